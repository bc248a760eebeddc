"""The public ``Model.plan`` fast path (swp.event.fastplan) and the spike counts of every backend.

* ``Model.plan`` returns, field by field, what the SWP planner (``SWPPlanner.plan``, the
  general path) returns, for several layer choices and delay resolutions;
* a model changed in any way (in-place writes to the layer values, a layer set, a layer added,
  E-prop updates, another layers object) is never served a stale plan: the result equals a
  freshly built model's;
* ``spikes`` (first spikes), ``refires`` and ``synaptic_events`` are the same on the event
  engine, the reference (which steps the paper's Eqs. 1-4 with beta = -10 and measures
  re-fires), Brian2 and a NIR run.
"""

from __future__ import annotations

import numpy as np
import pytest

from spikenav import Model, NoPathError
from spikenav.planners import make_planner
from spikenav.swp import dynamics


def random_model(seed: int, rows=7, cols=8) -> Model:
    rng = np.random.default_rng(seed)
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < 0.12][: len(cells) - 2]
    m = Model.grid(rows, cols, removed=removed)
    m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    return m


def fresh(m: Model) -> Model:
    return Model(m.graph, m.layers.copy())


def same_result(a, b):
    assert a.nodes == b.nodes and a.path == b.path
    assert a.delay_cost == b.delay_cost and a.steps == b.steps and a.spikes == b.spikes
    assert a.normalized_cost == b.normalized_cost  # same summation order, to the last bit
    assert a.length_m == b.length_m
    assert a.synaptic_events == b.synaptic_events and a.refires == b.refires
    np.testing.assert_array_equal(a.first_spike, b.first_spike)
    assert a.to_dict().keys() == b.to_dict().keys()


