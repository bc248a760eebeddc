"""Grid maps stored as grids, native resolution, export-map (unknown kept, trinary and scale)
and costmap filter masks. Pixels written here are read back with the independent map_io
reference of test_nav2_read (reference_cell), not with spikenav's reader."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
import yaml
from PIL import Image
from tests.test_nav2_read import reference_cell

from spikenav.formats.modelfile import dumps
from spikenav.formats.nav2 import write_map, write_mask
from spikenav.formats.nav2.gridmodel import grid_from_map
from spikenav.model import load, model_from_map


def _map(tmp_path, img: np.ndarray, mode="trinary", name="m", alpha=None, **extra):
    ext = "pgm" if alpha is None else "png"
    im = Image.fromarray(img.astype(np.uint8), "L") if alpha is None else Image.fromarray(np.dstack([img, alpha]), "LA")
    im.save(tmp_path / f"{name}.{ext}")
    doc = {
        "image": f"{name}.{ext}",
        "resolution": 0.05,
        "origin": [-3.0, 2.5, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": mode,
        **extra,
    }
    (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(doc))
    return tmp_path / f"{name}.yaml"


def _office(rng, h=23, w=31, scale=False):
    img = np.full((h, w), 254, np.uint8)
    img[0] = img[-1] = img[:, 0] = img[:, -1] = 0
    img[5:15, 10] = 0
    img[rng.random((h, w)) < 0.15] = 205  # unknown
    if scale:
        mid = rng.random((h, w)) < 0.3
        img[mid] = rng.integers(120, 250, mid.sum())
    return img


def _reference_image(yaml_path):
    """The exported image read back pixel by pixel with the map_io reference."""
    doc = yaml.safe_load(yaml_path.read_text())
    im = Image.open(yaml_path.parent / doc["image"])
    has_alpha = im.mode in ("LA", "RGBA")
    w, h = im.size
    return np.array(
        [
            [
                reference_cell(
                    im.getpixel((x, r)),
                    has_alpha,
                    8,
                    doc["mode"],
                    doc["negate"],
                    doc["occupied_thresh"],
                    doc["free_thresh"],
                )
                for x in range(w)
            ]
            for r in range(h)
        ]
    )


def _same_model(a, b):
    assert a.graph.shape == b.graph.shape
    np.testing.assert_array_equal(a.graph.rowcol, b.graph.rowcol)
    np.testing.assert_array_equal(a.graph.indptr, b.graph.indptr)
    np.testing.assert_array_equal(a.graph.indices, b.graph.indices)
    np.testing.assert_array_equal(a.graph.xy, b.graph.xy)
    for name in a.layers.names:
        np.testing.assert_array_equal(a.layers[name], b.layers[name])


@pytest.mark.parametrize("mode", ["trinary", "scale"])
def test_export_keeps_unknown_and_reimports_the_same_model(tmp_path, mode):
    rng = np.random.default_rng(3)
    src = _office(rng, scale=mode == "scale")
    alpha = np.where(src == 205, 0, 255).astype(np.uint8) if mode == "scale" else None  # scale: unknown is transparent
    m = model_from_map(_map(tmp_path, src, mode, alpha=alpha))
    info = write_map(m, tmp_path / "out" / "e.yaml", mode=mode)
    got = _reference_image(tmp_path / "out" / "e.yaml")
    want = _reference_image(tmp_path / "m.yaml")
    if mode == "trinary":  # 205 stays 205 in the file, and reads back unknown
        back = np.asarray(Image.open(info["image"]))
        np.testing.assert_array_equal(back, np.where(src == 205, 205, np.where(src == 0, 0, 254)))
    np.testing.assert_array_equal(got, want)  # every cell as map_io reads it: unknown, occupied, levels
    assert info["unknown"] == int((want == -1).sum()) > 0
    _same_model(m, model_from_map(tmp_path / "out" / "e.yaml"))


def test_learned_costs_exported_in_scale_mode(tmp_path):
    rng = np.random.default_rng(4)
    m = model_from_map(_map(tmp_path, _office(rng)))
    g = m.graph
    cell_cost = 1 + rng.integers(0, 100, g.n_nodes) / 11  # a learned per-cell cost on the level grid
    m.layers.add("learned", cell_cost[g.indices])
    layer = "learned"
    write_map(m, tmp_path / "l.yaml", layers=layer, mode="scale")
    vals = _reference_image(tmp_path / "l.yaml")
    r, c = g.rowcol[:, 0], g.rowcol[:, 1]
    np.testing.assert_array_equal(vals[r, c], np.rint((cell_cost - 1) * 11))  # map_io's values are the levels
    back = model_from_map(tmp_path / "l.yaml")
    np.testing.assert_allclose(back.layers["occupancy"], m.layers[layer], rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", ["keepout", "speed"])
def test_costmap_filter_mask_round_trip(tmp_path, kind):
    rng = np.random.default_rng(5)
    m = model_from_map(_map(tmp_path, _office(rng)))
    g = m.graph
    cost = np.where(rng.random(g.n_nodes) < 0.2, 10.0, 1 + rng.integers(0, 100, g.n_nodes) / 11)
    cost[rng.random(g.n_nodes) < 0.3] = 1.0
    m.layers.add("learned", cost[g.indices])
    info = write_mask(m, tmp_path / "mask.yaml", kind, layers="learned")
    fi = yaml.safe_load((tmp_path / "mask_filter_info.yaml").read_text())["costmap_filter_info_server"][
        "ros__parameters"
    ]
    assert (fi["type"], fi["base"], fi["multiplier"]) == ({"keepout": 0, "speed": 1}[kind], 0.0, 1.0)
    vals = _reference_image(tmp_path / "mask.yaml")  # what map_server serves, by the independent reader
    r, c = g.rowcol[:, 0], g.rowcol[:, 1]
    if kind == "keepout":
        want = [100 if x == 10.0 else int(round((x - 1) * 11)) for x in cost]
    else:  # Nav2's speed limit in percent = base + multiplier * value; 0 = no limit
        want = [0 if x == 1.0 else min(100, max(1, int(np.rint(100 / x)))) for x in cost]
    np.testing.assert_array_equal(vals[r, c], want)
    assert info["marked"] == int(np.count_nonzero(want))
    # spikenav reads its own mask back as Nav2's filters mean it
    y = tmp_path / "m.yaml"
    back = model_from_map(y, masks=[("mask", tmp_path / "mask.yaml", kind)])
    keep = {tuple(rc) for rc in back.graph.rowcol}
    for k, (rr, cc) in enumerate(g.rowcol):
        if kind == "keepout" and cost[k] == 10.0:
            assert (rr, cc) not in keep  # forbidden
    per_cell = {tuple(back.graph.rowcol[v]): back.layers["mask"][e] for e, v in enumerate(back.graph.indices)}
    for k, rc in enumerate(map(tuple, g.rowcol)):
        if rc not in per_cell:
            continue
        expect = cost[k] if kind == "keepout" else (1.0 if want[k] == 0 else min(10.0, 100.0 / want[k]))
        assert per_cell[rc] == pytest.approx(expect, abs=1e-12)


def test_grid_storage_and_old_files(tmp_path):
    rng = np.random.default_rng(6)
    y = _map(tmp_path, _office(rng, scale=True), "scale")
    m = model_from_map(y)
    m.save(tmp_path / "g.npz")
    with zipfile.ZipFile(tmp_path / "g.npz") as zf:
        names = set(zf.namelist())
        meta = json.loads(zf.read("meta.json"))
    assert meta["version"] == 2 and meta["storage"] == "grid" and "indices.npy" not in names
    back = load(tmp_path / "g.npz")
    _same_model(m, back)
    np.testing.assert_array_equal(back.map_cells, m.map_cells)
    # a version 1 file (explicit edges, written before the grid storage) still loads
    raw = dumps(m)
    with zipfile.ZipFile(__import__("io").BytesIO(raw)) as zf:
        parts = {n: zf.read(n) for n in zf.namelist() if n != "map_cells.npy"}
    meta1 = json.loads(parts["meta.json"])
    meta1["version"] = 1
    parts["meta.json"] = json.dumps(meta1).encode()
    with zipfile.ZipFile(tmp_path / "v1.npz", "w") as zf:
        for n, b in parts.items():
            zf.writestr(n, b)
    old = load(tmp_path / "v1.npz")
    _same_model(m, old)
    assert old.map_cells is None
    # a learned layer that differs per edge is stored with explicit edges
    m.layers.add("learned", 1 + rng.random(m.graph.n_edges))
    m.save(tmp_path / "e.npz")
    with zipfile.ZipFile(tmp_path / "e.npz") as zf:
        assert json.loads(zf.read("meta.json")).get("storage") is None and "indices.npy" in zf.namelist()
    _same_model(m, load(tmp_path / "e.npz"))


def test_warehouse_sized_map_imports_at_native_resolution(tmp_path):
    """Nav2's warehouse map is 1674 x 1006 with 1,422,292 free cells: over the old 1 M cap."""
    h, w = 1006, 1674
    img = np.full((h, w), 205, np.uint8)  # unknown, free shelves of aisles inside a wall
    img[:, :2] = img[:, -2:] = img[:2] = img[-2:] = 0
    inner = img[2:-2, 2:-2].reshape(-1)
    inner[:1_422_292] = 254
    img[2:-2, 2:-2] = inner.reshape(h - 4, w - 4)
    assert int((img == 254).sum()) == 1_422_292
    gm = grid_from_map(_map(tmp_path, img))
    assert gm.n_nodes == 1_422_292 and gm.meta["map"]["downsample"] == 1
    from spikenav.formats.modelfile import save_grid

    save_grid(gm, tmp_path / "w.npz")
    with zipfile.ZipFile(tmp_path / "w.npz") as zf:
        assert sum(i.file_size for i in zf.infolist()) < 3 * h * w  # a few bytes per cell, no edge arrays


