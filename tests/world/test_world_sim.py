"""Simulator behaviour: physics, sensors, controller, truth, determinism, checkpoints."""

import json
import math

import numpy as np
import pytest

from spikenav.core.errors import SpikenavError
from spikenav.core.graph import GraphError
from spikenav.core.layers import Calibration
from spikenav.worlds import (
    DriveResult,
    WaypointVisit,
    World,
    WorldConfig,
    WorldConfigError,
    WorldError,
    make_world,
    summarize_visits,
)


@pytest.fixture(scope="module")
def park():
    return make_world("park", seed=0)


@pytest.fixture(scope="module")
def quiet():
    # No pedestrians: legs are repeatable in what they meet, only sensor noise varies.
    return make_world("park", seed=0, n_pedestrians=0)


def leg_visits(world, a, b, n=3):
    g = world.graph
    out = []
    for _ in range(n):
        world.reset(node=g.node(a))
        res = world.drive([g.node(a), g.node(b)])
        out.append(res.visits[0])
    return out


def mean(vs, attr):
    return float(np.mean([getattr(v, attr) for v in vs]))


# ---------------------------------------------------------------- layout
def test_park_defaults_and_root_zones_removed(park):
    cfg = park.config
    assert (cfg.rows, cfg.cols, cfg.spacing_m, cfg.rotation_deg) == (17, 17, 5.0, 20.0)
    removed = cfg.removed_cells()
    assert len(removed) == 46
    g = park.graph
    assert g.n_nodes == 17 * 17 - 46
    for rc in removed:
        with pytest.raises(GraphError):
            g.node(rc)
        assert park.surface(*park.cell_xy(rc)) == "roots"
    from scipy.sparse.csgraph import connected_components

    assert connected_components(g.to_csr_matrix(np.ones(g.n_edges)), directed=True, connection="strong")[0] == 1
    # geodetic anchor
    assert g.latlon is not None and np.allclose(g.latlon[g.node((0, 0))], cfg.origin)


def test_hill_is_in_the_bottom_right_quadrant_with_a_flat_ridge(park):
    g = park.graph
    h = park.height(g.xy[:, 0], g.xy[:, 1])
    rc = g.rowcol
    br = (rc[:, 0] >= 9) & (rc[:, 1] >= 9)
    assert h[br].max() > 2.0 and np.abs(h[~br]).max() < 0.5
    ridge = [park.height(*park.cell_xy((13.0, c))) for c in np.linspace(11, 16, 11)]
    assert np.ptp(ridge) < 0.3  # flat along the ridge
    assert park.surface(*park.cell_xy((8, 5))) == "paved"
    assert park.surface(*park.cell_xy((15, 5))) == "grass"


# ---------------------------------------------------------------- physics and sensors
def test_uphill_draws_more_current_than_flat(quiet):
    up = leg_visits(quiet, (11, 12), (12, 12))
    flat = leg_visits(quiet, (15, 4), (15, 5))
    assert mean(up, "current_mean_A") > mean(flat, "current_mean_A") + 0.5


def test_grass_and_pavement_draw_similar_current(quiet):
    """The paper found similar current on grass, dirt road and pavement (world/config.py SURFACES);
    a slope draws far more (test_uphill_draws_more_current_than_flat)."""
    assert quiet.surface(*quiet.cell_xy((8, 5.5))) == "paved"
    assert quiet.surface(*quiet.cell_xy((11, 6.5))) == "grass"
    paved = leg_visits(quiet, (8, 5), (8, 6))
    grass = leg_visits(quiet, (11, 6), (11, 7))
    diff = mean(grass, "current_mean_A") - mean(paved, "current_mean_A")
    assert 0.0 < diff < 0.25  # grass a little more, within a fifth of an ampere


def expected_slope(world, a, b, n=200):
    """Mean |pitch| + |roll| of the terrain under the wheels along the straight leg."""
    c = world.config
    pa, pb = world.cell_xy(a), world.cell_xy(b)
    psi = math.atan2(*(pb - pa)[::-1])
    f = np.array([math.cos(psi), math.sin(psi)])
    left = np.array([-f[1], f[0]])
    p = pa + np.linspace(0.0, 1.0, n)[:, None] * (pb - pa)
    dh_f = world.height(*(p + f * c.wheelbase_m / 2).T) - world.height(*(p - f * c.wheelbase_m / 2).T)
    dh_l = world.height(*(p + left * c.track_m / 2).T) - world.height(*(p - left * c.track_m / 2).T)
    return float(np.mean(np.abs(np.arctan(dh_f / c.wheelbase_m)) + np.abs(np.arctan(dh_l / c.track_m))))