def pairs(m, k, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < k:
        s, g = (int(x) for x in rng.integers(0, m.graph.n_nodes, 2))
        if s != g:
            out.append((s, g))
    return out


@pytest.mark.parametrize("layers, res", [(None, 1), (["slope"], 1), ("current,obstacle", 3)])
def test_public_plan_equals_the_planner(layers, res):
    m = random_model(1)
    planner = make_planner("swp", m.graph, m.costmap(layers, res))
    for s, g in pairs(m, 60, 2):
        try:
            want = planner.plan(s, g)
        except NoPathError:
            with pytest.raises(NoPathError):
                m.plan(s, g, layers=layers, delay_resolution=res)
            continue
        got = m.plan(m.graph.cell(s), m.graph.cell(g), layers=layers, delay_resolution=res)
        same_result(got, want)
        same_result(m.plan(s, g, layers=layers, delay_resolution=res), want)


def _connected_pair(m, seed=4):
    for s, g in pairs(m, 200, seed):
        try:
            fresh(m).plan(s, g)
            return s, g
        except NoPathError:
            continue
    raise AssertionError("no connected pair")


@pytest.mark.parametrize(
    "change", ["inplace_all", "inplace_one_edge", "set", "setitem", "add_layer", "eprop", "new_layers"]
)
def test_a_changed_model_is_not_served_a_stale_plan(change):
    from spikenav.learning import eprop

    m = random_model(5)
    s, g = _connected_pair(m)
    before = m.plan(s, g)
    path_edges = m.graph.path_edges(before.nodes)
    rng = np.random.default_rng(9)
    if change == "inplace_all":
        m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    elif change == "inplace_one_edge":  # one edge of the planned path becomes very expensive
        with m.layers.edit() as values:
            values[m.layers.index("current"), path_edges[len(path_edges) // 2]] = 10.0
            values[m.layers.index("obstacle"), path_edges[len(path_edges) // 2]] = 10.0
    elif change == "set":
        m.layers.set("current", path_edges, 10.0)
    elif change == "setitem":
        m.layers["slope"] = rng.uniform(1.0, 10.0, m.graph.n_edges)
    elif change == "add_layer":
        m.layers.add("mud", rng.uniform(1.0, 10.0, m.graph.n_edges))
    elif change == "eprop":
        first = before.first_spike
        elig = eprop.eligibility(first, before.steps)
        meas = {k: np.full(len(before.nodes) - 1, 10.0) for k in ("current", "obstacle", "slope")}
        meas["blocked"] = np.ones(len(before.nodes) - 1)
        eprop.update(m.layers, m.graph, np.asarray(before.nodes[1:]), meas, elig)
    else:
        m.layers = m.layers.copy()
        m.layers.values = rng.uniform(1.0, 10.0, m.layers.values.shape)
    want = fresh(m).plan(s, g)
    got = m.plan(s, g)
    same_result(got, want)
    same_result(m.plan(s, g, layers=m.layers.names), fresh(m).plan(s, g, layers=m.layers.names))


def test_stale_detection_changes_the_path():
    """A change that moves the optimum: the public call follows it at once."""
    m = random_model(6)
    s, g = _connected_pair(m, 8)
    first = m.plan(s, g)
    e = m.graph.path_edges(first.nodes)
    for name in m.layers.names:
        m.layers.set(name, e, 10.0)
    again = m.plan(s, g)
    same_result(again, fresh(m).plan(s, g))
    assert again.nodes != first.nodes
    assert again.delay_cost == fresh(m).planner("dijkstra").plan(s, g).delay_cost


# ------------------------------------------------------------------ spike counts
def test_refire_counter_equals_the_stepped_equations():
    """dynamics.count_refires (event-driven) against dynamics.simulate's spike table (stepped)."""
    seen_refires = 0
    for seed in range(80):
        m = random_model(100 + seed, 6, 6)
        rng = np.random.default_rng(seed)
        delays = rng.integers(1, 16 if seed % 2 else 11, m.graph.n_edges)
        s, g = (int(x) for x in rng.integers(0, m.graph.n_nodes, 2))
        if s == g:
            continue
        try:
            table = dynamics.simulate(m.graph.indptr, m.graph.indices, delays, s, g)
        except NoPathError:
            continue
        T = table.goal_time
        first = int(np.count_nonzero((table.first_spike >= 0) & (table.first_spike <= T)))
        assert dynamics.count_refires(m.graph.indptr, m.graph.indices, delays, s, T) == (first, table.n_spikes - first)
        seen_refires += table.n_spikes - first
    assert seen_refires > 0  # the cases do exercise re-fires


def test_counts_are_the_same_on_every_backend(tmp_path):
    pytest.importorskip("brian2")
    pytest.importorskip("nir")
    from spikenav import from_nir
    from spikenav.formats.nir.exporter import export_nir

    m = random_model(11, 5, 6)
    nirp = from_nir(export_nir(m, tmp_path / "m.nir"))
    total_refires = 0
    for s, g in pairs(m, 6, 3):
        try:
            ref = m.plan(s, g, backend="reference")
        except NoPathError:
            continue
        old = make_planner("swp", m.graph, m.costmap(), engine="reference").plan(s, g)  # beta = -10 stepped
        rows = {
            "engine": m.plan(s, g),
            "reference": ref,
            "reference planner": old,
            "brian2": m.plan(s, g, backend="brian2"),
            "nir": nirp.plan(s, g),
        }
        counts = {
            k: (r.spikes, r.refires, r.synaptic_events, r.first_spikes, r.to_dict()["refires"]) for k, r in rows.items()
        }
        assert len(set(counts.values())) == 1, counts
        total_refires += ref.refires
    assert total_refires > 0


def test_park_query_counts_first_spikes_and_refires_apart(aldrich_model):
    """The query of issue 13: the reference used to say 241 (re-fires counted), the engine 240."""
    m = aldrich_model
    found = None
    for s, g in pairs(m, 300, 1):
        r = m.plan(s, g, backend="reference")
        if r.refires:
            found = (s, g, r)
            break
    assert found is not None
    s, g, ref = found
    eng = m.plan(s, g)
    table = dynamics.simulate(m.graph.indptr, m.graph.indices, m.costmap().delays, s, g)
    assert eng.spikes == ref.spikes and eng.refires == ref.refires == table.n_spikes - ref.spikes


def test_large_maps_take_the_planner_path():
    """From FAST_PLAN_MAX_NODES on, Model.plan goes through the SWP planner (its engine choice)."""
    from spikenav.swp.event.fastplan import FAST_PLAN_MAX_NODES

    m = Model.grid(64, 64)
    assert m.graph.n_nodes >= FAST_PLAN_MAX_NODES
    r = m.plan((0, 0), (63, 63))
    assert m._fast_default is None and not m._fast
    assert r.delay_cost == m.planner("dijkstra").plan(0, m.graph.n_nodes - 1).delay_cost and r.spikes > 0


def test_fast_path_refuses_what_the_general_path_refuses():
    from spikenav.core.errors import QueryError, SpikenavError

    m = random_model(2)
    s, g = _connected_pair(m)
    m.plan(s, g)
    for bad in (float(s), True, (99, 99), "0,0"):
        with pytest.raises(SpikenavError):
            m.plan(bad, g)
    with pytest.raises(QueryError):
        m.plan(s, s)
    same_result(m.plan(np.int64(s), np.int64(g)), m.plan(m.graph.cell(s), m.graph.cell(g)))


def test_pairwise_sum_is_numpys_sum_to_the_last_bit():
    # The fast path's costs and lengths must equal make_result's np.sum (and the viewer's) exactly,
    # also past numpy's 128-value blocks, where it splits the range in halves.
    from spikenav.swp.event.fastplan import pairwise_sum

    rng = np.random.default_rng(7)
    for n in [*range(0, 300), 1000, 4097, 50_001]:
        a = rng.uniform(0.0, 10.0, n)
        assert pairwise_sum(a, 0, n) == a.sum(), n
