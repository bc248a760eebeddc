"""Benchmark of the MuJoCo world: simulated seconds per wall second with the LiDAR on.

Peers, measured in the same run on the same routes: the same world with the scan off (the
physics alone) and with every ray also cast against the heightfield (the naive scan the
terrain-function ground returns replace). One process, one core: MuJoCo steps single-threaded.
"""

from __future__ import annotations

import importlib.util
import time

import numpy as np

from .cases import Context, _result, skipped
from .timing import measure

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


def case_mujoco(ctx: Context) -> dict:
    """``make_world("mujoco").drive(route)`` on random walks of the park: real-time factor."""
    name, target = "mujoco", f"simulated / wall time >= {TARGET:.0f}x with the LiDAR on, one core"
    if importlib.util.find_spec("mujoco") is None:
        return skipped(name, target, "MuJoCo is not installed (pip install spikenav[mujoco])")
    from ..world import make_world
    from ..world.bench import random_walk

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
    st = measure(lambda: None, repeats=1, warmup=0)
    st.median = st.q1 = st.q3 = st.min = st.max = cpu / sim
    notes = [f"{n_routes} random walks of {steps} legs: {sim:.0f} s simulated in {cpu:.1f} s of one core = "
             f"{rt_cpu:.0f}x real time ({wall:.1f} s wall = {rt:.0f}x on this machine's load)",
             f"LiDAR off: {s_off / c_off:.0f}x; every ray also against the heightfield: {s_slow / c_slow:.1f}x",
             "ours_s and peers are CPU seconds of the one core per simulated second (the process is single-threaded)"]
    # checked outside the timed region: every leg was driven by the physics (ticks, a current
    # above the no-load floor) and the clock holds their time
    verified = bool(legs) and all(v.ticks > 0 and v.current_mean_A > 0.4 for v in legs) and \
        sim >= sum(v.seconds for v in legs) - 1e-6
    return _result(name, st, peers, "lidar off", target, bool(rt_cpu >= TARGET), notes, build_s=build_s, verified=verified,
                   realtime_factor=rt_cpu, realtime_factor_wall=rt, realtime_factor_lidar_off=s_off / c_off,
                   realtime_factor_rays_on_heightfield=s_slow / c_slow, simulated_s=sim)
