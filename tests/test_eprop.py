"""E-prop: eligibility (Eq. 6) and the delay update (Eq. 5) against a hand-worked example."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from spikenav import Model
from spikenav.learning.eprop import eligibility, update


def line_model():
    return Model.grid(1, 3, 5.0)  # nodes 0 - 1 - 2, edges 0->1, 1->0, 1->2, 2->1


def test_hand_worked_update():
    m = line_model()
    g = m.graph
    res = m.plan((0, 0), (0, 2), layers=["current"])
    assert res.nodes == [0, 1, 2] and res.steps == 2
    e = eligibility(res.first_spike, res.steps)
    # By hand: e = 1 at the spike, times (1 - 1/25) per step until the goal fires at t = 2.
    np.testing.assert_allclose(e, [0.96**2, 0.96, 1.0])
    update(m.layers, g, [1, 2], {"current": np.array([5.0, 9.0])}, e)
    cur = m.layers["current"]
    # Into node 1 (from 0 and from 2): 1 + 0.5 * 0.96 * (5 - 1) = 2.92
    assert cur[g.edge_id(0, 1)] == cur[g.edge_id(2, 1)] == 1 + 0.5 * 0.96 * 4
    # Into node 2 (from 1): 1 + 0.5 * 1 * (9 - 1) = 5
    assert cur[g.edge_id(1, 2)] == 5.0
    # Out of the path's last node, and into the start: untouched.
    assert cur[g.edge_id(1, 0)] == 1.0
    # Other layers were not measured: unchanged.
    for name in ("obstacle", "slope", "blocked"):
        assert np.all(m.layers[name] == 1.0)


def test_missing_measurement_leaves_layer_and_timeout_blocks():
    m = line_model()
    g = m.graph
    e = np.ones(3)
    update(
        m.layers, g, [1, 2], {"current": np.array([np.nan, 3.0]), "slope": np.array([2.0, np.nan])}, e, timeout_node=2
    )
    cur, slope, blocked = m.layers["current"], m.layers["slope"], m.layers["blocked"]
    assert cur[g.edge_id(0, 1)] == 1.0 and cur[g.edge_id(1, 2)] == 2.0
    assert slope[g.edge_id(0, 1)] == 1.5 and slope[g.edge_id(1, 2)] == 1.0
    assert blocked[g.edge_id(1, 2)] == 10.0 and blocked[g.edge_id(0, 1)] == 1.0


def test_repeated_updates_converge_to_the_measurement():
    m = line_model()
    g = m.graph
    for _ in range(60):
        update(m.layers, g, [1], {"obstacle": np.array([7.0])}, np.ones(3))
    assert abs(m.layers["obstacle"][g.edge_id(0, 1)] - 7.0) < 1e-9


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=4, max_size=4),
    st.lists(st.floats(0, 1), min_size=9, max_size=9),
    st.floats(0, 2),
)
def test_delays_never_leave_range(meas, elig, delta):
    m = Model.grid(3, 3, 5.0)
    nodes = [4, 5, 8, 7]
    update(
        m.layers,
        m.graph,
        nodes,
        {"current": np.array(meas), "slope": np.array(meas[::-1])},
        np.array(elig),
        delta=delta,
    )
    v = m.layers.values
    assert np.all(np.isfinite(v)) and v.min() >= 1.0 and v.max() <= 10.0


def test_eligibility_of_unfired_is_zero():
    e = eligibility(np.array([0, -1, 3, 9]), 5, tau=25)
    np.testing.assert_allclose(e, [0.96**5, 0.0, 0.96**2, 0.0])
