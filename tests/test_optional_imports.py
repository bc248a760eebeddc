"""Each heavy optional dependency is imported at one documented place, and only when used.

The ROS libraries have their own test (``tests/ros/test_ros_library_imports.py``). The rest:
the module named here imports its library (by statement or ``importlib.import_module``), every
other module goes through it, and ``import spikenav`` plus the CLI's parser load none of them.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "spikenav"

#: library -> the modules that import it
ONE_PLACE = {
    "mujoco": ["worlds/mujoco/engine.py"],
    "brian2": ["swp/brian2_backend.py"],
    "rosbags": ["formats/bags/rosbags_io.py"],
    "distributed": ["sweep/scheduler.py"],
    "foxglove": ["formats/foxglove/sdk.py"],
    "playwright": [],  # the browser tests' only
    # Two on purpose: the registration hook touches only Gymnasium's registry (Gymnasium's own
    # plugin pattern, run when gymnasium is imported), and the environment subclasses gymnasium.Env.
    "gymnasium": ["gym/env.py", "gym/registration.py"],
}


def _importers(library: str) -> list[str]:
    statement = re.compile(
        rf"^\s*(import {library}(\.|\s|$)|from {library}(\.| import))|import_module\(f?[\"']{library}\b", re.M
    )
    return sorted(str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if statement.search(p.read_text()))


@pytest.mark.parametrize("library", sorted(ONE_PLACE))
def test_each_library_is_imported_in_its_one_place(library):
    assert _importers(library) == ONE_PLACE[library]


def test_import_spikenav_and_the_cli_load_none_of_them():
    code = (
        "import sys\n"
        "import spikenav\n"
        "from spikenav.cli.main import build_parser\n"
        "build_parser()\n"
        "import spikenav.formats.foxglove, spikenav.formats.bags, spikenav.sweep, spikenav.swp, spikenav.gym\n"
        f"print(sorted(m for m in {sorted(ONE_PLACE)!r} if m in sys.modules))\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(SRC), os.environ.get("PYTHONPATH")]))}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.strip() == "[]"
