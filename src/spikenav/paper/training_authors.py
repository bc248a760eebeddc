"""The authors' training, checked against their own per-trial snapshots (``wps/``).

For each transition between consecutive snapshots (:mod:`spikenav.learning.schedule`), using
only the network before the trial:

* the SWP (legacy trace-back, layers current, obstacle, slope, blocked) is run from the chain's
  start to its end, which gives every neuron's first spike; the traces are Eq. 6 at the goal's
  time. A timed-out trial's goal lies beyond the waypoint not reached and is not in the
  snapshots: its time is inferred from the blocked change, which must be ``delta e (10 - D)``
  with ``e = (1 - 1/tau) ** k`` for an integer ``k`` (to 1e-9) - the check of the timeout;
* a rule (:data:`spikenav.learning.rules.RULES`) explains the change when exactly the delays it
  moves changed, and every implied leg cost ``m = D + dD / (delta e)`` lies in 1..10 (the
  waypoint rules also need one cost per waypoint and layer for all its moved delays).

Also: the fill-in (:func:`spikenav.learning.fillin.fill_unlearned`) of the last snapshot
against ``fixed_wgts.pkl``, ``chkpt.pkl`` against it, and the recovered chains of the first
trials against the authors' ``log.txt`` (the planned paths, in order).
"""

from __future__ import annotations

import ast
import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from spikenav.core.layers import COST_MAX, COST_MIN
from spikenav.formats.authors.legacy import LEGACY_QUERY
from spikenav.learning.eprop import DELTA, TAU, eligibility
from spikenav.learning.fillin import fill_unlearned
from spikenav.learning.rules import RULES, driven_edges_of
from spikenav.learning.schedule import TOL, RecoveredTrial, read_snapshots, recover_schedule, untrained
from spikenav.model import Model

if TYPE_CHECKING:
    from spikenav.formats.parts import ModelParts
    from spikenav.learning.fillin import FillableModel

#: Implied costs may leave 1..10 by this much (float64 round-off of the stored values).
RANGE_TOL = 1e-6


def trial_traces(
    before, after, trial: RecoveredTrial, tau: float = TAU, delta: float = DELTA
) -> tuple[np.ndarray | None, str | None, bool]:
    """Eligibility per neuron for ``trial`` on the network ``before`` (or why not), and whether the
    SWP's path is the chain driven.
    """
    g = before.graph
    target = trial.timeout_node if trial.timeout_node is not None else trial.chain[-1]
    plan = before.plan(trial.chain[0], target, planner="swp", layers=list(LEGACY_QUERY), readout="legacy")
    driven = trial.chain + ([trial.timeout_node] if trial.timeout_node is not None else [])
    same_path = list(plan.nodes) == driven
    goal_time = int(plan.steps)
    if trial.timeout_node is not None:
        e = g.edge_id(trial.chain[-1], trial.timeout_node)
        d0, d1 = float(before.layers["blocked"][e]), float(after.layers["blocked"][e])
        rate = (d1 - d0) / (COST_MAX - d0) / delta if d0 < COST_MAX else float("nan")
        k = round(math.log(rate) / math.log(1 - 1 / tau)) if rate > 0 else -1
        if k < 0 or abs((1 - 1 / tau) ** k - rate) > 1e-9:
            return (
                None,
                (
                    f"the timed-out leg's blocked change {d1 - d0:.6g} is not delta e (10 - D) for any "
                    f"trace e = (1 - 1/tau)^k"
                ),
                same_path,
            )
        goal_time = int(plan.first_spike[trial.chain[-1]]) + k
    return eligibility(plan.first_spike, goal_time, tau), None, same_path


