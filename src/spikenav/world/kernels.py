"""The simulator's compiled kernels and their index constants, under one name.

See :mod:`.indices` for the vectors' layouts, :mod:`.terrain_kernels`, :mod:`.pedestrians`,
:mod:`.lidar` and :mod:`.leg` for the kernels.
"""

from .indices import *  # noqa: F403
from .indices import N_STATE, N_STATE_V1  # noqa: F401
from .leg import run_leg, truth_kernel  # noqa: F401
from .pedestrians import init_pedestrians, move_pedestrians  # noqa: F401
from .terrain_kernels import height, heights_at, surface_at  # noqa: F401
