"""The paper's results recomputed from the authors' released robot data, for the demo report.

Runs only when the data is present (see :mod:`spikenav.data`): Table II with the paper's
settings (SWP legacy readout, the released A* and Naive), Table I from the route logs driven
by all three planners, and the Fig. 5 adaptation route on the three released networks.
"""

from __future__ import annotations

import warnings
from pathlib import Path


def reproduce_all(aldrich: Path, rrt_seeds: int = 5) -> dict:
    """``{"table2": rows, "table1": rows, "adaptation": {...}, "model": Model}`` (per-pair arrays kept)."""
    from ..io.legacy import import_legacy
    from ..reproduce.adaptation import adaptation
    from ..reproduce.table1 import reproduce_table1
    from ..reproduce.table2 import run_table2

    model = import_legacy(aldrich / "fixed_wgts.pkl")
    out = {"model": model, "table2": run_table2(model, readout="legacy", rrt_seeds=rrt_seeds)}
    if (aldrich / "routes").is_dir():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # unusable logs are listed in _meta.skipped
            out["table1"] = reproduce_table1(model, aldrich / "routes")
    nets = [aldrich / "chkpt.pkl", aldrich / "adaptive" / "trial1.pkl", aldrich / "adaptive" / "trial2.pkl"]
    if all(p.is_file() for p in nets):
        out["adaptation"] = adaptation(nets)
    return out
