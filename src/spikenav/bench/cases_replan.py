"""Benchmark case of incremental replanning: a 10x10 obstacle on the path and a cost drop beside it,
repaired by :class:`~spikenav.swp.replan.Replanner`, against a fresh wave and D* Lite's replan.

Our side and the fresh wave are timed in turns (:func:`~spikenav.bench.cases_maps.interleaved`),
each after the same setup; the results are checked outside the timed region (the same path as a
fresh wave's, the same cost as D* Lite's).
"""

from __future__ import annotations

import numpy as np

from .cases import _result
from .timing import measure, timed


# ============================================================================ replanning
def case_replan(ctx) -> dict:
    from ..graph import WaypointGraph
    from ..layers import CostMap
    from ..planners.dstar_lite import DStarLitePlanner
    from ..swp.grid_engine import GridLayout, GridQuery
    from ..swp.replan import Replanner
    from .cases_maps import _side, cell_cost, interleaved

    side = _side(ctx)
    cost = cell_cost(side, ctx.seed)
    flat = cost.reshape(-1)
    gq = GridQuery(GridLayout.from_cell_costs(cost, 1.0))
    s, t = 0, side * side - 1
    rp, tree_s = timed(lambda: Replanner(gq, s))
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

    def patch_on():
        rp.replan(patch, 0)
        return rp.path(t)

    def patch_off():
        rp.replan(patch, old_patch)

    def drop_on():
        rp.replan(drop, 1)
        return rp.path(t)

    def drop_off():
        rp.replan(drop, old_drop)

    def fresh_patched():  # a fresh wave on the same changed delays, from scratch
        gq(s, t)

    tm = interleaved({"ours": patch_on, "fresh": fresh_patched}, repeats=reps,
                     setups={"ours": patch_off, "fresh": lambda: (patch_off(), rp.replan(patch, 0))})
    st, fresh = tm["ours"], tm["fresh"]
    patch_off()
    patch_on()
    refired = rp.last_refired
    new_path = rp.path(t)
    ok = bool(np.array_equal(new_path, gq(s, t))) and not np.isin(new_path, patch).any()
    t_goal_patch = int(rp.first_spike()[t])
    patch_off()
    tm = interleaved({"ours": drop_on, "fresh": lambda: gq(s, t)}, repeats=reps,
                     setups={"ours": drop_off, "fresh": lambda: (drop_off(), rp.replan(drop, 1))})
    sd, fresh_drop = tm["ours"], tm["fresh"]
    drop_off()
    drop_on()
    drop_refired = rp.last_refired
    ok &= bool(np.array_equal(rp.path(t), gq(s, t)))
    t_goal_drop = int(rp.first_spike()[t])
    drop_off()
    notes = [f"{side}x{side} cell costs, wave from the corner kept up to date (Replanner: full wave once, "
             f"{tree_s:.2f} s untimed; after each repair every neuron's time equals a fresh full wave's); "
             "path to the opposite corner",
             f"patch: {len(patch)} cells on the current path removed; ours: Replanner.replan + path = "
             f"{st.median * 1e3:.2f} ms, {refired} neurons fired again ({100 * refired / side**2:.1f}% of the map)",
             f"fresh wave on the changed map (GridQuery(s, g)): {fresh.median * 1e3:.2f} ms; "
             f"repair / fresh = {st.median / fresh.median:.3f}",
             f"cost drop: {len(drop)} cells beside the path to cost 1: repair {sd.median * 1e3:.2f} ms, {drop_refired} "
             f"re-fired; fresh {fresh_drop.median * 1e3:.2f} ms; ratio {sd.median / fresh_drop.median:.3f}"]
    peers = {"fresh wave": fresh.median}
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
    ratio = st.median / fresh.median
    met = bool(ok and ratio <= 0.1 and ("D* Lite replan" not in peers or st.median < peers["D* Lite replan"]))
    extra = {"refired": refired, "drop_s": sd.median, "drop_refired": drop_refired, "fresh_drop_s": fresh_drop.median,
             "ratio_fresh_wave": ratio, "ratio_drop_fresh": sd.median / fresh_drop.median}
    if "D* Lite replan" in peers:
        extra["ratio_dstar_lite"] = st.median / peers["D* Lite replan"]
        extra["dstar_drop_s"] = dsd.median
    return _result("replan", st, peers, "fresh wave", "patch repair <= 0.1x a fresh wave and < D* Lite's replan", met,
                   notes, build_s=tree_s, verified=bool(ok), **extra)
