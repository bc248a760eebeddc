"""Timing of the simulator alone: random trials of about a dozen waypoints."""

from __future__ import annotations

import time

import numpy as np

from spikenav.worlds import make_world


def random_walk(graph, start: int, n_steps: int, rng: np.random.Generator) -> list[int]:
    """A path of ``n_steps`` random 8-neighbour moves from ``start`` that never steps straight back."""
    route = [int(start)]
    for _ in range(int(n_steps)):
        nb = graph.neighbours(route[-1])
        if len(route) > 1 and len(nb) > 1:
            nb = nb[nb != route[-2]]
        route.append(int(nb[rng.integers(len(nb))]))
    return route


def benchmark(n_trials: int = 350, waypoints: int = 12, seed: int = 0, **overrides) -> dict:
    """Drive ``n_trials`` random walks of ``waypoints`` waypoints and time them.

    Parameters
    ----------
    n_trials, waypoints : int
    seed : int
        World seed (routes use ``seed + 1``).
    **overrides
        :class:`~spikenav.worlds.WorldConfig` fields.

    Returns
    -------
    dict
        ``build_s`` (world construction, incl. loading/compiling kernels), ``first_drive_s``,
        ``trials_s``, ``per_trial_ms``, ``ticks``, ``ticks_per_s``, ``sim_s``, ``timeouts``,
        ``truth_s``.
    """
    t = time.perf_counter()
    world = make_world("park", seed=seed, **overrides)
    build = time.perf_counter() - t
    rng = np.random.default_rng(seed + 1)
    t = time.perf_counter()
    world.drive(random_walk(world.graph, world.robot_node, 1, rng))
    first = time.perf_counter() - t
    ticks = timeouts = 0
    sim0 = world.sim_time_s
    t = time.perf_counter()
    for _ in range(int(n_trials)):
        res = world.drive(random_walk(world.graph, world.robot_node, waypoints, rng))
        ticks += sum(v.ticks for v in res.visits)
        timeouts += res.timed_out
    el = time.perf_counter() - t
    t = time.perf_counter()
    world.truth_raw()
    truth = time.perf_counter() - t
    return {
        "build_s": build,
        "first_drive_s": first,
        "trials_s": el,
        "per_trial_ms": 1000 * el / max(n_trials, 1),
        "ticks": ticks,
        "ticks_per_s": ticks / el if el else float("nan"),
        "sim_s": world.sim_time_s - sim0,
        "timeouts": timeouts,
        "truth_s": truth,
    }


if __name__ == "__main__":  # python -m spikenav.bench.simulator
    for k, v in benchmark().items():
        print(f"{k:>14}: {v:.4g}" if isinstance(v, float) else f"{k:>14}: {v}")
