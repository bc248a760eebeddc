"""Properties that hold for every graph, map, layer choice, planner and measurement (hypothesis).

* Learning: after any sequence of E-prop updates, whatever was measured (NaN, infinities,
  negative or huge readings, any eligibility, any learning rate in [0, 1], timeouts), every
  learned value and every delay derived from it stays finite and within its range.
* Planning: every returned path is connected, starts at the start and ends at the goal; its
  reported costs and length equal sums computed here from the graph's own arrays; an
  unreachable goal raises :class:`NoPathError` exactly when scipy finds no path; and no query
  changes the model (its file bytes are the same before and after).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import shortest_path

from spikenav import Model
from spikenav.core.errors import NoPathError
from spikenav.core.graph import WaypointGraph
from spikenav.core.layers import COST_MAX, COST_MIN, STANDARD_LAYERS, to_delays
from spikenav.formats.modelfile import dumps
from spikenav.learning import eprop
from spikenav.planners.base import available

# 40 examples per run by default; SPIKENAV_PROPERTY_EXAMPLES=2000 for a deeper search.
PROPERTY_SETTINGS = settings(
    max_examples=int(os.environ.get("SPIKENAV_PROPERTY_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# Readings a faulty sensor could produce, beside ordinary ones.
READING = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([np.nan, np.inf, -np.inf, 0.0, -1.0, 1e300, -1e300, 5e-324]),
)


def random_model(seed: int, rows: int, cols: int) -> Model:
    rng = np.random.default_rng(seed)
    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < 0.15][: len(cells) - 2]  # islands and dead ends
    graph = WaypointGraph.grid(rows, cols, 5.0, removed=removed)
    model = Model(graph)
    model.layers.values = rng.uniform(COST_MIN, COST_MAX, model.layers.values.shape)
    return model


def random_walk(model: Model, rng: np.random.Generator, length: int) -> list[int]:
    g = model.graph
    node = int(rng.integers(g.n_nodes))
    walk = []
    for _ in range(length):
        nbrs = g.indices[g.indptr[node] : g.indptr[node + 1]]
        if nbrs.size == 0:
            break
        node = int(rng.choice(nbrs))
        walk.append(node)
    return walk


@PROPERTY_SETTINGS
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(2, 6), cols=st.integers(2, 6), data=st.data())
def test_learned_values_and_delays_stay_in_range(seed, rows, cols, data):
    model = random_model(seed, rows, cols)
    rng = np.random.default_rng(seed + 1)
    n = model.graph.n_nodes
    for _ in range(data.draw(st.integers(1, 6), label="updates")):
        entered = random_walk(model, rng, data.draw(st.integers(0, 8), label="walk length"))
        measured_layers = data.draw(st.lists(st.sampled_from(STANDARD_LAYERS), unique=True), label="layers measured")
        measurements = {
            name: np.array(data.draw(st.lists(READING, min_size=len(entered), max_size=len(entered))))
            for name in measured_layers
        }
        first_spike = rng.integers(-1, 30, size=n)
        elig = eprop.eligibility(
            first_spike, int(data.draw(st.integers(0, 40))), tau=data.draw(st.floats(1.0, 100.0), label="tau")
        )
        timeout = data.draw(st.one_of(st.none(), st.integers(0, n - 1)), label="timeout node")
        eprop.update(
            model.layers,
            model.graph,
            entered,
            measurements,
            elig,
            delta=data.draw(st.floats(0.0, 1.0), label="delta"),
            timeout_node=timeout,
        )
        values = model.layers.values
        assert np.all(np.isfinite(values))
        assert values.min() >= COST_MIN and values.max() <= COST_MAX
    chosen = data.draw(st.lists(st.sampled_from(STANDARD_LAYERS), min_size=1, unique=True), label="query layers")
    k = data.draw(st.integers(1, 20), label="delay resolution")
    cm = model.costmap(chosen, k)
    assert np.all(np.isfinite(cm.values)) and cm.values.min() >= COST_MIN and cm.values.max() <= COST_MAX
    assert cm.delays.dtype.kind == "i" and cm.delays.min() >= 1 and cm.delays.max() <= round(COST_MAX * k)
    np.testing.assert_array_equal(cm.delays, to_delays(cm.values, k))


PLANNERS = [p for p in available()]


@PROPERTY_SETTINGS
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(2, 6), cols=st.integers(2, 6), data=st.data())
def test_every_plan_is_a_connected_correctly_scored_path_and_leaves_the_model_alone(seed, rows, cols, data):
    model = random_model(seed, rows, cols)
    g = model.graph
    if g.n_nodes < 2:
        return
    before = dumps(model)
    planner = data.draw(st.sampled_from(PLANNERS), label="planner")
    chosen = data.draw(st.lists(st.sampled_from(STANDARD_LAYERS), min_size=1, unique=True), label="layers")
    k = data.draw(st.integers(1, 10), label="delay resolution")
    start = data.draw(st.integers(0, g.n_nodes - 1), label="start")
    goal = data.draw(st.integers(0, g.n_nodes - 1).filter(lambda v: v != start), label="goal")
    extra = {}
    if planner == "swp":
        extra["readout"] = data.draw(st.sampled_from(["causal", "legacy"]), label="readout")
        extra["backend"] = data.draw(st.sampled_from(["engine", "reference"]), label="backend")
    # Independent facts from the graph's own arrays.
    edge_of = {
        (int(a), int(b)): e
        for e, (a, b) in enumerate(zip(np.repeat(np.arange(g.n_nodes), np.diff(g.indptr)), g.indices))
    }
    reachable = np.isfinite(
        shortest_path(g.to_csr_matrix(np.ones(g.n_edges)), indices=[start], unweighted=True)[0, goal]
    )
    try:
        res = model.plan(start, goal, layers=chosen, planner=planner, delay_resolution=k, **extra)
    except NoPathError:
        assert not reachable, f"{planner} found no path although scipy reaches {goal} from {start}"
        assert dumps(model) == before
        return
    assert reachable
    nodes = [int(v) for v in res.nodes]
    assert nodes[0] == start and nodes[-1] == goal
    edges = [edge_of[(a, b)] for a, b in zip(nodes, nodes[1:])]  # KeyError = a step along no edge
    assert res.path == [tuple(int(v) for v in g.rowcol[n]) for n in nodes]
    combined = model.layers.values[[model.layers.names.index(n) for n in chosen]].sum(axis=0)
    span = combined.max() - combined.min()
    values = (
        np.full_like(combined, COST_MIN)
        if span == 0
        else COST_MIN + (COST_MAX - COST_MIN) * (combined - combined.min()) / span
    )
    assert res.normalized_cost == pytest.approx(float(values[edges].sum()), rel=1e-12, abs=1e-12)
    assert res.delay_cost == int(np.maximum(np.rint(values[edges] * k), 1).sum())
    steps = g.xy[nodes[1:]] - g.xy[nodes[:-1]]
    assert res.length_m == pytest.approx(float(np.hypot(steps[:, 0], steps[:, 1]).sum()), rel=1e-9)
    assert dumps(model) == before, "planning changed the model"
