"""A grid model written back as Nav2 reads maps: a map_server map, or a costmap filter mask.

* :func:`write_map` ``mode="trinary"``: map_saver's own encoding (254 free, 0 occupied, 205
  unknown; ``free_thresh`` 0.196 so that 205 reads back as unknown, ``occupied_thresh`` 0.65).
* :func:`write_map` ``mode="scale"``: each waypoint's cost ``c`` as the occupancy level
  ``v = round(11 (c - 1))`` (pixel ``255 - v``, ``free_thresh = 0``, ``occupied_thresh =
  100 / 255``, so map_io's ``rint(100 (occ - free) / (occupied - free))`` gives ``v`` back
  exactly); cells without a waypoint are occupied (pixel 0). Unknown cells of the imported map
  stay unknown: the image is then a grey + alpha PNG, unknown cells transparent (scale mode
  reads a pixel that is not opaque as unknown); without unknown cells it is a PGM.
* :func:`write_mask`: a layer as a costmap filter mask (same map_server encoding as scale, so
  mask values 0..100 are exact) plus the ``costmap_filter_info_server`` parameters:

  - ``keepout`` (filter type 0, base 0, multiplier 1): a cell of cost 10 (the ceiling) is
    forbidden (100); others carry their level (Nav2's "preferred lanes" values), 0 = no cost;
  - ``speed`` (filter type 1, speed limit in percent = mask value; 0 = no limit): a cell of
    cost ``c > 1`` is limited to ``round(100 / c)`` percent (the inverse of how
    ``import-map --speed`` reads a speed mask: ``min(10, 100 / percent)``).

Cells without a waypoint get mask value 0 (the map itself blocks them).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from spikenav._util.atomic import write_bytes_atomic, write_text_atomic
from spikenav.formats.nav2.gridmodel import (
    EXPORT_FREE_THRESH,
    EXPORT_OCCUPIED_THRESH,
    cell_costs,
    cost_level,
    map_frame,
)
from spikenav.formats.nav2.map_server import UNKNOWN, MapError

EXPORT_MODES = ("trinary", "scale")
MASK_KINDS = ("keepout", "speed")
#: map_saver's trinary pixels and the thresholds that read them back (205 stays unknown).
TRINARY_FREE, TRINARY_OCCUPIED, TRINARY_UNKNOWN = 254, 0, 205
TRINARY_THRESH = {"occupied_thresh": 0.65, "free_thresh": 0.196}
#: costmap_filter_info_server's filter types (CostmapFilterInfo.msg).
FILTER_TYPE = {"keepout": 0, "speed": 1}


def unknown_cells(model) -> np.ndarray:
    """(H, W) cells the imported map left unknown and that are no waypoint."""
    cells = getattr(model, "map_cells", None)
    g = model.graph
    if cells is None or cells.shape != g.shape:
        return np.zeros(g.shape, bool)
    return (cells == UNKNOWN) & (g.node_at < 0)


def _check_yaml(out_yaml) -> Path:
    out_yaml = Path(out_yaml)
    if out_yaml.suffix.lower() not in (".yaml", ".yml"):
        raise MapError(f"the output is a map YAML (.yaml), got {out_yaml.name}")
    return out_yaml


def image_path(out_yaml, model, mode: str) -> Path:
    """Where :func:`write_map` writes the image: a PNG for a scale map with unknown cells, else a PGM."""
    png = mode == "scale" and bool(unknown_cells(model).any())
    return Path(out_yaml).with_suffix(".png" if png else ".pgm")


def _write(out_yaml: Path, image: Path, img: np.ndarray, alpha: np.ndarray | None, doc: dict) -> None:
    import yaml
    from PIL import Image

    buf = io.BytesIO()
    if alpha is None:
        Image.fromarray(img, "L").save(buf, format="PPM")
    else:
        Image.fromarray(np.dstack([img, alpha]), "LA").save(buf, format="PNG")
    write_bytes_atomic(image, buf.getvalue())
    write_text_atomic(out_yaml, yaml.safe_dump({"image": image.name, **doc}, sort_keys=False))


def write_map(model, out_yaml: str | Path, layers=None, mode: str = "scale") -> dict:
    """Write ``model`` as a map_server map (see the module notes); returns a summary.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import read_map, write_map
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "map.yaml"
    >>> summary = write_map(Model.grid(2, 3, spacing_m=0.5, removed=[(0, 2)]), out, layers="current")
    >>> summary["mode"], summary["width"], summary["height"], summary["cells"]
    ('scale', 3, 2, 5)
    >>> read_map(out).cells.tolist()  # the removed cell reads back occupied
    [[0, 0, 100], [0, 0, 0]]
    """
    if mode not in EXPORT_MODES:
        raise MapError(f"--mode is trinary or scale, got {mode!r}")
    out_yaml = _check_yaml(out_yaml)
    res, origin = map_frame(model)
    cost, exact = cell_costs(model, layers)
    node = np.isfinite(cost)
    unknown = unknown_cells(model)
    frame = {"resolution": res, "origin": [float(v) for v in origin], "negate": 0}
    alpha = None
    if mode == "trinary":
        img = np.where(node, TRINARY_FREE, np.where(unknown, TRINARY_UNKNOWN, TRINARY_OCCUPIED)).astype(np.uint8)
        doc = {"mode": "trinary", **frame, **TRINARY_THRESH}
    else:
        img = np.zeros(cost.shape, np.uint8)
        img[node] = (255 - cost_level(cost[node])).astype(np.uint8)
        if unknown.any():
            alpha = np.where(unknown, 0, 255).astype(np.uint8)
        doc = {"mode": "scale", **frame, "occupied_thresh": EXPORT_OCCUPIED_THRESH, "free_thresh": EXPORT_FREE_THRESH}
    image = image_path(out_yaml, model, mode)
    _write(out_yaml, image, img, alpha, doc)
    return {
        "yaml": str(out_yaml),
        "image": str(image),
        "mode": mode,
        "width": img.shape[1],
        "height": img.shape[0],
        "resolution": res,
        "origin": list(origin),
        "cells": int(node.sum()),
        "unknown": int(unknown.sum()),
        "layers": list(model.layers.resolve(layers)),
        "per_cell_exact": exact,
    }


def mask_values(cost: np.ndarray, kind: str) -> np.ndarray:
    """(H, W) int mask values 0..100 of per-cell costs (NaN: no waypoint -> 0); see the module notes."""
    node = np.isfinite(cost)
    c = np.where(node, cost, 1.0)
    if kind == "keepout":
        v = np.where(c >= 10.0 - 1e-9, 100, cost_level(c))
    elif kind == "speed":
        v = np.where(c > 1.0 + 1e-12, np.clip(np.rint(100.0 / c), 1, 100), 0)
    else:
        raise MapError(f"--mask is keepout or speed, got {kind!r}")
    return np.where(node, v, 0).astype(np.int64)


def filter_info_path(out_yaml) -> Path:
    """Return the path of the ``<stem>_filter_info.yaml`` written beside the mask ``out_yaml``."""
    p = Path(out_yaml)
    return p.with_name(p.stem + "_filter_info.yaml")


def write_mask(model, out_yaml: str | Path, kind: str, layers=None) -> dict:
    """Write a layer (or the query's combination) as a Nav2 costmap filter mask: the map_server
    YAML + PGM and ``<stem>_filter_info.yaml`` (``costmap_filter_info_server`` parameters).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav import Model
    >>> from spikenav.formats.nav2 import write_mask
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "keepout.yaml"
    >>> summary = write_mask(Model.grid(2, 3), out, "keepout", layers="current")
    >>> summary["filter_type"], summary["marked"], pathlib.Path(summary["filter_info"]).name
    (0, 0, 'keepout_filter_info.yaml')
    """
    import yaml

    out_yaml = _check_yaml(out_yaml)
    res, origin = map_frame(model)
    cost, exact = cell_costs(model, layers)
    values = mask_values(cost, kind)
    img = (255 - values).astype(np.uint8)  # scale mode with these thresholds reads 255 - x back exactly
    doc = {
        "mode": "scale",
        "resolution": res,
        "origin": [float(v) for v in origin],
        "negate": 0,
        "occupied_thresh": EXPORT_OCCUPIED_THRESH,
        "free_thresh": EXPORT_FREE_THRESH,
    }
    image = out_yaml.with_suffix(".pgm")
    info = {
        "costmap_filter_info_server": {
            "ros__parameters": {
                "type": FILTER_TYPE[kind],
                "filter_info_topic": "/costmap_filter_info",
                "mask_topic": f"/{kind}_filter_mask",
                "base": 0.0,
                "multiplier": 1.0,
            }
        }
    }
    _write(out_yaml, image, img, None, doc)
    write_text_atomic(filter_info_path(out_yaml), yaml.safe_dump(info, sort_keys=False))
    return {
        "yaml": str(out_yaml),
        "image": str(image),
        "filter_info": str(filter_info_path(out_yaml)),
        "mask": kind,
        "filter_type": FILTER_TYPE[kind],
        "base": 0.0,
        "multiplier": 1.0,
        "width": img.shape[1],
        "height": img.shape[0],
        "marked": int((values > 0).sum()),
        "layers": list(model.layers.resolve(layers)),
        "per_cell_exact": exact,
    }
