"""Nav2 maps in and out: maps we write ourselves, read back and compared with independent readings.

Pixels are decoded independently with numpy from the raw PGM bytes; route graphs are checked
with scipy's Dijkstra; the commands are run through the real CLI (one-line errors, exit 2,
nothing written).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from spikenav.cli.main import main
from spikenav.formats.nav2 import MapError, write_geojson, write_map
from spikenav.formats.nav2.gridmodel import occupancy_cost
from spikenav.model import Model, load, model_from_geojson, model_from_map


def _pgm(path, arr, maxval=255):
    """Write a binary PGM by hand (8 or 16 bit, big-endian as the format says)."""
    arr = np.asarray(arr)
    data = arr.astype(">u2").tobytes() if maxval > 255 else arr.astype(np.uint8).tobytes()
    path.write_bytes(f"P5\n{arr.shape[1]} {arr.shape[0]}\n{maxval}\n".encode() + data)


def _read_pgm_numpy(path):
    """Independent PGM reader (binary P5, 8/16 bit)."""
    raw = path.read_bytes()
    fields, pos = [], 2
    while len(fields) < 3:
        while raw[pos : pos + 1].isspace():
            pos += 1
        end = pos
        while not raw[end : end + 1].isspace():
            end += 1
        fields.append(int(raw[pos:end]))
        pos = end
    pos += 1
    w, h, maxval = fields
    dt = ">u2" if maxval > 255 else np.uint8
    return np.frombuffer(raw[pos:], dtype=dt, count=w * h).reshape(h, w).astype(np.float64), maxval


def _yaml(path, image, **kw):
    doc = {
        "image": image,
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "mode": "trinary",
        **kw,
    }
    lines = [f"{k}: {json.dumps(v)}" for k, v in doc.items() if v is not None]
    path.write_text("\n".join(lines) + "\n")
    return path


def _expected_occupancy(x, maxval, mode, negate=0, occ=0.65, free=0.196, alpha=None):
    """map_io.cpp's rules (scale: 100 levels, non-opaque unknown), written independently of the reader."""
    x = x * 255.0 / maxval
    p = x / 255 if negate else (255 - x) / 255
    out = np.full(x.shape, -1, np.int64)
    if mode == "scale":
        out = np.clip(np.rint(100 * (p - free) / (occ - free)), 0, 100).astype(np.int64)
    out[p > occ] = 100
    out[p < free] = 0
    if mode == "scale" and alpha is not None:
        out[alpha != 255] = -1
    return out


def _model_cells(model):
    """(H, W) occupancy cost of every node's cell (NaN: no node), from the model's in-edges."""
    g = model.graph
    c = np.full(g.shape, np.nan)
    vals = model.layers.values[0]
    c[g.rowcol[g.indices, 0], g.rowcol[g.indices, 1]] = vals
    return c


@pytest.mark.parametrize("mode", ["trinary", "scale"])
@pytest.mark.parametrize("negate", [0, 1])
def test_pgm_nonsquare_far_origin(tmp_path, mode, negate):
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (23, 41))
    img[:, 0] = 255 if not negate else 0  # a free column keeps the map connected enough to plan
    _pgm(tmp_path / "m.pgm", img)
    y = _yaml(tmp_path / "m.yaml", "m.pgm", mode=mode, negate=negate, origin=[-12345.5, 98765.25, 0.0])
    m = model_from_map(y, unknown="blocked")
    x, maxval = _read_pgm_numpy(tmp_path / "m.pgm")
    occ = _expected_occupancy(x, maxval, mode, negate)
    keep = (occ >= 0) & (occ < 100)
    g = m.graph
    assert g.shape == (23, 41)
    assert np.array_equal(np.argwhere(keep), g.rowcol)
    # cell centres in the map frame: row 0 is the top
    r, c = g.rowcol[:, 0], g.rowcol[:, 1]
    np.testing.assert_allclose(g.xy[:, 0], -12345.5 + (c + 0.5) * 0.05, rtol=0, atol=1e-9)
    np.testing.assert_allclose(g.xy[:, 1], 98765.25 + (23 - r - 0.5) * 0.05, rtol=0, atol=1e-9)
    cells = _model_cells(m)
    exp = np.where(keep, 1.0 + np.clip(occ, 0, 99) / 11.0, np.nan)
    entered = np.isfinite(cells)
    np.testing.assert_array_equal(cells[entered], exp[entered])
    # every 8-neighbour pair of kept cells is joined both ways
    pairs = sum(
        int(
            (
                keep[max(0, -dr) : keep.shape[0] - max(0, dr), max(0, -dc) : keep.shape[1] - max(0, dc)]
                & keep[
                    max(0, dr) : keep.shape[0] - max(0, -dr) or None, max(0, dc) : keep.shape[1] - max(0, -dc) or None
                ]
            ).sum()
        )
        for dr in (-1, 0, 1)
        for dc in (-1, 0, 1)
        if (dr, dc) != (0, 0)
    )
    assert g.n_edges == pairs


