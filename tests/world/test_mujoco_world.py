"""``make_world("mujoco")``: legs, timeouts at benches, determinism, resume, training, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="the mujoco extra is not installed (pip install spikenav[mujoco])")

from spikenav.worlds import WorldConfigError, make_world

#: A 3 x 3 park with no hill, trees, root zones or benches unless a test adds them.
SMALL = dict(
    rows=3,
    cols=3,
    root_zones=(),
    tree_rows=(),
    n_extra_trees=0,
    benches=(),
    hill_height_m=0.0,
    n_pedestrians=0,
    truth_repeats=1,
)


def _world(seed=0, **kw):
    return make_world("mujoco", seed=seed, **{**SMALL, **kw})


def test_a_leg_reaches_the_next_waypoint_in_about_the_time_the_distance_takes():
    w = _world()
    a, b = w.graph.node((1, 1)), w.graph.node((1, 2))
    w.reset(node=a)
    res = w.drive([a, b])
    v = res.visits[0]
    assert v.reached and not res.timed_out and w.robot_node == b
    # 5 m at 0.5 m/s is 10 s, plus turning toward it at the start (GPS error moves the goal)
    assert 8.0 < v.seconds < 30.0
    x, y, _ = w.robot_pose
    assert np.hypot(*(w.graph.xy[b] - (x, y))) < 2.5
    assert v.current_mean_A > 0.4 and v.slope_mean_rad < 0.05 and v.obstacle_fraction == 0.0


def test_a_bench_ahead_ends_the_leg_in_the_45_s_timeout():
    # a bench across the middle of the leg (0,0) -> (0,1): under the scan plane, so unseen
    w = _world(benches=((0.0, 0.5, 90.0),))
    a, b = w.graph.node((0, 0)), w.graph.node((0, 1))
    w.reset(node=a)
    res = w.drive([a, b, w.graph.node((0, 2))])
    assert res.timed_out and res.timeout_node == b and len(res.visits) == 1
    v = res.visits[0]
    assert not v.reached and v.ticks == 450 and v.seconds == pytest.approx(45.0)
    assert v.obstacle_ticks == 0  # the LiDAR never saw it
    assert w.robot_node == a  # carried back to where the leg began
    # pushing against it the motors work hard: more current than driving freely
    free = _world()
    free.reset(node=a)
    assert v.current_mean_A > free.drive([a, b]).visits[0].current_mean_A


def test_a_tree_ahead_is_seen_and_driven_around():
    w = _world()
    a, b = w.graph.node((0, 0)), w.graph.node((0, 2))
    w.place_obstacle(cell=(0.0, 1.0), radius_m=0.3, lidar_visible=True)
    w.reset(node=a)
    res = w.drive([a, w.graph.node((0, 1)), b])
    # the obstacle sits on the middle waypoint: the robot sees it on the way in
    assert res.visits[0].obstacle_ticks > 0


def test_same_seed_same_trajectory_other_seed_other():
    def run(seed):
        w = _world(seed=seed, n_pedestrians=2)
        start = w.reset(node=w.graph.node((0, 0)))
        route = [start, w.graph.node((1, 1)), w.graph.node((2, 1)), w.graph.node((2, 2))]
        res = w.drive(route)
        return [v.to_dict() for v in res.visits], w.robot_pose, w.position_estimate

    a, b, c = run(4), run(4), run(5)
    assert a == b
    assert a[0] != c[0]


def test_resume_from_a_state_dict_gives_the_same_drive():
    w = _world(seed=2, n_pedestrians=1)
    g = w.graph
    w.reset(node=g.node((0, 0)))
    w.drive([g.node((0, 0)), g.node((0, 1))])
    state = json.loads(json.dumps(w.state_dict()))
    rest = [g.node((0, 1)), g.node((1, 1)), g.node((1, 0))]
    first = [v.to_dict() for v in w.drive(rest).visits]
    w2 = _world(seed=2, n_pedestrians=1)
    w2.load_state_dict(state)
    assert [v.to_dict() for v in w2.drive(rest).visits] == first
    assert w2.robot_pose == w.robot_pose


def test_train_on_mujoco_learns_from_physics(tmp_path):
    from spikenav.learning.agent import TrainConfig, train

    cfg = TrainConfig(
        world="mujoco", trials=3, seed=1, calibration_drives=3, world_overrides=dict(SMALL, rows=4, cols=4)
    )
    s = train(tmp_path / "run", cfg)
    assert s.trials == 3 and (tmp_path / "run" / "model.npz").exists()
    with np.load(tmp_path / "run" / "truth.npz") as z:
        for k in ("current", "obstacle", "slope", "blocked"):
            assert np.all((z[k] >= 1.0) & (z[k] <= 10.0))
    import spikenav

    learned = spikenav.load(tmp_path / "run" / "model.npz").layers
    # the legs driven moved the current delays away from where they started (all equal)
    assert np.unique(np.round(learned["current"], 6)).size > 1


def test_an_interrupted_mujoco_run_resumes_to_the_same_bytes(tmp_path):
    from spikenav.learning.agent import TrainConfig, train

    def cfg():
        return TrainConfig(
            world="mujoco",
            trials=3,
            seed=2,
            calibration_drives=2,
            world_overrides=dict(SMALL, rows=4, cols=4, n_pedestrians=1),
        )

    train(tmp_path / "a", cfg())
    train(tmp_path / "b", cfg(), stop_after=1)
    train(tmp_path / "b", cfg(), resume=True)
    assert (tmp_path / "a" / "model.npz").read_bytes() == (tmp_path / "b" / "model.npz").read_bytes()


def test_unknown_world_and_bad_input_are_one_line_exit_2(tmp_path):
    def cli(*args):
        return subprocess.run(
            [sys.executable, "-m", "spikenav.cli", *args], capture_output=True, text=True, timeout=120
        )

    r = cli("train", "--world", "nosuch", "--trials", "1", "--out", str(tmp_path / "r"))
    assert r.returncode == 2 and "unknown world 'nosuch'" in r.stderr and "mujoco" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "r").exists()


def test_a_heightfield_too_large_is_refused_before_allocating():
    with pytest.raises(WorldConfigError, match="heightfield"):
        make_world("mujoco", terrain_res_m=0.005)


def test_faults_are_refused_on_mujoco():
    from spikenav.worlds import SensorFaults

    with pytest.raises(WorldConfigError, match="faults"):
        make_world("mujoco", faults=SensorFaults.parse("mild"), **SMALL)


def test_mujoco_missing_says_how_to_install(monkeypatch):
    from spikenav.worlds.mujoco.physics import MujocoMissingError

    monkeypatch.setitem(sys.modules, "mujoco", None)  # the one fault that cannot be produced otherwise here
    with pytest.raises(MujocoMissingError, match=r"pip install 'spikenav\[mujoco\]'"):
        make_world("mujoco", **SMALL)


def test_cli_without_mujoco_is_one_line_exit_2_saying_how_to_install(tmp_path):
    # a Python where `import mujoco` fails: the one fault that cannot be produced otherwise here
    code = (
        "import sys; sys.modules['mujoco'] = None; from spikenav.cli.main import main; "
        f"sys.exit(main(['train', '--world', 'mujoco', '--trials', '1', '--out', {str(tmp_path / 'r')!r}]))"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == "spikenav train: error: the mujoco world needs MuJoCo: pip install 'spikenav[mujoco]'"
    assert not (tmp_path / "r").exists()


def test_demo_refuses_an_unknown_world_before_any_work(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "demo", "--world", "mujoko", "--quick", "--out", str(tmp_path / "d")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "unknown world 'mujoko'" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "d").exists()


def _aldrich_data():
    from spikenav.formats.authors.data import aldrich_dir

    return aldrich_dir()


@pytest.mark.skipif(_aldrich_data() is None, reason="needs the authors' data in ../shared (spikenav data fetch)")
def test_the_aldrich_twin_runs_on_mujoco():
    w = make_world("mujoco-aldrich", seed=0, n_pedestrians=0)
    assert w.graph.n_nodes == 243 and w.physics.m.nhfield == 1
    rng = np.random.default_rng(0)
    from spikenav.bench.simulator import random_walk

    res = w.drive(random_walk(w.graph, w.robot_node, 3, rng))
    assert len(res.visits) >= 1
    for v in res.visits:
        assert v.ticks > 0 and v.current_mean_A > 0.4 and 0.0 <= v.obstacle_fraction <= 1.0
    # the twin's calibration band, as --world aldrich uses
    cal = w.calibrate(n_drives=2)
    assert set(cal) >= {"current", "obstacle", "slope"}


def test_the_aldrich_twin_without_data_says_how_to_fetch_it(tmp_path, monkeypatch):
    from spikenav.worlds.aldrich.twin import TwinDataError

    monkeypatch.setenv("SPIKENAV_SHARED", str(tmp_path))  # an empty shared folder
    with pytest.raises(TwinDataError, match="spikenav data fetch"):
        make_world("mujoco-aldrich")


def test_the_truth_is_computed_once_per_world_and_equals_the_uncached_one(tmp_path, monkeypatch):
    """A second world of the same seed loads the stored truth (no physics drive at all) and it
    equals the truth computed on the physics; another seed or scenario is computed anew."""
    from spikenav.worlds.mujoco import world as mw

    monkeypatch.setenv("SPIKENAV_CACHE_DIR", str(tmp_path / "cache"))
    first = _world(seed=3).truth_raw()
    assert len(list((tmp_path / "cache" / "mujoco-truth").glob("*.npz"))) == 1
    uncached = _world(seed=3).compute_truth_raw()
    calls = []
    real = mw.drive_path
    monkeypatch.setattr(mw, "drive_path", lambda *a, **k: calls.append(1) or real(*a, **k))
    again = _world(seed=3).truth_raw()
    assert calls == []  # loaded, not driven
    for k in ("current", "obstacle", "slope", "timeout"):
        np.testing.assert_array_equal(again[k], uncached[k])
        np.testing.assert_array_equal(first[k], uncached[k])
    other = _world(seed=4)
    other.truth_raw()
    assert calls  # another seed: driven
    n = len(calls)
    closed = _world(seed=3)
    closed.close_edge(0, 1)
    closed.truth_raw()
    assert len(calls) > n  # another scenario: driven
    # the key is the same in another process (a run started again finds the file)
    from spikenav.worlds.mujoco.truth_cache import truth_key

    code = (
        f"from spikenav.worlds import make_world; from spikenav.worlds.mujoco.truth_cache import truth_key; "
        f"print(truth_key(make_world('mujoco', seed=3, **{SMALL!r})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == truth_key(_world(seed=3)), out.stderr[-2000:]
    # a damaged file is ignored and written again
    for p in (tmp_path / "cache" / "mujoco-truth").glob("*.npz"):
        p.write_bytes(b"not a zip")
    np.testing.assert_array_equal(_world(seed=3).truth_raw()["slope"], uncached["slope"])
