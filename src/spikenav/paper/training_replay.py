"""The authors' recovered schedule replayed in the Aldrich twin, scored on what the fit did not see.

:func:`replay_schedule` drives each recovered trial in a world: by default the recovered path
exactly (chain, then the timed-out leg), so the same edges are learned as the authors learned
them; with ``replan`` the SWP plans the same start and goal on the network learned so far (the
closed loop). Each trial learns with the one learning step (:mod:`spikenav.learning.step`),
its traces from the SWP plan of that start and goal on the network learned so far.

:func:`cross_validated_replay` fits the twin k times to the last snapshot (``wp_350.pkl``,
what the authors' robot actually learned, no fill-in), each time without one fold of the
waypoints (:func:`spikenav.worlds.aldrich.build.build_twin` ``holdout``), replays the schedule in it
and scores the learned layers against the authors' on the edges they drove (the edges that
left 1 in ``wp_350``): "held-back" on the edges into the fold's waypoints, "fitted" on the
others. Table II is measured on fold 0's filled-in map (the paper's, after the fill-in) and on
the map before the fill-in beside it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.core.layers import STANDARD_LAYERS, CostLayers
from spikenav.learning import eprop
from spikenav.learning.schedule import RecoveredTrial, ScheduleError, snapshot_files
from spikenav.learning.step import learn_drive

if TYPE_CHECKING:
    from spikenav.model import Model


def load_schedule(folder, legs: list | None = None) -> tuple[list[RecoveredTrial], Model, str, dict]:
    """The replayable trials of a ``wps/`` folder, the last snapshot's model, its path, and the
    twin's targets: per edge and layer the mean leg cost the driven rule implies (the costs the
    robot measured, which its delays only moved toward), blocked as learned. ``legs`` collects
    every explained leg, ``(snapshot, edge, rate, {layer: cost})``, in order.

    Raises
    ------
    ScheduleError
        Not a schedule folder, or a snapshot it cannot read (the first problem, file named).
    """
    from spikenav.paper.training_authors import check_schedule

    snapshot_files(folder)  # not a schedule folder: said before any work
    implied: dict = {}
    res = check_schedule(folder, rules=("driven",), implied=implied, legs=legs)
    if res["problems"]:
        raise ScheduleError(res["problems"][0])
    models = res["models"]
    explained = {row["snapshot"] for row in res["trials"] if row["rules"].get("driven", "x") is None}
    trials = [t for t in res["recovered"] if t.ok and t.snapshot in explained]
    if not trials:
        raise ScheduleError(f"{folder}: no transition between its snapshots is one trial")
    last = models[max(models)]
    n = last.graph.n_edges
    targets = {"blocked": np.asarray(last.layers["blocked"], float).copy(), "driven": np.zeros(n, bool)}
    for name in ("current", "obstacle", "slope"):
        v = np.ones(n)
        for e, ms in implied.get(name, {}).items():
            v[e] = float(np.mean(ms))
            targets["driven"][e] = True
        targets[name] = v
    return trials, last, str(f"{folder}/wp_{max(models)}.pkl"), targets


def check_same_waypoints(world_graph, schedule_graph) -> None:
    """Refuse a world whose waypoints differ from the schedule's (names the first mismatch)."""
    a, b = world_graph, schedule_graph
    if a.n_nodes != b.n_nodes:
        raise ScheduleError(f"the world has {a.n_nodes} waypoints, the schedule's network {b.n_nodes}")
    for k in range(a.n_nodes):
        if tuple(a.rowcol[k]) != tuple(b.rowcol[k]):
            raise ScheduleError(
                f"waypoint {k} is {tuple(int(x) for x in a.rowcol[k])} in the world, "
                f"{tuple(int(x) for x in b.rowcol[k])} in the schedule"
            )
    if a.n_edges != b.n_edges or not np.array_equal(a.indices, b.indices):
        first = next((k for k in range(a.n_nodes) if not np.array_equal(a.neighbours(k), b.neighbours(k))), 0)
        raise ScheduleError(
            f"the neighbours of waypoint {tuple(int(x) for x in a.rowcol[first])} differ "
            f"between the world and the schedule"
        )


def replay_schedule(
    world,
    model,
    trials,
    calibration,
    rule: str = "driven",
    replan: bool = False,
    tau: float = eprop.TAU,
    delta: float = eprop.DELTA,
    on_trial=None,
) -> dict:
    """Drive and learn every trial in ``world`` (``model`` updated in place); counts of what happened.

    The recovered paths are driven with the authors' outcomes
    (:meth:`~spikenav.worlds.aldrich.world.AldrichWorld.drive_recovered`): a leg they completed
    is driven without the destination's bench, a timed-out leg toward a blocked waypoint. So the
    same edges are learned as they learned them, the blocked layer included (the twin's own
    outcomes put two timeouts on some edges, which the authors' map never holds: its largest
    blocked delay is one timeout's). With ``replan`` the twin's own outcomes count.
    """
    timeouts = replanned_same = recovered_timeouts = as_recovered = 0
    for k, t in enumerate(trials):
        start = t.chain[0]
        goal = t.timeout_node if t.timeout_node is not None else t.chain[-1]
        world.reset(node=start)
        # The SWP as the authors' robot ran it (legacy trace-back): its spike times give the traces.
        plan = model.plan(start, goal, planner="swp", layers=list(STANDARD_LAYERS), readout="legacy")
        recovered = t.chain + ([t.timeout_node] if t.timeout_node is not None else [])
        path = list(plan.nodes) if replan else recovered
        replanned_same += list(plan.nodes) == recovered
        # Recovered paths keep the authors' outcomes (the same edges learned); a replan meets the twin's own.
        drive = world.drive(path) if replan else world.drive_recovered(path, t.timeout_node is not None)
        timeouts += bool(drive.timed_out)
        recovered_timeouts += t.timeout_node is not None
        as_recovered += drive.timed_out == (t.timeout_node is not None) and (
            not drive.timed_out or drive.timeout_node == t.timeout_node
        )
        learn_drive(model, plan, start, drive, calibration, rule=rule, delta=delta, tau=tau)
        if on_trial:
            on_trial(k + 1)
    return {
        "trials": len(trials),
        "timeouts": timeouts,
        "recovered_timeouts": recovered_timeouts,
        "outcome_as_recovered": as_recovered,
        "plan_is_recovered_path": replanned_same,
    }


