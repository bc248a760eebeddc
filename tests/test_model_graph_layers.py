"""Graph construction, cost layers, model files and the CLI contract."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import spikenav
from spikenav import Model
from spikenav.core.errors import ModelFileError, NoPathError
from spikenav.core.graph import GraphError, WaypointGraph, geodetic_to_enu
from spikenav.core.layers import Calibration, CostLayers, LayerError


def test_grid_8_neighbours_and_removed_cells():
    g = WaypointGraph.grid(3, 3, 5.0, removed=[(1, 1)])
    assert g.n_nodes == 8
    assert set(g.neighbours(g.node((0, 0)))) == {g.node((0, 1)), g.node((1, 0))}
    full = WaypointGraph.grid(17, 17, 5.0)
    assert full.n_edges == 2 * (17 * 16 * 2 + 16 * 16 * 2)
    with pytest.raises(GraphError):
        g.node((1, 1))


def test_geodetic_roundtrip_and_rotation():
    origin = (33.646362, -117.843127)
    g = WaypointGraph.grid(17, 17, 5.0, origin=origin, rotation_deg=20)
    back = geodetic_to_enu(g.latlon, origin)
    np.testing.assert_allclose(back, g.xy, atol=1e-6)
    # Haversine agrees with the local metres to < 0.5% at 5 m.
    e = g.edge_length_m
    planar = np.linalg.norm(g.xy[g.indices] - g.xy[g.edge_src], axis=1)
    np.testing.assert_allclose(e, planar, rtol=5e-3)
    a = g.xy[g.node((0, 1))] - g.xy[g.node((0, 0))]
    assert np.degrees(np.arctan2(a[1], a[0])) == pytest.approx(20.0)


def test_from_coordinates_radius():
    xy = np.array([[0, 0], [5, 0], [10, 0], [5, 5], [20, 20]], float)
    g = WaypointGraph.from_coordinates(np.zeros((5, 2), int), xy=xy, radius_m=7.75)
    assert set(g.neighbours(1)) == {0, 2, 3}
    assert len(g.neighbours(4)) == 0
    assert g.n_edges == 2 * 5  # 0-1, 1-2, 1-3, 0-3 (7.07 m), 2-3 (7.07 m)


def test_combine_sum_then_rescale():
    layers = CostLayers(4, ("a", "b"))
    layers["a"] = [1, 2, 3, 4]
    layers["b"] = [1, 1, 10, 10]
    np.testing.assert_allclose(layers.combine(["a", "b"]), 1 + 9 * (np.array([2, 3, 13, 14]) - 2) / 12)
    np.testing.assert_allclose(layers.combine("a"), [1, 4, 7, 10])
    cm = layers.costmap("a", delay_resolution=10)
    np.testing.assert_array_equal(cm.delays, [10, 40, 70, 100])
    with pytest.raises(LayerError):
        layers.combine(["nope"])
    with pytest.raises(LayerError):
        layers["a"] = [0, 1, 2, 3]


def test_calibration_mean_2sd():
    cal = Calibration.fit([1.0, 2.0, 3.0, 4.0, 5.0])
    sd = np.std([1, 2, 3, 4, 5], ddof=1)
    assert cal.to_cost(3.0 - 2 * sd) == 1.0 and cal.to_cost(3.0 + 2 * sd) == 10.0
    assert cal.to_cost(3.0) == pytest.approx(5.5)
    assert cal.to_cost(1e9) == 10.0 and cal.to_cost(-1e9) == 1.0


def test_model_file_roundtrip_exact(tmp_path):
    m = Model.grid(5, 6, 5.0, removed=[(2, 2)], origin=(33.6, -117.8), meta={"trials": 3})
    rng = np.random.default_rng(0)
    m.layers.values = rng.uniform(1, 10, m.layers.values.shape)
    m.layers.add("user", rng.uniform(1, 10, m.graph.n_edges))
    p = m.save(tmp_path / "m.npz")
    m2 = spikenav.load(p)
    assert m2.layers.names == m.layers.names and m2.meta == m.meta
    assert np.array_equal(m2.layers.values, m.layers.values)
    for attr in ("rowcol", "xy", "latlon", "indptr", "indices"):
        assert np.array_equal(getattr(m2.graph, attr), getattr(m.graph, attr))
    # Deterministic bytes.
    p2 = m2.save(tmp_path / "m2.npz")
    assert p.read_bytes() == p2.read_bytes()
    assert m2.plan((0, 0), (4, 5)).path == m.plan((0, 0), (4, 5)).path


def test_model_file_errors(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ModelFileError):
        spikenav.load(bad)
    with pytest.raises(ModelFileError):
        spikenav.load(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(ModelFileError):
        spikenav.load(tmp_path / "other.npz")


def test_plan_api_and_delay_resolution(aldrich_model):
    r1 = aldrich_model.plan(start=(0, 0), goal=(11, 3))
    r10 = aldrich_model.plan(start=(0, 0), goal=(11, 3), delay_resolution=10)
    assert r1.path[0] == (0, 0) and r1.path[-1] == (11, 3)
    assert r10.normalized_cost <= r1.normalized_cost + 1e-9 or r10.delay_cost <= 10 * r1.delay_cost
    cm = aldrich_model.costmap()
    assert cm.layers == ("current", "obstacle", "slope", "blocked")
    assert r1.delay_cost == int(cm.delays[aldrich_model.graph.path_edges(r1.nodes)].sum())


def test_unreachable_goal_raises():
    m = Model(WaypointGraph.grid(1, 5, 5.0, removed=[(0, 2)]))
    with pytest.raises(NoPathError):
        m.plan((0, 0), (0, 4))


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "spikenav.cli", *args], capture_output=True, text=True)


def test_cli_plan_json_and_errors(tmp_path):
    m = Model.grid(6, 6, 5.0)
    p = m.save(tmp_path / "m.npz")
    r = run_cli("plan", "--model", str(p), "--start", "0,0", "--goal", "5,5", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["path"][0] == [0, 0] and out["path"][-1] == [5, 5] and out["delay_cost"] == 5
    for bad in (["--goal", "9,9"], ["--goal", "x"], ["--goal", "5,5", "--layers", "nope"]):
        r = run_cli("plan", "--model", str(p), "--start", "0,0", *bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    r = run_cli("plan", "--model", str(tmp_path / "none.npz"), "--start", "0,0", "--goal", "1,1")
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_cli_import_legacy(tmp_path, fixed_wgts_path):
    r = run_cli("import-legacy", str(fixed_wgts_path), "-o", str(tmp_path / "fw.npz"), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["edges"] == 1720
    assert spikenav.load(tmp_path / "fw.npz").graph.n_nodes == 243
