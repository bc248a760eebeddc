"""`plan --frame map`: metres in the map frame in, poses in the map frame out; inflation on import and plan."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt
from scipy.sparse.csgraph import dijkstra

from spikenav.cli.main import main
from spikenav.model import load

RES, OX, OY, YAW = 0.05, -3.0, 2.0, 0.4


def _map(tmp_path, rows=50, cols=70):
    img = np.full((rows, cols), 254, np.uint8)
    img[20:24, 10:55] = 0  # a wall
    img[5, 60] = 0  # a post
    (tmp_path / "m.pgm").write_bytes(f"P5\n{cols} {rows}\n255\n".encode() + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        f"image: m.pgm\nresolution: {RES}\norigin: [{OX}, {OY}, {YAW}]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n"
    )
    return tmp_path / "m.yaml", img == 0


def _centre(r, c, rows):
    """Cell centre in the map frame, from the YAML's definition (independent of spikenav.formats.nav2.frame)."""
    u, v = (c + 0.5) * RES, (rows - r - 0.5) * RES
    return OX + math.cos(YAW) * u - math.sin(YAW) * v, OY + math.sin(YAW) * u + math.cos(YAW) * v


def _run(capsys, *argv):
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_plan_in_the_map_frame(tmp_path, capsys):
    y, _ = _map(tmp_path)
    assert _run(capsys, "import-map", y, "-o", tmp_path / "m.npz")[0] == 0
    sx, sy = _centre(45, 3, 50)
    gx, gy = _centre(2, 66, 50)
    rc, out, err = _run(
        capsys,
        "plan",
        "--model",
        tmp_path / "m.npz",
        f"--start={sx + 0.01},{sy - 0.01}",
        f"--goal={gx},{gy}",
        "--frame",
        "map",
        "--json",
    )
    assert rc == 0, err
    d = json.loads(out)
    assert d["path"][0] == [45, 3] and d["path"][-1] == [2, 66] and d["costs"] == "metric"
    poses = d["poses"]
    assert len(poses) == len(d["path"])
    for (r, c), p in zip(d["path"], poses):
        assert (p["x"], p["y"]) == pytest.approx(_centre(r, c, 50))
    xy = np.array([[p["x"], p["y"]] for p in poses])
    step = np.diff(xy, axis=0)
    assert [p["yaw"] for p in poses[:-1]] == pytest.approx(np.arctan2(step[:, 1], step[:, 0]).tolist())
    assert d["length_m"] == pytest.approx(np.hypot(*step.T).sum())
    model = load(tmp_path / "m.npz")
    cm = model.costmap(None)
    s = model.graph.node((45, 3))
    assert d["delay_cost"] == int(dijkstra(model.graph.to_csr_matrix(cm.delays), indices=s)[model.graph.node((2, 66))])


@pytest.mark.parametrize("where,what", [((-50.0, 40.0), "off the map"), (None, "occupied")])
def test_bad_map_frame_points_name_the_nearest_free_pose(tmp_path, capsys, where, what):
    y, _ = _map(tmp_path)
    _run(capsys, "import-map", y, "-o", tmp_path / "m.npz")
    x, yy = where if where is not None else _centre(21, 30, 50)  # inside the wall
    gx, gy = _centre(2, 66, 50)
    rc, out, err = _run(
        capsys, "plan", "--model", tmp_path / "m.npz", f"--start={x},{yy}", f"--goal={gx},{gy}", "--frame", "map"
    )
    assert rc == 2 and what in err and "nearest free pose" in err and len(err.strip().splitlines()) == 1
    nx, ny = (float(v) for v in err.strip().rsplit(" ", 1)[1].split(","))
    model = load(tmp_path / "m.npz")
    best = np.hypot(model.graph.xy[:, 0] - x, model.graph.xy[:, 1] - yy).min()
    assert math.hypot(nx - x, ny - yy) == pytest.approx(best, abs=1e-3)


def test_inflated_plans_keep_the_inscribed_radius(tmp_path, capsys):
    y, occupied = _map(tmp_path)
    radius = 0.12
    assert (
        _run(
            capsys,
            "import-map",
            y,
            "-o",
            tmp_path / "i.npz",
            "--robot-radius",
            radius,
            "--inflation-radius",
            0.4,
            "--cost-scaling-factor",
            5,
        )[0]
        == 0
    )
    model = load(tmp_path / "i.npz")
    clear = distance_transform_edt(~occupied) * RES
    rc = model.graph.rowcol
    assert clear[rc[:, 0], rc[:, 1]].min() > radius  # no waypoint within the inscribed radius
    assert np.count_nonzero(clear > radius) == model.graph.n_nodes  # and every cell beyond it is one
    # the layer: Nav2's cost of the cell entered, 1 + 9 * cost / 252 (the free cells' own cost is 1)
    d = clear[rc[:, 0], rc[:, 1]] / RES
    nav2 = np.where(d <= math.ceil(0.4 / RES - 1e-9), np.floor(252 * np.exp(-5 * (d * RES - radius))), 0)
    into = model.graph.indices
    np.testing.assert_allclose(model.layers["occupancy"], 1 + 9 * nav2[into] / 252)
    for start, goal in (("45,3", "2,66"), ("30,5", "10,50")):
        out = _run(capsys, "plan", "--model", tmp_path / "i.npz", "--start", start, "--goal", goal, "--json")[1]
        p = np.array(json.loads(out)["path"])
        assert clear[p[:, 0], p[:, 1]].min() > radius
    # the same inflation at plan time on the plain import
    _run(capsys, "import-map", y, "-o", tmp_path / "m.npz")
    out = _run(
        capsys,
        "plan",
        "--model",
        tmp_path / "m.npz",
        "--start",
        "45,3",
        "--goal",
        "2,66",
        "--json",
        "--robot-radius",
        radius,
        "--inflation-radius",
        0.4,
        "--cost-scaling-factor",
        5,
    )[1]
    p = np.array(json.loads(out)["path"])
    assert clear[p[:, 0], p[:, 1]].min() > radius


def test_inflation_that_leaves_no_free_cell_exits_2(tmp_path, capsys):
    y, _ = _map(tmp_path)
    rc, out, err = _run(
        capsys, "import-map", y, "-o", tmp_path / "m.npz", "--robot-radius", 2.0, "--inflation-radius", 2.0
    )
    assert rc == 2 and "every free cell lethal" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "m.npz").exists()
