"""Models from files: each reader of :mod:`spikenav.formats` returns a model's parts, and the model is built here.

The model layer sits above the file formats: a reader returns
:class:`~spikenav.formats.parts.ModelParts` and :meth:`Model.from_parts
<spikenav.model.learned_map.Model.from_parts>` builds the model, so no format imports the
model it describes. The readers are imported where they are used, so that ``import spikenav``
loads none of the formats (nor numba, which the inflation layer compiles with).
"""

from __future__ import annotations

from pathlib import Path

from spikenav.model.learned_map import Model

__all__ = ["import_legacy", "inflate_model", "load", "load_map", "model_from_geojson", "model_from_map"]


# Each reader below is a public entry point with its own numpydoc docstring: their Parameters,
# The readers' Returns and Raises sections repeat by design, each telling what reaches its caller.
def load(path: str | Path) -> Model:
    """Read a model file written by :meth:`Model.save` (:mod:`spikenav.formats.modelfile`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Model

    Raises
    ------
    ModelFileError
        If the file is missing, not a spikenav model, of a newer version, too large for the
        limits, or inconsistent.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.model import Model, load
    >>> path = Model.grid(2, 3).save(pathlib.Path(tempfile.mkdtemp()) / "model.npz")
    >>> load(path).graph.n_nodes
    6
    """
    from spikenav.formats.modelfile import load as read_parts

    return Model.from_parts(read_parts(path))


# Its Returns and Raises sections repeat load's by design (see above).
def import_legacy(path: str | Path) -> Model:
    """Read one of the authors' network pickles safely (:func:`spikenav.formats.authors.legacy.legacy_parts`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Model

    Raises
    ------
    LegacyFormatError
        On any structural problem or forbidden pickle content (the pickle never reaches :mod:`pickle`).

    Examples
    --------
    >>> import pickle, tempfile, pathlib
    >>> from spikenav.model import import_legacy
    >>> net = [(1, 2), 1, {0: (0, 0), 1: (0, 1)},
    ...        [[0, (33.6, -117.8), {1: [2.0]}, [], 0], [1, (33.6, -117.79995), {0: [4.0]}, [], 0]]]
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "net.pkl"
    >>> _ = path.write_bytes(pickle.dumps(net))
    >>> import_legacy(path).plan((0, 0), (0, 1), layers="current").path
    [(0, 0), (0, 1)]
    """
    from spikenav.formats.authors.legacy import legacy_parts

    return Model.from_parts(legacy_parts(path))


# Written out, not shared: grid_from_map's parameters, spelled out so the signature documents itself.
def model_from_map(
    path: str | Path,
    unknown: str = "blocked",
    layer: str = "occupancy",
    masks=(),
    downsample: int = 1,
    costs: str = "metric",
    inflation=None,
) -> Model:
    r"""Import a Nav2 map_server map (YAML + image) as a grid model (``spikenav import-map``).

    Parameters are those of :func:`spikenav.formats.nav2.gridmodel.grid_from_map`: ``unknown``
    (``"blocked"`` or ``"free"``), the occupancy ``layer``'s name, ``masks`` (``(name, yaml,
    kind)``), ``downsample`` (pixels per cell side), ``costs`` (``"metric"`` or ``"cell"``) and
    an optional :class:`~spikenav.formats.nav2.inflation.Inflation`.

    Returns
    -------
    Model
        One waypoint per traversable cell, 8-connected, with the map's cells in ``map_cells``.

    Raises
    ------
    MapError
        A bad map or mask, no traversable cell, or more cells than fit the memory.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.model import model_from_map
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "map.pgm").write_bytes(b"P5 3 2 255 " + bytes([254, 254, 254, 254, 0, 254]))
    >>> _ = (d / "map.yaml").write_text("image: map.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n"
    ...                                 "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    >>> model = model_from_map(d / "map.yaml")
    >>> model.graph.n_nodes, model.map_cells.shape
    (5, (2, 3))
    """
    from spikenav.formats.nav2.gridmodel import map_parts

    return Model.from_parts(map_parts(path, unknown, layer, masks, downsample, costs, inflation))


