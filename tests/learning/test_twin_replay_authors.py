"""The authors' recovered schedule replayed in the Aldrich twin, scored on waypoints its fit did not see.

Needs the authors' release (``../shared/data/aldrich``; skipped without it). The figures asserted
are the ones ``docs/modelling.md`` ("The authors' training, recovered and replayed") gives for
``spikenav train --world aldrich --schedule wps/ --seed S``, seeds 0, 1 and 2: the held-back r
against the authors' ``wp_350`` on the 775 edges they drove, and Table II on fold 0's
filled-in map against the paper's published numbers.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from spikenav.paper.training_replay import cross_validated_replay, load_schedule

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reproduce"))
from repro_helpers import shared

# CPU-bound for minutes: run on the ROS 1 group's worker, one after the other, so the ROS lock-step
# tests (mostly waiting on real processes) never share the machine with it.
pytestmark = pytest.mark.xdist_group("ros1")

SEEDS = (0, 1, 2)
#: The held-back r the docs claim on every seed (the issue's targets: current 0.6, slope 0.7,
#: obstacle 0.7, which the obstacle layer does not reach; see the docs for why).
HELD_BACK_AT_LEAST = {"current": 0.66, "slope": 0.77, "obstacle": 0.22}


@pytest.fixture(scope="module")
def legs_and_schedule():
    legs: list = []
    return legs, load_schedule(shared("wps"), legs=legs)


@pytest.fixture(scope="module")
def schedule(legs_and_schedule):
    return legs_and_schedule[1]


@pytest.fixture(scope="module")
def replays(schedule):
    return {s: cross_validated_replay(schedule, seed=s) for s in SEEDS}


@pytest.mark.parametrize("seed", SEEDS)
def test_held_back_r_per_layer(replays, seed):
    res = replays[seed]
    assert res["authors_driven_edges"] == 775 and res["per_edge"] and res["rule"] == "driven"
    r = res["r"]
    for layer, low in HELD_BACK_AT_LEAST.items():
        assert r[layer]["held_back"] >= low, (seed, layer, r[layer])
    # every edge the authors drove is scored once, held back in exactly one fold
    assert sum(r[k]["n_held_back"] for k in ("current",)) == 775
    assert r["current"]["fitted"] >= 0.8 and r["slope"]["fitted"] >= 0.78
    assert r["obstacle"]["held_back"] < 0.7  # the shortfall the docs report, not hidden


@pytest.mark.parametrize("seed", SEEDS)
def test_table2_on_the_filled_in_map(replays, seed):
    rows = replays[seed]["per_fold"][0]["table2"]["filled_in"]
    before = replays[seed]["per_fold"][0]["table2"]["before_fill_in"]
    for name, row in rows.items():
        paper = row["paper"]
        assert abs(row["length_m"] / paper["length_m"] - 1) <= 0.05, (seed, name)
        dev = row["normalized_cost"] / paper["normalized_cost"] - 1
        # seeds 1 and 2 within 5 % on every cell; seed 0's costs are the known misses (+5 to +11 %)
        limit = 0.05 if seed != 0 else 0.11
        assert abs(dev) <= limit, (seed, name, dev)
        # the fill-in is what brings the costs to the paper's scale, as it did for the authors
        assert before[name]["normalized_cost"] < 0.8 * row["normalized_cost"], (seed, name)
    assert rows["swp"]["normalized_cost"] < rows["astar"]["normalized_cost"] < rows["naive"]["normalized_cost"]


def test_recovered_outcomes_are_kept(replays):
    for res in replays.values():
        for fold in res["per_fold"]:
            assert fold["recovered_timeouts"] == 22 and fold["trials"] == 348
            # the twin arrives where the authors did and is stopped where they were, nearly always
            assert fold["outcome_as_recovered"] >= 340, fold


def test_the_authors_rates_on_their_own_legs_give_back_their_delays_and_guesses_fall_short(legs_and_schedule):
    """No simulator: the driven rule at the authors' rates. On each leg's own cost it must give
    back ``wp_350`` (the check of the rule, rates and leg order); on costs guessed from the other
    folds the obstacle layer stays far under 0.7, the figure the docs give for why the twin does.
    """
    from spikenav.core.layers import STANDARD_LAYERS
    from spikenav.paper.leg_predictability import held_back_guesses, leg_predictability
    from spikenav.paper.training_replay import waypoint_folds
    from spikenav.worlds.aldrich.fit import driven_edges

    legs, (_, last, _, _) = legs_and_schedule
    assert len(legs) == 1003  # the 348 explained trials' legs, the timed-out ones included
    learned = {k: np.asarray(last.layers[k], float) for k in STANDARD_LAYERS}
    for seed in SEEDS:
        parts = waypoint_folds(last.graph.n_nodes, 3, seed)
        g = held_back_guesses(legs, last.graph, learned, driven_edges(learned), parts)
        assert min(g[k]["own legs"] for k in g) >= 0.98, g
        assert max(g["obstacle"][k] for k in ("neighbours", "reverse edge", "blend")) < 0.6, g["obstacle"]
    p = leg_predictability(legs, last.graph)
    assert p["current"]["reverse edge"]["r"] < -0.4 and abs(p["current"]["same waypoint"]["r"]) < 0.1
    assert p["obstacle"]["same edge"]["r"] < 0.6 and p["slope"]["same edge"]["r"] > 0.9
