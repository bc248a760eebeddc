"""The array types the robot's compiled kernels pass around (state, parameters, accumulators, counters)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: Float vectors and tables: the robot state ``R``, the parameters ``P``, a leg's accumulators ``L``.
FloatArray = npt.NDArray[np.float64]
#: Integer vectors: handled-reading counters, stamps, node ids.
IntArray = npt.NDArray[np.int64]
#: LiDAR hit flags of one scan (1: the beam hit something in range).
HitArray = npt.NDArray[np.int8]
