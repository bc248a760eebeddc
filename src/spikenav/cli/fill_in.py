"""``spikenav fill-in``: the authors' fill-in of never-learned delays (``fixwgts.py``) as its own step."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from spikenav._util.outpolicy import Declaration, Output, declare
from spikenav.cli.main import print_json

if TYPE_CHECKING:
    from spikenav.model import Model


def register(sub) -> None:
    """Add the `spikenav fill-in` parser to `sub`."""
    p = sub.add_parser(
        "fill-in",
        help="fill in the never-learned delays of a model as the authors did",
        description="For layers current, obstacle, slope and blocked and each waypoint: if exactly "
        "one incoming delay is above 1, the ones still at 1 are set to it; if several "
        "but not all, to their mean (the authors' fixwgts.py, which turned wps/wp_350.pkl "
        "into Table II's fixed_wgts.pkl).",
    )
    p.add_argument("model", help="model file (.npz) or an authors' network pickle (.pkl)")
    p.add_argument("-o", "--out", required=True, help="model file to write (.npz)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    declare(p, lambda args: Declaration([args.model], [Output(args.out, "-o")]))


def load_any(path) -> Model:
    """A model file, or an authors' network pickle (by its ``.pkl`` suffix)."""
    from spikenav.model import import_legacy, load_map

    return import_legacy(path) if Path(path).suffix.lower() == ".pkl" else load_map(path)


def run(args) -> int:
    """Run `spikenav fill-in`; returns the exit code."""
    from spikenav._util.outpath import check_output
    from spikenav.learning.fillin import fill_unlearned

    out = check_output(args.out, inputs=[args.model], kind="file", option="-o")
    filled, counts = fill_unlearned(load_any(args.model))
    path = filled.save(out)
    info: dict[str, Any] = {
        "model": str(path),
        "edges_changed": counts["edges"],
        "changed": {k: v for k, v in counts.items() if k != "edges"},
    }
    if args.json:
        print_json(info)
    else:
        print(
            f"wrote {path}: {info['edges_changed']} edges filled in ("
            + ", ".join(f"{k} {v}" for k, v in info["changed"].items())
            + ")"
        )
    return 0
