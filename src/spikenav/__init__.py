"""spikenav: the Spiking Wavefront Planner with E-prop delay learning.

A robot learns traversal-cost maps online and plans with them (Espino, Bain, Krichmar 2024).

>>> import spikenav
>>> m = spikenav.Model.grid(5, 5)
>>> m.plan(start=(0, 0), goal=(4, 4)).path[-1]
(4, 4)
"""

from ._gym_registration import install as _install_gym
from ._version import __version__
from .errors import LegacyFormatError, ModelFileError, NoPathError, SpikenavError
from .graph import WaypointGraph
from .layers import Calibration, CostLayers, CostMap
from .model import Model, load
from .planners.base import PlanResult

_install_gym()  # gymnasium.make("spikenav/Park-v0", ...) without importing Gymnasium here


def import_legacy(path) -> Model:
    """Read one of the authors' network pickles safely (see :mod:`spikenav.io.legacy`)."""
    from .io.legacy import import_legacy as _imp

    return _imp(path)


def from_nir(path_or_graph):
    """Rebuild the SWP planner from a NIR file or graph (see :mod:`spikenav.io.nir_import`).

    Parameters
    ----------
    path_or_graph : str, Path or nir.NIRGraph
        Written by ``spikenav export-nir``.

    Returns
    -------
    spikenav.io.nir_import.NirPlanner
        ``.plan(start, goal, backend="nir")`` gives the same spike times and path as the model.

    Raises
    ------
    NirExportError
        If nir is missing or the input is not an exported SWP network.
    """
    from .io.nir_import import from_nir as _from_nir

    return _from_nir(path_or_graph)


__all__ = [
    "Calibration", "CostLayers", "CostMap", "LegacyFormatError", "Model", "ModelFileError", "NoPathError",
    "PlanResult", "SpikenavError", "WaypointGraph", "from_nir", "import_legacy", "load", "__version__",
]
