"""Learning curve (Fig. 4): error of the map after each trial against the final map and the truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spikenav.core.layers import STANDARD_LAYERS, rescale
from spikenav.model import load


def learning_curve(run: str | Path) -> dict:
    """Per trial: MSE of the combined (rescaled) map against the final model's, and against truth.

    The paper's Fig. 4 compares the delays after each step with the final learned ones; we use
    the combined map of current+obstacle+slope+blocked (what the planner sees). ``mse_truth``
    is the mean over layers of the per-edge squared error of the raw layers against the
    world's expected costs (as stored per trial by ``train``).
    """
    from spikenav.runs.folder import latest_checkpoint, load_truth

    run = Path(run)
    ck = latest_checkpoint(run)
    if ck is None:
        return {"trials": [], "mse_final": [], "mse_truth": [], "mse_truth_combined": []}
    final = load(ck[1])
    final_map = final.layers.combine(STANDARD_LAYERS)
    truth = load_truth(run)
    truth_map = rescale(sum((truth[k] for k in STANDARD_LAYERS if k in truth), np.zeros(final.graph.n_edges)))
    trials, mse_final, mse_truth, mse_truth_combined = [0], [], [], []
    untrained = np.ones_like(final_map)
    mse_final.append(float(np.mean((untrained - final_map) ** 2)))
    mse_truth.append(float(np.mean([np.mean((1.0 - truth[k]) ** 2) for k in truth])))
    mse_truth_combined.append(float(np.mean((untrained - truth_map) ** 2)))
    for k in range(1, ck[0] + 1):
        p = run / "checkpoints" / f"trial_{k:04d}.npz"
        if not p.exists():
            continue
        m = load(p)
        cmb = m.layers.combine(STANDARD_LAYERS)
        trials.append(k)
        mse_final.append(float(np.mean((cmb - final_map) ** 2)))
        mse_truth.append(float(np.mean([np.mean((m.layers[n] - truth[n]) ** 2) for n in truth if n in m.layers])))
        mse_truth_combined.append(float(np.mean((cmb - truth_map) ** 2)))
    return {"trials": trials, "mse_final": mse_final, "mse_truth": mse_truth, "mse_truth_combined": mse_truth_combined}
