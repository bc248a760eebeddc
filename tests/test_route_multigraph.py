"""Route Server graphs with what Nav2's GeoJsonGraphFileLoader accepts: repeated edge ids,
self-loops, parallel edges. Every plan is checked against networkx's MultiDiGraph shortest paths."""

from __future__ import annotations

import json
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest

from spikenav.formats.nav2 import MapError, write_geojson
from spikenav.formats.nav2.waypoints import path_edge_ids, resolve_waypoint
from spikenav.model import load, model_from_geojson


def _node(i, x, y, **props):
    return {
        "type": "Feature",
        "geometry": {"type": "Point", "coordinates": [x, y]},
        "properties": {"id": i, "frame": "map", **props},
    }


def _edge(i, s, e, xy, cost=None, **props):
    p = {"id": i, "startid": s, "endid": e, "overridable": False, **props}
    if cost is not None:
        p["cost"] = cost
    return {
        "type": "Feature",
        "properties": p,
        "geometry": {"type": "MultiLineString", "coordinates": [[list(xy[s]), list(xy[e])]]},
    }


def nav2_like_graph(seed: int, n: int = 14):
    """A graph shaped like Nav2's shipped ones (crs, name, node metadata and operations,
    MultiLineString edges) with repeated edge ids, self-loops and parallel edges."""
    rng = np.random.default_rng(seed)
    ids = rng.choice(np.arange(100, 400), n, replace=False)
    xy = {int(i): (float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20))) for i in ids}
    feats = [
        _node(
            int(i),
            *xy[int(i)],
            metadata={"region": {"class_type": "aisle"}},
            operations={"stop": {"type": "stop", "trigger": "NODE", "metadata": {"wait_for": 5.0}}},
        )
        for i in ids
    ]
    eid = 1000
    edges = []
    for k in range(n):  # a ring both ways keeps every node reachable
        a, b = int(ids[k]), int(ids[(k + 1) % n])
        edges += [(a, b), (b, a)]
    edges += [(int(rng.choice(ids)), int(rng.choice(ids))) for _ in range(2 * n)]
    edges += [edges[k] for k in rng.choice(len(edges), 8)]  # parallel edges (same direction)
    edges += [(int(ids[k]), int(ids[k])) for k in range(3)]  # self-loops
    for k, (a, b) in enumerate(edges):
        cost = None if k % 4 == 0 else round(float(rng.uniform(0.5, 30.0)), 3)
        feats.append(_edge(eid if k % 9 else 1000, a, b, xy, cost, metadata={"speed_limit": 0.8}))  # repeated ids
        eid += 1
    rng.shuffle(feats)
    return {
        "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3857"}},
        "name": "graph",
        "type": "FeatureCollection",
        "features": feats,
    }


