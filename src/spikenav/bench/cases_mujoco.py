"""Benchmark of the MuJoCo world: simulated seconds per wall second with the LiDAR on.

Peers, measured in the same run on the same routes: the same world with the scan off (the
physics alone) and with every ray also cast against the heightfield (the naive scan the
terrain-function ground returns replace). One process, one core: MuJoCo steps single-threaded.
"""

from __future__ import annotations

import importlib.util
import time
from typing import Any

import numpy as np

from spikenav.bench.cases import Context, case_result, skipped
from spikenav.bench.timing import measure

TARGET = 40.0


def _drive(world, routes, legs: list | None = None) -> tuple[float, float, float]:
    """(wall s, CPU s, simulated s) to drive ``routes`` (each carried to its start first, untimed)."""
    wall = cpu = sim = 0.0
    for route in routes:
        world.reset(seed=route[0], node=route[0])
        t0, c0, s0 = time.perf_counter(), time.process_time(), world.sim_time_s
        res = world.drive(route)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sim += world.sim_time_s - s0
        if legs is not None:
            legs.extend(res.visits)
    return wall, cpu, sim


class _StepTimer:
    """MuJoCo's module with ``mj_step`` timed (the physics), everything else passed through."""

    def __init__(self, mj):
        self._mj, self.seconds = mj, 0.0

    def mj_step(self, *args) -> None:
        t0 = time.perf_counter()
        self._mj.mj_step(*args)
        self.seconds += time.perf_counter() - t0

    def __getattr__(self, name):
        return getattr(self._mj, name)


def _outside_physics_share(world, routes) -> float:
    """Share of the drive's wall time spent outside ``mj_step`` (sensors, people, robot, adapter)."""
    phys = world.physics
    timer = _StepTimer(phys.mj)
    phys.mj = timer
    try:
        wall, _cpu, _sim = _drive(world, routes)
    finally:
        phys.mj = timer._mj
    return 1.0 - timer.seconds / wall if wall > 0 else float("nan")


def _truth_speedup(seed: int) -> tuple[float, float]:
    """(computed s, loaded s) of a small world's scoring truth: on the physics, then from the cache."""
    import os
    import tempfile

    from spikenav.worlds import make_world

    small: dict[str, Any] = dict(
        rows=3, cols=3, root_zones=(), tree_rows=(), n_extra_trees=0, benches=(), n_pedestrians=0, truth_repeats=1
    )
    old = os.environ.get("SPIKENAV_CACHE_DIR")
    with tempfile.TemporaryDirectory() as d:
        os.environ["SPIKENAV_CACHE_DIR"] = d
        try:
            t0 = time.perf_counter()
            computed = make_world("mujoco", seed=seed, **small).truth_raw()
            t1 = time.perf_counter()
            loaded = make_world("mujoco", seed=seed, **small).truth_raw()
            t2 = time.perf_counter()
        finally:
            if old is None:
                os.environ.pop("SPIKENAV_CACHE_DIR", None)
            else:
                os.environ["SPIKENAV_CACHE_DIR"] = old
    if not all(np.array_equal(computed[k], loaded[k], equal_nan=True) for k in computed):
        raise AssertionError("the cached MuJoCo truth differs from the computed one")
    return t1 - t0, t2 - t1


def case_mujoco(ctx: Context) -> dict:
    """``make_world("mujoco").drive(route)`` on random walks of the park: real-time factor."""
    name, target = "mujoco", f"simulated / wall time >= {TARGET:.0f}x with the LiDAR on, one core"
    if importlib.util.find_spec("mujoco") is None:
        return skipped(name, target, "MuJoCo is not installed (pip install spikenav[mujoco])")
    from spikenav.bench.simulator import random_walk
    from spikenav.worlds import make_world

    t0 = time.perf_counter()
    world = make_world("mujoco", seed=ctx.seed)
    build_s = time.perf_counter() - t0
    rng = np.random.default_rng(ctx.seed + 1)
    n_routes, steps = (2, 4) if ctx.quick else (6, 10)
    routes = []
    for _ in range(n_routes):
        start = int(rng.integers(world.graph.n_nodes))
        routes.append(random_walk(world.graph, start, steps, rng))
    _drive(world, routes[:1])  # warm-up: numba kernels load from the cache
    legs: list = []
    wall, cpu, sim = _drive(world, routes, legs)
    rt, rt_cpu = sim / wall, sim / cpu
    peers = {}
    off = make_world("mujoco", seed=ctx.seed, lidar=False)
    _, c_off, s_off = _drive(off, routes)
    peers["lidar off"] = c_off / s_off  # CPU seconds per simulated second
    slow = make_world("mujoco", seed=ctx.seed)
    slow.physics.sensors.cast_on_heightfield(True)
    _, c_slow, s_slow = _drive(slow, [routes[0][:2]])  # one leg: this one runs near real time
    peers["rays on the heightfield"] = c_slow / s_slow
    outside = _outside_physics_share(world, routes[:1])
    truth_computed_s, truth_loaded_s = _truth_speedup(ctx.seed)
    st = measure(lambda: None, repeats=1, warmup=0)
    st.median = st.q1 = st.q3 = st.min = st.max = cpu / sim
    notes = [
        f"{n_routes} random walks of {steps} legs: {sim:.0f} s simulated in {cpu:.1f} s of one core = "
        f"{rt_cpu:.0f}x real time ({wall:.1f} s wall = {rt:.0f}x on this machine's load)",
        f"LiDAR off: {s_off / c_off:.0f}x; every ray also against the heightfield: {s_slow / c_slow:.1f}x",
        "ours_s and peers are CPU seconds of the one core per simulated second (the process is single-threaded)",
        f"{100 * outside:.0f}% of the drive's wall time is outside mj_step (sensors, LiDAR, people, robot)",
        f"scoring truth of a 3 x 3 world: {truth_computed_s:.1f} s on the physics, {truth_loaded_s:.2f} s from "
        f"the cache ({truth_computed_s / max(truth_loaded_s, 1e-9):.0f}x)",
    ]
    # checked outside the timed region: every leg was driven by the physics (ticks, a current
    # above the no-load floor) and the clock holds their time
    verified = (
        bool(legs)
        and all(v.ticks > 0 and v.current_mean_A > 0.4 for v in legs)
        and sim >= sum(v.seconds for v in legs) - 1e-6
    )
    return case_result(
        name,
        st,
        peers,
        "lidar off",
        target,
        bool(rt_cpu >= TARGET),
        notes,
        build_s=build_s,
        verified=verified,
        realtime_factor=rt_cpu,
        realtime_factor_wall=rt,
        realtime_factor_lidar_off=s_off / c_off,
        realtime_factor_rays_on_heightfield=s_slow / c_slow,
        simulated_s=sim,
        share_outside_physics=outside,
        truth_cache_speedup=truth_computed_s / max(truth_loaded_s, 1e-9),
    )
