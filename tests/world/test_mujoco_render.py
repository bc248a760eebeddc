"""A rendered clip of a drive (only where an offscreen GL exists: EGL or OSMesa)."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="the mujoco extra is not installed")

SCRIPT = r"""
import json, sys
import numpy as np
from PIL import Image
from spikenav.worlds import make_world
from spikenav.worlds.mujoco.render import render_clip
w = make_world("mujoco", seed=0, rows=3, cols=3, root_zones=(), tree_rows=(((0.0, 0.0), (0.0, 2.0)),), n_extra_trees=0,
               benches=(), hill_height_m=0.0, n_pedestrians=0)
g = w.graph
w.reset(node=g.node((2, 0)))
r = render_clip(w, [g.node((2, 0)), g.node((2, 1)), g.node((1, 1))], sys.argv[1])
im = Image.open(sys.argv[1])
frames = []
for k in range(im.n_frames):
    im.seek(k)
    frames.append(np.asarray(im.convert("RGB"), dtype=np.int16))
f = np.stack(frames)
h, wd = f.shape[1:3]
centre = f[:, h // 2:, wd // 3: 2 * wd // 3]
yellow = (centre[..., 0] > 180) & (centre[..., 1] > 130) & (centre[..., 2] < 90)
print(json.dumps({"frames": r["frames"], "n_frames": int(im.n_frames), "size": [int(wd), int(h)],
                  "yellow_min": float(yellow.mean(axis=(1, 2)).min()),
                  "change": float(np.abs(np.diff(f, axis=0)).mean()), "reached": [v.reached for v in r["drive"].visits]}))
"""


def test_clip_shows_the_robot_driving(tmp_path):
    from spikenav.worlds.mujoco.render import gl_available

    backend = gl_available()
    if backend is None:
        pytest.skip("no offscreen GL (install libegl1 or libosmesa6 and set MUJOCO_GL)")
    out = tmp_path / "clip.gif"
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(out)], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res["reached"] == [True, True]
    assert res["n_frames"] == res["frames"] >= 40 and res["size"] == [320, 240]
    assert res["yellow_min"] > 0.01  # the yellow chassis is in every frame, ahead of the camera
    assert res["change"] > 1.0  # the view changes as the robot drives and turns


def test_render_without_offscreen_gl_is_a_clear_error(monkeypatch):
    from spikenav.worlds import make_world
    from spikenav.worlds.mujoco.render import RenderUnavailableError, render_clip

    monkeypatch.delenv("MUJOCO_GL", raising=False)
    w = make_world("mujoco", seed=0, rows=3, cols=3, root_zones=(), n_pedestrians=0)
    with pytest.raises(RenderUnavailableError, match="MUJOCO_GL=egl"):
        render_clip(w, [w.robot_node], "unused.gif")
