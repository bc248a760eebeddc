"""Hand-made scenes for the physical checks of the MuJoCo Jackal: flat ground, ramps, obstacles.

``python -m spikenav.worlds.mujoco.scenes`` prints the table of the README's "MuJoCo and
Gymnasium" section: current, speed and yaw rate for open-loop commands on grades and turns.
"""

from __future__ import annotations

import math

import numpy as np

from spikenav.worlds.park.config import GRASS, WorldConfig
from spikenav.worlds.park.terrain import GridFrame, Layout


def ramp_layout(
    slope_deg: float = 0.0,
    surface: int = GRASS,
    length_m: float = 40.0,
    width_m: float = 12.0,
    res: float = 0.25,
    trees=(),
) -> Layout:
    """Terrain rising along +x at ``slope_deg`` (0: flat), from x = 0, y in [-width/2, width/2]."""
    xs = np.arange(0.0, length_m + 1e-9, res)
    ys = np.arange(-width_m / 2, width_m / 2 + 1e-9, res)
    gx, _ = np.meshgrid(xs, ys)
    heights = np.ascontiguousarray(math.tan(math.radians(slope_deg)) * gx)
    surf = np.full(heights.shape, surface, dtype=np.uint8)
    road = np.array([[0.0, 0.0], [length_m, 0.0]])
    return Layout(
        heights,
        surf,
        np.array([0.0, -width_m / 2, 1.0 / res]),
        np.asarray(trees, float).reshape(-1, 3),
        np.zeros((0, 3)),
        road,
        np.array([0.0, length_m]),
    )


def physics(layout: Layout, seed: int = 0, obstacles=(), **overrides):
    """A :class:`~spikenav.worlds.mujoco.physics.Physics` of ``layout`` with no people and no benches."""
    from spikenav.worlds.mujoco.physics import Physics

    cfg = WorldConfig.from_overrides(**{"n_pedestrians": 0, "benches": (), **overrides})
    return Physics(
        cfg,
        GridFrame(cfg.spacing_m, cfg.rotation_deg),
        layout,
        np.random.default_rng(seed),
        obstacles=obstacles,
        node_xy=np.zeros((0, 2)),
    )


def drive_open_loop(phys, v: float, w: float, seconds: float, start=(4.0, 0.0), settle_s: float = 2.0) -> dict:
    """Command (v, w) from ``start`` heading +x; mean currents (per side), speed and yaw rate after ``settle_s``."""
    phys.place_robot(start, 0.0)
    dt = phys.c.dt_s
    cur, speed, yaw = [], [], []
    for k in range(int(round(seconds / dt))):
        msgs = phys.sense(dt)
        fb, imu = msgs[0], msgs[1]
        if k * dt >= settle_s:
            cur.append(fb.current_A)
            speed.append(phys.speed())
            yaw.append(imu.angular_velocity[2])
        phys.act(v, w, dt)
    sides = np.asarray(cur)
    return {
        "left": float(sides[:, 0].mean()),
        "right": float(sides[:, 1].mean()),
        "min": float(sides.min(axis=1).mean()),
        "speed": float(np.mean(speed)),
        "yaw_rate": float(np.mean(yaw)),
        "pose": phys.pose(),
    }


def main() -> None:
    """Print current (lower side), speed and yaw rate for the README's table."""
    from spikenav.worlds.park.config import PAVED

    print("| scene | command (v m/s, w rad/s) | left / right current (A) | speed (m/s) | yaw rate (rad/s) |")
    print("| --- | --- | --- | --- | --- |")
    rows = [(f"paved, {s} deg climb", s, PAVED, 0.5, 0.0) for s in (0, 10, 20, 30)]
    rows += [
        ("grass, flat", 0, GRASS, v, w)
        for v, w in ((0.25, 0.0), (0.5, 0.0), (1.0, 0.0), (2.0, 0.0), (0.5, 0.5), (0.0, 0.5))
    ]
    for label, slope, surf, v, w in rows:
        r = drive_open_loop(physics(ramp_layout(slope, surf)), v, w, 8.0)
        print(f"| {label} | {v}, {w} | {r['left']:.2f} / {r['right']:.2f} | {r['speed']:.3f} | {r['yaw_rate']:.2f} |")


if __name__ == "__main__":
    main()