def explains(
    rule: str,
    before,
    after,
    trial: RecoveredTrial,
    elig: np.ndarray,
    delta: float = DELTA,
    implied: dict | None = None,
    legs: list | None = None,
) -> str | None:
    """None when ``rule`` explains the trial's change; else why not (one line). ``implied``
    collects the implied leg costs, ``{layer: {edge: [m, ...]}}``, of an explained change;
    ``legs`` one ``(snapshot, edge, rate, {layer: m})`` per leg, in order (``rate`` = delta e; a
    layer that did not move implies the cost it held).
    """
    g = before.graph
    entered = trial.chain[1:] + ([trial.timeout_node] if trial.timeout_node is not None else [])
    expected = set(driven_edges_of(rule, g, trial.chain, trial.timeout_node).tolist())
    if rule == "incoming":  # a source neuron that never fired moves nothing
        expected = {e for e in expected if elig[g.edge_src[e]] > 0}
    if rule == "text":
        expected = {e for e in expected if elig[g.edge_dst[e]] > 0}
    changed = set(trial.changed.tolist())
    cell = lambda e: f"{g.cell(int(g.edge_src[e]))}->{g.cell(int(g.edge_dst[e]))}"  # noqa: E731
    if changed - expected:
        extra = sorted(changed - expected)
        return f"{len(extra)} delay(s) changed that the rule leaves alone (first {cell(extra[0])})"
    if expected - changed:
        missing = sorted(expected - changed)
        return f"{len(missing)} delay(s) the rule moves did not change (first {cell(missing[0])})"
    per_wp: dict[tuple[int, str], float] = {}
    seen: list[tuple[str, int, float]] = []
    for e in sorted(changed):
        src, dst = int(g.edge_src[e]), int(g.edge_dst[e])
        rate = delta * (elig[dst] if rule == "text" else elig[src])
        for name in before.layers.names:
            d0, d1 = float(before.layers[name][e]), float(after.layers[name][e])
            if abs(d1 - d0) <= TOL:
                continue
            if rate <= 0:
                return f"{cell(e)} {name} changed with a zero trace"
            m = d0 + (d1 - d0) / rate
            if not COST_MIN - RANGE_TOL <= m <= COST_MAX + RANGE_TOL:
                return f"implied {name} cost {m:.3f} on {cell(e)} is outside 1..10"
            if rule != "driven" and dst in entered:
                prev = per_wp.setdefault((dst, name), m)
                if abs(prev - m) > RANGE_TOL:
                    return f"{name} into {g.cell(dst)}: implied costs {prev:.3f} and {m:.3f} differ"
            seen.append((name, e, m))
    if implied is not None:
        for name, e, m in seen:
            implied.setdefault(name, {}).setdefault(e, []).append(min(max(m, COST_MIN), COST_MAX))
    if legs is not None:
        moved = {(name, e): m for name, e, m in seen}
        for e in _in_chain_order(g, trial, changed):
            held = {name: float(before.layers[name][e]) for name in before.layers.names}
            rate = delta * float(elig[g.edge_dst[e]] if rule == "text" else elig[g.edge_src[e]])
            costs = {k: min(max(moved.get((k, e), v), COST_MIN), COST_MAX) for k, v in held.items()}
            legs.append((trial.snapshot, e, rate, costs))
    return None


def _in_chain_order(g, trial: RecoveredTrial, changed: set) -> list[int]:
    """The trial's changed edges in the order they were driven (chain, then the timed-out leg)."""
    path = trial.chain + ([trial.timeout_node] if trial.timeout_node is not None else [])
    return [int(e) for e in g.path_edges(path) if int(e) in changed]


