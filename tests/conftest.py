"""Shared fixtures. Data from ../shared is used only when present; tests skip otherwise."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ["SPIKENAV_SHARED"]) if os.environ.get("SPIKENAV_SHARED") else REPO.parent / "shared"
ALDRICH = SHARED / "data" / "aldrich"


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
    from spikenav.graph import WaypointGraph

    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < p_remove][: len(cells) - 2]
    return WaypointGraph.grid(rows, cols, 5.0, removed=removed)


# --- Parallel runs (`make test`: pytest-xdist, -n 2 --dist loadgroup) --------------------------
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
#: Tests (a node id, or its prefix before ``[``) that take seconds each on an idle 2-core machine;
#: ``make check`` leaves them out. Measured with ``--durations``.
SLOW: frozenset[str] = frozenset()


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
        if group in LONG_GROUPS or it.nodeid.split("[")[0] in SLOW or it.nodeid in SLOW:
            it.add_marker(pytest.mark.slow)
        r = LONG_GROUPS.index(group) if group in LONG_GROUPS \
            else len(LONG_GROUPS) + (0 if it.get_closest_marker("slow") else 1)
        rank[it.nodeid] = (group, r)
        if group is not None:
            group_rank[group] = min(r, group_rank.get(group, r))
    if hasattr(config, "workerinput"):  # an xdist worker: the long work first (a stable sort)
        items.sort(key=lambda it: group_rank.get(rank[it.nodeid][0], rank[it.nodeid][1]))