def test_memory_limits_name_the_size_that_fits(tmp_path, monkeypatch):
    from spikenav.formats.nav2 import MapError
    from spikenav.formats.nav2 import map_server as nav2

    y = _map(tmp_path, np.full((200, 300), 254, np.uint8))
    monkeypatch.setattr(nav2, "available_memory", lambda: 100_000)  # a fault impossible otherwise: 100 kB free
    with pytest.raises(MapError, match=r"at most 12,500 pixels fit"):
        model_from_map(y)


def test_trinary_cells_are_stored_as_bit_planes_and_version_2_files_still_load(tmp_path, monkeypatch):
    from spikenav.core.errors import ModelFileError
    from spikenav.formats import gridfile

    rng = np.random.default_rng(8)
    img = _office(rng, h=37, w=29)  # 37 x 29: not a whole number of bytes per plane
    img[rng.random(img.shape) < 0.1] = 205  # unknown
    y = _map(tmp_path, img, "trinary")
    m = model_from_map(y)
    expect = np.array(
        [[reference_cell(int(v), False, 8, "trinary", 0, 0.65, 0.196) for v in row] for row in img], np.int8
    )
    assert set(np.unique(expect)) == {-1, 0, 100}
    m.save(tmp_path / "v3.npz")
    with zipfile.ZipFile(tmp_path / "v3.npz") as zf:
        names, meta = set(zf.namelist()), json.loads(zf.read("meta.json"))
    assert meta["version"] == 3 and "grid_cell_planes.npy" in names and "grid_cells.npy" not in names
    back = load(tmp_path / "v3.npz")
    _same_model(m, back)
    np.testing.assert_array_equal(back.map_cells, expect)
    monkeypatch.setattr(gridfile, "cell_planes", lambda cells: None)  # as spikenav wrote grid files before
    m.save(tmp_path / "v2.npz")
    monkeypatch.undo()
    with zipfile.ZipFile(tmp_path / "v2.npz") as zf:
        assert json.loads(zf.read("meta.json"))["version"] == 2 and "grid_cells.npy" in zf.namelist()
    old = load(tmp_path / "v2.npz")
    _same_model(m, old)
    np.testing.assert_array_equal(old.map_cells, expect)
    with zipfile.ZipFile(tmp_path / "v3.npz") as zf:  # a cell both free and occupied is refused
        parts = {n: zf.read(n) for n in zf.namelist()}
    planes = np.load(__import__("io").BytesIO(parts["grid_cell_planes.npy"]))
    planes[1] |= planes[0]
    buf = __import__("io").BytesIO()
    np.save(buf, planes)
    parts["grid_cell_planes.npy"] = buf.getvalue()
    with zipfile.ZipFile(tmp_path / "bad.npz", "w") as zf:
        for n, b in parts.items():
            zf.writestr(n, b)
    with pytest.raises(ModelFileError, match="both free and occupied"):
        load(tmp_path / "bad.npz")


