"""The learning package: rules against plain-Python references, the fill-in against fixwgts.py's
semantics and the authors' own files, the release's bands and exploration."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from spikenav import Model
from spikenav.learning.eprop import EpropError
from spikenav.learning.fillin import fill_unlearned
from spikenav.learning.rules import apply_rule
from spikenav.worlds.park.calibration import RELEASE_BANDS, release_calibration

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reproduce"))
from repro_helpers import shared


def reference_driven(values, chain, costs, elig, delta, timeout=None, timeout_costs=None):
    """The release's eProp in plain Python: per leg a -> b, D_ab += delta * (m - D_ab) * e_a, skip -1."""
    out = {k: dict(v) for k, v in values.items()}
    legs = [(chain[k], chain[k + 1], {n: c[k] for n, c in costs.items()}) for k in range(len(chain) - 1)]
    if timeout is not None:
        legs.append((chain[-1], timeout, {**(timeout_costs or {}), "blocked": 10.0}))
    for a, b, leg in legs:
        for name, m in leg.items():
            if m == -1 or m != m:
                continue
            loss = m - out[name][(a, b)]
            out[name][(a, b)] += delta * loss * elig[a]
    return out


@pytest.mark.parametrize("seed", range(5))
def test_driven_rule_matches_the_released_eprop(seed):
    rng = np.random.default_rng(seed)
    m = Model.grid(4, 4, 5.0)
    g = m.graph
    for name in m.layers.names:
        m.layers[name] = rng.uniform(1, 10, g.n_edges)
    chain = [0]
    for _ in range(5):
        nb = g.neighbours(chain[-1])
        chain.append(int(nb[rng.integers(len(nb))]))
    costs = {"current": rng.uniform(1, 10, 5), "slope": rng.uniform(1, 10, 5), "obstacle": rng.uniform(1, 10, 5)}
    costs["slope"][1] = np.nan  # the release's -1: no reading
    elig = rng.uniform(0, 1, g.n_nodes)
    nb = g.neighbours(chain[-1])
    timeout = int(nb[0])
    values = {
        n: {(int(g.edge_src[e]), int(g.edge_dst[e])): float(m.layers[n][e]) for e in range(g.n_edges)}
        for n in m.layers.names
    }
    want = reference_driven(values, chain, costs, elig, 0.5, timeout, {"current": 4.0})
    before = {n: m.layers[n].copy() for n in m.layers.names}
    apply_rule("driven", m.layers, g, chain, costs, elig, 0.5, timeout_node=timeout, timeout_costs={"current": 4.0})
    legs = set(zip(chain[:-1], chain[1:])) | {(chain[-1], timeout)}
    for n in m.layers.names:
        for (a, b), v in want[n].items():
            assert m.layers[n][g.edge_id(a, b)] == pytest.approx(v, abs=1e-12), (n, a, b)
        moved = {(int(g.edge_src[e]), int(g.edge_dst[e])) for e in np.flatnonzero(m.layers[n] != before[n])}
        assert moved <= legs  # only driven edges move


def test_rules_differ_as_named():
    m = Model.grid(1, 3, 5.0)  # 0 - 1 - 2
    g = m.graph
    elig = np.array([0.5, 0.9, 0.0])
    costs = {"current": np.array([9.0]), "blocked": np.array([np.nan])}
    a, b, c = m.copy(), m.copy(), m.copy()
    apply_rule("driven", a.layers, g, [0, 1], costs, elig)
    apply_rule("incoming", b.layers, g, [0, 1], {"current": np.array([9.0])}, elig)
    apply_rule("text", c.layers, g, [0, 1], {"current": np.array([9.0])}, elig)
    into = lambda x, s: float(x.layers["current"][g.edge_id(s, 1)])  # noqa: E731
    assert (into(a, 0), into(a, 2)) == (1 + 0.5 * 0.5 * 8, 1.0)  # driven: only 0 -> 1, with e_0
    assert (into(b, 0), into(b, 2)) == (1 + 0.5 * 0.5 * 8, 1.0)  # incoming: e_2 = 0 leaves 2 -> 1
    assert (into(c, 0), into(c, 2)) == (1 + 0.5 * 0.9 * 8,) * 2  # text: e_1 for both
    assert float(a.layers["blocked"].max()) == 1.0  # a completed leg leaves blocked alone
    with pytest.raises(EpropError, match="rule"):
        apply_rule("released", a.layers, g, [0, 1], costs, elig)


