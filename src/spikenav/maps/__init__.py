"""Nav2 maps in and out: map_server occupancy maps (YAML + image) and Route Server graphs (GeoJSON).

* :func:`model_from_map` / :func:`write_map` / :func:`write_mask`: an occupancy map <-> an
  8-connected grid model (:mod:`spikenav.maps.gridmodel`, reading in :mod:`spikenav.maps.nav2`,
  the grid kept as a grid in :mod:`spikenav.maps.gridmap`, writing in :mod:`spikenav.maps.mapexport`);
* :func:`model_from_geojson` / :func:`write_geojson`: a route graph <-> a model
  (:mod:`spikenav.maps.geojson`).
"""

from .gridmodel import cell_costs, map_frame, map_image, model_from_map
from .mapexport import write_map, write_mask
from .nav2 import MapError, MapInfo, read_map

__all__ = ["MapError", "MapInfo", "cell_costs", "map_frame", "map_image", "model_from_map", "read_map", "write_map", "write_mask"]
from .geojson import geojson_doc, model_from_geojson, write_geojson

__all__ += ["geojson_doc", "model_from_geojson", "write_geojson"]


def load_map(path):
    """A model from a map YAML (imported as ``import-map`` does, defaults) or a model file
    (``.npz``: an imported map or route graph, a learned park); errors are the loaders' typed ones.
    """
    from pathlib import Path

    if Path(path).suffix.lower() in (".yaml", ".yml"):
        return model_from_map(path)
    from ..model import load

    return load(path)


__all__ += ["load_map"]
