"""export -> NIR file -> spikenav.from_nir -> plan: the same spike times, path and counts.

The imported planner is built from the file alone; its ``"nir"`` backend interprets the NIR
graph itself, independently of the engine that planned on the original model.
"""

from __future__ import annotations

import numpy as np
import pytest

import spikenav
from spikenav import Model, NoPathError
from spikenav.cli.main import main
from spikenav.core.graph import WaypointGraph
from spikenav.formats.nir.exporter import export_nir, to_nir
from spikenav.formats.nir.interpreter import run_nir

nir = pytest.importorskip("nir", reason="the `nir` package is not installed (pip install 'nir>=1.0')")


def random_model(seed: int) -> Model:
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(2, 7)), int(rng.integers(2, 7))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < 0.15][: len(cells) - 2]
    origin = (33.64, -117.84) if seed % 2 else None  # geodetic and planar maps
    m = Model.grid(rows, cols, removed=removed, origin=origin)
    m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    return m


def assert_same_plan(a, b):
    assert a.nodes == b.nodes and a.path == b.path
    assert (a.steps, a.spikes, a.synaptic_events, a.delay_cost) == (b.steps, b.spikes, b.synaptic_events, b.delay_cost)
    np.testing.assert_array_equal(a.first_spike, b.first_spike)
    assert a.normalized_cost == pytest.approx(b.normalized_cost, abs=1e-9)
    assert a.length_m == pytest.approx(b.length_m, abs=1e-9)


@pytest.mark.parametrize("seed", range(8))
def test_round_trip_on_random_maps(seed, tmp_path):
    model = random_model(seed)
    rng = np.random.default_rng(seed)
    names = list(model.layers.names)
    layers = list(rng.choice(names, size=int(rng.integers(1, len(names) + 1)), replace=False))
    k = int(rng.integers(1, 3))
    dt = float(rng.choice([1.0, 0.5]))
    path = tmp_path / "swp.nir"
    export_nir(model, path, layers=layers, delay_resolution=k, dt=dt)
    planner = spikenav.from_nir(path)
    n = model.graph.n_nodes
    np.testing.assert_array_equal(planner.graph.rowcol, model.graph.rowcol)
    np.testing.assert_array_equal(planner.costmap.delays, model.costmap(layers, k).delays)
    for _ in range(4):
        s, g = (int(x) for x in rng.integers(0, n, 2))
        try:
            want = model.plan(s, g, layers=layers, delay_resolution=k)
        except NoPathError:
            with pytest.raises(NoPathError):
                planner.plan(s, g)
            continue
        assert_same_plan(planner.plan(s, g), want)  # the NIR graph interpreted
        assert_same_plan(planner.plan(s, g, backend="engine"), want)  # the rebuilt network on the engine
        assert_same_plan(
            planner.plan(s, g, readout="legacy"), model.plan(s, g, layers=layers, delay_resolution=k, readout="legacy")
        )


def test_round_trip_on_the_authors_map(aldrich_model, tmp_path):
    path = tmp_path / "aldrich.nir"
    assert main(["export-nir", "--model", str(aldrich_model.save(tmp_path / "m.npz")), "-o", str(path)]) == 0
    planner = spikenav.from_nir(path)
    rng = np.random.default_rng(0)
    n = aldrich_model.graph.n_nodes
    for s, g in rng.integers(0, n, (25, 2)):
        assert_same_plan(planner.plan(int(s), int(g)), aldrich_model.plan(int(s), int(g)))


def test_fire_once_export_on_dense_graphs():
    # Every node connected to every other (in-degree 13): with v_reset = beta = -10 a neuron would
    # re-fire on the 12 later arrivals and the NIR spike count would differ from the other backends'.
    rng = np.random.default_rng(3)
    xy = rng.uniform(0, 10, (14, 2))
    g = WaypointGraph.from_coordinates(np.column_stack([np.arange(14), np.zeros(14, int)]), xy=xy, radius_m=100.0)
    model = Model(g)
    model.layers.values = rng.uniform(1.0, 10.0, model.layers.values.shape)
    graph = to_nir(model)
    np.testing.assert_array_equal(graph.nodes["neurons"].v_reset, -13.0)
    planner = spikenav.from_nir(graph)
    for s, goal in [(0, 13), (5, 2), (7, 8)]:
        assert_same_plan(planner.plan(s, goal), model.plan(s, goal))
        run = run_nir(graph, s)  # full wave: every neuron exactly once
        assert run.spikes_emitted == g.n_nodes and run.synaptic_events == g.n_edges


def test_exported_file_names_the_expected_nodes(tmp_path, capsys):
    import json

    model = random_model(5)
    path = tmp_path / "swp.nir"
    assert main(["export-nir", "--model", str(model.save(tmp_path / "m.npz")), "-o", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    graph = nir.read(path)
    types = {name: type(node).__name__ for name, node in graph.nodes.items()}
    assert (
        types
        == info["node_types"]
        == {
            "input": "Input",
            "neurons": "IF",
            "fanout": "Linear",
            "delays": "Delay",
            "fanin": "Linear",
            "output": "Output",
        }
    )
    n, m = model.graph.n_nodes, model.graph.n_edges
    assert graph.nodes["neurons"].v_threshold.shape == (n,) and graph.nodes["delays"].delay.shape == (m,)
    assert len(graph.edges) == 6 and info["neurons"] == n and info["synapses"] == m
    np.testing.assert_allclose(graph.nodes["delays"].metadata["cost_values"], model.costmap().values)


@pytest.mark.parametrize("command", ["export-nir", "export"])
@pytest.mark.parametrize("bad", ["model", "layer"])
def test_cli_bad_input_exits_2_without_output(command, bad, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    model_path = random_model(1).save(tmp_path / "m.npz")
    argv = [command, "--model", "missing.npz" if bad == "model" else str(model_path), "-o", "x.nir"]
    if bad == "layer":
        argv += ["--layers", "current,lava"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"spikenav {command}: error:") and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz"]


def test_from_nir_refuses_what_it_cannot_plan_on(tmp_path):
    from spikenav.formats.nir.exporter import NirExportError, to_nir

    with pytest.raises(NirExportError, match="no such NIR file"):
        spikenav.from_nir(tmp_path / "none.nir")
    junk = tmp_path / "junk.nir"
    junk.write_bytes(b"not hdf5")
    with pytest.raises(NirExportError, match="cannot read"):
        spikenav.from_nir(junk)
    graph = to_nir(random_model(2))
    graph.nodes["delays"].metadata["edge_dst"] = graph.nodes["delays"].metadata["edge_dst"][::-1].copy()
    with pytest.raises(NirExportError, match="disagrees"):
        spikenav.from_nir(graph)
    graph = to_nir(random_model(2))
    del graph.nodes["neurons"].metadata["waypoint_rowcol"]
    with pytest.raises(NirExportError, match="waypoint_rowcol"):
        spikenav.from_nir(graph)
