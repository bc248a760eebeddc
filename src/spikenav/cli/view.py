"""``spikenav view``: a self-contained HTML page to click routes on a model or training run."""

from __future__ import annotations

import sys
from pathlib import Path

from spikenav._util.outpolicy import Declaration, Output, has_marker
from spikenav.cli.main import finish_parser, int_in_range, print_json


def register(sub) -> None:
    """Add the `spikenav view` parser to `sub`."""
    p = sub.add_parser(
        "view",
        help="write (and optionally serve) a clickable map page",
        description="Write one self-contained HTML page showing the map of a model file or a training "
        "run: edges coloured by the learned cost of the layers you pick, click a start and a "
        "goal and the Spiking Wavefront Planner runs in the page (the same path, cost and "
        "length as `spikenav plan`), with the wave animated; a learned/true toggle and, "
        "for a training run, a slider over the trials.",
    )
    p.add_argument("source", metavar="RUN|MODEL", help="training run directory or model file (.npz)")
    p.add_argument(
        "-o",
        "--out",
        default=None,
        metavar="PAGE.html",
        help="page to write (default: view.html in RUN, or MODEL with .html)",
    )
    p.add_argument("--serve", action="store_true", help="serve the page on http://127.0.0.1:PORT/ until Ctrl-C")
    p.add_argument("--port", type=int_in_range(0, 65535), default=8765, help="port for --serve (0: any free port)")
    p.add_argument(
        "--checkpoints",
        type=int_in_range(1, 1000),
        default=None,
        metavar="N",
        help="checkpoints on the trial slider of a run (default 24)",
    )
    finish_parser(p, run, declared)


def page_path(args) -> Path:
    """-o, or view.html in RUN, or MODEL with .html."""
    source = Path(args.source)
    if args.out is not None:
        return Path(args.out)
    return source / "view.html" if source.is_dir() else source.with_suffix(".html")


def declared(args) -> Declaration:
    """Reads the model or every file of the run; writes the page (a default name: only over a page of ours)."""
    from spikenav.viewer import GENERATOR

    return Declaration(
        [args.source], [Output(page_path(args), "-o", named=args.out is not None, owned=has_marker(GENERATOR.encode()))]
    )


def run(args) -> int:
    """Run `spikenav view`; returns the exit code."""
    from spikenav.viewer import MAX_CHECKPOINTS, ViewError, serve, write_page

    source = Path(args.source)
    out = page_path(args)
    if out.exists() and out.is_dir():
        raise ViewError(f"-o {out} is a directory; give a file name such as {out / 'view.html'}")
    page = write_page(source, out, args.checkpoints or MAX_CHECKPOINTS)
    if args.json and not args.serve:
        print_json({"page": str(page), "bytes": page.stat().st_size})
        return 0
    print(f"page: {page}", flush=True)
    if args.serve:

        def ready(url):
            print(f"serving {url} (Ctrl-C to stop)", flush=True)

        serve(page, args.port, on_ready=ready)
        print("stopped", file=sys.stderr)
    return 0
