"""A plan's summary counts the paper's echo re-fires on maps up to a size, and only when asked
beyond it (counting replays Eqs. 1-4 and takes far longer than the plan on a large map). The
count, when given, is the literal stepped equations' (dynamics.simulate)."""

import json

import numpy as np

from spikenav.cli.main import main
from spikenav.core import limits
from spikenav.model import Model
from spikenav.swp.dynamics import DEFAULT_BETA, simulate


def _model(tmp_path):
    m = Model.grid(7, 8)
    m.layers.values = np.random.default_rng(5).uniform(1, 10, m.layers.values.shape)
    return m, m.save(tmp_path / "m.npz")


def _plan(capsys, path, *extra):
    assert main(["plan", "--model", str(path), "--start", "0,0", "--goal", "6,7", "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def _stepped_refires(m):
    cm = m.costmap(None)
    g = m.graph
    table = simulate(g.indptr, g.indices, cm.delays, g.node((0, 0)), g.node((6, 7)), beta=DEFAULT_BETA)
    return table.n_spikes - int(np.count_nonzero(table.first_spike >= 0))


def test_small_maps_count_refires_unasked(tmp_path, capsys):
    m, path = _model(tmp_path)
    out = _plan(capsys, path)
    assert out["refires"] == _stepped_refires(m) and out["first_spikes"] == out["spikes"]
    assert _plan(capsys, path, "--no-refires")["refires"] is None


def test_large_maps_count_refires_only_when_asked(tmp_path, capsys, monkeypatch):
    m, path = _model(tmp_path)
    monkeypatch.setattr(limits, "REFIRES_AUTO_MAX_NODES", m.graph.n_nodes - 1)
    out = _plan(capsys, path)
    assert out["refires"] is None and out["spikes"] > 0 and out["delay_cost"] > 0
    assert _plan(capsys, path, "--refires")["refires"] == _stepped_refires(m) > 0
