"""`evaluate` on imported maps: which pairs count, and the exhaustive mode's map layers.

A route graph's rows and columns are only its node order, so its pairs are filtered by edges
between nodes (checked with networkx on the raw links); an imported Nav2 map's exhaustive
evaluation uses its own layer and agrees with the pair-by-pair one.
"""

from __future__ import annotations

import json

import networkx as nx
import numpy as np
import pytest

from spikenav.cli.main import main
from spikenav.model import model_from_geojson
from spikenav.paper.evaluation import all_pairs, sample_pairs


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _graph(tmp_path, n=9, seed=0):
    rng = np.random.default_rng(seed)
    pts = {int(i): rng.uniform(0, 50, 2).tolist() for i in rng.choice(1000, n, replace=False)}
    ids = sorted(pts)
    links = {(a, b) for a, b in zip(ids, ids[1:] + ids[:1])}  # a one-way ring, then chords both ways
    for _ in range(n):
        a, b = rng.choice(ids, 2, replace=False)
        links |= {(int(a), int(b)), (int(b), int(a))}
    feats = [
        {"type": "Feature", "properties": {"id": i}, "geometry": {"type": "Point", "coordinates": p}}
        for i, p in pts.items()
    ]
    feats += [
        {
            "type": "Feature",
            "properties": {"id": 5000 + k, "startid": a, "endid": b},
            "geometry": {"type": "LineString", "coordinates": [pts[a], pts[b]]},
        }
        for k, (a, b) in enumerate(sorted(links))
    ]
    path = tmp_path / "g.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    U = nx.Graph()
    U.add_nodes_from(ids)
    U.add_edges_from(links)
    return path, ids, U


@pytest.mark.parametrize("k", [1, 2, 3])
def test_route_graph_pairs_follow_its_edges(tmp_path, k):
    path, ids, U = _graph(tmp_path)
    model = model_from_geojson(path)
    hops = dict(nx.all_pairs_shortest_path_length(U))
    want = {(a, b) for a in ids for b in ids if a != b and hops[a].get(b, np.inf) >= k}
    s, g = all_pairs(model.graph, k)
    assert {(ids[i], ids[j]) for i, j in zip(s, g)} == want
    s, g = sample_pairs(model.graph, 40, k, seed=1)
    assert len(s) == 40 and all((ids[i], ids[j]) in want for i, j in zip(s, g))


def test_route_graph_evaluate_counts_every_unjoined_pair(tmp_path, capsys):
    path, ids, U = _graph(tmp_path)
    out = tmp_path / "g.npz"
    assert main(["import-graph", str(path), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--model", str(out), "--planners", "swp,dijkstra", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    joined = {(a, b) for a, b in U.edges} | {(b, a) for a, b in U.edges}
    assert res["swp"]["n"] + res["swp"]["unreachable"] == len(ids) * (len(ids) - 1) - len(joined)
    # the exhaustive mode filters by grid distance, which a route graph does not have: refused
    assert _exit_code(["evaluate", "--model", str(out), "--scheduler", "serial"]) == 2
    err = capsys.readouterr().err.strip()
    assert "route graph" in err and len(err.splitlines()) == 1


def test_exhaustive_evaluate_on_an_imported_map(tmp_path, capsys):
    img = np.full((12, 15), 254, np.uint8)
    img[3:9, 7] = 0
    img[2, 2:6] = 128  # costlier cells (scale mode)
    (tmp_path / "m.pgm").write_bytes(b"P5\n15 12\n255\n" + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n"
    )
    out = tmp_path / "m.npz"
    assert main(["import-map", str(tmp_path / "m.yaml"), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--model", str(out), "--planners", "swp,dijkstra", "--json"]) == 0
    pairwise = json.loads(capsys.readouterr().out)
    assert main(["evaluate", "--model", str(out), "--planners", "swp,dijkstra", "--scheduler", "serial", "--json"]) == 0
    tree = json.loads(capsys.readouterr().out)
    tree = tree.get("planners", tree)
    for p in ("swp", "dijkstra"):
        assert tree[p]["n"] == pairwise[p]["n"]
        assert tree[p]["normalized_cost"] == pytest.approx(pairwise[p]["normalized_cost"], rel=1e-9)
