"""`spikenav report MAP` on a map the user has (no training run): planners on its pairs, routes
drawn on the map image. The least-cost mean is recomputed with scipy on every pair, the figures
are counted and read in the page, and a broken map gets one line and exit 2."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from spikenav.cli.main import main
from spikenav.model import load


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


@pytest.fixture
def small_map(tmp_path):
    img = np.full((12, 16), 254, np.uint8)
    img[2:10, 8] = 0
    img[3, 2:6] = 128  # costlier cells (scale mode)
    (tmp_path / "m.pgm").write_bytes(b"P5\n16 12\n255\n" + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.5\norigin: [4, -3, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n"
    )
    assert main(["import-map", str(tmp_path / "m.yaml"), "-o", str(tmp_path / "m.npz")]) == 0
    return tmp_path


def test_map_report_numbers_and_figures(small_map, capsys):
    out = small_map / "rep"
    capsys.readouterr()
    assert main(["report", str(small_map / "m.yaml"), "-o", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res == json.loads((out / "results.json").read_text())
    model = load(small_map / "m.npz")
    g, cm = model.graph, model.costmap(None)
    D = dijkstra(g.to_csr_matrix(cm.values))  # every pair, on the map's rescaled costs
    rc = g.rowcol
    far = np.max(np.abs(rc[:, None, :] - rc[None, :, :]), axis=-1) >= 2
    ok = far & np.isfinite(D)
    dj = res["planners"]["dijkstra"]
    assert dj["n"] == int(ok.sum()) and dj["normalized_cost"] == pytest.approx(D[ok].mean(), rel=1e-9)
    assert res["planners"]["swp"]["normalized_cost"] >= dj["normalized_cost"] - 1e-9
    page = (out / "index.html").read_text()
    for heading in ("The map", "Planners on this map", "Routes on the map"):
        assert f">{heading}</h2>" in page
    assert page.count("<figure") == 1 + len(res["routes"]) and len(res["routes"]) == 3
    # the route figures name their ends, in the map's cells; the page cites the map's own costs
    for s, t in res["routes"]:
        a, b = tuple(int(v) for v in rc[s]), tuple(int(v) for v in rc[t])
        assert f"routes {a} -&gt; {b}" in page or f"routes {a} -> {b}" in page
    assert "the paper: 57086" not in page and "no paper values" in page


def test_map_report_on_a_route_graph_names_its_ids(tmp_path, capsys):
    pts = {3: (0.0, 0.0), 9: (10.0, 0.0), 27: (10.0, 10.0), 81: (0.0, 10.0)}
    feats = [
        {"type": "Feature", "properties": {"id": i}, "geometry": {"type": "Point", "coordinates": list(p)}}
        for i, p in pts.items()
    ]
    for k, (a, b) in enumerate([(3, 9), (9, 27), (27, 81), (81, 3), (9, 3), (27, 9)]):
        feats.append(
            {
                "type": "Feature",
                "properties": {"id": 100 + k, "startid": a, "endid": b},
                "geometry": {"type": "LineString", "coordinates": [list(pts[a]), list(pts[b])]},
            }
        )
    (tmp_path / "g.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    assert main(["import-graph", str(tmp_path / "g.geojson"), "-o", str(tmp_path / "g.npz")]) == 0
    capsys.readouterr()
    assert main(["report", str(tmp_path / "g.npz"), "-o", str(tmp_path / "rep")]) == 0
    page = (tmp_path / "rep" / "index.html").read_text()
    titles = re.findall(r"routes node (\d+) -&gt; node (\d+)|routes node (\d+) -> node (\d+)", page)
    assert titles and all({int(v) for v in t if v} <= set(pts) for t in titles)


@pytest.mark.parametrize(
    "name, content",
    [("missing.yaml", None), ("junk.npz", b"not a zip"), ("noimage.yaml", b"resolution: 0.05\norigin: [0, 0, 0]\n")],
)
def test_map_report_bad_input(tmp_path, capsys, name, content):
    if content is not None:
        (tmp_path / name).write_bytes(content)
    code = _exit_code(["report", str(tmp_path / name), "-o", str(tmp_path / "rep")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and not (tmp_path / "rep" / "index.html").exists()