@pytest.mark.parametrize("a,b", [((11, 12), (12, 12)), ((12, 11), (12, 12)), ((15, 4), (15, 5))])
def test_slope_readings_match_terrain_gradient(quiet, a, b):
    vs = leg_visits(quiet, a, b)
    measured = mean(vs, "slope_mean_rad")
    want = expected_slope(quiet, a, b)
    # vibration adds a small positive bias (mean of |x + noise|), GPS wander a lateral offset
    assert abs(measured - want) < 0.04 + 0.15 * want, (measured, want)
    for v in vs:
        assert v.slope_readings == v.ticks and math.isclose(v.slope_mean_rad, v.slope_sum_rad / v.ticks)


def test_visit_bookkeeping(quiet):
    v = leg_visits(quiet, (15, 4), (15, 5), n=1)[0]
    assert isinstance(v, WaypointVisit) and v.reached
    assert math.isclose(v.seconds, v.ticks * quiet.config.dt_s)
    assert math.isclose(v.charge_As, v.current_mean_A * v.seconds, rel_tol=1e-9)
    assert v.obstacle_fraction == v.obstacle_ticks / v.ticks
    s = summarize_visits([v])
    assert math.isclose(s["mean_current_A"], v.current_mean_A) and math.isclose(s["charge_As"], v.charge_As)
    assert math.isclose(s["slope_deg"], math.degrees(v.slope_mean_rad))


# ---------------------------------------------------------------- controller
def test_controller_reaches_open_waypoints(quiet):
    g = quiet.graph
    path = [g.node(rc) for rc in [(15, 4), (15, 5), (14, 6), (13, 6), (13, 5), (14, 5), (15, 4)]]
    quiet.reset(node=path[0])
    res = quiet.drive(path)
    assert isinstance(res, DriveResult)
    assert not res.timed_out and res.timeout_node is None and res.end_node == path[-1] == quiet.robot_node
    assert [v.node for v in res.visits] == path[1:] and [v.from_node for v in res.visits] == path[:-1]
    assert all(v.reached and 0 < v.seconds < 30 for v in res.visits)
    assert math.isclose(res.seconds, sum(v.seconds for v in res.visits))


def test_times_out_at_a_bench_and_returns(quiet):
    g = quiet.graph
    a, b, c = g.node((8, 2)), g.node((8, 3)), g.node((9, 3))  # bench across (8, 3) -> (9, 3)
    quiet.reset(node=a)
    t0 = quiet.sim_time_s
    res = quiet.drive([a, b, c, g.node((10, 2))])
    assert res.timed_out and res.timeout_node == c and res.end_node == b == quiet.robot_node
    assert len(res.visits) == 2 and res.visits[0].reached and not res.visits[1].reached
    bad = res.visits[1]
    assert bad.ticks == round(quiet.config.timeout_s / quiet.config.dt_s)
    assert bad.obstacle_ticks == 0  # the bench is above the LiDAR plane
    assert bad.current_mean_A > 2.0  # pushing against it
    assert res.seconds > quiet.config.timeout_s and math.isclose(quiet.sim_time_s - t0, res.seconds)
    assert np.hypot(*(np.array(quiet.robot_pose[:2]) - g.xy[b])) < 1e-9  # teleported back


def test_drive_validates_path(quiet):
    g = quiet.graph
    quiet.reset(node=g.node((15, 4)))
    with pytest.raises(WorldError, match="starts where the robot is"):
        quiet.drive([g.node((15, 5))])
    with pytest.raises(WorldError, match="no edge"):
        quiet.drive([g.node((15, 4)), g.node((15, 7))])
    with pytest.raises(SpikenavError):
        quiet.drive([10_000])


def test_foot_traffic_raises_obstacle_cost_on_the_road():
    out_and_back = [(8, 5), (8, 6), (8, 7), (8, 8), (8, 9), (8, 8), (8, 7), (8, 6), (8, 5), (8, 4)]
    g_path = [(8, 4)] + out_and_back * 3
    fracs = {}
    for n_ped in (0, 12):
        w = make_world("park", seed=3, n_pedestrians=n_ped)
        path = [w.graph.node(rc) for rc in g_path]
        w.reset(node=path[0])
        visits = w.drive(path).visits
        fracs[n_ped] = summarize_visits(visits)["obstacle_pct"]
    assert fracs[0] == 0.0
    assert fracs[12] > 1.0


