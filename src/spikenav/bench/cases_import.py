"""Bench case: ``import-map`` on a 4000 x 4000 Nav2 map against reading its image with Pillow + numpy.

Target (issue 27): the import takes at most 2x the time and 2x the memory of decoding the image
into a numpy array. Each side runs in a fresh subprocess, alternately, ``repeats`` times; time is
the work alone (imports done), memory the peak RSS (VmHWM) above the RSS after the imports. The
import is checked: its waypoints are the free pixels (map_io's trinary rule, counted in the
Pillow child) and the model file stores that many. Nav2's own maps are PGMs (raw bytes: decoding
is a copy, so writing the model file is most of the import); the same map as a PNG is measured too.
The import's time waiting in ``os.fsync`` (the atomic write's durability, which depends on the disk,
not on the work) is measured in the child and reported beside: the time without it, and its ratio.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

_CHILD = r"""
import json, sys, time
who, yaml_path, image, out = sys.argv[1:5]


def kb(key):
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(key):
                return int(line.split()[1])


import numpy as np
from PIL import Image
if who == "ours":
    import yaml  # noqa: F401  (an import, like Pillow's: not the work)
    from spikenav.formats.modelfile import save_grid
    from spikenav.formats.nav2.gridmodel import grid_from_map
if who == "ours":  # the time spent waiting in fsync (the durability of the atomic write), reported beside
    import os
    _fsync, waited = os.fsync, [0.0]

    def _timed_fsync(fd):
        t0 = time.perf_counter()
        _fsync(fd)
        waited[0] += time.perf_counter() - t0

    os.fsync = _timed_fsync
base = kb("VmRSS:")
t = time.perf_counter()
if who == "ours":
    gm = grid_from_map(yaml_path)
    save_grid(gm, out)
    count = gm.n_nodes
else:
    a = np.asarray(Image.open(image))
    count = None
seconds = time.perf_counter() - t
peak = kb("VmHWM:")
if count is None:
    count = int(np.count_nonzero(1.0 - a / 255.0 < 0.196))  # map_io trinary: occ < free_thresh is free
print(json.dumps({"seconds": seconds, "peak_mb": (peak - base) / 1024, "free": count,
                  "fsync_s": waited[0] if who == "ours" else 0.0}))
