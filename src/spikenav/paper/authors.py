"""The paper's results recomputed from the authors' released robot data, for the demo report.

Runs only when the data is present (see :mod:`spikenav.formats.authors.data`): Table II with the paper's
settings (SWP legacy readout, the released A* and Naive), Table I from the route logs driven
by all three planners, and the Fig. 5 adaptation route on the three released networks.
"""

from __future__ import annotations

import warnings
from pathlib import Path


def reproduce_all(aldrich: Path | None = None, rrt_seeds: int = 3) -> dict:
    """``{"table2": rows, "table1": rows, "adaptation": {...}, "model": Model, "sources": {...}}``.

    With ``aldrich`` a folder in the ``../shared/data/aldrich`` layout is used; by default each
    item is located with :func:`spikenav.formats.authors.data.locate` (fetched first, then ``../shared``), and
    ``sources`` says which (``{item: {"path", "source"}}``). Per-pair arrays are kept.
    """
    from spikenav.formats.authors.data import Located, locate
    from spikenav.model import import_legacy
    from spikenav.paper.adaptation_authors import adaptation
    from spikenav.paper.table1_authors import reproduce_table1
    from spikenav.paper.table2_authors import run_table2

    if aldrich is not None:
        aldrich = Path(aldrich)
        found = {
            k: Located(aldrich / rel, "given")
            for k, rel in (
                ("network", "fixed_wgts.pkl"),
                ("chkpt", "chkpt.pkl"),
                ("adaptive", "adaptive"),
                ("routes", "routes"),
            )
            if (aldrich / rel).exists()
        }
    else:
        found = {k: loc for k in ("network", "chkpt", "adaptive", "routes") if (loc := locate(k)) is not None}
    if "network" not in found:
        from spikenav.formats.authors.data import DataError

        raise DataError("the authors' learned network fixed_wgts.pkl is not here; run `spikenav data fetch`")
    model = import_legacy(found["network"].path)
    out = {
        "model": model,
        "sources": {k: {"path": str(v.path), "source": v.source} for k, v in found.items()},
        "table2": run_table2(model, readout="legacy", rrt_seeds=rrt_seeds),
    }
    if "routes" in found:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # unusable logs are listed in _meta.skipped
            out["table1"] = reproduce_table1(model, found["routes"].path)
    if "chkpt" in found and "adaptive" in found:
        nets = [found["chkpt"].path, found["adaptive"].path / "trial1.pkl", found["adaptive"].path / "trial2.pkl"]
        if all(p.is_file() for p in nets):
            out["adaptation"] = adaptation(nets)
    return out
