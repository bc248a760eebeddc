"""Array types of the SWP's kernels and engines (numpy.typing), named once.

Kernels take arrays of whichever integer width their caller chose (delays stored in ``uint8``,
cell tables in ``int32``, ...), so an integer array is any integer dtype.
"""

from __future__ import annotations

from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

#: An array of any integer dtype.
IntArray: TypeAlias = npt.NDArray[np.integer[Any]]
#: First-spike times, causes, node paths.
I64Array: TypeAlias = npt.NDArray[np.int64]
#: Lengths in metres.
F64Array: TypeAlias = npt.NDArray[np.float64]
#: An array of any dtype the kernels accept (lengths or integers).
NumArray: TypeAlias = npt.NDArray[Any]
#: A scalar integer in compiled code: a Python int or a numpy one (``np.int64(...)``, an element).
Int: TypeAlias = int | np.integer[Any]
