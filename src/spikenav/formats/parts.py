"""What a reader returns: the parts of a model (graph, layers, metadata, map cells), not a Model.

Every importer in :mod:`spikenav.formats` (model files, the authors' pickles, Nav2 maps and route
graphs) reads a file into these parts; :class:`spikenav.model.Model` is built from them one
layer up (:meth:`spikenav.model.Model.from_parts`), so the file formats never import the model
they describe and data flows one way (``docs/architecture.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import CostLayers

__all__ = ["ModelParts"]


@dataclass
class ModelParts:
    """A model's parts as a reader returns them: graph, layers, metadata and the map's cells.

    It has the data attributes of :class:`spikenav.model.Model` (and :meth:`copy`), so code that
    only reads a model's graph and layers takes either.

    Parameters
    ----------
    graph : WaypointGraph
        The waypoints and their directed edges.
    layers : CostLayers
        One value per edge of ``graph`` in each named layer.
    meta : dict
        JSON-serialisable provenance (source, map, route graph, ...).
    map_cells : (H, W) int8 array, optional
        Occupancy of the map a grid model was imported from (-1 unknown), or None.

    Examples
    --------
    >>> from spikenav.core.graph import WaypointGraph
    >>> from spikenav.core.layers import CostLayers
    >>> from spikenav.formats.parts import ModelParts
    >>> g = WaypointGraph.grid(2, 2)
    >>> parts = ModelParts(g, CostLayers(g.n_edges, ("current",)), {"source": "example"})
    >>> parts.graph.n_nodes, list(parts.layers.names), parts.map_cells is None
    (4, ['current'], True)
    >>> other = parts.copy()  # its own layers
    >>> other.layers["current"] = [4.0] * g.n_edges
    >>> float(parts.layers["current"].max()), float(other.layers["current"].max())
    (1.0, 4.0)
    """

    graph: WaypointGraph
    layers: CostLayers
    meta: dict = field(default_factory=dict)
    map_cells: npt.NDArray[np.int8] | None = None

    def copy(self) -> ModelParts:
        """A copy with its own layers and metadata (the graph and the map's cells are shared).

        Returns
        -------
        ModelParts
            See the class's example.
        """
        return ModelParts(self.graph, self.layers.copy(), dict(self.meta), self.map_cells)
