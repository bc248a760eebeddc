"""The ceiling r reported beside each layer's r: no map with one value per waypoint (what the
text's E-prop rule learns) correlates better with the authors' layer, and the per-waypoint
means of the authors' layer reach it. Synthetic maps: no data needed."""

import numpy as np

from spikenav.model import Model
from spikenav.paper.twin_check import layer_correlations


def _maps(seed):
    rng = np.random.default_rng(seed)
    real, mine = Model.grid(9, 9), Model.grid(9, 9)
    g = real.graph
    real.layers.values = rng.uniform(1.5, 10, real.layers.values.shape)
    per_node = rng.uniform(1.5, 10, (len(mine.layers.names), g.n_nodes))
    mine.layers.values = per_node[:, g.edge_dst]  # one value for all edges into a waypoint
    return real, mine


def test_no_map_with_one_value_per_waypoint_beats_the_ceiling():
    for seed in range(20):
        real, mine = _maps(seed)
        out = layer_correlations(mine, real)
        for k in ("current", "obstacle", "slope"):
            assert 0 < out[k]["ceiling_r"] < 1 and out[k]["r"] <= out[k]["ceiling_r"] + 1e-12


def test_the_authors_own_means_per_waypoint_reach_the_ceiling():
    real, mine = _maps(7)
    g = real.graph
    with mine.layers.edit() as values:
        for i, k in enumerate(mine.layers.names):
            sums = np.bincount(g.edge_dst, weights=real.layers[k], minlength=g.n_nodes)
            values[i] = (sums / np.bincount(g.edge_dst, minlength=g.n_nodes))[g.edge_dst]
    out = layer_correlations(mine, real)
    for k in ("current", "obstacle", "slope"):
        assert abs(out[k]["r"] - out[k]["ceiling_r"]) < 1e-12