def test_unknown_free_or_blocked(tmp_path):
    img = np.full((5, 6), 254)
    img[2, 3] = 205  # map_saver's unknown
    img[0, 0] = 0  # occupied
    _pgm(tmp_path / "m.pgm", img)
    y = _yaml(tmp_path / "m.yaml", "m.pgm")
    blocked = model_from_map(y, unknown="blocked")
    free = model_from_map(y, unknown="free")
    assert blocked.graph.n_nodes == 28 and free.graph.n_nodes == 29
    assert free.graph.node((2, 3)) >= 0
    with pytest.raises(Exception):
        blocked.graph.node((2, 3))
    assert np.all(free.layers.values == 1.0)


def test_16bit_pgm_and_raw_mode(tmp_path):
    rng = np.random.default_rng(5)
    img = rng.integers(0, 65536, (9, 14))
    _pgm(tmp_path / "m.pgm", img, maxval=65535)
    m = model_from_map(_yaml(tmp_path / "m.yaml", "m.pgm", mode="scale"))
    x, maxval = _read_pgm_numpy(tmp_path / "m.pgm")
    assert maxval == 65535
    occ = _expected_occupancy(x, maxval, "scale")
    assert np.array_equal(np.argwhere((occ >= 0) & (occ < 100)), m.graph.rowcol)
    raw = np.array([[0, 50, 100], [101, 255, 7]])
    _pgm(tmp_path / "r.pgm", raw)
    r = model_from_map(_yaml(tmp_path / "r.yaml", "r.pgm", mode="raw"), unknown="free")
    cells = {tuple(rc) for rc in r.graph.rowcol}
    assert cells == {(0, 0), (0, 1), (1, 0), (1, 1), (1, 2)}  # 100 occupied; 101 and 255 unknown -> free
    c = _model_cells(r)
    assert c[0, 1] == occupancy_cost(50) and c[1, 2] == occupancy_cost(7) and c[1, 1] == 1.0 and c[1, 0] == 1.0


def test_colour_png_with_alpha(tmp_path):
    rng = np.random.default_rng(7)
    rgba = rng.integers(0, 256, (12, 17, 4)).astype(np.uint8)
    rgba[..., 3] = np.where(rng.random((12, 17)) < 0.3, 0, 255)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "m.png")
    m = model_from_map(_yaml(tmp_path / "m.yaml", "m.png", mode="scale"))
    back = np.asarray(Image.open(tmp_path / "m.png"))
    x = back[..., :3].astype(np.float64).mean(axis=2)
    occ = _expected_occupancy(x, 255, "scale", alpha=back[..., 3])
    assert np.array_equal(np.argwhere((occ >= 0) & (occ < 100)), m.graph.rowcol)
    rgb = rgba[..., :3].copy()
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    mt = model_from_map(_yaml(tmp_path / "c.yaml", "c.png", mode="trinary"))
    occ_t = _expected_occupancy(rgb.astype(np.float64).mean(axis=2), 255, "trinary")
    assert np.array_equal(np.argwhere(occ_t == 0), mt.graph.rowcol)


