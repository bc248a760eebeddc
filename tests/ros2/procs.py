"""spikenav commands as child processes (own process group, output to files, killed at teardown)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

SPIKENAV = [sys.executable, "-m", "spikenav.cli"]
#: The park's seed-0 calibration bands (an input of the node, so the tests need no calibration drives).
CALIBRATION = {
    "current": {"mean": 1.087083673762287, "n_sd": 2.0, "sd": 0.2865382209225746},
    "obstacle": {"mean": 0.24488787654494526, "n_sd": 2.0, "sd": 0.12244393827247263},
    "slope": {"mean": 0.06493328418669583, "n_sd": 2.0, "sd": 0.10033158320055797},
}


class Proc:
    def __init__(self, args, env: dict, cwd: Path, name: str):
        self.out, self.err = cwd / f"{name}.out", cwd / f"{name}.err"
        full = {**os.environ, **env, "PYTHONPATH": os.pathsep.join(sys.path)}
        with open(self.out, "wb") as o, open(self.err, "wb") as e:
            self.p = subprocess.Popen(
                SPIKENAV + [str(a) for a in args],
                env=full,
                cwd=cwd,
                stdin=subprocess.DEVNULL,
                stdout=o,
                stderr=e,
                start_new_session=True,
            )

    def wait(self, timeout: float) -> int:
        return self.p.wait(timeout)

    def stderr(self) -> str:
        return self.err.read_text(errors="replace")

    def json(self) -> dict:
        return json.loads(self.out.read_text())

    def stop(self) -> None:
        if self.p.poll() is None:
            os.killpg(self.p.pid, signal.SIGTERM)
            try:
                self.p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(10)


@pytest.fixture
def spawn(tmp_path):
    procs = []

    def start(args, env, name="proc"):
        p = Proc(args, env, tmp_path, name)
        procs.append(p)
        return p

    yield start
    for p in procs:
        p.stop()


def calibration_file(d: Path) -> Path:
    p = d / "calibration.json"
    p.write_text(json.dumps({"calibration": CALIBRATION}))
    return p