def test_lidar_sees_ground_on_the_hill_only_briefly(park):
    raw = park.truth_raw()
    g = park.graph
    dst = g.rowcol[g.edge_dst]
    src = g.rowcol[g.edge_src]
    hill = (dst[:, 0] >= 11) & (dst[:, 1] >= 10) & (src[:, 0] >= 11) & (src[:, 1] >= 10)
    assert 0 < raw["obstacle"][hill].mean() < 0.05  # no trees there: these are ground returns


# ---------------------------------------------------------------- determinism and checkpoints
def random_route(world, rng, k=8):
    route = [world.robot_node]
    for _ in range(k):
        nb = world.graph.neighbours(route[-1])
        route.append(int(nb[rng.integers(len(nb))]))
    return route


def test_same_seed_same_run():
    runs = []
    for _ in range(2):
        w = make_world("park", seed=11)
        rng = np.random.default_rng(5)
        runs.append([w.drive(random_route(w, rng)) for _ in range(3)])
    assert runs[0] == runs[1]
    other = make_world("park", seed=12)
    rng = np.random.default_rng(5)
    assert [other.drive(random_route(other, rng)) for _ in range(3)] != runs[0]


def test_state_dict_round_trip_resumes_identically():
    a = make_world("park", seed=4)
    a.place_obstacle(cell=(8.0, 6.5))
    a.close_edge(a.graph.node((5, 5)), a.graph.node((5, 6)))
    rng = np.random.default_rng(9)
    a.drive(random_route(a, rng))
    state = json.loads(json.dumps(a.state_dict()))
    routes = [random_route(a, np.random.default_rng(s)) for s in (1,)]
    after_a = [a.drive(routes[0])]
    b = make_world("park", seed=4)
    b.load_state_dict(state)
    assert b.robot_node == routes[0][0]
    after_b = [b.drive(routes[0])]
    assert after_a == after_b
    assert a.sim_time_s == b.sim_time_s
    assert a.state_dict() == b.state_dict()


def test_load_state_dict_rejects_other_worlds():
    a = make_world("park", seed=4)
    with pytest.raises(WorldError, match="different world"):
        make_world("park", seed=5).load_state_dict(a.state_dict())
    with pytest.raises(WorldError, match="malformed"):
        a.load_state_dict({"version": 1})


def test_reset_with_seed_is_reproducible(quiet):
    s1 = quiet.reset(seed=123)
    r1 = quiet.drive([s1, int(quiet.graph.neighbours(s1)[0])])
    s2 = quiet.reset(seed=123)
    r2 = quiet.drive([s2, int(quiet.graph.neighbours(s2)[0])])
    assert s1 == s2 and r1 == r2 and quiet.sim_time_s == r2.seconds


# ---------------------------------------------------------------- calibration and truth
def test_calibration_bands(park):
    cal = park.calibrate(n_drives=25, rng=np.random.default_rng(0))
    assert set(cal) == {"current", "obstacle", "slope"}
    assert all(isinstance(c, Calibration) and c.sd > 0 for c in cal.values())
    assert cal["obstacle"].low == pytest.approx(0.0, abs=1e-12)  # no obstacle -> minimum cost
    assert cal["obstacle"].to_cost(0.0) == 1.0
    assert 0.8 < cal["current"].mean < 3.0


