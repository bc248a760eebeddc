"""The simulator's compiled kernels and their index constants, under one name.

See :mod:`.indices` for the vectors' layouts, :mod:`.terrain_kernels`, :mod:`.pedestrians`,
:mod:`.lidar` and :mod:`.leg` for the kernels.
"""

from spikenav.worlds.park.indices import *  # noqa: F403
from spikenav.worlds.park.indices import N_STATE, N_STATE_V1  # noqa: F401
from spikenav.worlds.park.leg import run_leg, truth_kernel  # noqa: F401
from spikenav.worlds.park.pedestrians import init_pedestrians, move_pedestrians  # noqa: F401
from spikenav.worlds.park.terrain_kernels import height, heights_at, surface_at  # noqa: F401
