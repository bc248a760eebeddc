"""NIR export: the exported graph, interpreted on its own, reproduces the SWP wavefront.

Chain checked on random grid maps: ``simulate_nir(nir.read(file))`` first-spike times ==
the event engine's ``full_wave`` == the literal Eqs. 1-4 (``swp.dynamics.simulate``) ==
Dijkstra on the integer delays.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from spikenav import Model
from spikenav.cli.main import main


def _has_nir() -> bool:
    try:
        import nir  # noqa: F401
    except ImportError:
        return False
    return True


NO_NIR = "the `nir` package is not installed (pip install 'nir>=1.0')"
needs_nir = pytest.mark.skipif(not _has_nir(), reason=NO_NIR)


def random_model(seed: int) -> tuple[Model, np.random.Generator]:
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(2, 7)), int(rng.integers(2, 7))
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < 0.15][: len(cells) - 2]
    m = Model.grid(rows, cols, removed=removed)
    m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    return m, rng


def expected_first_spikes(model: Model, delays: np.ndarray, source: int) -> np.ndarray:
    from scipy.sparse.csgraph import dijkstra

    from spikenav.swp.dynamics import DEFAULT_BETA, simulate
    from spikenav.swp.event.engine import full_wave

    g = model.graph
    t_engine, _ = full_wave(g.indptr, g.indices, delays, source)
    dist = dijkstra(g.to_csr_matrix(delays), directed=True, indices=source)
    t_dijkstra = np.where(np.isfinite(dist), dist, -1).astype(np.int64)
    np.testing.assert_array_equal(t_engine, t_dijkstra)
    if delays.max() <= -DEFAULT_BETA:
        # Only then: with a delay longer than the refractory window, a re-firing neuron restarts
        # a running Eq. 4 countdown (one per synapse), which postpones (or, in an echo
        # oscillation, prevents) a first spike; NIR Delays are delay lines, like the engine.
        t_literal = simulate(g.indptr, g.indices, delays, source).first_spike
        np.testing.assert_array_equal(t_literal, t_dijkstra)
    return t_dijkstra


@needs_nir
@pytest.mark.parametrize("seed", range(8))
def test_nir_file_reproduces_the_wavefront(seed, tmp_path):
    import nir

    from spikenav.formats.nir.exporter import export_nir
    from spikenav.formats.nir.interpreter import simulate_nir

    model, rng = random_model(seed)
    names = list(model.layers.names)
    layers = list(rng.choice(names, size=int(rng.integers(1, len(names) + 1)), replace=False))
    k = int(rng.integers(1, 3))
    dt = float(rng.choice([1.0, 0.5, 2.0]))
    delays = model.costmap(layers, k).delays
    path = tmp_path / "swp.nir"
    export_nir(model, path, layers=layers, delay_resolution=k, dt=dt)
    graph = nir.read(path)
    assert [p.name for p in tmp_path.iterdir()] == ["swp.nir"]  # no temporary file left behind
    n = model.graph.n_nodes
    for source in rng.choice(n, size=min(n, 3), replace=False):
        want = expected_first_spikes(model, delays, int(source))
        got = simulate_nir(graph, int(source), steps=int(want.max()) + 2)
        np.testing.assert_array_equal(got, want)


@needs_nir
def test_unreachable_neurons_never_spike(tmp_path):
    from spikenav.formats.nir.exporter import to_nir
    from spikenav.formats.nir.interpreter import simulate_nir

    # Two components: (0,0)-(0,1) and (0,3) (column 2 removed).
    model = Model.grid(1, 4, removed=[(0, 2)])
    got = simulate_nir(to_nir(model), 0, steps=50)
    np.testing.assert_array_equal(got, expected_first_spikes(model, model.costmap().delays, 0))
    assert got[-1] == -1


@needs_nir
def test_round_trip_and_structure(tmp_path):
    import nir

    import spikenav
    from spikenav.formats.nir.exporter import NIR_THRESHOLD, export_nir

    model, _ = random_model(11)
    g, cm = model.graph, model.costmap("current,slope", 2)
    written = export_nir(model, tmp_path / "m.nir", layers="current,slope", delay_resolution=2, dt=0.25)
    back = nir.read(tmp_path / "m.nir")
    assert set(back.nodes) == set(written.nodes) == {"input", "neurons", "fanout", "delays", "fanin", "output"}
    assert sorted(back.edges) == sorted(written.edges)
    assert ("fanin", "neurons") in back.edges and ("input", "neurons") in back.edges  # recurrent + stimulus
    for name, node in written.nodes.items():
        assert type(back.nodes[name]) is type(node)
    n, m = g.n_nodes, g.n_edges
    neurons, delays = back.nodes["neurons"], back.nodes["delays"]
    assert isinstance(neurons, nir.IF)
    np.testing.assert_array_equal(neurons.v_threshold, np.full(n, NIR_THRESHOLD))
    np.testing.assert_array_equal(neurons.v_reset, np.full(n, -10.0))
    np.testing.assert_array_equal(neurons.r, np.ones(n))
    np.testing.assert_allclose(delays.delay, cm.delays * 0.25)
    fanout, fanin = back.nodes["fanout"].weight, back.nodes["fanin"].weight
    assert fanout.shape == (m, n) and fanin.shape == (n, m)
    # One channel per synapse, weight 1: fanin @ fanout is the adjacency matrix (targets x sources).
    np.testing.assert_array_equal(fanin @ fanout, g.to_csr_matrix(np.ones(m)).toarray().T)
    assert fanout.sum() == m and fanin.sum() == m
    # Metadata survives the file.
    meta = back.metadata
    assert meta["layers"] == "current,slope" and int(meta["delay_resolution"]) == 2
    assert float(meta["dt"]) == 0.25 and meta["spikenav_version"] == spikenav.__version__
    assert "t + D" in meta["delay_convention"]
    np.testing.assert_array_equal(neurons.metadata["waypoint_rowcol"], g.rowcol)
    np.testing.assert_array_equal(delays.metadata["delay_steps"], cm.delays)
    np.testing.assert_array_equal(delays.metadata["edge_src"], g.edge_src)
    np.testing.assert_array_equal(delays.metadata["edge_dst"], g.indices)


@needs_nir
def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    import nir

    from spikenav.formats.nir.exporter import export_nir

    model, _ = random_model(3)
    path = tmp_path / "m.nir"
    path.write_bytes(b"old")

    def boom(*a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(nir, "write", boom)
    from spikenav.formats.nir.exporter import NirExportError

    with pytest.raises(NirExportError, match="disk on fire"):  # a typed error: one line in the CLI
        export_nir(model, path)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["m.nir"]


@pytest.fixture
def model_file(tmp_path):
    model, _ = random_model(5)
    return model.save(tmp_path / "m.npz"), model


@needs_nir
def test_cli_writes_a_readable_file(model_file, tmp_path, capsys):
    import nir

    from spikenav.formats.nir.interpreter import simulate_nir

    path, model = model_file
    out = tmp_path / "out" / "swp.nir"
    assert (
        main(
            [
                "export",
                "--model",
                str(path),
                "-o",
                str(out),
                "--layers",
                "current,obstacle",
                "--delay-resolution",
                "2",
                "--json",
            ]
        )
        == 0
    )
    info = json.loads(capsys.readouterr().out)
    g = model.graph
    assert info["nodes"] == 6 and info["edges"] == 6
    assert info["neurons"] == g.n_nodes and info["synapses"] == g.n_edges
    assert info["layers"] == ["current", "obstacle"] and info["delay_resolution"] == 2
    graph = nir.read(out)
    delays = model.costmap("current,obstacle", 2).delays
    np.testing.assert_array_equal(simulate_nir(graph, 0, 10 * 2 * g.n_nodes), expected_first_spikes(model, delays, 0))

    assert main(["export", "--model", str(path), "-o", str(out)]) == 0
    assert "synapses" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv",
    [
        ["export", "--model", "/nonexistent.npz", "-o", "x.nir"],
        ["export", "--model", "MODEL", "-o", "x.nir", "--layers", "nope"],
        ["export", "--model", "MODEL", "-o", "x.nir", "--delay-resolution", "0"],
        ["export", "--model", "MODEL", "-o", "x.nir", "--dt", "-1"],
    ],
)
def test_cli_bad_input_exits_2_with_one_line(argv, model_file, tmp_path, capsys, monkeypatch):
    if not _has_nir():
        pytest.skip(NO_NIR)
    monkeypatch.chdir(tmp_path)
    argv = [str(model_file[0]) if a == "MODEL" else a for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:  # refused by the argument parser itself (a count out of range)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("spikenav export: error:") and "\n" not in err
    assert not (tmp_path / "x.nir").exists()


def test_cli_without_nir_names_the_package(model_file, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "nir", None)  # makes `import nir` raise ImportError
    assert main(["export", "--model", str(model_file[0]), "-o", str(tmp_path / "x.nir")]) == 2
    err = capsys.readouterr().err.strip()
    assert "pip install" in err and "nir" in err and "\n" not in err


def test_cli_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["export", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "usage:" in out and "--delay-resolution" in out