def test_export_round_trip_exact(tmp_path):
    rng = np.random.default_rng(11)
    img = rng.integers(0, 256, (31, 20))
    _pgm(tmp_path / "m.pgm", img)
    m = model_from_map(_yaml(tmp_path / "m.yaml", "m.pgm", mode="scale", origin=[5.5, -7.25, 0.0]))
    info = write_map(m, tmp_path / "out" / "e.yaml")
    assert info["per_cell_exact"]
    m2 = model_from_map(tmp_path / "out" / "e.yaml")
    assert np.array_equal(m.graph.rowcol, m2.graph.rowcol)
    assert np.array_equal(m.graph.indices, m2.graph.indices)
    assert np.array_equal(m.layers.values, m2.layers.values)
    np.testing.assert_allclose(m.graph.xy, m2.graph.xy, atol=1e-9)
    # the PGM read independently: pixel 255 - level for nodes, 0 elsewhere
    x, _ = _read_pgm_numpy(tmp_path / "out" / "e.pgm")
    cells = _model_cells(m)
    nodes = np.zeros(m.graph.shape, bool)
    nodes[m.graph.rowcol[:, 0], m.graph.rowcol[:, 1]] = True
    assert np.all(x[~nodes] == 0)
    ok = np.isfinite(cells)
    assert np.array_equal(x[ok], 255 - np.rint((cells[ok] - 1) * 11))
    # a learned (changed) cost survives at the PGM's resolution (1/11)
    m.layers.set(m.layers.names[0], m.graph.indices == 5, 7.3)
    write_map(m, tmp_path / "f.yaml")
    m3 = model_from_map(tmp_path / "f.yaml")
    got = m3.layers.values[0, m3.graph.indices == 5]
    assert np.all(np.abs(got - 7.3) <= 0.5 / 11 + 1e-12)


def test_grid_born_model_round_trip(tmp_path):
    m = Model.grid(7, 9, spacing_m=2.0, removed=[(3, 4), (0, 8)], layers=("current",))
    rng = np.random.default_rng(2)
    cell = 1 + rng.integers(0, 100, m.graph.n_nodes) / 11.0
    m.layers["current"] = cell[m.graph.indices]
    write_map(m, tmp_path / "g.yaml", layers="current")
    back = model_from_map(tmp_path / "g.yaml", layer="current")
    assert np.array_equal(back.graph.rowcol, m.graph.rowcol)
    assert np.array_equal(back.graph.indices, m.graph.indices)
    np.testing.assert_array_equal(back.layers["current"], m.layers["current"])
    np.testing.assert_allclose(back.graph.edge_length_m, m.graph.edge_length_m, rtol=1e-12)


def test_masks(tmp_path):
    _pgm(tmp_path / "m.pgm", np.full((4, 5), 254))
    keep = np.full((4, 5), 254)
    keep[1, 1] = 0  # forbidden
    keep[2, 2] = 128  # between: a cost
    _pgm(tmp_path / "k.pgm", keep)
    spd = np.zeros((4, 5), np.uint8)
    spd[3, 4] = 20  # 20 percent
    _pgm(tmp_path / "s.pgm", spd)
    y = _yaml(tmp_path / "m.yaml", "m.pgm")
    ky = _yaml(tmp_path / "k.yaml", "k.pgm", mode="scale")
    sy = _yaml(tmp_path / "s.yaml", "s.pgm", mode="raw")
    m = model_from_map(y, masks=[("keepout", ky, "keepout"), ("speed", sy, "speed")])
    assert m.layers.names == ("occupancy", "keepout", "speed")
    assert (1, 1) not in {tuple(rc) for rc in m.graph.rowcol}
    into = m.graph.indices == m.graph.node((2, 2))
    p = (255 - 128) / 255
    assert np.all(m.layers["keepout"][into] == 1 + np.rint(100 * (p - 0.196) / (0.65 - 0.196)) / 11)
    into = m.graph.indices == m.graph.node((3, 4))
    assert np.all(m.layers["speed"][into] == 5.0)
    _pgm(tmp_path / "w.pgm", np.full((4, 6), 254))
    with pytest.raises(MapError, match="mask"):
        model_from_map(y, masks=[("w", _yaml(tmp_path / "w.yaml", "w.pgm"), "cost")])


