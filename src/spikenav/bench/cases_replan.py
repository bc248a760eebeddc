"""Benchmark case of incremental replanning: a 10x10 obstacle on the path and a cost drop beside it,
repaired by :class:`~spikenav.swp.replan.Replanner`, against a fresh wave and D* Lite's replan.

The replanner is goal-directed (LPA*): a repair leaves work queued that only other questions need.
No such work is done untimed: the patch and its removal are both timed, each right after a fresh
wave, and so is ``first_spike()``, which completes the queue. The results are checked outside the
timed region (the same path as a fresh wave's, the same cost as D* Lite's, every neuron's time equal
to a fresh full wave's after the timed repairs).
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from spikenav.bench.context import Context, case_result
from spikenav.bench.timing import Stats, measure, stats_of, timed

if TYPE_CHECKING:
    from spikenav.swp.grid import GridQuery
    from spikenav.swp.replan import Replanner

Cells = npt.NDArray[np.int64]


# ============================================================================ replanning
def _warm_kernels() -> None:
    """Load the compiled kernels (a tiny map, its own objects): the timed calls then measure work only."""
    from spikenav.swp.grid import GridLayout, GridQuery
    from spikenav.swp.replan import Replanner

    small = np.random.default_rng(0).integers(1, 11, (30, 30))
    rp = Replanner(GridQuery(GridLayout.from_cell_costs(small, 1.0)), 0, goal=899)
    block = np.array([r * 30 + c for r in range(12, 16) for c in range(12, 16)])
    for cells, d in ((block, 0), (block, small.reshape(-1)[block]), ([77], 1), (block, 0)):
        rp.replan(cells, d)
        rp.path(899)
    rp.first_spike()  # (a full wave completes it: a shadow of more than 1/32 of the map)
    rp.replan(block, small.reshape(-1)[block])
    rp.path(77)


@dataclass
class _Problem:
    """The map, the replanner built on it, and the two changes: a patch on the path, a drop beside it."""

    side: int
    flat: npt.NDArray[np.int64]
    gq: GridQuery
    rp: Replanner
    s: int
    t: int
    patch: Cells
    drop: Cells
    reps: int

    def fresh(self) -> Any:
        """A fresh point-to-point wave on the same (changed) delays, from scratch."""
        return self.gq(self.s, self.t)

    def repair(self, cells: Cells, new: Any) -> Any:
        """Replanner.replan + path: the timed repair."""
        return (self.rp.replan(cells, new), self.rp.path(self.t))[1]


@dataclass
class _Cycle:
    """A change switched on and off ``reps`` times: the times of each repair and of a fresh wave after each."""

    seconds: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))  # on, off, fresh_on, fresh_off
    pops: list[int] = field(default_factory=list)
    refired: list[int] = field(default_factory=list)
    ok: bool = True

    def stats(self, which: str) -> Stats:
        return stats_of(self.seconds[which])


def _cycle(pb: _Problem, cells: Cells, new: Any, old: Any) -> _Cycle:
    """Changes on and off, ``reps`` times: every repair timed (the restores too: each one's deferred
    work stays in the replanner's queue, for whichever later call needs it), each right after a
    fresh wave (which leaves the caches cold for it); the paths checked outside the timed region.
    """
    out = _Cycle()
    for _ in range(pb.reps):
        out.seconds["fresh_off"].append(timed(pb.fresh)[1])
        p_on, dt = timed(lambda: pb.repair(cells, new))
        out.seconds["on"].append(dt)
        out.pops.append(pb.rp.last_popped)
        out.refired.append(pb.rp.last_refired)
        f_on, dt = timed(pb.fresh)
        out.seconds["fresh_on"].append(dt)
        out.ok &= bool(np.array_equal(p_on, f_on))
        p_off, dt = timed(lambda: pb.repair(cells, old))
        out.seconds["off"].append(dt)
        out.ok &= bool(np.array_equal(p_off, pb.fresh()))
    return out


@dataclass
class _Completion:
    """The patch again, then every neuron's time (the queued work done), then the patch lifted."""

    seconds: dict[str, list[float]] = field(default_factory=lambda: defaultdict(list))  # again, comp, full, lift
    comp_pops: list[int] = field(default_factory=list)
    on_path: Any = None
    times: Any = None
    ok: bool = True


def _complete(pb: _Problem, old_patch: npt.NDArray[np.int64]) -> _Completion:
    """The patch once more, then every neuron's time (the queued work done, timed) = a fresh full wave's."""
    out = _Completion()
    for _ in range(max(1, pb.reps // 2)):
        out.on_path, dt = timed(lambda: pb.repair(pb.patch, 0))
        out.seconds["again"].append(dt)
        out.ok &= not np.isin(out.on_path, pb.patch).any()
        out.times, dt = timed(pb.rp.first_spike)  # the queued work done: equal to a fresh full wave's times
        out.seconds["comp"].append(dt)
        out.comp_pops.append(pb.rp.last_popped)
        fresh_times, dt = timed(lambda: (pb.gq.times(pb.s), pb.gq.first_spike())[1])  # (both return a new array)
        out.seconds["full"].append(dt)
        out.ok &= bool(np.array_equal(out.times, fresh_times))
        out.seconds["lift"].append(timed(lambda: (pb.rp.replan(pb.patch, old_patch), pb.rp.path(pb.t)))[1])
    return out


def _dstar_lite(pb: _Problem, goal_cost_patch: int, goal_cost_drop: int) -> tuple[Stats, Stats, float, bool]:
    """D* Lite's replan on the same changes: (patch repair, drop repair, first plan s, same costs)."""
    from spikenav.core.graph import WaypointGraph
    from spikenav.core.layers import CostMap
    from spikenav.planners.dstar_lite import DStarLitePlanner

    flat = pb.flat
    g = WaypointGraph.grid(pb.side, pb.side, 1.0)
    cm = CostMap(flat[g.indices].astype(np.float64), flat[g.indices], ("cost",))
    ds, _ds_build = timed(lambda: DStarLitePlanner(g, cm))
    _, ds_first = timed(lambda: ds.plan(pb.s, pb.t))
    results: dict[str, Any] = {}

    def change_and_undo(
        into: npt.NDArray[np.intp], cost: float, key: str
    ) -> tuple[Callable[[], None], Callable[[], None]]:
        def change() -> None:
            ds.update_costs(into, cost)
            results[key] = ds.replan()

        def undo() -> None:
            ds.update_costs(into, flat[g.indices[into]].astype(np.float64))
            ds.replan()

        return change, undo

    ds_patch, ds_unpatch = change_and_undo(np.nonzero(np.isin(g.indices, pb.patch))[0], 1e6, "patch")
    dsr = measure(ds_patch, repeats=3, warmup=0, setup=ds_unpatch)
    ok = abs(results["patch"].normalized_cost - goal_cost_patch) < 1e-6
    ds_unpatch()
    ds_drop, ds_undrop = change_and_undo(np.nonzero(np.isin(g.indices, pb.drop))[0], 1.0, "drop")
    dsd = measure(ds_drop, repeats=3, warmup=0, setup=ds_undrop)
    ok &= abs(results["drop"].normalized_cost - goal_cost_drop) < 1e-6
    return dsr, dsd, ds_first, bool(ok)


def _changes(path: Any, side: int, s: int, t: int) -> tuple[Cells, Cells]:
    """The patch (cells around the middle of the path) and the cost drop (as many cells 3h rows lower)."""
    mid = path[len(path) // 2]
    r0, c0 = divmod(int(mid), side)
    h = 5 if side >= 20 else 2
    patch = np.array(
        [
            r * side + c
            for r in range(r0 - h, r0 + h)
            for c in range(c0 - h, c0 + h)
            if 0 <= r < side and 0 <= c < side and (r, c) != (0, 0)
        ],
        np.int64,
    )
    drop = np.array(
        [min(max(r + 3 * h, 0), side - 1) * side + c for r, c in (divmod(int(p), side) for p in patch)], np.int64
    )
    return patch, np.unique(drop[(drop != s) & (drop != t)])


def _notes(
    pb: _Problem, P: _Cycle, D: _Cycle, C: _Completion, build_s: float, wave_s: float, changed: int, ok: bool
) -> list[str]:
    side, st, sd = pb.side, P.stats("on"), D.stats("on")
    fresh_s, off, fresh_off = P.stats("fresh_on").median, P.stats("off").median, P.stats("fresh_off").median
    pct = 100 * np.median(P.refired) / side**2
    return [
        f"{side}x{side} cell costs, path from corner to corner; Replanner(query, start, goal): goal-directed "
        f"repair (LPA*), built with two full waves (from the robot and from the goal: {build_s:.2f} s untimed; "
        f"one full wave {wave_s * 1e3:.1f} ms)",
        f"patch: {len(pb.patch)} cells on the current path removed; ours: Replanner.replan + path = "
        f"{st.median * 1e3:.2f} ms (the first, on the replanner as built: {P.seconds['on'][0] * 1e3:.2f} ms, "
        f"{P.pops[0]} popped), "
        f"{int(np.median(P.pops))} neurons popped, {int(np.median(P.refired))} fired again "
        f"({pct:.2f}% of the map; the patch changes {changed} neurons' times, "
        f"{100 * changed / side**2:.1f}%, all of which a repair of every neuron fires again)",
        f"fresh wave on the changed map (GridQuery(s, g)): {fresh_s * 1e3:.2f} ms; patch repair / fresh = "
        f"{st.median / fresh_s:.3f}",
        f"restore (the patch lifted, timed too): {off * 1e3:.2f} ms, / fresh = {off / fresh_off:.3f}; "
        f"cycle (patch + restore) / 2 fresh waves = {(st.median + off) / (fresh_s + fresh_off):.3f}",
        "first_spike() after a repair, the queued work done (past 1/32 of the map a full wave does the rest; "
        f"the patch again first: {float(np.median(C.seconds['again'])) * 1e3:.2f} ms): "
        + "; ".join(
            f"{c * 1e3:.1f} ms = {c / f:.2f}x a fresh full wave ({f * 1e3:.1f} ms, GridQuery.times + "
            f"first_spike), {p} neurons popped"
            for c, f, p in zip(C.seconds["comp"], C.seconds["full"], C.comp_pops)
        )
        + f" (the first after the cycles above; then each after a completed one and the patch lifted: "
        f"{float(np.median(C.seconds['lift'])) * 1e3:.2f} ms); equal to the fresh full wave's times: {ok}",
        f"cost drop: {len(pb.drop)} cells beside the path to cost 1: repair {sd.median * 1e3:.2f} ms (the "
        f"first, which repairs the heuristic's wave too: {D.seconds['on'][0] * 1e3:.2f} ms), "
        f"{int(np.median(D.pops))} popped; restore {D.stats('off').median * 1e3:.2f} ms; fresh "
        f"{D.stats('fresh_on').median * 1e3:.2f} ms; ratio {sd.median / D.stats('fresh_on').median:.3f}",
    ]


def case_replan(ctx: Context) -> dict[str, Any]:
    """A patch on the path and a cost drop beside it, repaired by the Replanner, against a fresh wave
    and D* Lite's replan (see the module docstring).
    """
    from spikenav.bench.cases_maps import big_side, cell_cost
    from spikenav.swp.grid import GridLayout, GridQuery
    from spikenav.swp.replan import Replanner

    side = big_side(ctx)
    cost = cell_cost(side, ctx.seed)
    flat = cost.reshape(-1)
    gq = GridQuery(GridLayout.from_cell_costs(cost, 1.0))
    s, t = 0, side * side - 1
    _warm_kernels()
    _, wave_s = timed(lambda: gq.times(s))
    first_times = gq.first_spike()
    rp, build_s = timed(lambda: Replanner(gq, s, goal=t))  # two full waves: from the robot and from the goal
    patch, drop = _changes(rp.path(t), side, s, t)
    pb = _Problem(side, flat, gq, rp, s, t, patch, drop, 3 if ctx.quick else 7)
    old_patch, old_drop = flat[patch].copy(), flat[drop].copy()

    P = _cycle(pb, patch, 0, old_patch)  # the patch: its cells removed (cost 0 in flat: the path avoids them)
    st, fresh_s = P.stats("on"), P.stats("fresh_on").median
    C = _complete(pb, old_patch)
    ok = P.ok and C.ok
    flat_patched = flat.copy()
    flat_patched[patch] = 0
    t_goal_patch = int(flat_patched[C.on_path[1:]].sum())
    changed = int(np.count_nonzero(C.times != first_times))  # what a repair of every neuron re-fires
    # a cost drop beside the path: the first time below the delays the heuristic assumed (its wave is repaired)
    D = _cycle(pb, drop, 1, old_drop)
    ok &= D.ok
    flat_drop = flat.copy()
    flat_drop[drop] = 1
    rp.replan(drop, 1)
    t_goal_drop = int(flat_drop[rp.path(t)[1:]].sum())
    rp.replan(drop, old_drop)
    ok &= bool(np.array_equal(rp.first_spike(), (gq.times(s), gq.first_spike())[1]))
    peers = {"fresh wave": fresh_s}
    notes = _notes(pb, P, D, C, build_s, wave_s, changed, ok)  # (ok before D* Lite's check)
    dstar = _dstar_lite(pb, t_goal_patch, t_goal_drop) if not ctx.quick or side <= 200 else None
    if dstar is not None:
        dsr, dsd, ds_first, same_costs = dstar
        ok &= same_costs
        peers["D* Lite replan"] = dsr.median
        notes.append(
            f"D* Lite (planners/dstar_lite): update_costs(edges into the patch -> 1e6) + replan = "
            f"{dsr.median * 1e3:.2f} ms (first plan {ds_first:.2f} s untimed); cost drop "
            f"{dsd.median * 1e3:.2f} ms; same path costs: {ok}"
        )
    met = bool(
        ok and st.median / fresh_s <= 0.1 and ("D* Lite replan" not in peers or st.median < peers["D* Lite replan"])
    )
    return case_result(
        "replan",
        st,
        peers,
        "fresh wave",
        "patch repair <= 0.1x a fresh wave and < D* Lite's replan",
        met,
        notes,
        build_s=build_s,
        verified=bool(ok),
        **_extra(P, D, C, changed, dstar),
    )


def _extra(
    P: _Cycle, D: _Cycle, C: _Completion, changed: int, dstar: tuple[Stats, Stats, float, bool] | None
) -> dict[str, Any]:
    st, fresh_s, off, fresh_off = P.stats("on"), P.stats("fresh_on").median, P.stats("off"), P.stats("fresh_off")
    sd, fresh_drop = D.stats("on"), D.stats("fresh_on").median
    extra = {
        "refired": int(np.median(P.refired)),
        "popped": int(np.median(P.pops)),
        "first_s": P.seconds["on"][0],
        "first_popped": P.pops[0],
        "restore_s": off.median,
        "fresh_restore_s": fresh_off.median,
        "ratio_restore_fresh": off.median / fresh_off.median,
        "ratio_cycle": (st.median + off.median) / (fresh_s + fresh_off.median),
        "first_spike_complete_s": C.seconds["comp"],
        "first_spike_complete_popped": C.comp_pops,
        "times_changed": changed,
        "full_wave_s": C.seconds["full"],
        "ratio_complete_full": C.seconds["comp"][0] / C.seconds["full"][0],
        "drop_s": sd.median,
        "drop_first_s": D.seconds["on"][0],
        "drop_popped": int(np.median(D.pops)),
        "drop_restore_s": D.stats("off").median,
        "fresh_drop_s": fresh_drop,
        "ratio_fresh_wave": st.median / fresh_s,
        "ratio_drop_fresh": sd.median / fresh_drop,
    }
    if dstar is not None:
        extra["ratio_dstar_lite"] = st.median / dstar[0].median
        extra["dstar_drop_s"] = dstar[1].median
    return extra
