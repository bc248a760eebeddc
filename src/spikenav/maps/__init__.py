"""Nav2 maps in and out: map_server occupancy maps (YAML + image) and Route Server graphs (GeoJSON).

* :func:`model_from_map` / :func:`write_map`: an occupancy map <-> an 8-connected grid model
  (:mod:`spikenav.maps.gridmodel`, reading in :mod:`spikenav.maps.nav2`);
* :func:`model_from_geojson` / :func:`write_geojson`: a route graph <-> a model
  (:mod:`spikenav.maps.geojson`).
"""

from .gridmodel import cell_costs, map_frame, map_image, model_from_map, write_map
from .nav2 import MapError, MapInfo, read_map

__all__ = ["MapError", "MapInfo", "cell_costs", "map_frame", "map_image", "model_from_map", "read_map", "write_map"]
from .geojson import geojson_doc, model_from_geojson, write_geojson  # noqa: E402

__all__ += ["geojson_doc", "model_from_geojson", "write_geojson"]