def check_schedule(
    folder,
    rules=tuple(RULES),
    tau: float = TAU,
    delta: float = DELTA,
    on_trial=None,
    implied: dict | None = None,
    legs: list | None = None,
) -> dict:
    """Recover and check the schedule in ``folder`` (``wps/``); see the module docstring.

    Returns ``{"snapshots", "problems", "trials": [...], "explained": {rule: n}, "unexplained":
    {rule: [{snapshot, why}]}, "timeouts", "same_path", "models", "recovered"}``; each trial row
    holds the snapshot, chain (cells), timeout cell, and per rule None or why not. ``implied``
    collects the first rule's implied leg costs, ``legs`` its legs (:func:`explains`).
    """
    parts, problems = read_snapshots(folder, on_file=on_trial)
    # read_snapshots gives ModelParts (its annotation says FillableModel, which a Model is too)
    models = {n: Model.from_parts(cast("ModelParts", p)) for n, p in parts.items()}  # planned on below
    fillable: dict[int, FillableModel] = dict(models)
    trials = recover_schedule(fillable)
    rows: list[dict[str, Any]] = []
    explained: dict[str, int] = {r: 0 for r in rules}
    unexplained: dict[str, list[Any]] = {r: [] for r in rules}
    same = 0
    for t in trials:
        row: dict[str, Any] = {"snapshot": t.snapshot, "chain": [], "timeout": None, "problem": t.problem, "rules": {}}
        if t.ok:
            before = models.get(t.snapshot - 1) or untrained(models[t.snapshot])  # wp_0: untrained
            after = models[t.snapshot]
            assert isinstance(before, Model)  # read_snapshots reads models (typed object there)
            g = before.graph
            row["chain"] = [list(g.cell(n)) for n in t.chain]
            row["timeout"] = list(g.cell(t.timeout_node)) if t.timeout_node is not None else None
            elig, why, same_path = trial_traces(before, after, t, tau, delta)
            same += bool(same_path)
            row["same_path"] = bool(same_path)
            for r in rules:
                row["rules"][r] = (
                    why
                    if elig is None
                    else explains(
                        r, before, after, t, elig, delta, *((implied, legs) if r == rules[0] else (None, None))
                    )
                )
        for r in rules:
            why = row["rules"].get(r, t.problem)
            if why is None:
                explained[r] += 1
            else:
                unexplained[r].append({"snapshot": t.snapshot, "why": why})
        rows.append(row)
    return {
        "snapshots": len(models),
        "transitions": len(trials),
        "problems": problems,
        "trials": rows,
        "explained": explained,
        "unexplained": unexplained,
        "timeouts": sum(1 for t in trials if t.ok and t.timeout_node is not None),
        "same_path": same,
        "models": models,
        "recovered": trials,
    }


def check_fill_in(last, fixed=None, chkpt=None) -> dict:
    """The fill-in of ``last`` (the last snapshot) against ``fixed_wgts.pkl`` and ``chkpt.pkl`` models."""
    filled, counts = fill_unlearned(last)
    out: dict[str, Any] = {"changed": counts}
    for name, ref in (("fixed_wgts", fixed), ("chkpt", chkpt)):
        if ref is None:
            continue
        diff = max(float(np.abs(filled.layers[k] - ref.layers[k]).max()) for k in ref.layers.names)
        out[name] = {"max_abs_difference": diff, "equal": diff == 0.0}
    return out


def read_log(path) -> list[list[tuple[int, int]]]:
    """The authors' ``log.txt``: the planned paths, Python list literals one after another."""
    text = Path(path).read_text()
    return [[tuple(c) for c in ast.literal_eval(part)] for part in re.findall(r"\[[^\[\]]*\]", text)]


def match_log(rows: list[dict], log: list) -> dict:
    """Recovered chains in order (snapshots that change nothing skipped) against the log's paths."""
    chains = [r for r in rows if r["problem"] is None or "merged" in r["problem"]]
    matched, first_bad = 0, None
    for k, path in enumerate(log):
        if k >= len(chains):
            break
        r = chains[k]
        reached = [tuple(c) for c in r["chain"]]
        driven = reached + ([tuple(r["timeout"])] if r["timeout"] else [])
        path = [tuple(c) for c in path]
        # A timed-out trial's log line holds the part reached; a completed one the planned path.
        if reached and (path == reached or path[: len(driven)] == driven):
            matched += 1
        elif first_bad is None:
            first_bad = {
                "log_trial": k + 1,
                "snapshot": r["snapshot"],
                "log": [list(c) for c in path],
                "recovered": [list(c) for c in driven],
            }
    return {"log_trials": len(log), "matched": matched, "first_mismatch": first_bad}
