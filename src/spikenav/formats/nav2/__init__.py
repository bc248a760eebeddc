"""Nav2 maps in and out: map_server occupancy maps (YAML + image) and Route Server graphs (GeoJSON).

* :func:`map_parts` / :func:`write_map` / :func:`write_mask`: an occupancy map <-> an
  8-connected grid model (:mod:`spikenav.formats.nav2.gridmodel`, reading in
  :mod:`spikenav.formats.nav2.map_server`, the grid kept as a grid in
  :mod:`spikenav.formats.nav2.gridmap`, writing in :mod:`spikenav.formats.nav2.mapexport`);
* :func:`geojson_parts` / :func:`write_geojson`: a route graph <-> a model
  (:mod:`spikenav.formats.nav2.geojson`).

The readers return a model's parts (:class:`~spikenav.formats.parts.ModelParts`);
:func:`spikenav.model.model_from_map` and :func:`spikenav.model.model_from_geojson` build the
:class:`~spikenav.model.Model`. The old names here (``model_from_map``, ``model_from_geojson``,
``load_map``) still work and warn.
"""

from spikenav._util.deprecated import moved_names
from spikenav.formats.nav2.geojson import geojson_doc, geojson_parts, write_geojson
from spikenav.formats.nav2.gridmodel import cell_costs, map_frame, map_image, map_parts
from spikenav.formats.nav2.map_server import MapError, MapInfo, read_map
from spikenav.formats.nav2.mapexport import write_map, write_mask

__all__ = [
    "MapError",
    "MapInfo",
    "cell_costs",
    "geojson_doc",
    "geojson_parts",
    "map_frame",
    "map_image",
    "map_parts",
    "read_map",
    "write_geojson",
    "write_map",
    "write_mask",
]

#: These build a Model, so they moved up to :mod:`spikenav.model`; the old names warn and forward.
__getattr__ = moved_names(
    __name__, dict.fromkeys(("model_from_map", "model_from_geojson", "load_map"), "spikenav.model")
)
