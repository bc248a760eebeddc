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
from spikenav.model import import_legacy as _import_legacy
from spikenav.planners.base import PlanResult

_install_gym()  # gymnasium.make("spikenav/Park-v0", ...) without importing Gymnasium here


def import_legacy(path) -> Model:
    """Read one of the authors' network pickles safely (see :mod:`spikenav.formats.authors.legacy`).

    The pickle never reaches :mod:`pickle`: a small interpreter builds plain data only, and the
    result is checked against the format's schema (:func:`spikenav.model.import_legacy`).

    Parameters
    ----------
    path : str or Path
        A network pickle of the authors' release (``fixed_wgts.pkl``, ``wps/wp_N.pkl``).

    Returns
    -------
    Model
        Layers ``current``, ``obstacle``, ``gps_accuracy``, ``wifi``, ``slope``, ``blocked``.

    Raises
    ------
    LegacyFormatError
        On any structural problem or forbidden pickle content.

    Examples
    --------
    >>> import pickle, tempfile, pathlib
    >>> from spikenav import import_legacy
    >>> net = [(1, 2), 1, {0: (0, 0), 1: (0, 1)},
    ...        [[0, (33.6, -117.8), {1: [2.0]}, [], 0], [1, (33.6, -117.79995), {0: [4.0]}, [], 0]]]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "net.pkl"
    >>> _ = path.write_bytes(pickle.dumps(net))
    >>> model = import_legacy(path)
    >>> model.graph.n_nodes, list(model.layers.names)
    (2, ['current'])
    """
    return _import_legacy(path)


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

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import spikenav
    >>> from spikenav.formats.nir import export_nir
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "swp.nir"
    >>> _ = export_nir(spikenav.Model.grid(2, 3), path)
    >>> spikenav.from_nir(path).plan((0, 0), (1, 2), backend="nir").path
    [(0, 0), (0, 1), (1, 2)]
    """
    from spikenav.formats.nir.importer import from_nir as _from_nir

    return _from_nir(path_or_graph)


__all__ = [
    "Calibration",
    "CostLayers",
    "CostMap",
    "LegacyFormatError",
    "Model",
    "ModelFileError",
    "NoPathError",
    "PlanResult",
    "SpikenavError",
    "WaypointGraph",
    "from_nir",
    "import_legacy",
    "load",
    "__version__",
]
