"""spikenav: the Spiking Wavefront Planner with E-prop delay learning.

A robot learns traversal-cost maps online and plans with them (Espino, Bain, Krichmar 2024).

>>> import spikenav
>>> m = spikenav.Model.grid(5, 5)
>>> m.plan(start=(0, 0), goal=(4, 4)).path[-1]
(4, 4)
"""

from spikenav._version import __version__
from spikenav.core.errors import LegacyFormatError, ModelFileError, NoPathError, SpikenavError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import Calibration, CostLayers, CostMap
from spikenav.gym.registration import install as _install_gym
from spikenav.model import Model, load
from spikenav.planners.base import PlanResult

_install_gym()  # gymnasium.make("spikenav/Park-v0", ...) without importing Gymnasium here


def import_legacy(path) -> Model:
    """Read one of the authors' network pickles safely (see :mod:`spikenav.formats.authors.legacy`)."""
    from spikenav.formats.authors.legacy import import_legacy as _imp

    return _imp(path)


def from_nir(path_or_graph):
    """Rebuild the SWP planner from a NIR file or graph (see :mod:`spikenav.formats.nir.importer`).

    Parameters
    ----------
    path_or_graph : str, Path or nir.NIRGraph
        Written by ``spikenav export-nir``.

    Returns
    -------
    spikenav.formats.nir.importer.NirPlanner
        ``.plan(start, goal, backend="nir")`` gives the same spike times and path as the model.

    Raises
    ------
    NirExportError
        If nir is missing or the input is not an exported SWP network.
    """
    from spikenav.formats.nir.importer import from_nir as _from_nir

    return _from_nir(path_or_graph)


__all__ = [
    "Calibration", "CostLayers", "CostMap", "LegacyFormatError", "Model", "ModelFileError", "NoPathError",
    "PlanResult", "SpikenavError", "WaypointGraph", "from_nir", "import_legacy", "load", "__version__",
]
