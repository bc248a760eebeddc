"""A short rendered clip of a drive on the MuJoCo world (offscreen OpenGL: EGL or OSMesa).

Rendering needs an offscreen GL, chosen by ``MUJOCO_GL`` before MuJoCo is imported: ``egl``
(Debian ``libegl1``) or ``osmesa`` (``libosmesa6``). :func:`gl_available` answers in a child
process (a missing GL can abort the process that tries it); :func:`render_clip` drives a
route and writes an animated GIF seen from a camera behind the robot.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from spikenav.worlds.mujoco.engine import GL_PROBE
from spikenav.worlds.park.config import WorldError


class RenderUnavailableError(WorldError):
    """No offscreen OpenGL for MuJoCo here."""


def gl_available(backend: str | None = None) -> str | None:
    """The first offscreen GL backend (``egl``, ``osmesa``) MuJoCo can render with, or None.

    Parameters
    ----------
    backend : str, optional
        Only try this one (default: ``MUJOCO_GL`` if set, else egl then osmesa).
    """
    tries = [backend] if backend else ([os.environ["MUJOCO_GL"]] if os.environ.get("MUJOCO_GL") else ["egl", "osmesa"])
    for b in tries:
        env = {**os.environ, "MUJOCO_GL": b, "PYOPENGL_PLATFORM": b}
        try:
            r = subprocess.run([sys.executable, "-c", GL_PROBE], env=env, capture_output=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if r.returncode == 0:
            return b
    return None


def render_clip(
    world, nodes, out: str | Path, width: int = 320, height: int = 240, every: int = 2, max_frames: int = 300
) -> dict:
    """Drive ``nodes`` on a MuJoCo world and write what a camera behind the robot sees as a GIF.

    Parameters
    ----------
    world : MujocoWorld
        Its robot stands on ``nodes[0]``.
    nodes : sequence of int
        The route (as :meth:`~spikenav.worlds.World.drive`).
    out : path
        The ``.gif`` to write (atomically).
    width, height : int
        Frame size in pixels.
    every : int
        One frame every ``every`` control ticks (10 Hz ticks; 2 gives 5 frames per second of
        simulated time, played at 10 fps: twice real time).
    max_frames : int
        Stop recording after this many frames (the drive goes on).

    Returns
    -------
    dict
        ``path``, ``frames``, ``seconds`` (simulated), ``drive`` (the :class:`DriveResult`).

    Raises
    ------
    RenderUnavailableError
        No offscreen GL (set ``MUJOCO_GL=egl`` or ``osmesa`` before importing spikenav, with
        Debian's libegl1 or libosmesa6).
    """
    from PIL import Image

    from spikenav._util.atomic import atomic_write

    phys = world.physics
    mj = phys.mj
    if os.environ.get("MUJOCO_GL") not in ("egl", "osmesa"):
        raise RenderUnavailableError(
            "rendering needs an offscreen GL: set MUJOCO_GL=egl (libegl1) or "
            "MUJOCO_GL=osmesa (libosmesa6) before starting"
        )
    try:
        renderer = mj.Renderer(phys.m, int(height), int(width))
    except Exception as exc:
        raise RenderUnavailableError(f"no offscreen GL for MuJoCo ({type(exc).__name__}: {exc})") from None
    frames: list[np.ndarray] = []
    tick = [0]
    step = phys.act

    def act_and_film(v, w, dt):
        step(v, w, dt)
        tick[0] += 1
        if tick[0] % max(int(every), 1) == 0 and len(frames) < max_frames:
            renderer.update_scene(phys.d, camera="chase")
            frames.append(renderer.render().copy())

    t0 = world.sim_time_s
    phys.act = act_and_film
    try:
        drive = world.drive(nodes)
    finally:
        phys.act = step
        renderer.close()
    if not frames:
        raise WorldError("the drive was too short to film a frame")
    images = [Image.fromarray(f) for f in frames]
    out = Path(out)
    with atomic_write(out) as fh:
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:], duration=100, loop=0)
    return {"path": str(out), "frames": len(frames), "seconds": world.sim_time_s - t0, "drive": drive}
