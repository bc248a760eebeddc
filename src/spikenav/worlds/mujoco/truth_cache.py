"""The MuJoCo world's scoring truth, kept on disk once per world.

The truth (``truth_repeats`` physics drives of every directed edge, :meth:`MujocoWorld.truth_raw`)
costs minutes: 1,737 ``drive_path`` calls on the park, most of a short ``train --world
mujoco``. It is a pure function of the world's seed, its configuration, its scenario (closed
edges and waypoints, obstacles), the LiDAR switch, MuJoCo's version and the code that drives
the physics, so it is computed once and stored under a key hashed from all of these:
``$SPIKENAV_CACHE_DIR/mujoco-truth/KEY.npz`` (default ``$XDG_CACHE_HOME/spikenav`` or
``~/.cache/spikenav``; ``SPIKENAV_CACHE_DIR=""`` turns the cache off). Files are plain ``.npz``
written atomically and read without pickle; one that does not hold the expected arrays is
ignored and written again.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from spikenav._util.atomic import write_bytes_atomic
from spikenav.worlds.mujoco.engine import mujoco_version

FIELDS = ("current", "obstacle", "slope", "timeout")
_FORMAT = 1
#: Packages whose code decides the truth's numbers (the robot, the worlds, MuJoCo's adapter).
_CODE = ("robot", "worlds")


def cache_dir() -> Path | None:
    """Where truths are kept (None: caching off)."""
    env = os.environ.get("SPIKENAV_CACHE_DIR")
    if env is not None:
        return Path(env) / "mujoco-truth" if env else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "spikenav" / "mujoco-truth"


def _code_hash() -> str:
    root = Path(__file__).resolve().parents[2]
    h = hashlib.sha256()
    for pkg in _CODE:
        for p in sorted((root / pkg).rglob("*.py")):
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def truth_key(world) -> str:
    """Hex key of everything the world's truth depends on."""
    scenario = {
        "closed_edges": sorted(world._closed_edges),
        "closed_nodes": sorted(world._closed_nodes),
        "obstacles": [list(o) for o in world._obstacles],
    }
    h = hashlib.sha256()  # the built world itself: a twin's map data are not in its config
    for arr in (world._node_xy, world.layout.heights, world.layout.surface, world._friction_table()):
        if arr is None:  # the park's own surfaces (an object array's bytes would be an address)
            h.update(b"none")
            continue
        a = np.ascontiguousarray(arr, dtype=np.float64)
        h.update(str((a.dtype, a.shape)).encode())
        h.update(a.tobytes())
    spec = {
        "format": _FORMAT,
        "layout": h.hexdigest(),
        "name": world.name,
        "class": type(world).__name__,
        "seed": world.seed,
        "config": asdict(world.config),
        "scenario": scenario,
        "lidar": world._lidar_on,
        "robot": asdict(world.robot_config),
        "mujoco": mujoco_version(),
        "code": _code_hash(),
    }
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:32]


def load_truth(key: str, n_edges: int) -> dict[str, np.ndarray] | None:
    """The stored truth of ``key`` (None: absent, caching off, or not the expected arrays)."""
    d = cache_dir()
    if d is None:
        return None
    try:
        with np.load(d / f"{key}.npz", allow_pickle=False) as z:
            raw = {k: np.array(z[k], dtype=np.float64) for k in FIELDS}
    except (OSError, KeyError, ValueError, EOFError):
        return None
    if any(v.shape != (n_edges,) for v in raw.values()):
        return None
    return raw


def save_truth(key: str, raw: dict[str, np.ndarray]) -> None:
    """Store a truth (atomic; a cache that cannot be written is skipped: it only saves time)."""
    d = cache_dir()
    if d is None:
        return
    buf = io.BytesIO()
    # Any: numpy's stub lets a ** mapping fill savez's allow_pickle (a bool); the keys here are FIELDS.
    arrays: dict[str, Any] = {k: np.asarray(raw[k], dtype=np.float64) for k in FIELDS}
    np.savez(buf, **arrays)
    try:
        d.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(d / f"{key}.npz", buf.getvalue())
    except OSError:
        pass
