"""spikenav: the Spiking Wavefront Planner with E-prop delay learning.

A robot learns traversal-cost maps online and plans with them (Espino, Bain, Krichmar 2024).

>>> import spikenav
>>> m = spikenav.Model.grid(5, 5)
>>> m.plan(start=(0, 0), goal=(4, 4)).path[-1]
(4, 4)
"""

from .errors import LegacyFormatError, ModelFileError, NoPathError, SpikenavError
from .graph import WaypointGraph
from .layers import Calibration, CostLayers, CostMap
from .model import Model, load
from .planners.base import PlanResult

__version__ = "0.1.0"


def import_legacy(path) -> Model:
    """Read one of the authors' network pickles safely (see :mod:`spikenav.io.legacy`)."""
    from .io.legacy import import_legacy as _imp

    return _imp(path)


__all__ = [
    "Calibration", "CostLayers", "CostMap", "LegacyFormatError", "Model", "ModelFileError", "NoPathError",
    "PlanResult", "SpikenavError", "WaypointGraph", "import_legacy", "load", "__version__",
]