def test_plan_on_imported_map_is_least_cost(tmp_path):
    rng = np.random.default_rng(4)
    img = rng.integers(150, 256, (40, 60))
    img[10:30, 25] = 0  # a wall
    _pgm(tmp_path / "m.pgm", img)
    m = model_from_map(_yaml(tmp_path / "m.yaml", "m.pgm", mode="scale"))
    s, t = m.graph.node((0, 0)), m.graph.node((39, 59))
    res = m.plan(s, t)
    cm = m.costmap(None)
    d = dijkstra(m.graph.to_csr_matrix(cm.delays), indices=s)[t]
    assert res.delay_cost == int(d)
    assert all(rc[1] != 25 or not 10 <= rc[0] < 30 for rc in res.path)


def test_no_free_cell(tmp_path):
    _pgm(tmp_path / "m.pgm", np.zeros((6, 6)))
    with pytest.raises(MapError, match="no free cell"):
        model_from_map(_yaml(tmp_path / "m.yaml", "m.pgm"))


# ----------------------------------------------------------------------------- route graphs
def _graph_doc(rng, n=30):
    feats = []
    ids = rng.permutation(np.arange(1000, 1000 + 3 * n))[:n]
    xy = rng.uniform(-50, 50, (n, 2))
    for i, nid in enumerate(ids):
        feats.append(
            {
                "type": "Feature",
                "properties": {"id": int(nid), "frame": "map"},
                "geometry": {"type": "Point", "coordinates": [float(xy[i, 0]), float(xy[i, 1])]},
            }
        )
    eid = 5000
    pairs = set()
    for _ in range(4 * n):
        a, b = rng.integers(0, n, 2)
        if a == b or (a, b) in pairs:
            continue
        pairs.add((a, b))  # one-way unless the reverse is drawn too
        props = {"id": eid, "startid": int(ids[a]), "endid": int(ids[b])}
        if rng.random() < 0.6:
            props["cost"] = float(rng.uniform(0.5, 40))
        if rng.random() < 0.3:
            props["metadata"] = {"layers": {"slope": float(rng.uniform(1, 30))}}
        feats.append(
            {
                "type": "Feature",
                "properties": props,
                "geometry": {
                    "type": "LineString",
                    "coordinates": [[float(xy[a, 0]), float(xy[a, 1])], [float(xy[b, 0]), float(xy[b, 1])]],
                },
            }
        )
        eid += 1
    return {"type": "FeatureCollection", "name": "test", "date_generated": "today", "features": feats}, ids, xy


def test_geojson_round_trip_and_dijkstra(tmp_path):
    rng = np.random.default_rng(9)
    doc, ids, xy = _graph_doc(rng)
    (tmp_path / "g.geojson").write_text(json.dumps(doc))
    m = model_from_geojson(tmp_path / "g.geojson")
    order = np.argsort(ids)
    np.testing.assert_array_equal(m.graph.xy, xy[order])
    # edge costs: the given cost, else the length in metres, as scipy sees them
    idx = {int(ids[k]): r for r, k in enumerate(order)}
    n = len(ids)
    rows, cols, w = [], [], []
    for f in doc["features"]:
        p = f["properties"]
        if "startid" in p:
            a, b = idx[p["startid"]], idx[p["endid"]]
            rows.append(a)
            cols.append(b)
            w.append(p.get("cost", float(np.hypot(*(xy[order][a] - xy[order][b])))))
    M = csr_matrix((w, (rows, cols)), shape=(n, n))
    lo, hi = min(w), max(w)
    unit = csr_matrix((1 + 9 * (np.array(w) - lo) / (hi - lo), (rows, cols)), shape=(n, n))
    cm = m.costmap("cost")
    np.testing.assert_allclose(np.sort(cm.values), np.sort(unit.data), rtol=1e-12)
    Dm = dijkstra(m.graph.to_csr_matrix(cm.values))
    np.testing.assert_allclose(Dm, dijkstra(unit), rtol=1e-9)
    assert dijkstra(M).shape == (n, n)
    # one-way edges stay one-way
    assert np.any(m.graph.reverse_edge < 0)
    write_geojson(m, tmp_path / "back.geojson")
    assert json.loads((tmp_path / "back.geojson").read_text()) == doc
    m.save(tmp_path / "m.npz")
    write_geojson(load(tmp_path / "m.npz"), tmp_path / "back2.geojson")
    assert json.loads((tmp_path / "back2.geojson").read_text()) == doc


