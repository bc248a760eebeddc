"""E-prop with the released code's trace (``trace="released"``) against independent references.

* a plain-Python implementation of Eq. 5 with the incoming neighbour's trace, on random graphs;
* the authors' own networks: ``adaptive/trial1.pkl`` is ``fixed_wgts.pkl`` after one driven
  trial, ``trial2.pkl`` is ``trial1.pkl`` after another. With the trial's SWP plan (the
  released trace-back), the released rule reproduces every changed edge from one measurement
  per waypoint and layer; the text's rule cannot.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from spikenav import Model
from spikenav.learning.eprop import EpropError, eligibility, update


def reference_update(
    values: dict, edges: list, entered: list, meas: dict, elig: list, delta: float, trace: str, timeout=None
) -> dict:
    """Eq. 5 in plain Python on ``{(layer, (j, i)): value}``; ``edges`` the directed ``(j, i)`` pairs."""
    out = dict(values)
    for k, i in enumerate(entered):
        for layer, ms in meas.items():
            m = ms[k]
            if m != m or m in (float("inf"), float("-inf")):
                continue
            m = min(max(m, 1.0), 10.0)
            for j, t in edges:
                if t != i:
                    continue
                rate = delta * (elig[j] if trace == "released" else elig[i])
                d = out[(layer, (j, t))]
                out[(layer, (j, t))] = min(max(d + rate * (m - d), 1.0), 10.0)
    if timeout is not None:
        for j, t in edges:
            if t == timeout:
                d = out[("blocked", (j, t))]
                out[("blocked", (j, t))] = min(d + delta * elig[t] * (10.0 - d), 10.0) if trace == "released" else 10.0
    return out


@pytest.mark.parametrize("trace", ["released", "text"])
@pytest.mark.parametrize("seed", range(6))
def test_matches_plain_python(trace, seed):
    rng = np.random.default_rng(seed)
    m = Model.grid(4, 5, 5.0)
    g = m.graph
    for name in m.layers.names:
        m.layers[name] = rng.uniform(1, 10, g.n_edges)
    edges = [(int(g.edge_src[e]), int(g.edge_dst[e])) for e in range(g.n_edges)]
    before = {(name, edges[e]): float(m.layers[name][e]) for name in m.layers.names for e in range(g.n_edges)}
    entered = [int(v) for v in rng.choice(g.n_nodes, size=7)]  # repeats allowed: updates apply in order
    meas = {"current": rng.uniform(0, 11, 7), "slope": rng.uniform(1, 10, 7)}
    meas["slope"][2] = np.nan
    elig = rng.uniform(0, 1, g.n_nodes)
    elig[rng.choice(g.n_nodes, size=4, replace=False)] = 0.0  # neurons that never fired
    timeout = int(rng.integers(g.n_nodes))
    want = reference_update(
        before, edges, entered, {k: list(v) for k, v in meas.items()}, list(elig), 0.5, trace, timeout=timeout
    )
    update(m.layers, g, entered, meas, elig, delta=0.5, timeout_node=timeout, trace=trace)
    for (name, (j, i)), v in want.items():
        assert m.layers[name][g.edge_id(j, i)] == pytest.approx(v, abs=1e-12), (name, j, i)


def test_released_moves_each_incoming_delay_by_its_neighbours_trace():
    m = Model.grid(1, 3, 5.0)  # 0 - 1 - 2
    g = m.graph
    e = np.array([0.5, 0.9, 0.0])  # node 2 never fired
    update(m.layers, g, [1], {"current": np.array([9.0])}, e, trace="released")
    cur = m.layers["current"]
    assert cur[g.edge_id(0, 1)] == 1 + 0.5 * 0.5 * 8  # e_0
    assert cur[g.edge_id(2, 1)] == 1.0  # e_2 = 0: unchanged
    update(m.layers, g, [1], {"current": np.array([9.0])}, e, trace="text")
    assert cur[g.edge_id(2, 1)] == 1 + 0.5 * 0.9 * 8  # the text's rule: e_1 for every delay into 1


def test_unknown_trace_refused():
    m = Model.grid(1, 3, 5.0)
    with pytest.raises(EpropError, match="trace"):
        update(m.layers, m.graph, [1], {"current": np.array([2.0])}, np.ones(3), trace="neighbour")


# ------------------------------------------------------------------ the authors' networks
def _aldrich():
    from spikenav.formats.authors.data import aldrich_dir

    d = aldrich_dir()
    if d is None or not (Path(d) / "adaptive" / "trial2.pkl").is_file():
        pytest.skip("needs the authors' data (../shared/data/aldrich or `spikenav data fetch`)")
    return Path(d)


LAYERS = ("current", "obstacle", "slope")


def _fit_measurements(before, after, g, nodes, elig, trace):
    """One measurement per entered waypoint and layer, least squares on the delays into it."""
    meas = {k: [] for k in LAYERS}
    for i in nodes:
        into = g.in_edges[g.in_indptr[i] : g.in_indptr[i + 1]]
        rate = 0.5 * (elig[g.edge_src[into]] if trace == "released" else np.full(len(into), elig[i]))
        for k in LAYERS:
            o, n = before.layers[k][into], after.layers[k][into]
            y = n - o + rate * o  # n = o + rate (m - o)  =>  y = rate m
            meas[k].append(float(rate @ y / (rate @ rate)))
    return {k: np.array(v) for k, v in meas.items()}


@pytest.mark.parametrize("trial", [1, 2])
def test_released_rule_reproduces_the_authors_update(trial):
    from spikenav.formats.authors.legacy import LEGACY_QUERY
    from spikenav.model import import_legacy

    d = _aldrich()
    before = import_legacy(d / ("fixed_wgts.pkl" if trial == 1 else "adaptive/trial1.pkl"))
    after = import_legacy(d / f"adaptive/trial{trial}.pkl")
    g = before.graph
    route = ast.literal_eval((d / f"adaptive/trial{trial}.txt").read_text().splitlines()[0])
    nodes = [g.node(tuple(c)) for c in route]
    plan = before.plan(nodes[0], nodes[-1], planner="swp", layers=list(LEGACY_QUERY), readout="legacy")
    assert plan.nodes == nodes  # the route the robot drove is the plan on the network before
    elig = eligibility(plan.first_spike, plan.steps)
    worst = {}
    for trace in ("released", "text"):
        meas = _fit_measurements(before, after, g, nodes[1:], elig, trace)
        mine = Model(g, before.layers.copy())
        update(mine.layers, g, nodes[1:], meas, elig, trace=trace)
        worst[trace] = max(float(np.abs(mine.layers[k] - after.layers[k]).max()) for k in LAYERS)
        if trace == "released":  # nothing else changed: every edge of the layers the paper plans with
            for k in LEGACY_QUERY:
                np.testing.assert_allclose(mine.layers[k], after.layers[k], atol=1e-9, rtol=0, err_msg=k)
    assert worst["released"] < 1e-9
    assert worst["text"] > 0.05  # the text's reading does not produce the released networks


def test_previous_leg_pairing_and_config():
    from spikenav.learning.agent import Agent, RunError, TrainConfig

    costs = {
        "current": np.array([2.0, 3.0, 4.0]),
        "obstacle": np.array([1.0, 5.0, 1.0]),
        "slope": np.array([6.0, 7.0, 8.0]),
        "blocked": np.ones(3),
    }
    agent = Agent.__new__(Agent)  # only the pairing is exercised: no world needed
    agent.config = TrainConfig(eprop_legs="previous")
    got = agent.paired(costs)
    np.testing.assert_array_equal(got["current"], [2.0, 2.0, 3.0])  # waypoint k learns leg k-1's costs
    np.testing.assert_array_equal(got["obstacle"], [1.0, 1.0, 5.0])
    np.testing.assert_array_equal(got["blocked"], [1.0, 1.0, 1.0])
    agent.config = TrainConfig()
    assert agent.paired(costs) is costs
    for bad in ({"eprop_trace": "neighbour"}, {"eprop_legs": "next"}):
        with pytest.raises(RunError):
            TrainConfig(**bad).validate()


def test_train_cli_records_the_rule_and_refuses_a_changed_one_on_resume(tmp_path, capsys):
    import json

    from spikenav.cli.main import main

    out = tmp_path / "run"
    # --eprop-trace is now the deprecated alias of --eprop-rule ('released' was the later rule, 'incoming'):
    # it still works, with a warning, and the run records the rule it names.
    assert main(["train", "--trials", "2", "--out", str(out), "--eprop-trace", "released", "--json"]) == 0
    cfg = json.loads((out / "config.json").read_text())["config"]
    assert cfg["eprop_rule"] == "incoming" and cfg["eprop_legs"] == "own" and cfg["exploration"] == "released"
    assert "deprecated" in capsys.readouterr().err
    assert main(["train", "--trials", "3", "--out", str(out), "--resume", "--eprop-trace", "text"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "deprecated" in err[0] and "--eprop-rule incoming" in err[1]
    assert main(["train", "--trials", "3", "--out", str(out), "--resume", "--eprop-rule", "driven"]) == 2
    assert "--eprop-rule incoming" in capsys.readouterr().err
    assert main(["train", "--trials", "3", "--out", str(out), "--resume", "--eprop-trace", "released", "--json"]) == 0