"""


def write_test_map(directory: Path, side: int, seed: int, fmt: str = "pgm") -> Path:
    """A trinary map as map_saver writes them (254 free, 0 occupied, 205 unknown): shelves, walls."""
    from PIL import Image

    rng = np.random.default_rng(seed)
    img = np.full((side, side), 254, np.uint8)
    img[:, :3] = img[:, -3:] = img[:3] = img[-3:] = 0
    for _ in range(side * side // 20000):
        r, c = rng.integers(0, side - 40, 2)
        img[r : r + rng.integers(3, 30), c : c + rng.integers(3, 30)] = 0
    img[rng.random((side, side)) < 0.02] = 205
    Image.fromarray(img, "L").save(directory / f"map.{fmt}")
    (directory / "map.yaml").write_text(
        f"image: map.{fmt}\nmode: trinary\nresolution: 0.05\norigin: [-100.0, -100.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    return directory / "map.yaml"


def _run(who: str, yaml_path: Path, image: Path, out: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2]) + os.pathsep + env.get("PYTHONPATH", "")
    p = subprocess.run(
        [sys.executable, "-c", _CHILD, who, str(yaml_path), str(image), str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    if p.returncode != 0:
        raise RuntimeError(p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"{who} child failed")
    return json.loads(p.stdout.strip().splitlines()[-1])


def _measure(tmp: Path, side: int, seed: int, fmt: str, repeats: int) -> dict:
    from spikenav.formats.modelfile import read_npy_members

    d = tmp / fmt
    d.mkdir()
    y = write_test_map(d, side, seed, fmt)
    out = d / "model.npz"
    runs: dict[str, list[dict]] = {"ours": [], "pillow": []}
    for _ in range(repeats):
        for who in runs:
            runs[who].append(_run(who, y, d / f"map.{fmt}", out))
    packed = read_npy_members(out, {"grid_nodes": ("u", 1)})["grid_nodes"]  # the file's waypoints (no graph)
    stored = int(np.unpackbits(packed).sum())
    t = {who: min(r["seconds"] for r in rs) for who, rs in runs.items()}
    no_sync = min(r["seconds"] - r["fsync_s"] for r in runs["ours"])
    mem = {who: min(r["peak_mb"] for r in rs) for who, rs in runs.items()}
    free = {runs["pillow"][0]["free"], *(r["free"] for r in runs["ours"])}
    return {
        "time": t,
        "mem": mem,
        "time_ratio": t["ours"] / t["pillow"],
        "no_fsync_s": no_sync,
        "no_fsync_ratio": no_sync / t["pillow"],
        "mem_ratio": mem["ours"] / max(mem["pillow"], 1e-9),
        "verified": len(free) == 1 and stored in free,
        "waypoints": stored,
        "spread": max(r["seconds"] for r in runs["ours"]) / t["ours"] - 1.0,
    }


def case_map_import(ctx) -> dict:
    """Time and peak memory of ``import-map`` on a large trinary PGM and PNG against Pillow + numpy."""
    side = 300 if ctx.quick else 4000
    repeats = 3 if ctx.quick else 5
    target = "import-map <= 2x the time and 2x the memory of reading the image with Pillow + numpy"
    with tempfile.TemporaryDirectory(prefix="spikenav-import-") as tmp:
        res = {fmt: _measure(Path(tmp), side, ctx.seed, fmt, repeats) for fmt in ("pgm", "png")}
    pgm = res["pgm"]
    notes = [
        f"{side}x{side} trinary map (254 free, 0 occupied, 205 unknown), {pgm['waypoints']:,} waypoints; each "
        f"side in a fresh subprocess, {repeats} alternating runs, fastest time and least peak memory",
        "ours: grid_from_map + save_grid (the work of spikenav import-map: YAML, decode, map_server's conversion, "
        "waypoint mask, the model file written as a grid and fsynced); Pillow: numpy.asarray(Image.open(image))",
    ]
    for fmt, r in res.items():
        t, m = r["time"], r["mem"]
        notes.append(
            f"{fmt.upper()}: time {t['ours']:.3f} s vs {t['pillow']:.3f} s = {r['time_ratio']:.2f}x; peak "
            f"memory above the imports {m['ours']:.1f} MB vs {m['pillow']:.1f} MB = {r['mem_ratio']:.2f}x; "
            f"ours without the fsync wait {r['no_fsync_s']:.3f} s = {r['no_fsync_ratio']:.2f}x"
            + ("" if r["verified"] else " (NOT verified)")
        )
    notes.append(
        "verified: waypoints = free pixels counted by map_io's trinary rule, stored in the file"
        if all(r["verified"] for r in res.values())
        else "NOT verified"
    )
    met = all(r["verified"] and r["time_ratio"] <= 2.0 and r["mem_ratio"] <= 2.0 for r in res.values())
    return {
        "name": "map import",
        "ours_s": pgm["time"]["ours"],
        "peers": {"pillow+numpy": pgm["time"]["pillow"]},
        "ratio": pgm["time_ratio"],
        "memory_ratio": pgm["mem_ratio"],
        "png_ratio": res["png"]["time_ratio"],
        "png_memory_ratio": res["png"]["mem_ratio"],
        "no_fsync_ratio": pgm["no_fsync_ratio"],
        "png_no_fsync_ratio": res["png"]["no_fsync_ratio"],
        "target": target,
        "met": bool(met),
        "repeats": repeats,
        "spread": pgm["spread"],
        "notes": notes,
        "verified": all(r["verified"] for r in res.values()),
    }


IMPORT_CASES = {"map import": case_map_import}