def test_one_way_graph(tmp_path):
    from spikenav.core.errors import NoPathError

    doc = {
        "type": "FeatureCollection",
        "features": [
            _feat({"id": 7, "xy": [0.0, 0.0]}),
            _feat({"id": 3, "xy": [3.0, 4.0]}),
            _feat({"id": 9, "s": 7, "e": 3}),
        ],
    }
    (tmp_path / "g.geojson").write_text(json.dumps(doc))
    m = model_from_geojson(tmp_path / "g.geojson")
    assert m.graph.n_edges == 1 and m.graph.cell(m.graph.edge_src[0]) == (0, 1)  # node 7 is the second id
    assert m.plan(1, 0).length_m == pytest.approx(5.0)
    with pytest.raises(NoPathError):
        m.plan(0, 1)


def test_geojson_learned_costs_exported(tmp_path):
    park = Model.grid(4, 4, layers=("current", "slope"))
    rng = np.random.default_rng(1)
    park.layers.values = rng.uniform(1, 10, park.layers.values.shape)
    write_geojson(park, tmp_path / "p.geojson")
    doc = json.loads((tmp_path / "p.geojson").read_text())
    edges = [f for f in doc["features"] if "startid" in f["properties"]]
    assert len(edges) == park.graph.n_edges
    cm = park.costmap(None)
    for e, f in enumerate(edges):
        assert f["properties"]["cost"] == pytest.approx(park.layers["current"][e] + park.layers["slope"][e])
        assert f["properties"]["metadata"]["layers"]["slope"] == park.layers["slope"][e]
    back = model_from_geojson(tmp_path / "p.geojson")
    np.testing.assert_array_equal(back.layers["current"], park.layers["current"])
    np.testing.assert_array_equal(back.graph.xy, park.graph.xy)
    assert cm.layers == ("current", "slope")


# ----------------------------------------------------------------------------- CLI and bad input
def _cli(*argv):
    return main([str(a) for a in argv])


def test_cli_import_plan_export(tmp_path, capsys):
    rng = np.random.default_rng(0)
    _pgm(tmp_path / "m.pgm", rng.integers(200, 256, (15, 25)))
    _yaml(tmp_path / "m.yaml", "m.pgm", mode="scale")
    assert _cli("import-map", tmp_path / "m.yaml", "-o", tmp_path / "m.npz") == 0
    assert _cli("plan", "--model", tmp_path / "m.npz", "--start", "0,0", "--goal", "14,24", "--json") == 0
    out = capsys.readouterr().out
    res = json.loads(out[out.index("{") :])
    assert res["path"][0] == [0, 0] and res["path"][-1] == [14, 24]
    assert _cli("export-map", "--model", tmp_path / "m.npz", "-o", tmp_path / "e.yaml") == 0
    assert (tmp_path / "e.pgm").is_file()
    assert _cli("export-nir", "--model", tmp_path / "m.npz", "-o", tmp_path / "m.nir") == 0


BAD_YAML = {
    "no image": "resolution: 0.05\norigin: [0, 0, 0]\n",
    "zero resolution": "image: m.pgm\nresolution: 0\n",
    "negative resolution": "image: m.pgm\nresolution: -0.1\n",
    "unknown mode": "image: m.pgm\nresolution: 0.1\nmode: fancy\n",
    "thresholds out of order": "image: m.pgm\nresolution: 0.1\noccupied_thresh: 0.2\nfree_thresh: 0.6\n",
    "missing image": "image: nothere.pgm\nresolution: 0.1\n",
    "not an image": "image: junk.pgm\nresolution: 0.1\n",
    "truncated image": "image: short.pgm\nresolution: 0.1\n",
    "too large": "image: huge.pgm\nresolution: 0.1\n",
}


@pytest.mark.parametrize("case", sorted(BAD_YAML))
def test_bad_maps_one_line_exit_2(tmp_path, case, capsys):
    _pgm(tmp_path / "m.pgm", np.full((4, 4), 254))
    (tmp_path / "junk.pgm").write_bytes(b"this is not an image at all")
    (tmp_path / "short.pgm").write_bytes(b"P5\n100 100\n255\n" + bytes(500))
    (tmp_path / "huge.pgm").write_bytes(b"P5\n200000 200000\n255\n" + bytes(64))  # header says 40 G pixels
    (tmp_path / "bad.yaml").write_text(BAD_YAML[case])
    out = tmp_path / "o.npz"
    assert _cli("import-map", tmp_path / "bad.yaml", "-o", out) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