def test_truth_ranks_hill_and_tree_rows(park):
    cal = park.calibrate(n_drives=25, rng=np.random.default_rng(0))
    tr = park.truth(cal)
    g = park.graph
    assert set(tr) == {"current", "obstacle", "slope", "blocked"}
    for v in tr.values():
        assert v.shape == (g.n_edges,) and v.min() >= 1.0 and v.max() <= 10.0
    src, dst = g.rowcol[g.edge_src], g.rowcol[g.edge_dst]
    # flank edges of the hill: climbing from row 11 onto the ridge side at row 12
    flank = (src[:, 0] == 11) & (dst[:, 0] == 12) & (src[:, 1] >= 11) & (dst[:, 1] >= 11)
    open_flat = (src[:, 0] >= 13) & (dst[:, 0] >= 13) & (src[:, 1] <= 6) & (dst[:, 1] <= 6) & (src[:, 1] >= 4)
    assert flank.sum() > 5 and open_flat.sum() > 5
    assert tr["slope"][flank].min() > np.percentile(tr["slope"], 75)
    assert tr["slope"][flank].mean() > tr["slope"][open_flat].mean() + 3
    # edges crossing the east-west tree row between grid rows 3 and 4 (cols 6..12)
    cross = (np.minimum(src[:, 0], dst[:, 0]) == 3) & (np.maximum(src[:, 0], dst[:, 0]) == 4)
    cross &= (src[:, 1] >= 6) & (src[:, 1] <= 12) & (dst[:, 1] >= 6) & (dst[:, 1] <= 12)
    assert tr["obstacle"][cross].mean() > 4.0
    assert tr["obstacle"][open_flat].mean() < 1.5
    # blocked: bench edges only
    bench = g.edge_id(g.node((8, 3)), g.node((9, 3)))
    assert tr["blocked"][bench] == 10.0 and np.median(tr["blocked"]) == 1.0
    # truth does not touch the world's generator and is cached
    st = park.rng.bit_generator.state
    assert park.truth(cal)["slope"] is not None and park.rng.bit_generator.state == st


def small_world(**kw):
    return make_world(
        "park", seed=1, rows=5, cols=6, root_zones=(), n_pedestrians=0, tree_rows=(), n_extra_trees=0, benches=(), **kw
    )


def test_scenario_changes_are_reflected_in_truth():
    w = small_world()
    cal = {"current": Calibration(1.3, 0.3), "obstacle": Calibration(0.1, 0.05), "slope": Calibration(0.05, 0.02)}
    g = w.graph
    a, b, c = g.node((2, 1)), g.node((2, 2)), g.node((2, 3))
    before = {k: v.copy() for k, v in w.truth(cal).items()}
    assert before["obstacle"].max() == 1.0 and before["blocked"].max() == 1.0
    w.place_obstacle(cell=(2.0, 2.5))  # between (2, 2) and (2, 3)
    after = w.truth(cal)
    e = g.edge_id(b, c)
    assert after["obstacle"][e] > before["obstacle"][e] + 2
    w.close_edge(a, b)
    closed = w.truth(cal)
    assert closed["blocked"][g.edge_id(a, b)] == 10.0 and closed["blocked"][g.edge_id(b, a)] == 10.0
    w.close_waypoint(g.node((0, 0)))
    assert w.truth(cal)["blocked"][g.edge_id(g.node((0, 1)), g.node((0, 0)))] == 10.0
    w.reset(node=g.node((0, 1)))
    res = w.drive([g.node((0, 1)), g.node((0, 0))])
    assert res.timed_out and res.end_node == g.node((0, 1))
    w.clear_scenario()
    assert np.array_equal(w.truth(cal)["blocked"], before["blocked"])


def test_hidden_obstacle_blocks_without_lidar_returns():
    w = small_world()
    g = w.graph
    w.place_obstacle(cell=(2.0, 2.5), lidar_visible=False, radius_m=0.8)
    w.reset(node=g.node((2, 2)))
    res = w.drive([g.node((2, 2)), g.node((2, 3))])
    assert res.timed_out and res.visits[0].obstacle_ticks == 0


# ---------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "kw,msg",
    [
        ({"rows": 1}, "at least 2x2"),
        ({"spacing_m": 0}, "spacing_m must be positive"),
        ({"root_zones": ((0, 20, 0, 0),)}, "outside the 17x17 grid"),
        ({"n_pedestrians": -1}, "n_pedestrians"),
        ({"bogus": 1}, "unknown WorldConfig field 'bogus'"),
    ],
)
def test_bad_config_raises_one_line_error(kw, msg):
    with pytest.raises(WorldConfigError, match=msg) as exc:
        make_world("park", **kw)
    assert "\n" not in str(exc.value) and isinstance(exc.value, SpikenavError)


def test_unknown_world_and_bad_calls():
    with pytest.raises(WorldConfigError, match="unknown world 'moon'"):
        make_world("moon")
    with pytest.raises(WorldConfigError):
        World(config={"rows": 3})
    w = small_world()
    with pytest.raises(WorldError, match="calibrate"):
        w.truth()
    with pytest.raises(WorldError):
        w.place_obstacle()
    assert isinstance(WorldConfig(), WorldConfig)