def waypoint_folds(n_nodes: int, k: int, seed: int) -> list[np.ndarray]:
    """``k`` disjoint random folds of the waypoints (seeded)."""
    if not 2 <= k <= n_nodes:
        raise SpikenavError(f"--folds must be between 2 and the number of waypoints ({n_nodes}), got {k}")
    perm = np.random.default_rng([seed, 0x666F6C64]).permutation(n_nodes)
    return [np.sort(f) for f in np.array_split(perm, k)]


def _r(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a, b)[0, 1]) if len(a) > 2 and a.std() > 0 and b.std() > 0 else float("nan")


def cross_validated_replay(
    schedule,
    seed: int = 0,
    folds: int = 3,
    rule: str = "driven",
    replan: bool = False,
    table2: bool = True,
    on_step=None,
    keep_models: bool = False,
    target: str = "implied",
    per_edge: bool = True,
) -> dict:
    """Fit on k-1 folds of the waypoints, replay, score on the held-back fold (see the module docstring).

    ``schedule``: a ``wps/`` folder or what :func:`load_schedule` returned. With ``keep_models``
    the result's ``models`` holds each fold's learned model (before the fill-in). ``target``:
    fit the twin to the leg costs the snapshots imply (``"implied"``) or to ``wp_350``'s delays
    (``"learned"``, which the replay's delays only move toward). ``per_edge``: the twin is fitted
    to each driven edge's costs, grade included (:func:`~spikenav.worlds.aldrich.build.build_twin`);
    False fits node means, as for a learner that moves every delay into a waypoint.
    """
    from spikenav.model import Model
    from spikenav.paper.twin_check import table2_rows
    from spikenav.worlds.aldrich.build import make_aldrich
    from spikenav.worlds.aldrich.fit import driven_edges

    trials, last, last_path, targets = load_schedule(schedule) if not isinstance(schedule, tuple) else schedule
    g = last.graph
    real = {k: np.asarray(last.layers[k], float) for k in STANDARD_LAYERS}
    authors_driven = driven_edges(real)
    parts = waypoint_folds(g.n_nodes, folds, seed)
    held: dict[str, tuple[list[Any], list[Any]]] = {k: ([], []) for k in ("current", "obstacle", "slope")}
    per_fold, models = [], []
    for f, part in enumerate(parts):
        world = make_aldrich(
            seed=seed,
            network=last_path,
            holdout=tuple(int(v) for v in part),
            targets=targets if target == "implied" else None,
            per_edge=per_edge,
        )
        check_same_waypoints(world.graph, g)
        model = Model(
            world.graph,
            CostLayers(world.graph.n_edges, STANDARD_LAYERS),
            meta={"source": "replay", "seed": seed, "fold": f, "eprop_rule": rule},
        )
        stats = replay_schedule(
            world,
            model,
            trials,
            world.spec.calibration(),
            rule=rule,
            replan=replan,
            on_trial=(lambda n, f=f: on_step(f, n)) if on_step else None,
        )
        into_fold = np.isin(g.edge_dst, part)
        row = {"fold": f, "waypoints": len(part), **stats, "r": _fold_r(model, real, authors_driven, into_fold, held)}
        if table2 and f == 0:  # one map is enough for Table II (each takes minutes)
            filled = model.fill_unlearned()
            row["table2"] = {"filled_in": table2_rows(filled), "before_fill_in": table2_rows(model)}
        per_fold.append(row)
        if keep_models:
            models.append(model)
    return {
        "seed": seed,
        "folds": folds,
        "rule": rule,
        "replan": replan,
        "trials": len(trials),
        "target": target,
        "per_edge": per_edge,
        "authors_driven_edges": int(authors_driven.sum()),
        "r": _pooled_r(held, per_fold),
        "per_fold": per_fold,
        **({"models": models} if keep_models else {}),
    }


def _fold_r(model, real: dict, authors_driven, into_fold, held: dict) -> dict:
    """One fold's r per layer on the edges it was fitted on and those it held back; the held-back
    values are added to ``held`` (learned, real) for the pooled r.
    """
    out = {}
    for k in held:
        h, fit = authors_driven & into_fold, authors_driven & ~into_fold
        held[k][0].append(model.layers[k][h])
        held[k][1].append(real[k][h])
        out[k] = {
            "fitted": _r(model.layers[k][fit], real[k][fit]),
            "held_back": _r(model.layers[k][h], real[k][h]),
            "n_fitted": int(fit.sum()),
            "n_held_back": int(h.sum()),
        }
    return out


def _pooled_r(held: dict, per_fold: list) -> dict:
    """The r over every fold's held-back edges pooled, and the folds' mean fitted r, per layer."""
    return {
        k: {
            "held_back": _r(np.concatenate(v[0]), np.concatenate(v[1])),
            "fitted": float(np.nanmean([r["r"][k]["fitted"] for r in per_fold])),
            "n_held_back": int(sum(len(x) for x in v[0])),
        }
        for k, v in held.items()
    }
