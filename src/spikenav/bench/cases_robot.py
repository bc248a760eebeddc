"""Benchmark cases of the robot and bags: ``learn-bag`` on an hour of simulated driving."""

from __future__ import annotations

import tempfile
from pathlib import Path

from spikenav.bench.cases import Context, case_result, skipped
from spikenav.bench.timing import measure
from spikenav.formats.bags import rosbags_io


def case_learn_bag(ctx: Context) -> dict:
    """``learn_from_bags`` (what ``spikenav learn-bag`` runs) on a ROS 1 bag of simulated driving.

    The bag is written by ``train --bag`` (the park, seed ``ctx.seed``); the figure is the bag's
    duration over the learning wall time (reading the bag with rosbags, the shared robot
    pipeline, planning and E-prop per trial, the model and the per-leg table written).
    """
    target = ">= 120x real time (bag duration / learning time) on an hour of driving"
    if not rosbags_io.rosbags_available():
        return skipped("learn-bag", target, "rosbags not installed (pip install spikenav[bags])")
    from spikenav.learning.agent import TrainConfig, train
    from spikenav.learning.bags import learn_from_bags
    from spikenav.runs.recording import Recording

    with tempfile.TemporaryDirectory(prefix="spikenav-bench-bag-") as tmp_name:
        tmp = Path(tmp_name)
        trials = 20 if ctx.quick else 110  # about 40 s of driving per trial in the park
        rec = Recording(bag=tmp / "drive.bag")
        train(tmp / "run", TrainConfig(trials=trials, seed=ctx.seed), record=rec)
        duration = float(rec.bag_info["duration_s"])
        n_msgs = sum(rec.bag_info["messages"].values())
        k = [0]

        def learn():
            k[0] += 1
            return learn_from_bags([tmp / "drive.bag"], tmp / "run" / "start_model.npz", tmp / f"m{k[0]}.npz")

        st = measure(learn, repeats=1 if ctx.quick else 3, warmup=1)
    speed = duration / st.median
    notes = [
        f"spikenav.learning.bags.learn_from_bags on a ROS 1 bag from train --trials {trials} --seed {ctx.seed} --bag: "
        f"{duration / 3600:.2f} h of driving, {n_msgs} messages, {trials} trials",
        f"{speed:.0f}x real time",
    ]
    met = bool(speed >= 120.0) if duration >= 3600.0 else None
    if duration < 3600.0:
        notes.append("less than an hour of driving (--quick): target not assessed")
    return case_result(
        "learn-bag", st, {}, None, target, met, notes, realtime_factor=speed, bag_duration_s=duration, messages=n_msgs
    )