def model_from_geojson(path: str | Path, layer: str = "cost") -> Model:
    """Import a Nav2 Route Server graph (GeoJSON) as a model (``spikenav import-graph``).

    Parameters
    ----------
    path : str or Path
    layer : str
        Name of the layer that holds the edges' ``cost`` (see :mod:`spikenav.formats.nav2.geojson`).

    Returns
    -------
    Model
        Node ``k`` (ascending id) at cell ``(0, k)``; every edge a synapse.

    Raises
    ------
    MapError
        No nodes, non-numeric coordinates, an edge whose end is not a node, bad costs.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> from spikenav.model import model_from_geojson
    >>> point = lambda i, x: {"type": "Feature", "properties": {"id": i},
    ...                       "geometry": {"type": "Point", "coordinates": [x, 0.0]}}
    >>> edge = {"type": "Feature", "properties": {"id": 9, "startid": 1, "endid": 2, "cost": 3.0},
    ...         "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 0]]}}
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "graph.geojson"
    >>> _ = path.write_text(json.dumps({"type": "FeatureCollection", "features": [point(1, 0.0), point(2, 1.0), edge]}))
    >>> model = model_from_geojson(path)
    >>> model.graph.n_edges, model.layers["cost"].tolist()
    (1, [3.0])
    """
    from spikenav.formats.nav2.geojson import geojson_parts

    return Model.from_parts(geojson_parts(path, layer=layer))


def load_map(path: str | Path) -> Model:
    """A model from a map YAML (imported as ``spikenav import-map`` does, defaults) or a model file.

    Parameters
    ----------
    path : str or Path
        ``.yaml`` / ``.yml``: a Nav2 map; anything else: a model file (an imported map or route
        graph, a learned park).

    Returns
    -------
    Model

    Raises
    ------
    MapError, ModelFileError
        As :func:`model_from_map` and :func:`load`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.model import Model, load_map
    >>> path = Model.grid(2, 2).save(pathlib.Path(tempfile.mkdtemp()) / "park.npz")
    >>> load_map(path).graph.shape
    (2, 2)
    """
    if Path(path).suffix.lower() in (".yaml", ".yml"):
        return model_from_map(path)
    return load(path)


def inflate_model(model: Model, inflation) -> Model:
    """A grid model with Nav2's inflation layer applied (:func:`spikenav.formats.nav2.inflation.inflated_parts`).

    Parameters
    ----------
    model : Model
        An 8-connected grid model (an imported map).
    inflation : spikenav.formats.nav2.inflation.Inflation

    Returns
    -------
    Model
        Lethal waypoints dropped, every step's cost raised to at least the inflated cost of the cell it enters.

    Raises
    ------
    MapError
        If ``model`` is not an 8-connected grid model.

    Examples
    --------
    >>> import numpy as np
    >>> from spikenav.core.layers import CostLayers
    >>> from spikenav.model import Model, inflate_model
    >>> from spikenav.formats.nav2.gridmap import grid_graph
    >>> from spikenav.formats.nav2.inflation import Inflation
    >>> keep = np.ones((5, 5), bool)
    >>> keep[2, 2] = False
    >>> graph = grid_graph(keep, 0.5, (0.0, 0.0, 0.0))
    >>> model = Model(graph, CostLayers(graph.n_edges, ("cost",)), meta={"map": {"resolution": 0.5, "origin": [0, 0, 0]}})
    >>> inflated = inflate_model(model, Inflation(inscribed_radius=0.5, inflation_radius=1.0, cost_scaling_factor=3.0))
    >>> model.graph.n_nodes, inflated.graph.n_nodes  # the four cells beside the obstacle are lethal
    (24, 20)
    >>> bool(inflated.layers["cost"].max() > 1.0)  # steps near it cost more
    True
    """
    from spikenav.formats.nav2.inflation import inflated_parts

    return Model.from_parts(inflated_parts(model, inflation))
