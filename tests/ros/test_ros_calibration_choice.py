"""Which calibration ``ros run`` uses before driving (no ROS needed: the choice only)."""

from __future__ import annotations

import json

import pytest

from spikenav.learning.agent import RunError
from spikenav.ros.ros1.node import NodeOptions, chosen_calibration
from spikenav.ros.ros1.topics import load_topics
from spikenav.worlds.park.calibration import RELEASE_BANDS, release_calibration


def _opts(**kw):
    return NodeOptions(model="m.npz", out="run", topics=load_topics(None), **kw)


def test_release_bands_span_one_to_ten():
    for name, cal in release_calibration().items():
        lo, hi = RELEASE_BANDS[name]
        assert cal.to_cost(lo) == pytest.approx(1.0) and cal.to_cost(hi) == pytest.approx(10.0)


def test_the_choice(tmp_path):
    assert chosen_calibration(_opts())[1] == "release bands"  # the paper's robot
    assert chosen_calibration(_opts(calibration="release", topics_file="t.toml"))[1] == "release bands"
    assert chosen_calibration(_opts(topics_file="t.toml")) == (None, "calibration drives")  # another robot
    assert chosen_calibration(_opts(calibration_drives=5)) == (None, "calibration drives")  # asked for
    saved = {k: {"mean": 1.0 + i, "sd": 0.5, "n_sd": 2.0} for i, k in enumerate(("current", "obstacle", "slope"))}
    (tmp_path / "config.json").write_text(json.dumps({"calibration": saved}))
    cal, src = chosen_calibration(_opts(calibration=str(tmp_path)))
    assert src == str(tmp_path) and {k: v.to_dict() for k, v in cal.items()} == saved
    with pytest.raises(RunError, match="does not exist"):
        chosen_calibration(_opts(calibration=str(tmp_path / "nothing.json")))
