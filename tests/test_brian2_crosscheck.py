"""The Brian2 backend: an independent simulator gives the engine's first spikes, path and counts.

Brian2 is slow to set up per run (code objects for each network), so the maps are small.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from spikenav import Model, NoPathError
from spikenav.cli.main import main
from spikenav.core.graph import WaypointGraph
from spikenav.swp import dynamics
from spikenav.swp.event import engine


def _random_model(seed: int) -> Model:
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(3, 6)), int(rng.integers(3, 6))
    removed = [(r, c) for r in range(rows) for c in range(cols) if rng.random() < 0.1][: rows * cols - 2]
    m = Model.grid(rows, cols, removed=removed)
    m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    return m


@pytest.mark.parametrize("seed", range(6))
def test_brian2_backend_agrees_with_the_engine(seed):
    pytest.importorskip("brian2")
    m = _random_model(seed)
    rng = np.random.default_rng(100 + seed)
    n = m.graph.n_nodes
    s, g = (int(x) for x in rng.choice(n, 2, replace=False))
    try:
        want = m.plan(s, g)
    except NoPathError as exc:  # a disconnected random map: not what this test is about
        pytest.skip(f"no path on this random map: {exc}")
    got = m.plan(s, g, backend="brian2")
    assert got.nodes == want.nodes
    assert (got.steps, got.spikes, got.synaptic_events) == (want.steps, want.spikes, want.synaptic_events)
    np.testing.assert_array_equal(got.first_spike, want.first_spike)


def test_brian2_full_wave_matches_engine_and_reference_with_long_delays():
    pytest.importorskip("brian2")
    from spikenav.swp.brian2_backend import brian2_wave

    # Delays up to 15 > |beta|: the literal Eqs. 1-4 re-fire on echoes; first spikes must not change.
    rng = np.random.default_rng(7)
    g = WaypointGraph.grid(4, 5, 5.0, removed=[(1, 2)])
    d = rng.integers(1, 16, g.n_edges).astype(np.int64)
    ours, _ = engine.full_wave(g.indptr, g.indices, d, 0)
    far = int(np.argmax(ours))
    wave = brian2_wave(g.indptr, g.indices, d, 0, far)
    ref = dynamics.simulate(g.indptr, g.indices, d, 0, far).first_spike
    fired = ours <= ours[far]
    np.testing.assert_array_equal(wave.first_spike[fired], ours[fired])
    np.testing.assert_array_equal(ref[fired], ours[fired])
    assert wave.goal_time == ours[far] and wave.spikes_emitted == int(fired.sum())


def test_missing_brian2_names_the_extra(tmp_path, capsys, monkeypatch):
    from spikenav.swp.brian2_backend import Brian2MissingError

    m = _random_model(0)
    monkeypatch.setitem(sys.modules, "brian2", None)  # makes `import brian2` raise ImportError
    with pytest.raises(Brian2MissingError, match=r"pip install spikenav\[brian2\]"):
        m.plan(0, 1, backend="brian2")
    path = m.save(tmp_path / "m.npz")
    a, b = m.graph.cell(0), m.graph.cell(1)
    assert (
        main(["plan", "--model", str(path), "--start", "%d,%d" % a, "--goal", "%d,%d" % b, "--backend", "brian2"]) == 2
    )
    err = capsys.readouterr().err.strip()
    assert "pip install spikenav[brian2]" in err and "\n" not in err
