"""Shared fixtures. Data from ../shared is used only when present; tests skip otherwise."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ["SPIKENAV_SHARED"]) if os.environ.get("SPIKENAV_SHARED") else REPO.parent / "shared"
ALDRICH = SHARED / "data" / "aldrich"


#: Debian's chromium (`make browser`); Playwright drives it, it never downloads a browser of its own.
CHROMIUM = os.environ.get("SPIKENAV_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _unavailable() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install spikenav[viewer])"
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        return f"no chromium at {CHROMIUM} (run `make browser` as root: apt-get install chromium)"
    return None


@pytest.fixture(scope="session")
def browser():
    """One real headless Chromium per test process, Debian's, with an empty profile, driven by Playwright.

    Every browser test (report, viewer, docs site) shares it: two Playwright sessions cannot
    be open in one thread, and under pytest-xdist one worker runs the modules interleaved.
    Skips with the reason when the browser cannot be had; with SPIKENAV_REQUIRE_BROWSER=1
    (set by .ci/run) that is a failure instead.
    """
    why = _unavailable()
    if why:
        if os.environ.get("SPIKENAV_REQUIRE_BROWSER") == "1":
            pytest.fail(f"SPIKENAV_REQUIRE_BROWSER=1 but {why}")
        pytest.skip(why)
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="spikenav-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile,
            executable_path=CHROMIUM,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1280, "height": 800},
        )
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(profile, ignore_errors=True)


def need_shared(rel: str = "") -> Path:
    p = ALDRICH / rel
    if not p.exists():
        pytest.skip(f"../shared not present ({p} missing): the authors' data is not in this checkout")
    return p


@pytest.fixture(scope="session")
def fixed_wgts_path() -> Path:
    return need_shared("fixed_wgts.pkl")


@pytest.fixture(scope="session")
def aldrich_model(fixed_wgts_path):
    import spikenav

    return spikenav.import_legacy(fixed_wgts_path)


def random_grid_graph(rng: np.random.Generator, rows: int, cols: int, p_remove: float = 0.1):
    from spikenav.core.graph import WaypointGraph

    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < p_remove][: len(cells) - 2]
    return WaypointGraph.grid(rows, cols, 5.0, removed=removed)


# --- Parallel runs (`make test`: pytest-xdist, -n CPUs+2 --dist loadgroup) ------------------------
#
# Tests that share an expensive fixture, or that must not run beside each other, get one
# ``xdist_group`` so loadgroup keeps them on one worker, one after the other:
# - ROS 1 (a master, a simulator and a node per test, driven at a multiple of real time) and
#   ROS 2 (DDS participants and the Fast DDS peer built once per session) each form one group;
#   the two can run beside each other (free TCP ports; distinct ROS_DOMAIN_IDs per worker).
# - the browser tests share one Chromium per worker: one group, one browser;
# - the sweep tests share the serial reference run (session-scoped);
# - any other module with a module-scoped fixture is one group, so its fixture is built once.
# The rest is scheduled test by test. Tests of a group are also ``slow`` (``make check`` skips
# them), and so are the tests named in SLOW.

#: Path prefix -> group: every test below it runs on one worker.
DIR_GROUPS = {"tests/ros/": "ros1", "tests/ros2/": "ros2", "tests/sweep/": "sweep"}
#: Fixture -> group: every test using it runs on one worker (it is session-scoped and dear).
FIXTURE_GROUPS = {"browser": "browser"}
#: Groups that take minutes of wall clock: they go first, so no worker waits for them at the end.
LONG_GROUPS = ("ros1", "ros2", "browser", "sweep")
#: Tests (a file, a node id, or a node id's part before ``[``) that take seconds on an idle
#: 2-core machine (a module's fixture included); ``make check`` leaves them out. From
#: ``--durations``.
SLOW = frozenset(
    {
        # whole files: a dear module fixture, or every test drives a whole stack
        "tests/test_demo.py",
        "tests/world/test_aldrich_twin.py",
        "tests/learning/test_twin_replay_authors.py",
        "tests/test_hostile_fuzz.py",
        "tests/test_hostile_fuzz2.py",
        "tests/test_hostile_containers.py",
        "tests/test_crash_safety.py",
        "tests/world/test_mujoco_world.py",
        "tests/world/test_mujoco_render.py",
        "tests/bench/test_bench_suite.py",
        "tests/bench/test_bench_goal.py",
        "tests/bench/test_bench_import.py",
        "tests/bench/test_bench_user_map.py",
        "tests/reproduce/test_table2_cli.py",
        "tests/experiments/test_table2.py",
        "tests/robot/test_bags.py",
        # single tests
        "tests/bench/test_bench_correctness.py::test_big_wave_equals_scipy",
        "tests/bench/test_bench_correctness.py::test_memory_child_does_not_count_the_parent",
        "tests/bench/test_bench_correctness.py::test_path_query_no_path_and_trivial",
        "tests/bench/test_bench_correctness.py::test_table2_kernel_equals_per_pair_queries",
        "tests/experiments/test_exhaustive.py::test_totals_do_not_depend_on_chunking_or_order",
        "tests/learning/test_rules_fillin.py::test_fill_in_cli",
        "tests/learning/test_rules_fillin.py::test_fill_in_of_wp_350_is_fixed_wgts",
        "tests/learning/test_rules_fillin.py::test_released_exploration_accepts_diagonals_and_draws_per_coordinate",
        "tests/learning/test_schedule.py::test_the_authors_first_trials",
        "tests/planners/test_planners.py::test_dstar_lite_incremental_matches_dijkstra",
        "tests/planners/test_planners.py::test_optimal_planners_equal_scipy",
        "tests/planners/test_planners.py::test_single_queries_match_batches",
        "tests/planners/test_rrtstar_legacy.py::test_same_as_plain_python_on_the_authors_map",
        "tests/report/test_map_report.py::test_map_report_numbers_and_figures",
        "tests/report/test_map_report.py::test_map_report_on_a_route_graph_names_its_ids",
        "tests/report/test_mapfigure.py::test_large_maps_draw_with_one_collection_per_kind",
        "tests/report/test_mapfigure.py::test_plan_figure_draws_the_route",
        "tests/report/test_mapfigure.py::test_show_png_one_layer_and_refusals",
        "tests/report/test_mapfigure.py::test_show_svg_has_scale_bar_units_legend_and_coloured_edges",
        "tests/report/test_report.py::test_cli_reports_on_released_data",
        "tests/report/test_report.py::test_report_with_all_figures",
        "tests/report/test_report.py::test_svg_ids_unique_across_figures",
        "tests/report/test_report.py::test_wave_gif_spreads",
        "tests/report/test_twin_report.py::test_block_table_has_side_by_side_values_and_tolerance_verdicts",
        "tests/report/test_twin_report.py::test_figure_bar_follows_the_twin_value",
        "tests/report/test_twin_report.py::test_figure_labels_every_bar_with_its_value_and_names_planners_and_sources",
        "tests/reproduce/test_learning_adaptation.py::test_adaptation_routes_differ_between_the_three_networks",
        "tests/reproduce/test_table1.py::test_default_table1_is_the_papers_table_to_two_decimals",
        "tests/reproduce/test_table1.py::test_table1_on_released_routes_equals_hand_computation",
        "tests/robot/test_foxglove.py::test_learn_bag_mcap",
        "tests/robot/test_foxglove.py::test_train_mcap_matches_the_run",
        "tests/robot/test_leg_status.py::test_a_replaced_plan_abandons_its_leg_live_and_in_the_replay_alike",
        "tests/test_agent.py::test_error_against_truth_decreases_over_100_trials",
        "tests/test_agent.py::test_learned_map_ranks_hill_and_tree_rows_costly",
        "tests/test_agent.py::test_resume_after_interruption_gives_identical_model",
        "tests/test_agent.py::test_same_seed_same_run",
        "tests/test_agent.py::test_train_cli_json",
        "tests/test_bad_input.py::test_inputs_that_could_block_never_hang",
        "tests/test_brian2_crosscheck.py::test_brian2_backend_agrees_with_the_engine",
        "tests/test_brian2_crosscheck.py::test_brian2_full_wave_matches_engine_and_reference_with_long_delays",
        "tests/test_eprop.py::test_delays_never_leave_range",
        "tests/test_eprop_released.py::test_train_cli_records_the_rule_and_refuses_a_changed_one_on_resume",
        "tests/test_fast_plan.py::test_counts_are_the_same_on_every_backend",
        "tests/test_fast_plan.py::test_large_maps_take_the_planner_path",
        "tests/test_fast_plan.py::test_pairwise_sum_is_numpys_sum_to_the_last_bit",
        "tests/test_fast_plan.py::test_refire_counter_equals_the_stepped_equations",
        "tests/test_faults_training.py::test_a_trial_under_each_fault",
        "tests/test_faults_training.py::test_fault_free_runs_record_no_faults",
        "tests/test_faults_training.py::test_faulted_run_is_reproducible_and_resumes_identically",
        "tests/test_faults_training.py::test_train_cli_faults",
        "tests/test_goal_wave.py::test_model_plan_uses_the_goal_directed_wave_on_large_metric_maps",
        "tests/test_grid_engine.py::test_grid_with_one_way_steps_keeps_per_direction_delays",
        "tests/test_grid_engine.py::test_queue_grows_when_arrivals_improve",
        "tests/test_grid_engine.py::test_same_as_csr_engine_and_scipy",
        "tests/test_gym.py::test_import_spikenav_imports_neither_gymnasium_nor_mujoco_and_still_registers",
        "tests/test_gym.py::test_mujoco_env_velocity_mode_passes_the_checker_and_moves_the_robot",
        "tests/test_gym.py::test_mujoco_env_waypoint_mode_passes_gymnasiums_checker",
        "tests/test_hostile_formats.py::test_crafted_model_files",
        "tests/test_replan.py::test_repair_when_a_new_delay_needs_wider_times",
    }
)


def _rel(item) -> str:
    return Path(str(item.fspath)).resolve().relative_to(REPO).as_posix()


def _shares_module_fixture(item) -> bool:
    defs = getattr(item, "_fixtureinfo", None)
    if defs is None:
        return False
    for name in defs.names_closure:
        for fd in defs.name2fixturedefs.get(name, ()):
            if fd.scope in ("module", "class", "package") and fd.baseid:
                return True
    return False


def _group(item, rel: str, module_grouped: set[str]) -> str | None:
    for prefix, name in DIR_GROUPS.items():
        if rel.startswith(prefix):
            return name
    for fixture, name in FIXTURE_GROUPS.items():
        if fixture in getattr(item, "fixturenames", ()):
            return name
    return rel if rel in module_grouped else None


def pytest_collection_modifyitems(config, items):
    rels = [_rel(it) for it in items]
    module_grouped = {r for it, r in zip(items, rels) if _shares_module_fixture(it)}
    rank, group_rank = {}, {}
    for it, rel in zip(items, rels):
        explicit = it.get_closest_marker("xdist_group")
        if explicit:
            group = explicit.args[0] if explicit.args else explicit.kwargs.get("name")
        else:
            group = _group(it, rel, module_grouped)
            if group is not None:
                it.add_marker(pytest.mark.xdist_group(group))
        if group in LONG_GROUPS or {rel, it.nodeid, it.nodeid.split("[")[0]} & SLOW:
            it.add_marker(pytest.mark.slow)
        r = (
            LONG_GROUPS.index(group)
            if group in LONG_GROUPS
            else len(LONG_GROUPS) + (0 if it.get_closest_marker("slow") else 1)
        )
        rank[it.nodeid] = (group, r)
        if group is not None:
            group_rank[group] = min(r, group_rank.get(group, r))
    if hasattr(config, "workerinput"):  # an xdist worker: the long work first (a stable sort)
        items.sort(key=lambda it: group_rank.get(rank[it.nodeid][0], rank[it.nodeid][1]))
