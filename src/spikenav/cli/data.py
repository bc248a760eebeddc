"""``spikenav data fetch`` and ``spikenav data status``: the authors' released data for every user.

``fetch`` downloads the release files the project uses (see :mod:`spikenav.formats.authors.data`) from the
public repository at the pinned commit, checks each against its sha256 and stores them in the
user cache. ``status`` says where each item would be read from (fetched, or ``../shared``).
"""

from __future__ import annotations

import sys

from spikenav.cli.main import print_json, sub_commands
from spikenav.cli.progress import progress_bar
from spikenav.core.limits import argparse_float


def _groups(text: str) -> list[str]:
    import argparse

    from spikenav.formats.authors.data import GROUPS

    out = [g.strip().rstrip("/") for g in text.split(",") if g.strip()]
    bad = [g for g in out if g not in GROUPS]
    if not out or bad:
        raise argparse.ArgumentTypeError(f"groups are {', '.join(GROUPS)}; got {text!r}")
    return out


def register(sub) -> None:
    """Add the `spikenav data` parser and its `fetch` and `status` sub-commands to `sub`."""
    p = sub.add_parser(
        "data",
        help="fetch the authors' released robot data, or show where it is",
        description="The authors' released data (bainro/jackal_melodic at a pinned commit).",
    )
    ds = sub_commands(p)
    f = ds.add_parser(
        "fetch",
        help="download the release files (sha256-checked) into the user cache",
        description="Download the release files the project uses, check each against its sha256 and "
        "store them in the user cache (SPIKENAV_DATA or pooch's OS cache; --dir). Files "
        "already there are not downloaded again. Groups: network (fixed_wgts.pkl, "
        "chkpt.pkl), adaptive (adaptive/), routes (pathanalysis/paths/*.txt), "
        "checkpoints (wps/), paths (pathanalysis/*_pths.pkl). Commands read fetched "
        "files from SPIKENAV_DATA or the OS cache: with --dir, set SPIKENAV_DATA to it.",
    )
    f.add_argument("--dir", metavar="DIR", help="store the files in DIR (default: SPIKENAV_DATA or the OS cache)")
    f.add_argument(
        "--base-url",
        metavar="URL",
        help="replaces https://raw.githubusercontent.com/bainro/jackal_melodic/<commit> before each path",
    )
    f.add_argument("--only", type=_groups, metavar="GROUP,...", help="fetch only these groups (default: all)")
    f.add_argument(
        "--timeout",
        type=argparse_float(0.001, 3600.0),
        default=30.0,
        metavar="S",
        help="seconds to wait for the server on each step, at most 3600 (default 30); each file must also "
        "arrive within S + size / 16 kB/s",
    )
    f.add_argument("--json", action="store_true", help="print what was fetched as JSON")
    f.set_defaults(func=run_fetch)
    s = ds.add_parser(
        "status",
        help="where each item of the authors' data is read from",
        description="Each item of the authors' data and its source: fetched (user cache) or shared "
        "(../shared/data/aldrich), or missing.",
    )
    s.add_argument("--dir", metavar="DIR", help="the fetched data's folder (default: SPIKENAV_DATA or the OS cache)")
    s.add_argument("--json", action="store_true", help="print as JSON")
    s.set_defaults(func=run_status)


def run_fetch(args) -> int:
    """Run `spikenav data fetch`: download the missing release files into the cache; returns 0.

    Raises
    ------
    UsageError
        If ``--timeout`` is not positive.
    SpikenavError
        If the release repository cannot be reached.
    """
    from spikenav.formats.authors.data import DataUnreachableError, fetch, load_registry

    if not args.timeout > 0:
        from spikenav.cli.main import UsageError

        raise UsageError("--timeout must be > 0 seconds")
    entries = load_registry().select(args.only)
    total = sum(e.size for e in entries)
    with progress_bar("fetching the authors' data (bytes)", total, enabled=not args.json) as update:
        try:
            res = fetch(args.only, args.dir, args.base_url, timeout=args.timeout, advance=lambda n: update(advance=n))
        except DataUnreachableError as exc:
            from spikenav.core.errors import SpikenavError

            raise SpikenavError(
                f"the authors' data could not be fetched: {exc}; fetch it later with `spikenav data fetch`"
            ) from None
    doc = {
        "dir": str(res.root),
        "files": len(entries),
        "downloaded": len(res.downloaded),
        "already_there": len(res.present),
        "bytes_downloaded": res.bytes_downloaded,
        "groups": sorted({e.group for e in entries}),
    }
    if args.json:
        print_json(doc)
    else:
        print(
            f"{doc['files']} files of the authors' data in {res.root}: {doc['downloaded']} downloaded "
            f"({res.bytes_downloaded / 1e6:.1f} MB), {doc['already_there']} already there (sha256 checked)"
        )
    return 0


def run_status(args) -> int:
    """Run `spikenav data status`: print where each data item is read from; returns 0."""
    from spikenav.formats.authors.data import ITEMS, data_home, locate

    rows = {}
    for item in ITEMS:
        loc = locate(item, args.dir)
        rows[item] = {"path": str(loc.path), "source": loc.source} if loc else {"path": None, "source": "missing"}
    if args.json:
        print_json({"fetched_dir": str(data_home(args.dir)), "items": rows})
        return 0
    print(f"fetched data folder: {data_home(args.dir)}")
    for item, r in rows.items():
        print(f"  {item:12s} {r['source']:8s} {r['path'] or '(spikenav data fetch)'}")
    if any(r["source"] == "missing" for r in rows.values()):
        print("missing items: run `spikenav data fetch` (needs the network)", file=sys.stderr)
    return 0