def reference_fixwgts(values: dict, into: dict) -> dict:
    """fixwgts.py's loop: per cell, the incoming values; exactly one > 1 -> its value; several -> mean."""
    out = dict(values)
    for cell, sources in into.items():
        vals = np.array([out[(s, cell)] for s in sources])
        count = np.sum(vals > 1)
        if count == 1:
            fill = np.max(vals)
        elif count > 1 and count != len(vals):
            fill = np.mean(vals[vals > 1])
        else:
            continue
        for s in sources:
            if out[(s, cell)] == 1:
                out[(s, cell)] = fill
    return out


def test_fill_in_matches_fixwgts_semantics():
    rng = np.random.default_rng(4)
    m = Model.grid(5, 5, 5.0)
    g = m.graph
    for name in m.layers.names:
        v = np.ones(g.n_edges)
        pick = rng.random(g.n_edges) < 0.3
        v[pick] = rng.uniform(1.01, 10, pick.sum())
        m.layers[name] = v
    filled, counts = fill_unlearned(m)
    into = {i: [int(g.edge_src[e]) for e in g.in_edges[g.in_indptr[i] : g.in_indptr[i + 1]]] for i in range(g.n_nodes)}
    for name in ("current", "obstacle", "slope", "blocked"):
        vals = {(int(g.edge_src[e]), int(g.edge_dst[e])): float(m.layers[name][e]) for e in range(g.n_edges)}
        want = reference_fixwgts(vals, into)
        for (a, b), v in want.items():
            assert filled.layers[name][g.edge_id(a, b)] == pytest.approx(v, abs=1e-12)
        assert counts[name] == sum(want[k] != vals[k] for k in vals)
    np.testing.assert_array_equal(m.fill_unlearned().layers["slope"], filled.layers["slope"])


def test_fill_in_of_wp_350_is_fixed_wgts():
    from spikenav.model import import_legacy

    filled, counts = fill_unlearned(import_legacy(shared("wps/wp_350.pkl")))
    fixed = import_legacy(shared("fixed_wgts.pkl"))
    assert counts == {"edges": 1146, "current": 833, "obstacle": 777, "slope": 833, "blocked": 79}
    for name in fixed.layers.names:
        np.testing.assert_array_equal(filled.layers[name], fixed.layers[name], err_msg=name)


def test_fill_in_cli(tmp_path, capsys):
    from spikenav.cli.main import main

    out = tmp_path / "f.npz"
    assert main(["fill-in", str(shared("wps/wp_350.pkl")), "-o", str(out), "--json"]) == 0
    assert '"edges_changed": 1146' in capsys.readouterr().out
    assert main(["fill-in", str(tmp_path / "missing.npz"), "-o", str(tmp_path / "g.npz")]) == 2
    assert not (tmp_path / "g.npz").exists()


def test_release_bands_are_linear_and_clipped():
    cal = release_calibration()
    assert RELEASE_BANDS == {"current": (0.6, 10.0), "obstacle": (0.0, 1.0), "slope": (0.0, 0.5)}
    for k, (lo, hi) in RELEASE_BANDS.items():
        x = np.array([lo - 1, lo, (lo + hi) / 2, hi, hi + 1])
        np.testing.assert_allclose(cal[k].to_cost(x), [1, 1, 5.5, 10, 10], atol=1e-12)


def test_released_exploration_accepts_diagonals_and_draws_per_coordinate():
    from spikenav.learning.explore import levy_goal, levy_goal_released, levy_steps_released, mantegna_sigma

    m = Model.grid(17, 17, 5.0)
    g = m.graph
    start = g.node((8, 8))
    rng = np.random.default_rng(0)
    goals = [levy_goal_released(g, start, rng) for _ in range(3000)]
    d = np.array([math.hypot(*(g.rowcol[x] - g.rowcol[start])) for x in goals])
    assert d.min() > 1 and np.any(np.isclose(d, math.sqrt(2)))  # diagonal neighbours are accepted
    iso = [levy_goal(g, start, np.random.default_rng(1)) for _ in range(200)]
    assert all(max(abs(g.rowcol[x] - g.rowcol[start])) >= 2 for x in iso)  # the isotropic variant: Chebyshev >= 2
    # Each coordinate: 3 * u / |v|^(2/3), u ~ N(0, sd = sigma**2): the median of |u| is sd * 0.6745.
    steps = levy_steps_released(np.random.default_rng(2), 200_000)
    u_sd = mantegna_sigma(1.5) ** 2
    ref = (
        3
        * np.abs(np.random.default_rng(3).normal(0, u_sd, 200_000))
        / np.abs(np.random.default_rng(4).normal(0, 1, 200_000)) ** (1 / 1.5)
    )
    assert np.median(np.abs(steps)) == pytest.approx(np.median(ref), rel=0.02)
