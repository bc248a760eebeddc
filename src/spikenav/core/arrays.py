"""Names for the numpy array types the core nouns and the planners pass around.

Every per-node and per-edge attribute is a one-dimensional numpy array of one of these dtypes;
the names keep signatures short (``IntArray`` rather than ``npt.NDArray[np.int64]``).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: Node ids, edge ids, CSR pointers, integer delays.
IntArray = npt.NDArray[np.int64]
#: Costs, lengths, coordinates.
FloatArray = npt.NDArray[np.float64]
#: Masks and visited flags.
BoolArray = npt.NDArray[np.bool_]
