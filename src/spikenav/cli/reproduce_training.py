"""``spikenav reproduce training``: the authors' schedule recovered from ``wps/`` and each rule checked on it."""

from __future__ import annotations

import sys
from pathlib import Path

from spikenav.cli.main import print_json
from spikenav.cli.progress import progress_bar
from spikenav.core.errors import SpikenavError


def add_parser(rs, default_note: str, located) -> None:
    """Add ``training`` to ``rs``; ``located(value, item, flag)`` finds the authors' data item."""
    tr = rs.add_parser(
        "training",
        help="recover the authors' training schedule from wps/ and check each E-prop rule",
        description="Read the per-trial snapshots wp_N.pkl, recover each trial's driven chain, reached "
        "waypoints and timeouts, and check with the network before each trial which E-prop "
        "rule explains the change; check the fill-in of the last snapshot against "
        "fixed_wgts.pkl and chkpt.pkl, and the first trials against log.txt.",
    )
    tr.add_argument("--checkpoints", metavar="DIR", help=f"folder of wp_N.pkl snapshots ({default_note})")
    tr.add_argument("--network", metavar="PKL", help="fixed_wgts.pkl to compare the fill-in with (default: beside DIR)")
    tr.add_argument("--chkpt", metavar="PKL", help="chkpt.pkl to compare (default: beside DIR)")
    tr.add_argument("--log", metavar="TXT", help="the authors' log.txt (default: beside DIR)")
    tr.add_argument(
        "--eprop-rule",
        choices=("driven", "incoming", "text"),
        default="driven",
        help="the rule whose unexplained transitions are listed (default driven; all are counted)",
    )
    tr.add_argument("--json", action="store_true", help="print every number as JSON")
    tr.set_defaults(func=run, locate=located)


def _beside(value, folder: Path, name: str) -> Path | None:
    if value:
        return Path(value)
    p = folder.parent / name
    return p if p.is_file() else None


def run(args) -> int:
    """Run `spikenav reproduce training`; returns the exit code."""
    from spikenav.learning.schedule import snapshot_files
    from spikenav.model import import_legacy
    from spikenav.paper.training_authors import check_fill_in, check_schedule, match_log, read_log

    folder = Path(args.locate(args.checkpoints, "checkpoints", "--checkpoints"))
    n_files = len(snapshot_files(folder))  # not a schedule folder: one line, before any work
    with progress_bar("reading snapshots", n_files, enabled=not args.json) as update:
        res = check_schedule(folder, on_trial=lambda n: update())
    models = res.pop("models")
    res.pop("recovered")
    problems = list(res["problems"])
    if models:
        refs = {}
        for key, name, value in (("fixed", "fixed_wgts.pkl", args.network), ("chkpt", "chkpt.pkl", args.chkpt)):
            p = _beside(value, folder, name)
            if p is not None:
                try:
                    refs[key] = import_legacy(p)
                except SpikenavError as exc:
                    problems.append(str(exc))
        res["fill_in"] = {
            "snapshot": max(models),
            **check_fill_in(models[max(models)], refs.get("fixed"), refs.get("chkpt")),
        }
    log = _beside(args.log, folder, "log.txt")
    if log is not None:
        try:
            res["log"] = match_log(res["trials"], read_log(log))
        except (OSError, ValueError, SyntaxError) as exc:
            problems.append(f"{log}: not the authors' log of planned paths ({exc})")
    res["problems"] = problems
    if args.json:
        print_json(res)
    else:
        _print(res, args.eprop_rule)
    if problems:
        more = f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""
        raise SpikenavError(problems[0] + more)
    return 0


def _print(res: dict, rule: str) -> None:
    n = res["transitions"]
    print(
        f"{res['snapshots']} snapshots, {n} transitions, {res['timeouts']} timed-out trials; "
        f"the SWP on the network before plans the driven chain in {res['same_path']}"
    )
    for r, k in res["explained"].items():
        print(f"rule {r}: explains {k} of {n} transitions")
    bad = res["unexplained"].get(rule, [])
    if bad:
        print(f"not explained by {rule}:")
        for u in bad[:20]:
            print(f"  wp_{u['snapshot']}: {u['why']}")
        if len(bad) > 20:
            print(f"  ... and {len(bad) - 20} more (--json lists them all)")
    fi = res.get("fill_in")
    if fi:
        c = fi["changed"]
        print(
            f"fill-in of wp_{fi['snapshot']}: {c['edges']} edges change ("
            + ", ".join(f"{k} {v}" for k, v in c.items() if k != "edges")
            + ")"
            + "".join(
                f"; {name} {'equal' if d['equal'] else 'differs by ' + format(d['max_abs_difference'], '.3g')}"
                for name, d in fi.items()
                if name in ("fixed_wgts", "chkpt")
            )
        )
    lg = res.get("log")
    if lg:
        print(f"log.txt: {lg['matched']} of {lg['log_trials']} trials match the recovered chains")
    for p in res["problems"]:
        print(f"problem: {p}", file=sys.stderr)
