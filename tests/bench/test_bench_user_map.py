"""`spikenav bench --model`: the user's own map, timed against peers that must find the same cost.

The route cost each peer finds is recomputed here with scipy on the map as read by an
independent reading of the PGM, and a broken map is refused in one line with exit 2.
"""

from __future__ import annotations

import json

import numpy as np
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from spikenav.cli.main import main


def _map(tmp_path):
    rng = np.random.default_rng(5)
    H, W = 30, 40
    img = rng.choice(np.array([254, 254, 230, 200, 150], np.uint8), size=(H, W))
    img[5:25, 20] = 0  # a wall
    (tmp_path / "m.pgm").write_bytes(f"P5\n{W} {H}\n255\n".encode() + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [1, 2, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n"
    )
    return tmp_path / "m.yaml", img


def _farthest_cost(img):
    """The least delay sum from the first free cell to the farthest, from the format's rules."""
    p = (255 - img.astype(float)) / 255
    # map_server's scale mode (nav2_map_server map_io.cpp): rint(100 (p - free) / (occupied - free))
    occ = np.clip(np.rint(100 * (p - 0.196) / (0.65 - 0.196)), 0, 100)
    free = (p <= 0.65) & (occ < 100)
    cost = np.where(p < 0.196, 1.0, 1.0 + occ / 11.0)
    # one layer: rescaled to [1, 10] over the edges, times the step's length in cells, at 100 delay
    # steps per cell at cost 1 (the metric delays of an imported map, spikenav.formats.nav2.metric)
    H, W = img.shape
    ids = -np.ones((H, W), int)
    ids[free] = np.arange(free.sum())
    into = [
        cost[r, c]
        for r in range(H)
        for c in range(W)
        if free[r, c]
        for dr in (-1, 0, 1)
        for dc in (-1, 0, 1)
        if (dr or dc) and 0 <= r - dr < H and 0 <= c - dc < W and free[r - dr, c - dc]
    ]
    lo, hi = min(into), max(into)
    A = lil_matrix((free.sum(),) * 2)
    for r in range(H):
        for c in range(W):
            if not free[r, c]:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    rr, cc = r + dr, c + dc
                    if (dr or dc) and 0 <= rr < H and 0 <= cc < W and free[rr, cc]:
                        v = 1.0 + 9.0 * (cost[rr, cc] - lo) / (hi - lo) if hi > lo else 1.0
                        f = np.sqrt(2.0) if dr and dc else 1.0  # imported maps plan on metric costs
                        A[ids[r, c], ids[rr, cc]] = max(1, round((v * f) * 100))
    d = dijkstra(A.tocsr(), indices=0)
    return int(d[np.isfinite(d)].max())


def test_bench_on_the_users_map(tmp_path, capsys):
    yaml_path, img = _map(tmp_path)
    assert main(["bench", "--model", str(yaml_path), "--quick", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    (case,) = rep["cases"]  # alone, only the user's map runs
    assert case["name"] == "your map" and case["verified"] is True
    assert "scipy dijkstra" in case["peers"] and case["ours_s"] > 0
    assert f"delay cost {_farthest_cost(img)}," in case["notes"][1]


def test_bench_refuses_a_broken_map(tmp_path, capsys):
    (tmp_path / "bad.yaml").write_text("resolution: 0.05\norigin: [0, 0, 0]\n")
    try:
        code = main(["bench", "--model", str(tmp_path / "bad.yaml")])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and "image" in err and len(err.splitlines()) == 1
