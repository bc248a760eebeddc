"""Adaptation (Fig. 5): an obstacle placed on a learned route; drive, learn, replan, twice.

The paper placed an obstacle on the road the robot's learned route followed; after one and
two traversals the E-prop updates had raised the costs around it and the SWP routed around
it. Here: plan on the learned model, place a LiDAR-visible obstacle on the route's middle
waypoint, then ``updates`` times drive the current plan, apply the learning step
(:func:`spikenav.learning.step.learn_drive`; the authors' adaptive trials used the later rule,
``rule="incoming"``) with that plan's traces, and replan. Reported: the path after 0, 1, 2 updates and the
per-edge change of the combined cost map after each update.
"""

from __future__ import annotations

import numpy as np

from spikenav.core.layers import STANDARD_LAYERS
from spikenav.learning.agent import TrainConfig
from spikenav.learning.step import learn_drive
from spikenav.model import Model


def choose_route(model: Model, rng: np.random.Generator, min_steps: int = 6) -> tuple[int, int]:
    """A reachable route whose SWP plan has at least ``min_steps`` steps (longest of a sample)."""
    g = model.graph
    planner = model.planner("swp", STANDARD_LAYERS)
    best = None
    for _ in range(400):
        s, t = (int(v) for v in rng.integers(g.n_nodes, size=2))
        if int(g.grid_distance(s, t)) < min_steps:
            continue
        try:
            p = planner.plan(s, t)
        except Exception:
            continue
        if best is None or len(p.nodes) > best[2]:
            best = (s, t, len(p.nodes))
        if len(p.nodes) >= min_steps + 1 and best[2] >= min_steps + 1:
            break
    if best is None:
        raise ValueError("no route long enough for the adaptation experiment")
    return best[0], best[1]


def run_adaptation(
    world,
    model: Model,
    calibration,
    start: int,
    goal: int,
    updates: int = 2,
    seed: int = 0,
    obstacle_radius_m: float = 0.6,
    config: TrainConfig | None = None,
    rule: str = "text",
) -> dict:
    """Run the experiment on a copy of ``model`` (the world gets the obstacle; clear it after).

    ``rule`` is the learning step's rule (:data:`spikenav.learning.rules.RULES`; default
    ``"text"``, this experiment's reading so far; ``"incoming"`` is the authors' adaptive trials').
    ``config`` gives delta and tau.
    """
    config = config or TrainConfig()
    model = model.copy()
    g = model.graph
    planner = lambda: model.planner("swp", STANDARD_LAYERS)  # noqa: E731  (rebuilt as delays change)
    plan = planner().plan(start, goal)
    obstacle_node = plan.nodes[len(plan.nodes) // 2]
    world.place_obstacle(obstacle_node, radius_m=obstacle_radius_m)
    paths = [plan.path]
    changes = []
    drives = []
    for k in range(updates):
        before = model.costmap(STANDARD_LAYERS).values.copy()
        world.reset(seed=seed + k, node=start)
        drive = world.drive(plan.nodes)
        learn_drive(model, plan, start, drive, calibration, rule=rule, delta=config.delta, tau=config.tau)
        after = model.costmap(STANDARD_LAYERS).values
        delta = after - before
        top = np.argsort(-np.abs(delta))[:10]
        changes.append(
            {
                "edges_changed": int(np.count_nonzero(np.abs(delta) > 1e-9)),
                "max_abs_change": float(np.abs(delta).max()),
                "largest": [
                    {"from": list(g.cell(g.edge_src[e])), "to": list(g.cell(g.indices[e])), "change": float(delta[e])}
                    for e in top
                    if abs(delta[e]) > 1e-9
                ],
                "per_edge": delta.tolist(),
            }
        )
        drives.append({"timed_out": bool(drive.timed_out), "obstacle_pct": _obstacle_pct(drive)})
        plan = planner().plan(start, goal)
        paths.append(plan.path)
    world.clear_scenario()
    obstacle_cell = list(g.cell(obstacle_node))
    return {
        "start": list(g.cell(start)),
        "goal": list(g.cell(goal)),
        "obstacle": obstacle_cell,
        "paths": [[list(p) for p in path] for path in paths],
        "avoids_obstacle": [obstacle_cell not in [list(p) for p in path] for path in paths],
        "changes": changes,
        "drives": drives,
    }


def _obstacle_pct(drive) -> float:
    ticks = sum(v.ticks for v in drive.visits)
    return 100.0 * sum(v.obstacle_ticks for v in drive.visits) / ticks if ticks else 0.0