def _write(tmp_path, doc, name="g.geojson"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def _multidigraph(doc, model):
    """networkx MultiDiGraph straight from the GeoJSON, weights = the model's delays of each edge
    (found by the edge's feature, so the model's CSR order is not trusted)."""
    rg = model.meta["route_graph"]
    cm = model.costmap()
    G = nx.MultiDiGraph()
    for f in doc["features"]:
        if f["geometry"]["type"] == "Point":
            G.add_node(f["properties"]["id"])
    for e, f in enumerate(rg["edges"]):
        p = f["properties"]
        G.add_edge(p["startid"], p["endid"], key=e, weight=int(cm.delays[e]), value=float(cm.values[e]), fid=p["id"])
    return G


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_every_plan_matches_networkx_multidigraph(tmp_path, seed):
    doc = nav2_like_graph(seed)
    m = model_from_geojson(_write(tmp_path, doc))
    n_edges = sum(f["geometry"]["type"] != "Point" for f in doc["features"])
    assert m.graph.n_edges == n_edges and m.graph.multi  # every edge kept, each its own synapse
    notes = m.meta["route_graph"]["notes"]
    assert any("repeated edge ids" in s for s in notes) and any("self-loops" in s for s in notes)
    assert any("parallel edges" in s for s in notes)
    G = _multidigraph(doc, m)
    ids = sorted(G.nodes)
    for a in ids:
        dist = nx.single_source_dijkstra_path_length(G, a, weight="weight")
        vdist = nx.single_source_dijkstra_path_length(G, a, weight="value")
        for b in ids:
            if a == b:
                continue
            s, g = resolve_waypoint(m, a), resolve_waypoint(m, b)
            res = m.plan(s, g)
            assert res.delay_cost == dist[b], (a, b)
            named = path_edge_ids(m, res.nodes)
            # the named edges form a path a -> b in the GeoJSON whose delays add up to the optimum
            steps = list(zip(res.nodes[:-1], res.nodes[1:]))
            assert len(named) == len(steps)
            total = 0
            for (u, v), fid in zip(steps, named):
                uid, vid = ids[u], ids[v]
                best = min(d["weight"] for d in G[uid][vid].values())
                assert any(d["fid"] == fid and d["weight"] == best for d in G[uid][vid].values())
                total += best
            assert total == dist[b]
            if b == ids[-1]:  # the literal time-stepped Eqs. 1-4 on the same synapses
                assert m.plan(s, g, backend="reference").delay_cost == dist[b]
            assert m.plan(s, g, planner="dijkstra").normalized_cost == pytest.approx(vdist[b], rel=1e-12)


def test_parallel_edge_cheaper_one_wins_and_is_named(tmp_path):
    xy = {1: (0.0, 0.0), 2: (10.0, 0.0)}
    doc = {
        "type": "FeatureCollection",
        "features": [
            _node(1, *xy[1]),
            _node(2, *xy[2]),
            _edge(7, 1, 2, xy, 9.0),
            _edge(7, 1, 2, xy, 2.0),
            _edge(8, 1, 1, xy, 1.0),
            _edge(9, 2, 1, xy, 5.0),
        ],
    }
    m = model_from_geojson(_write(tmp_path, doc))
    res = m.plan(0, 1)
    assert res.nodes == [0, 1]
    g = m.graph
    between = (g.edge_src == 0) & (g.indices == 1)
    assert between.sum() == 2  # two synapses 1 -> 2
    assert res.normalized_cost == pytest.approx(1 + 9 * (2.0 - 1.0) / (9.0 - 1.0))  # the cost-2 one (of 1..9)
    assert res.normalized_cost == m.costmap().values[between].min()
    e = m.graph.path_edges(res.nodes, m.costmap().delays)[0]
    assert m.meta["route_graph"]["edges"][e]["properties"]["cost"] == 2.0
    # export writes every edge back as it was, in the original order
    out = tmp_path / "back.geojson"
    write_geojson(m, out)
    assert json.loads(out.read_text()) == doc


def test_model_file_keeps_the_multigraph(tmp_path):
    doc = nav2_like_graph(5)
    m = model_from_geojson(_write(tmp_path, doc))
    m.save(tmp_path / "m.npz")
    back = load(tmp_path / "m.npz")
    assert back.graph.multi and back.graph.n_edges == m.graph.n_edges
    np.testing.assert_array_equal(back.graph.indices, m.graph.indices)
    assert back.plan(0, 5).delay_cost == m.plan(0, 5).delay_cost


def test_edge_to_a_missing_node_is_one_line_exit_2(tmp_path):
    xy = {1: (0.0, 0.0), 2: (1.0, 0.0), 3: (2.0, 0.0)}
    doc = {
        "type": "FeatureCollection",
        "features": [_node(1, *xy[1]), _node(2, *xy[2]), _edge(40, 1, 2, xy), _edge(41, 2, 3, xy)],
    }
    with pytest.raises(MapError, match=r"edge 41 joins 2 -> 3, but its end 3 is not a node"):
        model_from_geojson(_write(tmp_path, doc))
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "spikenav.cli",
            "import-graph",
            str(tmp_path / "g.geojson"),
            "-o",
            str(tmp_path / "m.npz"),
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 2 and p.stderr.strip().count("\n") == 0 and "edge 41" in p.stderr
    assert not (tmp_path / "m.npz").exists()


def test_import_graph_says_what_was_unusual(tmp_path):
    p = _write(tmp_path, nav2_like_graph(4))
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "import-graph", str(p), "-o", str(tmp_path / "m.npz")],
        capture_output=True,
        text=True,
        check=True,
    )
    notes = [line for line in r.stdout.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and "self-loops" in notes[0] and "parallel edges" in notes[0]
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "spikenav.cli",
            "plan",
            "--model",
            str(tmp_path / "m.npz"),
            "--start",
            "0,0",
            "--goal",
            "0,6",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    out = json.loads(r.stdout)
    assert len(out["edge_ids"]) == len(out["path_ids"]) - 1


def test_shared_ids_are_keyed_as_nav2_keys_them(tmp_path):
    """Nav2's id map keeps the last node of an id; an edge may share a node's id."""
    xy = {1: (0.0, 0.0), 2: (3.0, 4.0)}
    first = _node(2, 100.0, 100.0)
    doc = {
        "type": "FeatureCollection",
        "features": [first, _node(1, *xy[1]), _node(2, *xy[2]), _edge(2, 1, 2, xy), _edge(1, 2, 1, xy)],
    }
    m = model_from_geojson(_write(tmp_path, doc))
    assert m.graph.n_nodes == 3 and any("repeated node ids" in s for s in m.meta["route_graph"]["notes"])
    res = m.plan(resolve_waypoint(m, 1), resolve_waypoint(m, 2))
    assert res.length_m == pytest.approx(5.0)  # to the (3, 4) node, the last with id 2
    assert path_edge_ids(m, res.nodes) == [2]
    out = tmp_path / "back.geojson"
    write_geojson(m, out)
    assert json.loads(out.read_text()) == doc
