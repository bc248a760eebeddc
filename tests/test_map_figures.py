"""What a Nav2 user sees and types: plans drawn on the map image, route graphs by their own ids.

The figures are rendered for real and read back as pixels at positions computed here from the
map's YAML (resolution, origin, yaw) by hand; route graph paths are checked against networkx
on the raw GeoJSON; the commands run through the real CLI.
"""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
import pytest

from spikenav.cli.main import main
from spikenav.model import load, model_from_geojson, model_from_map
from spikenav.report.mapfigure import plan_figure, show_figure

RES = 0.1
H, W = 40, 60
WALL = (slice(5, 30), slice(28, 31))  # rows 5..29, cols 28..30: occupied


def _map(tmp_path, origin=(3.0, -2.0, 0.0)):
    img = np.full((H, W), 254, np.uint8)
    img[WALL] = 0
    (tmp_path / "m.pgm").write_bytes(f"P5\n{W} {H}\n255\n".encode() + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        f"image: m.pgm\nresolution: {RES}\norigin: {list(origin)}\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return tmp_path / "m.yaml"


def _cell_xy(r, c, origin):
    """Centre of pixel (r, c) in the map frame, from the format's rules (row 0 is the top)."""
    ox, oy, yaw = origin
    u, v = (c + 0.5) * RES, (H - r - 0.5) * RES
    return ox + np.cos(yaw) * u - np.sin(yaw) * v, oy + np.sin(yaw) * u + np.cos(yaw) * v


def _rgb_at(fig, ax, xy):
    """The rendered colour (0..1 RGB) at map-frame point ``xy``."""
    fig.canvas.draw()
    buf = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0
    px, py = ax.transData.transform(xy)
    return buf[int(round(buf.shape[0] - py)), int(round(px))]


@pytest.mark.parametrize("yaw", [0.0, 0.5])
def test_plan_drawn_on_the_map_image(tmp_path, yaw):
    origin = (3.0, -2.0, yaw)
    model = model_from_map(_map(tmp_path, origin))
    res = model.plan((20, 5), (20, 55))  # around the wall's lower end
    fig = plan_figure(model, res)
    ax = fig.axes[0]
    try:
        # the wall is black, open floor white, at positions taken from the YAML by hand
        assert np.all(_rgb_at(fig, ax, _cell_xy(15, 29, origin)) < 0.1)
        assert np.all(_rgb_at(fig, ax, _cell_xy(35, 10, origin)) > 0.9)
        # the route is drawn in magenta where the plan passes, and it goes around the wall
        mid = res.nodes[len(res.nodes) // 2]
        r, c = model.graph.rowcol[mid]
        assert r >= 30
        rgb = _rgb_at(fig, ax, _cell_xy(r, c, origin))
        assert rgb[0] > 0.7 and rgb[1] < 0.3 and rgb[2] > 0.3, rgb
        # no "never driven" for an imported map; the legend names the route
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any(t.startswith("swp:") for t in texts) and not any("never driven" in t for t in texts)
        assert "map frame" in ax.get_xlabel()
    finally:
        plt.close(fig)


def test_show_imported_map_changes_with_the_map(tmp_path):
    model = model_from_map(_map(tmp_path))
    origin = (3.0, -2.0, 0.0)
    fig = show_figure(model)
    try:
        assert np.all(_rgb_at(fig, fig.axes[0], _cell_xy(15, 29, origin)) < 0.1)
    finally:
        plt.close(fig)
    # a costlier cell is drawn darker than a free one (cost of entry, as the exported PGM)
    with model.layers.edit() as v:
        into = np.nonzero(model.graph.indices == model.graph.node((35, 10)))[0]
        v[0, into] = 10.0
    fig = show_figure(model, layer="occupancy")
    try:
        dark = _rgb_at(fig, fig.axes[0], _cell_xy(35, 10, origin))
        light = _rgb_at(fig, fig.axes[0], _cell_xy(35, 20, origin))
        assert dark.mean() < light.mean() - 0.5 and dark.mean() > 0.1  # darker, yet not the black of walls
    finally:
        plt.close(fig)


def _graph(tmp_path):
    """Ids that are not 0..n-1, one-way edges, costs on some edges only."""
    pts = {10: (0.0, 0.0), 20: (10.0, 0.0), 35: (10.0, 10.0), 41: (0.0, 10.0), 7: (5.0, 5.0)}
    feats = [
        {
            "type": "Feature",
            "properties": {"id": i, "frame": "map"},
            "geometry": {"type": "Point", "coordinates": list(p)},
        }
        for i, p in pts.items()
    ]
    links = [
        (10, 20, None),
        (20, 35, None),
        (35, 41, 2.0),
        (41, 10, None),
        (10, 7, 30.0),
        (7, 35, 30.0),
        (20, 10, None),
        (41, 35, 40.0),
    ]
    for k, (a, b, cost) in enumerate(links):
        props = {"id": 100 + k, "startid": a, "endid": b, "metadata": {"speed_limit": 0.5}}
        if cost is not None:
            props["cost"] = cost
        feats.append(
            {
                "type": "Feature",
                "properties": props,
                "geometry": {"type": "LineString", "coordinates": [list(pts[a]), list(pts[b])]},
            }
        )
    path = tmp_path / "g.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    G = nx.DiGraph()
    for a, b, cost in links:
        G.add_edge(a, b, w=cost if cost is not None else float(np.hypot(*np.subtract(pts[a], pts[b]))))
    return path, G


def _exit_code(argv) -> int:
    """The CLI's exit code, whether the error came from argparse (SystemExit) or a command."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def test_route_graph_plans_by_its_own_ids(tmp_path, capsys):
    path, G = _graph(tmp_path)
    out = tmp_path / "g.npz"
    assert main(["import-graph", str(path), "-o", str(out)]) == 0
    capsys.readouterr()
    model = load(out)
    for s, g in [(10, 41), (41, 20), (7, 10), (20, 7)]:
        assert (
            main(["plan", "--model", str(out), "--start", str(s), "--goal", str(g), "--planner", "dijkstra", "--json"])
            == 0
        )
        got = json.loads(capsys.readouterr().out)
        assert got["path_ids"] == nx.shortest_path(G, s, g, weight="w"), (s, g)
        # the same route as cells (0, k) of the model's own order
        assert [model.graph.node(tuple(rc)) for rc in got["path"]] == [
            sorted(G.nodes).index(i) for i in got["path_ids"]
        ]
    assert main(["plan", "--model", str(out), "--start", "10", "--goal", "35"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == " -> ".join(map(str, nx.shortest_path(G, 10, 35, weight="w")))


@pytest.mark.parametrize(
    "start, goal, needle", [("10", "99", "no node with that id"), ("1,2,3", "10", "ROW,COL"), ("x", "10", "ROW,COL")]
)
def test_route_graph_bad_waypoints(tmp_path, capsys, start, goal, needle):
    path, _ = _graph(tmp_path)
    out = tmp_path / "g.npz"
    assert main(["import-graph", str(path), "-o", str(out)]) == 0
    capsys.readouterr()
    code = _exit_code(["plan", "--model", str(out), "--start", start, "--goal", goal])
    err = capsys.readouterr().err.strip()
    assert code == 2 and needle in err and len(err.splitlines()) == 1


def test_a_node_id_on_a_grid_map_is_refused(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["import-map", str(_map(tmp_path)), "-o", str(out)]) == 0
    capsys.readouterr()
    code = _exit_code(["plan", "--model", str(out), "--start", "5", "--goal", "20,55"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "ROW,COL" in err and len(err.splitlines()) == 1


def test_route_graph_figure_labels_its_ids(tmp_path):
    path, G = _graph(tmp_path)
    model = model_from_geojson(path)
    res = model.plan(0, 3, planner="dijkstra")  # node order is by id: 7, 10, 20, 35, 41
    fig = plan_figure(model, res)
    try:
        ax = fig.axes[0]
        labels = {t.get_text() for t in ax.texts}
        assert {str(i) for i in G.nodes} <= labels
        assert ax.get_title().endswith("node 7 -> node 35")
        texts = [t.get_text() for t in ax.get_legend().get_texts()]
        assert not any("never driven" in t for t in texts)
    finally:
        plt.close(fig)


# ------------------------------------------------------------------ maps larger than a model
def _write(tmp_path, img, name="d"):
    H_, W_ = img.shape
    (tmp_path / f"{name}.pgm").write_bytes(f"P5\n{W_} {H_}\n255\n".encode() + img.astype(np.uint8).tobytes())
    (tmp_path / f"{name}.yaml").write_text(
        f"image: {name}.pgm\nresolution: 0.05\norigin: [2.0, -1.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n"
    )
    return tmp_path / f"{name}.yaml"


def test_downsample_blocks_against_a_loop(tmp_path):
    rng = np.random.default_rng(3)
    H_, W_, K = 7, 10, 3
    img = rng.choice([254, 254, 254, 200, 150, 0, 205], size=(H_, W_))
    model = model_from_map(_write(tmp_path, img), downsample=K)
    full = model_from_map(_write(tmp_path, img, "f"))
    # per pixel: traversable, and its cost, from the model imported at full resolution
    pix_keep = full.graph.node_at >= 0
    pix_cost = np.full((H_, W_), np.nan)
    g = full.graph
    pix_cost[g.rowcol[g.indices, 0], g.rowcol[g.indices, 1]] = full.layers["occupancy"]
    top, right = (-H_) % K, (-W_) % K  # blocks aligned on the lower-left corner (the origin)
    Hb, Wb = (H_ + top) // K, (W_ + right) // K
    assert model.graph.shape == (Hb, Wb)
    for br in range(Hb):
        for bc in range(Wb):
            rows = [r - top for r in range(br * K, br * K + K) if 0 <= r - top < H_]
            cols = [c for c in range(bc * K, bc * K + K) if c < W_]
            keep = all(pix_keep[r, c] for r in rows for c in cols)
            node = model.graph.node_at[br, bc]
            assert (node >= 0) == keep, (br, bc)
            if keep:
                into = model.graph.indices == node
                if into.any():
                    want = max(pix_cost[r, c] for r in rows for c in cols)
                    assert np.allclose(model.layers["occupancy"][into], want)
                # a whole block's centre is the mean of its pixels' centres (the frame is exact)
                if len(rows) == K and len(cols) == K:
                    px = np.mean(
                        [[2.0 + (c + 0.5) * 0.05, -1.0 + (H_ - r - 0.5) * 0.05] for r in rows for c in cols], axis=0
                    )
                    assert np.allclose(model.graph.xy[node], px)
    assert model.meta["map"]["resolution"] == pytest.approx(0.05 * K)


def test_a_map_over_the_model_limit_is_refused_with_the_downsample_that_fits(tmp_path, capsys, monkeypatch):
    from spikenav.formats.nav2 import gridmap
    from spikenav.formats.nav2 import map_server as nav2

    side = 301
    # the limit follows the memory: with room for 25,000 waypoints to plan on (a fault faked here,
    # as no test machine is that small), 301 x 301 free cells need blocks of 2 x 2
    monkeypatch.setattr(nav2, "available_memory", lambda: 25_000 * gridmap.PLAN_BYTES_PER_NODE)
    yaml_path = _write(tmp_path, np.full((side, side), 254))
    out = tmp_path / "big.npz"
    code = _exit_code(["import-map", str(yaml_path), "-o", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--downsample 2" in err and len(err.splitlines()) == 1 and not out.exists()
    assert _exit_code(["import-map", str(yaml_path), "-o", str(out), "--downsample", "2", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    half = -(-side // 2)
    assert got["nodes"] == half * half and load(out).graph.shape == (half, half)
