"""Cost layers own their values: reads are read-only, every write gives a new version, and a
model's cached cost maps and plans follow every write (checked against scipy's Dijkstra)."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from spikenav.core.layers import CostLayers, LayerError
from spikenav.model import Model


def _model(seed=0, rows=6, cols=7):
    m = Model.grid(rows, cols)
    m.layers.values = np.random.default_rng(seed).uniform(1, 10, m.layers.values.shape)
    return m


def _least_delay(m, s, g):
    return int(dijkstra(m.graph.to_csr_matrix(m.layers.costmap(None).delays), indices=s)[g])


def test_reads_are_read_only_and_a_write_through_them_changes_nothing():
    m = _model()
    before = m.layers.values.copy()
    version = m.layers.version
    with pytest.raises(ValueError, match="read-only"):
        m.layers.values[0, 0] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        m.layers["slope"][:3] = 2.0
    assert np.array_equal(m.layers.values, before) and m.layers.version == version


def test_every_write_gives_a_new_version_unique_over_all_layers():
    m = _model()
    seen = {m.layers.version}

    def bumped():
        v = m.layers.version
        assert v not in seen and v != 0
        seen.add(v)

    m.layers.values = np.full(m.layers.values.shape, 2.0)
    bumped()
    m.layers["current"] = np.full(m.graph.n_edges, 3.0)
    bumped()
    m.layers.set("slope", [0, 1], 4.0)
    bumped()
    m.layers.add("mud")
    bumped()
    with m.layers.edit() as values:
        assert m.layers.version == 0  # values may change at any moment inside the block
        values[0, 0] = 9.0
    bumped()
    other = m.layers.copy()
    assert other.version not in seen and np.array_equal(other.values, m.layers.values)
    assert m.layers["current"][0] == 9.0 and m.layers["slope"][1] == 4.0 and np.all(m.layers["mud"] == 1.0)


def test_writes_are_checked():
    layers = CostLayers(5, ("a",))
    version = layers.version
    for bad in (np.full((1, 5), 11.0), np.full((1, 5), np.nan), np.ones((2, 5)), np.ones((1, 4))):
        with pytest.raises(LayerError):
            layers.values = bad
    with pytest.raises(LayerError):
        layers.set("a", 0, 0.5)
    with pytest.raises(LayerError):
        layers.set("b", 0, 2.0)
    assert layers.version == version and np.all(layers.values == 1.0)


def test_a_failed_edit_block_still_invalidates():
    m = _model(1)
    s, g = 0, m.graph.n_nodes - 1
    first = m.plan(s, g)
    with pytest.raises(RuntimeError):
        with m.layers.edit() as values:
            values[:, m.graph.path_edges(first.nodes)] = 10.0
            raise RuntimeError("interrupted")
    assert not m.layers.values.flags.writeable
    assert m.plan(s, g).delay_cost == _least_delay(m, s, g) != first.delay_cost


@pytest.mark.parametrize("planner", ["swp", "dijkstra"])
def test_plans_follow_every_write_even_inside_an_edit_block(planner):
    m = _model(2)
    s, g = 0, m.graph.n_nodes - 1
    first = m.plan(s, g, planner=planner)
    assert first.delay_cost == _least_delay(m, s, g)
    with m.layers.edit() as values:
        values[:, m.graph.path_edges(first.nodes)] = 10.0
        inside = m.plan(s, g, planner=planner)  # the block is open: nothing cached may answer
        assert inside.delay_cost == _least_delay(m, s, g)
        values[:, m.graph.path_edges(inside.nodes)] = 10.0
        again = m.plan(s, g, planner=planner)
        assert again.delay_cost == _least_delay(m, s, g)
    after = m.plan(s, g, planner=planner)
    assert after.delay_cost == _least_delay(m, s, g)
    m.layers.set("current", m.graph.path_edges(after.nodes), 10.0)
    assert m.plan(s, g, planner=planner).delay_cost == _least_delay(m, s, g)


def test_a_model_with_replaced_layers_plans_on_the_new_ones():
    m = _model(3)
    s, g = 0, m.graph.n_nodes - 1
    m.plan(s, g)
    m.layers = _model(4).layers
    assert m.plan(s, g).delay_cost == _least_delay(m, s, g)