BAD_GRAPHS = {
    "dangling": [{"id": 1, "xy": [0, 0]}, {"id": 2, "s": 1, "e": 9}],
    "non-numeric coordinates": [{"id": 1, "xy": ["a", 0]}],
    "nan coordinates": [{"id": 1, "xy": [float("nan"), 0]}],
    "no nodes": [],
}


def _feat(d):
    if "xy" in d:
        return {"type": "Feature", "properties": {"id": d["id"]}, "geometry": {"type": "Point", "coordinates": d["xy"]}}
    return {
        "type": "Feature",
        "properties": {"id": d["id"], "startid": d["s"], "endid": d["e"]},
        "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 1]]},
    }


@pytest.mark.parametrize("case", sorted(BAD_GRAPHS))
def test_bad_graphs(tmp_path, case, capsys):
    doc = {"type": "FeatureCollection", "features": [_feat(d) for d in BAD_GRAPHS[case]]}
    (tmp_path / "g.geojson").write_text(json.dumps(doc))
    with pytest.raises(MapError):
        model_from_geojson(tmp_path / "g.geojson")
    assert _cli("import-graph", tmp_path / "g.geojson", "-o", tmp_path / "o.npz") == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.npz").exists()


def test_output_that_is_an_input_is_refused(tmp_path, capsys):
    _pgm(tmp_path / "m.pgm", np.full((4, 4), 254))
    _yaml(tmp_path / "m.yaml", "m.pgm")
    before = (tmp_path / "m.yaml").read_bytes()
    assert _cli("import-map", tmp_path / "m.yaml", "-o", tmp_path / "m.yaml") == 2
    assert (tmp_path / "m.yaml").read_bytes() == before


def test_evaluate_on_imported_maps(tmp_path, capsys, monkeypatch):
    from spikenav.paper import pairs as table2  # (where the all-pairs limit lives)

    rng = np.random.default_rng(8)
    _pgm(tmp_path / "m.pgm", rng.integers(150, 256, (9, 11)))
    _yaml(tmp_path / "m.yaml", "m.pgm", mode="scale")
    assert _cli("import-map", tmp_path / "m.yaml", "-o", tmp_path / "m.npz") == 0
    capsys.readouterr()
    assert _cli("evaluate", "--model", tmp_path / "m.npz", "--planners", "swp,dijkstra", "--json") == 0
    res = json.loads(capsys.readouterr().out)
    n = 9 * 11
    assert res["swp"]["n"] == sum(
        1 for a in range(n) for b in range(n) if max(abs(a // 11 - b // 11), abs(a % 11 - b % 11)) >= 2
    )
    assert res["swp"]["normalized_cost"] >= res["dijkstra"]["normalized_cost"] - 1e-9
    assert _cli("evaluate", "--model", tmp_path / "m.npz", "--planners", "swp,dijkstra", "--pairs", "25", "--json") == 0
    assert json.loads(capsys.readouterr().out)["swp"]["n"] == 25
    monkeypatch.setattr(table2, "MAX_ALL_PAIRS_NODES", 50)  # a map too large for all pairs: one line, exit 2
    assert _cli("evaluate", "--model", tmp_path / "m.npz") == 2
    err = capsys.readouterr().err
    assert "--pairs" in err and len(err.strip().splitlines()) == 1


def test_export_never_overwrites_the_source_map(tmp_path, capsys):
    _pgm(tmp_path / "m.pgm", np.full((4, 4), 254))
    _yaml(tmp_path / "m.yaml", "m.pgm")
    assert _cli("import-map", tmp_path / "m.yaml", "-o", tmp_path / "m.npz") == 0
    before = (tmp_path / "m.pgm").read_bytes()
    assert _cli("export-map", "--model", tmp_path / "m.npz", "-o", tmp_path / "m.yaml") == 2
    assert (tmp_path / "m.pgm").read_bytes() == before
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