def test_the_cost_modes_are_the_ones_the_metric_costs_compute():
    from spikenav.formats.nav2 import gridmodel, metric

    assert gridmodel.COST_MODES == ("metric", "cell") and not hasattr(metric, "COST_MODES")


@pytest.mark.parametrize(
    "negate,occ_t,free_t,unknown",
    [(0, 0.65, 0.196, "blocked"), (1, 0.65, 0.196, "free"), (0, 0.9, 0.05, "free"), (1, 0.3, 0.1, "blocked")],
)
def test_a_plain_import_stores_the_planes_of_every_pixel_value_without_making_the_cells(
    tmp_path, negate, occ_t, free_t, unknown
):
    """Every 8-bit value, through the import's one-comparison planes, against map_io's reading."""
    from spikenav.formats.modelfile import save_grid

    rng = np.random.default_rng(3)
    img = np.concatenate([np.arange(256), rng.integers(0, 256, 37 * 11 - 256)]).reshape(37, 11).astype(np.uint8)
    y = _map(tmp_path, img, "trinary", negate=negate, occupied_thresh=occ_t, free_thresh=free_t)
    expect = np.array(
        [[reference_cell(int(v), False, 8, "trinary", negate, occ_t, free_t) for v in row] for row in img], np.int8
    )
    gm = grid_from_map(y, unknown=unknown)
    assert gm.planes is not None and gm._cells is None  # the cells were not made by the import
    np.testing.assert_array_equal(gm.nodes, (expect == 0) | ((expect == -1) & (unknown == "free")))
    np.testing.assert_array_equal(gm.cells, expect)  # made from the planes when read
    assert not gm.cells.flags.writeable
    save_grid(gm, tmp_path / "m.npz")
    np.testing.assert_array_equal(load(tmp_path / "m.npz").map_cells, expect)
    gm.cells = np.zeros_like(expect)  # new cells: the import's planes no longer describe them
    assert gm.planes is None and gm.stored_planes() is None
