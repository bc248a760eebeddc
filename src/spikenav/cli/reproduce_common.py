"""What every ``spikenav reproduce`` sub-command shares: locating the authors' data, the
``--json/--figures/--report`` options, the figure and report collector, and the plain-text table.
"""

from __future__ import annotations

import sys
from pathlib import Path

from spikenav._util.outpolicy import Declaration, Output, declare
from spikenav.core.errors import SpikenavError

DEFAULT_NOTE = "default: the authors' data, fetched (spikenav data fetch) or in ../shared"


def located(value, item: str, flag: str, sub: str = "") -> str:
    """The given path, or the authors' data item (fetched first, then ../shared)."""
    if value:
        return value
    from spikenav.formats.authors.data import locate

    loc = locate(item)
    if loc is None:
        raise SpikenavError(f"give {flag}, or run `spikenav data fetch` to get the authors' data")
    return str(loc.path / sub) if sub else str(loc.path)


def add_outputs(p) -> None:
    """The options every sub-command has: --json, --figures DIR, --report DIR."""
    p.add_argument("--json", action="store_true", help="print every number as JSON")
    p.add_argument("--figures", metavar="DIR", help="write the figures (PNG/GIF) into DIR")
    p.add_argument("--report", metavar="DIR", help="write a self-contained HTML report DIR/<command>.html")
    declare(p, declared)


def _inputs(args) -> list:
    """The networks, route logs and checkpoints a sub-command reads (None where not given)."""
    return [
        *(getattr(args, k, None) for k in ("network", "routes", "checkpoints", "before")),
        *(getattr(args, "after", None) or []),
    ]


def declared(args) -> Declaration:
    """Reads the networks, route logs and checkpoints given; writes into --figures and --report."""
    inputs = _inputs(args)
    outputs = [
        Output(getattr(args, o), f"--{o}", kind="dir", owned=lambda d: True)
        for o in ("figures", "report")
        if getattr(args, o, None)
    ]
    return Declaration(inputs, outputs)


# ---------------------------------------------------------------------- plumbing
def check_outputs(args) -> None:
    """Refuse --figures/--report that are inputs or not folders, before any work (spikenav._util.outpath)."""
    from spikenav._util.outpath import check_output

    inputs = _inputs(args)
    for option in ("figures", "report"):
        if getattr(args, option, None):
            check_output(getattr(args, option), inputs=inputs, kind="dir", option=f"--{option}")


class Outputs:
    """Collects figures into --figures DIR and an HTML report for --report DIR."""

    def __init__(self, args, name: str, title: str, settings: dict):
        from spikenav.report.html import Report

        self.name, self.args = name, args
        self.fig_dir = Path(args.figures) if args.figures else None
        self.report = Report(title, settings) if args.report else None
        self.written: list[str] = []

    @property
    def wanted(self) -> bool:
        """Whether any figure is wanted (``--figures`` or ``--report`` given)."""
        return self.fig_dir is not None or self.report is not None

    def figure(self, filename: str, fig, caption: str) -> None:
        """Add the matplotlib figure ``fig`` as PNG ``filename`` with ``caption``."""
        from spikenav.report.figures import png_bytes

        data = png_bytes(fig)
        self.image(filename, data, caption)

    def image(self, filename: str, data: bytes, caption: str) -> None:
        """Write PNG ``data`` as ``filename`` into the figures folder and/or add it to the report with ``caption``."""
        from spikenav._util.atomic import write_bytes_atomic

        if self.fig_dir is not None:
            write_bytes_atomic(self.fig_dir / filename, data)
            self.written.append(str(self.fig_dir / filename))
        if self.report is not None:
            self.report.add_figure(caption, data)

    def gif(self, filename: str, make) -> None:
        """Add the GIF that ``make(path)`` writes (and returns the path of) as ``filename``."""
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            path = make(Path(tmp) / filename)
            self.image(filename, Path(path).read_bytes(), "spike wave (first-spike times) and the read-out path")

    def finish(self) -> list[str]:
        """Write the report (with ``--report``) and print each written file unless ``--json``; returns the written paths."""
        if self.report is not None:
            path = self.report.write(Path(self.args.report) / f"{self.name}.html")
            self.written.append(str(path))
        if self.written and not self.args.json:
            for w in self.written:
                print(f"wrote {w}")
        return self.written


def warnings_to_stderr(caught, command: str) -> None:
    """Print each caught warning as one ``spikenav reproduce COMMAND: warning:`` line on stderr."""
    for w in caught:
        print(f"spikenav reproduce {command}: warning: {w.message}", file=sys.stderr)


def fmt(v, digits=2) -> str:
    """``v`` as table text with ``digits`` decimals (see :func:`spikenav.report.html.format_value`)."""
    from spikenav.report.html import format_value

    return format_value(v, digits)


def load_network(path):
    """The model of the authors' network pickle at ``path``.

    Raises
    ------
    SpikenavError
        If ``path`` is not a file.
    """
    from spikenav.model import import_legacy

    if not Path(path).is_file():
        raise SpikenavError(f"network pickle {path} does not exist")
    return import_legacy(path)


def print_rows(rows: list[dict]) -> None:
    """Print ``rows`` (dicts with the same keys) as an aligned plain-text table, the first column left-aligned."""
    cols = list(rows[0])
    text = [[fmt(r.get(c), 3 if c.startswith("p ") else 2).replace("\u2014", "-") for c in cols] for r in rows]
    width = [max(len(c), *(len(t[k]) for t in text)) for k, c in enumerate(cols)]
    print("  ".join(c.ljust(width[k]) if k == 0 else c.rjust(width[k]) for k, c in enumerate(cols)))
    for t in text:
        print("  ".join(v.ljust(width[k]) if k == 0 else v.rjust(width[k]) for k, v in enumerate(t)))
