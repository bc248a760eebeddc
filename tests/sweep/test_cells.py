"""A cell is the same computation as doing it by hand: train, then evaluate with its settings."""

from __future__ import annotations

import numpy as np
import pytest

from spikenav.learning import eprop
from spikenav.sweep.cells import clean, run_cell, train_config


def test_cell_equals_training_and_table2_by_hand(tmp_path):
    from spikenav.learning.agent import train
    from spikenav.model import load
    from spikenav.paper.evaluation import evaluate_pairs

    params = {
        "grid": 5,
        "trials": 3,
        "seed": 7,
        "tau": 12.0,
        "delta": 0.8,
        "delay_resolution": 10,
        "layers": ["current", "blocked"],
        "planners": ["swp", "naive"],
    }
    got = run_cell(params, ["table2"], {"routes": 1, "min_grid_distance": 2})
    config = train_config(params)
    assert (config.tau, config.delta, config.seed, config.trials) == (12.0, 0.8, 7, 3)
    assert config.world_overrides["rows"] == config.world_overrides["cols"] == 5
    summary = train(tmp_path / "run", config)
    rows = evaluate_pairs(
        load(tmp_path / "run" / "model.npz"),
        planners=["swp", "naive"],
        layers=["current", "blocked"],
        delay_resolution=10,
        keep_per_pair=False,
    )
    assert got["table2"] == clean(rows)
    assert (
        got["table2"]["_meta"]["layers"] == ["current", "blocked"] and got["table2"]["_meta"]["delay_resolution"] == 10
    )
    assert got["training"]["mse_truth_last"] == pytest.approx(summary.mse_truth_last, rel=0, abs=0)


def test_defaults_are_the_training_defaults():
    config = train_config({"seed": 1})
    assert (config.tau, config.delta, config.trials, config.world_overrides) == (eprop.TAU, eprop.DELTA, 20, {})


def test_clean_makes_plain_json():
    out = clean(
        {
            "a": np.float64("nan"),
            "b": (np.int64(3), np.inf),
            "seconds": 1.0,
            "c": {"per_pair": [1], "d": np.bool_(True)},
        }
    )
    assert out == {"a": None, "b": [3, None], "c": {"d": True}}
