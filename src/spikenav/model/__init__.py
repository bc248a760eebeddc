"""The model: a waypoint graph with its learned cost layers, planned on, saved, and read from files.

* :class:`Model` (:mod:`spikenav.model.learned_map`): the graph, the layers and planning on them;
* :func:`load`, :func:`import_legacy`, :func:`model_from_map`, :func:`model_from_geojson`,
  :func:`load_map`, :func:`inflate_model` (:mod:`spikenav.model.readers`): models from our model
  files, the authors' pickles and Nav2's maps and route graphs.

Examples
--------
>>> from spikenav.model import Model
>>> Model.grid(3, 3).plan((0, 0), (2, 2)).path[-1]
(2, 2)
"""

from spikenav.model.learned_map import Model
from spikenav.model.readers import import_legacy, inflate_model, load, load_map, model_from_geojson, model_from_map

__all__ = ["Model", "import_legacy", "inflate_model", "load", "load_map", "model_from_geojson", "model_from_map"]
