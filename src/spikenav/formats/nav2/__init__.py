"""Nav2 maps in and out: map_server occupancy maps (YAML + image) and Route Server graphs (GeoJSON).

* :func:`model_from_map` / :func:`write_map` / :func:`write_mask`: an occupancy map <-> an
  8-connected grid model (:mod:`spikenav.formats.nav2.gridmodel`, reading in :mod:`spikenav.formats.nav2.map_server`,
  the grid kept as a grid in :mod:`spikenav.formats.nav2.gridmap`, writing in :mod:`spikenav.formats.nav2.mapexport`);
* :func:`model_from_geojson` / :func:`write_geojson`: a route graph <-> a model
  (:mod:`spikenav.formats.nav2.geojson`).
"""

from spikenav.formats.nav2.gridmodel import cell_costs, map_frame, map_image, model_from_map
from spikenav.formats.nav2.map_server import MapError, MapInfo, read_map
from spikenav.formats.nav2.mapexport import write_map, write_mask

__all__ = ["MapError", "MapInfo", "cell_costs", "map_frame", "map_image", "model_from_map", "read_map", "write_map", "write_mask"]
from spikenav.formats.nav2.geojson import geojson_doc, model_from_geojson, write_geojson

__all__ += ["geojson_doc", "model_from_geojson", "write_geojson"]


def load_map(path):
    """A model from a map YAML (imported as ``import-map`` does, defaults) or a model file
    (``.npz``: an imported map or route graph, a learned park); errors are the loaders' typed ones.
    """
    from pathlib import Path

    if Path(path).suffix.lower() in (".yaml", ".yml"):
        return model_from_map(path)
    from spikenav.model import load

    return load(path)


__all__ += ["load_map"]
