"""Benchmark case of incremental replanning: a 10x10 obstacle on the path and a cost drop beside it,
repaired by :class:`~spikenav.swp.replan.Replanner`, against a fresh wave and D* Lite's replan.

The replanner is goal-directed (LPA*): a repair leaves work queued that only other questions need.
No such work is done untimed: the patch and its removal are both timed, each right after a fresh
wave, and so is ``first_spike()``, which completes the queue. The results are checked outside the
timed region (the same path as a fresh wave's, the same cost as D* Lite's, every neuron's time equal
to a fresh full wave's after the timed repairs).
"""

from __future__ import annotations

import numpy as np

from spikenav.bench.cases import _result
from spikenav.bench.timing import measure, timed


# ============================================================================ replanning
def _stats(samples):
    from spikenav.bench.timing import Stats

    a = np.asarray(samples, np.float64)
    return Stats(float(np.median(a)), float(np.percentile(a, 25)), float(np.percentile(a, 75)), float(a.min()),
                 float(a.max()), len(a))


def _clock(fn):
    import time

    t0 = time.perf_counter_ns()
    out = fn()
    return out, (time.perf_counter_ns() - t0) / 1e9


def _warm_kernels():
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


def case_replan(ctx) -> dict:
    from spikenav.bench.cases_maps import _side, cell_cost
    from spikenav.core.graph import WaypointGraph
    from spikenav.core.layers import CostMap
    from spikenav.planners.dstar_lite import DStarLitePlanner
    from spikenav.swp.grid import GridLayout, GridQuery
    from spikenav.swp.replan import Replanner

    side = _side(ctx)
    cost = cell_cost(side, ctx.seed)
    flat = cost.reshape(-1)
    gq = GridQuery(GridLayout.from_cell_costs(cost, 1.0))
    s, t = 0, side * side - 1
    _warm_kernels()
    _, wave_s = timed(lambda: gq.times(s))
    first_times = gq.first_spike()
    rp, build_s = timed(lambda: Replanner(gq, s, goal=t))  # two full waves: from the robot and from the goal
    path = rp.path(t)
    mid = path[len(path) // 2]
    r0, c0 = divmod(int(mid), side)
    h = 5 if side >= 20 else 2
    patch = np.array([r * side + c for r in range(r0 - h, r0 + h) for c in range(c0 - h, c0 + h)
                      if 0 <= r < side and 0 <= c < side and (r, c) != (0, 0)], np.int64)
    drop = np.array([min(max(r + 3 * h, 0), side - 1) * side + c for r, c in (divmod(int(p), side) for p in patch)],
                    np.int64)
    drop = np.unique(drop[(drop != s) & (drop != t)])
    old_patch, old_drop = flat[patch].copy(), flat[drop].copy()
    reps = 3 if ctx.quick else 7

    def fresh():  # a fresh point-to-point wave on the same (changed) delays, from scratch
        return gq(s, t)

    def cycle(cells, new, old):
        """Changes on and off, ``reps`` times: every repair timed (the restores too: each one's deferred
        work stays in the replanner's queue, for whichever later call needs it), each right after a
        fresh wave (which leaves the caches cold for it); the paths checked outside the timed region.
        """
        out = {"on": [], "off": [], "fresh_on": [], "fresh_off": [], "pops": [], "refired": [], "ok": True}
        for _ in range(reps):
            out["fresh_off"].append(_clock(fresh)[1])
            p_on, dt = _clock(lambda: (rp.replan(cells, new), rp.path(t))[1])
            out["on"].append(dt)
            out["pops"].append(rp.last_popped)
            out["refired"].append(rp.last_refired)
            f_on, dt = _clock(fresh)
            out["fresh_on"].append(dt)
            out["ok"] &= bool(np.array_equal(p_on, f_on))
            p_off, dt = _clock(lambda: (rp.replan(cells, old), rp.path(t))[1])
            out["off"].append(dt)
            out["ok"] &= bool(np.array_equal(p_off, fresh()))
        for k in ("on", "off", "fresh_on", "fresh_off"):
            out[k + "_raw"] = list(out[k])
            out[k] = _stats(out[k])
        return out

    P = cycle(patch, 0, old_patch)  # the patch: its cells removed (cost 0 in flat: the path avoids them)
    ok = P["ok"]
    st, fresh_s = P["on"], P["fresh_on"].median
    ratio = st.median / fresh_s
    ratio_off = P["off"].median / P["fresh_off"].median
    ratio_cycle = (st.median + P["off"].median) / (fresh_s + P["fresh_off"].median)
    # the patch once more, then every neuron's time (the queued work done, timed) = a fresh full wave's
    flat_patched = flat.copy()
    flat_patched[patch] = 0
    again, comp, full, lift, comp_pops = [], [], [], [], []
    for _ in range(max(1, reps // 2)):  # the patch again, then every neuron's time, then the patch lifted
        on_path, dt = _clock(lambda: (rp.replan(patch, 0), rp.path(t))[1])
        again.append(dt)
        ok &= not np.isin(on_path, patch).any()
        times, dt = _clock(rp.first_spike)  # the queued work done: equal to a fresh full wave's times
        comp.append(dt)
        comp_pops.append(rp.last_popped)
        fresh_times, dt = _clock(lambda: (gq.times(s), gq.first_spike())[1])  # (both return a new array)
        full.append(dt)
        ok &= bool(np.array_equal(times, fresh_times))
        lift.append(_clock(lambda: (rp.replan(patch, old_patch), rp.path(t)))[1])
    t_goal_patch = int(flat_patched[on_path[1:]].sum())
    changed = int(np.count_nonzero(times != first_times))  # what a repair of every neuron re-fires
    again_s, lift_s = float(np.median(again)), float(np.median(lift))
    # a cost drop beside the path: the first time below the delays the heuristic assumed (its wave is repaired)
    D = cycle(drop, 1, old_drop)
    ok &= D["ok"]
    flat_drop = flat.copy()
    flat_drop[drop] = 1
    rp.replan(drop, 1)
    t_goal_drop = int(flat_drop[rp.path(t)[1:]].sum())
    rp.replan(drop, old_drop)
    ok &= bool(np.array_equal(rp.first_spike(), (gq.times(s), gq.first_spike())[1]))
    sd = D["on"]
    pct = 100 * np.median(P["refired"]) / side**2
    notes = [f"{side}x{side} cell costs, path from corner to corner; Replanner(query, start, goal): goal-directed "
             f"repair (LPA*), built with two full waves (from the robot and from the goal: {build_s:.2f} s untimed; "
             f"one full wave {wave_s * 1e3:.1f} ms)",
             f"patch: {len(patch)} cells on the current path removed; ours: Replanner.replan + path = "
             f"{st.median * 1e3:.2f} ms (the first, on the replanner as built: {P['on_raw'][0] * 1e3:.2f} ms, "
             f"{P['pops'][0]} popped), "
             f"{int(np.median(P['pops']))} neurons popped, {int(np.median(P['refired']))} fired again "
             f"({pct:.2f}% of the map; the patch changes {changed} neurons' times, "
             f"{100 * changed / side**2:.1f}%, all of which a repair of every neuron fires again)",
             f"fresh wave on the changed map (GridQuery(s, g)): {fresh_s * 1e3:.2f} ms; patch repair / fresh = "
             f"{ratio:.3f}",
             f"restore (the patch lifted, timed too): {P['off'].median * 1e3:.2f} ms, / fresh = {ratio_off:.3f}; "
             f"cycle (patch + restore) / 2 fresh waves = {ratio_cycle:.3f}",
             "first_spike() after a repair, the queued work done (past 1/32 of the map a full wave does the rest; "
             f"the patch again first: {again_s * 1e3:.2f} ms): "
             + "; ".join(f"{c * 1e3:.1f} ms = {c / f:.2f}x a fresh full wave ({f * 1e3:.1f} ms, GridQuery.times + "
                         f"first_spike), {p} neurons popped" for c, f, p in zip(comp, full, comp_pops))
             + f" (the first after the cycles above; then each after a completed one and the patch lifted: "
             f"{lift_s * 1e3:.2f} ms); equal to the fresh full wave's times: {ok}",
             f"cost drop: {len(drop)} cells beside the path to cost 1: repair {sd.median * 1e3:.2f} ms (the "
             f"first, which repairs the heuristic's wave too: {D['on_raw'][0] * 1e3:.2f} ms), "
             f"{int(np.median(D['pops']))} popped; restore {D['off'].median * 1e3:.2f} ms; fresh "
             f"{D['fresh_on'].median * 1e3:.2f} ms; ratio {sd.median / D['fresh_on'].median:.3f}"]
    peers = {"fresh wave": fresh_s}
    if not ctx.quick or side <= 200:
        g = WaypointGraph.grid(side, side, 1.0)
        cm = CostMap(flat[g.indices].astype(np.float64), flat[g.indices], ("cost",))
        ds, ds_build = timed(lambda: DStarLitePlanner(g, cm))
        _, ds_first = timed(lambda: ds.plan(s, t))
        into_patch = np.nonzero(np.isin(g.indices, patch))[0]
        into_drop = np.nonzero(np.isin(g.indices, drop))[0]
        holder = {}

        def ds_patch():
            ds.update_costs(into_patch, 1e6)
            holder["r"] = ds.replan()

        def ds_unpatch():
            ds.update_costs(into_patch, flat[g.indices[into_patch]].astype(np.float64))
            ds.replan()

        dsr = measure(ds_patch, repeats=3, warmup=0, setup=ds_unpatch)
        ok &= abs(holder["r"].normalized_cost - t_goal_patch) < 1e-6
        ds_unpatch()

        def ds_drop():
            ds.update_costs(into_drop, 1.0)
            holder["d"] = ds.replan()

        def ds_undrop():
            ds.update_costs(into_drop, flat[g.indices[into_drop]].astype(np.float64))
            ds.replan()

        dsd = measure(ds_drop, repeats=3, warmup=0, setup=ds_undrop)
        ok &= abs(holder["d"].normalized_cost - t_goal_drop) < 1e-6
        peers["D* Lite replan"] = dsr.median
        notes.append(f"D* Lite (planners/dstar_lite): update_costs(edges into the patch -> 1e6) + replan = "
                     f"{dsr.median * 1e3:.2f} ms (first plan {ds_first:.2f} s untimed); cost drop "
                     f"{dsd.median * 1e3:.2f} ms; same path costs: {ok}")
    else:
        dsd = None
    met = bool(ok and ratio <= 0.1 and ("D* Lite replan" not in peers or st.median < peers["D* Lite replan"]))
    extra = {"refired": int(np.median(P["refired"])), "popped": int(np.median(P["pops"])),
             "first_s": P["on_raw"][0], "first_popped": P["pops"][0], "restore_s": P["off"].median,
             "fresh_restore_s": P["fresh_off"].median, "ratio_restore_fresh": ratio_off, "ratio_cycle": ratio_cycle,
             "first_spike_complete_s": comp, "first_spike_complete_popped": comp_pops, "times_changed": changed,
             "full_wave_s": full, "ratio_complete_full": comp[0] / full[0],
             "drop_s": sd.median, "drop_first_s": D["on_raw"][0], "drop_popped": int(np.median(D["pops"])),
             "drop_restore_s": D["off"].median, "fresh_drop_s": D["fresh_on"].median, "ratio_fresh_wave": ratio,
             "ratio_drop_fresh": sd.median / D["fresh_on"].median}
    if "D* Lite replan" in peers:
        extra["ratio_dstar_lite"] = st.median / peers["D* Lite replan"]
        extra["dstar_drop_s"] = dsd.median
    return _result("replan", st, peers, "fresh wave", "patch repair <= 0.1x a fresh wave and < D* Lite's replan", met,
                   notes, build_s=build_s, verified=bool(ok), **extra)
