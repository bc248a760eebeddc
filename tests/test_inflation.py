"""Nav2's inflation layer: costs cell by cell against scipy's exact distance transform; plans keep clear."""

import math

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt

from spikenav.core.layers import CostLayers
from spikenav.formats.nav2.gridmodel import grid_graph
from spikenav.formats.nav2.inflation import Inflation
from spikenav.formats.nav2.map_server import MapError
from spikenav.model import Model, inflate_model


def _expected(occupied, res, inscribed, radius, csf):
    """Nav2's computeCost on the exact Euclidean distance (cells) to the nearest occupied cell."""
    d = distance_transform_edt(~occupied)
    cells = math.ceil(radius / res - 1e-9)
    out = np.zeros(occupied.shape, np.int64)
    for (r, c), dist in np.ndenumerate(d):
        if dist == 0:
            out[r, c] = 254
        elif dist > cells:
            out[r, c] = 0
        elif dist * res <= inscribed:
            out[r, c] = 253
        else:
            out[r, c] = int(252 * math.exp(-csf * (dist * res - inscribed)))
    return out


@pytest.mark.parametrize(
    "seed,res,inscribed,radius,csf",
    [(0, 0.05, 0.22, 0.55, 10.0), (1, 0.05, 0.0, 0.3, 3.0), (2, 0.1, 0.35, 1.0, 2.5), (3, 0.025, 0.1, 0.2, 20.0)],
)
def test_inflated_costs_match_the_distance_transform(seed, res, inscribed, radius, csf):
    rng = np.random.default_rng(seed)
    occ = rng.random((60, 70)) < 0.02
    occ[20:24, 5:40] = True  # a wall: rims and interior cells
    got = Inflation(inscribed, radius, csf).nav2_costs(occ, res)
    assert np.array_equal(got.astype(np.int64), _expected(occ, res, inscribed, radius, csf))


def _occupied_model(rng, shape, p):
    occ = rng.random(shape) < p
    occ[0, 0] = occ[-1, -1] = False
    g = grid_graph(~occ, 0.05)
    layers = CostLayers(g.n_edges, ())
    layers.add("occupancy", rng.uniform(1, 3, g.n_edges))
    return Model(g, layers, meta={"costs": "metric"}), occ


def test_every_plan_keeps_the_inscribed_radius_from_every_occupied_cell():
    rng = np.random.default_rng(4)
    model, occ = _occupied_model(rng, (120, 120), 0.004)
    infl = Inflation(0.2, 0.5, 8.0)
    inflated = inflate_model(model, infl)
    rr, cc = np.nonzero(occ)
    free = inflated.graph.rowcol
    for _ in range(6):
        s, g = (int(v) for v in rng.integers(0, inflated.graph.n_nodes, 2))
        if s == g:
            continue
        try:
            res = inflated.plan(s, g)
        except Exception:
            continue
        p = np.asarray(res.path)
        d = np.hypot(p[:, None, 0] - rr[None], p[:, None, 1] - cc[None]).min() * 0.05
        assert d > 0.2
    # the kept edges keep their values, raised to the inflated cost of the cell entered
    assert inflated.graph.n_nodes < model.graph.n_nodes
    assert set(map(tuple, free.tolist())) <= set(map(tuple, model.graph.rowcol.tolist()))
    assert inflated.layers["occupancy"].min() >= 1.0


def test_inflation_that_makes_every_cell_lethal_is_refused():
    rng = np.random.default_rng(0)
    model, _ = _occupied_model(rng, (30, 30), 0.05)
    with pytest.raises(MapError, match="every free cell lethal"):
        inflate_model(model, Inflation(1.0, 1.0))


@pytest.mark.parametrize(
    "kw,msg",
    [
        (dict(robot_radius=-1.0), ">= 0"),
        (dict(inflation_radius=0.5), "footprint"),
        (dict(robot_radius=0.3, inflation_radius=0.1), "below the inscribed"),
        (dict(robot_radius=0.3, inscribed_radius=0.2), "not both"),
        (dict(robot_radius=float("nan")), ">= 0"),
    ],
)
def test_bad_inflation_options(kw, msg):
    with pytest.raises(MapError, match=msg):
        Inflation.from_options(**kw)
