"""One self-contained HTML report: title, settings, table of contents, sections, tables, figures.

No external resources: matplotlib figures are inlined as SVG (vector, text as text, ids made
unique per figure), PNG/GIF bytes as base64 data URIs, the CSS inline, and the only script is
the report's own wave player (:mod:`.wave`). Every piece of text is escaped with
:func:`html.escape`. :meth:`Report.write` writes atomically.

>>> r = Report("Table I", settings={"network": "fixed_wgts.pkl"})
>>> r.add_section("Table I")
'table-i'
>>> r.add_table("Table I", [{"planner": "SWP", "ours": 46.6, "paper": 46.6}]) is r
True
>>> "<table" in r.to_html() and 'href="#table-i"' in r.to_html()
True
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from spikenav._util.atomic import write_text_atomic
from spikenav.core.errors import SpikenavError

_CSS = """
*{box-sizing:border-box}
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0;color:#222;line-height:1.45}
main{max-width:1100px;margin:0 auto;padding:1em 1.2em 3em}
h1{font-size:1.6em;margin:.4em 0}h2{font-size:1.3em;margin-top:2em;border-bottom:2px solid #ddd;padding-bottom:.15em}
h3{font-size:1.08em;margin-top:1.4em}
nav.toc{background:#f6f7f9;border:1px solid #e2e4e8;border-radius:4px;padding:.5em 1em;margin:1em 0}
nav.toc ol{margin:.2em 0;padding-left:1.4em}nav.toc li{margin:.1em 0}
.tablewrap{overflow-x:auto;max-width:100%;margin:.8em 0}
table{border-collapse:collapse;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right;vertical-align:top}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}
caption{caption-side:top;text-align:left;font-weight:600;padding:.3em 0}
figure{margin:1.2em 0}figcaption{font-size:.9em;color:#444;max-width:900px}
figure svg,figure img{max-width:100%;height:auto;display:block}
.settings td{text-align:left}.note{color:#555;font-size:.9em;white-space:pre-wrap}
.meta{background:#f4f8fb;border-left:4px solid #5b8db8;padding:.4em .8em;font-size:.9em;margin:.6em 0}
.meta b{font-weight:600}
.wave-controls{display:flex;flex-wrap:wrap;align-items:center;gap:.6em;font-size:.9em;margin:.3em 0}
.wave-controls input[type=range]{flex:1 1 200px}
"""


class ReportError(SpikenavError, ValueError):
    """A figure is not PNG/GIF data or a matplotlib figure, or a table is malformed."""


def sniff_image(data: bytes) -> str:
    """MIME type of PNG or GIF bytes (raises :class:`ReportError` otherwise)."""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return "image/png"
    if data[:6] in (b"GIF87a", b"GIF89a"):
        return "image/gif"
    raise ReportError("a report figure must be PNG or GIF data or a matplotlib figure")


def data_uri(data: bytes) -> str:
    """Return ``data`` as a base64 ``data:`` URI with its sniffed image MIME type."""
    return f"data:{sniff_image(data)};base64,{base64.b64encode(data).decode('ascii')}"


def format_p(p: Any) -> str:
    """A p-value: ``< 1e-300`` when it underflows (0 or below 1e-300), 2 significant digits otherwise."""
    if p is None:
        return "\u2014"
    p = float(p)
    if not math.isfinite(p):
        return str(p)
    if p < 1e-300:
        return "< 1e-300"
    if p < 1e-3:
        return f"{p:.1e}"
    return f"{p:.3f}"


class PValue(float):
    """A float shown with :func:`format_p` in tables."""


def format_value(v: Any, digits: int = 2) -> str:
    """Cell text: floats rounded to ``digits``, None as an em dash, lists joined, p-values by :func:`format_p`."""
    if v is None:
        return "\u2014"
    if isinstance(v, PValue):
        return format_p(v)
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        if v != 0 and abs(v) < 10 ** (-digits):
            return f"{v:.{digits}e}"
        return f"{v:.{digits}f}"
    if isinstance(v, (list, tuple)):
        return ", ".join(format_value(x, digits) for x in v)
    if isinstance(v, Mapping):
        return "; ".join(f"{k}: {format_value(x, digits)}" for k, x in v.items())
    return str(v)


def render_table(
    rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None, caption: str | None = None, digits: int = 2
) -> str:
    """An escaped HTML ``<table>`` (in a horizontally scrolling box) from dict rows.

    Parameters
    ----------
    rows : sequence of mappings
        One mapping of column -> value per row.
    columns : sequence of str, optional
        The columns in order (default: every key, in the order first seen).
    caption : str, optional
    digits : int
        Decimals of floats (p-values, :class:`PValue`, keep their own format).

    Returns
    -------
    str
        The HTML, every value escaped; None is shown as an em dash.

    Raises
    ------
    ReportError
        If a row is not a mapping.

    Examples
    --------
    >>> from spikenav.report import render_table
    >>> html = render_table([{"planner": "SWP", "cost": 19.364}, {"planner": "A*", "cost": None}])
    >>> "<td>19.36</td>" in html and "\u2014" in html
    True
    """
    if columns is None:
        columns = []
        for r in rows:
            for k in r:
                if k not in columns:
                    columns.append(k)
    out = ['<div class="tablewrap"><table>']
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{html.escape(str(c))}</th>" for c in columns) + "</tr></thead><tbody>")
    for r in rows:
        if not isinstance(r, Mapping):
            raise ReportError("table rows must be mappings of column -> value")
        out.append(
            "<tr>" + "".join(f"<td>{html.escape(format_value(r.get(c), digits))}</td>" for c in columns) + "</tr>"
        )
    out.append("</tbody></table></div>")
    return "".join(out)


def slug(text: str) -> str:
    """Return an anchor id of ``text``: lower-case letter and digit runs joined by ``-`` (else ``section``)."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"


_ID = re.compile(r'\bid="([^"]+)"')


def unique_svg_ids(svg: str, prefix: str) -> str:
    """Prefix every id in an SVG and every reference to it (``#id``, ``url(#id)``)."""
    ids = set(_ID.findall(svg))
    if not ids:
        return svg
    svg = _ID.sub(lambda m: f'id="{prefix}{m.group(1)}"', svg)
    return re.sub(r"#([A-Za-z_][\w.-]*)", lambda m: f"#{prefix}{m.group(1)}" if m.group(1) in ids else m.group(0), svg)


class Report:
    """Build a report section by section, then :meth:`write` it.

    One self-contained HTML file: settings, tables and figures embedded (no network), written
    atomically.

    Parameters
    ----------
    title : str
    settings : mapping, optional
        Shown as a two-column table at the top (command, files, options, ...).
    figdir : path, optional
        Also write every matplotlib figure there as a standalone SVG file (``figNN_<caption>.svg``).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from spikenav.report import Report
    >>> report = Report("Table II", settings={"map": "a 3 x 3 grid"})
    >>> report.add_section("Planners")
    'planners'
    >>> _ = report.add_table("Means", [{"planner": "SWP", "normalized cost": 4.0}])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = report.write(Path(tmp) / "index.html")
    ...     "<td>4.00</td>" in path.read_text()
    True
    """

    def __init__(self, title: str, settings: Mapping[str, Any] | None = None, figdir: str | Path | None = None):
        self.figdir = Path(figdir) if figdir is not None else None
        self.title = str(title)
        self.settings = dict(settings or {})
        self._parts: list[str] = []
        self._toc: list[tuple[int, str, str]] = []
        self._ids: set[str] = set()
        self._n_fig = 0
        self._scripts: dict[str, str] = {}

    def _anchor(self, text: str) -> str:
        base = slug(text)
        a, k = base, 2
        while a in self._ids:
            a, k = f"{base}-{k}", k + 1
        self._ids.add(a)
        return a

    def add_section(self, text: str, level: int = 2) -> str:
        """A heading listed in the table of contents (level 2 or 3); returns its anchor."""
        a = self._anchor(text)
        self._toc.append((level, a, str(text)))
        self._parts.append(f'<h{level} id="{a}">{html.escape(str(text))}</h{level}>')
        return a

    def add_subsection(self, text: str) -> str:
        """Add a level-3 heading listed in the table of contents; return its anchor."""
        return self.add_section(text, level=3)

    def add_heading(self, text: str) -> Report:
        """Add a level-2 heading listed in the table of contents; return the report (chainable)."""
        self.add_section(text)
        return self

    def add_text(self, text: str, heading: str | None = None) -> Report:
        """Add an escaped paragraph of ``text``, after a new section ``heading`` if given; return the report."""
        if heading:
            self.add_section(heading)
        self._parts.append(f'<p class="note">{html.escape(str(text))}</p>')
        return self

    def add_meta(self, items: Mapping[str, Any]) -> Report:
        """A box of ``label: value`` lines (source, n, the paper's value, statistics)."""
        body = "<br>".join(
            f"<b>{html.escape(str(k))}:</b> {html.escape(format_value(v, 6))}"
            for k, v in items.items()
            if v is not None
        )
        self._parts.append(f'<div class="meta">{body}</div>')
        return self

    def add_table(
        self,
        caption: str,
        rows: Sequence[Mapping[str, Any]],
        columns: Sequence[str] | None = None,
        digits: int = 2,
        note: str | None = None,
    ) -> Report:
        """A table of dict rows (e.g. our numbers beside the published ones)."""
        self._parts.append(render_table(rows, columns, caption, digits))
        if note:
            self._parts.append(f'<p class="note">{html.escape(note)}</p>')
        return self

    def add_figure(self, caption: str, image, alt: str | None = None) -> Report:
        """Embed a figure: a matplotlib Figure (inline SVG), PNG/GIF bytes or a path to such a file."""
        self._n_fig += 1
        alt = html.escape(alt if alt is not None else caption, quote=True)
        if isinstance(image, (bytes, bytearray)):
            body = f'<img src="{data_uri(bytes(image))}" alt="{alt}">'
        elif isinstance(image, (str, Path)):
            body = f'<img src="{data_uri(Path(image).read_bytes())}" alt="{alt}">'
        elif hasattr(image, "savefig"):
            from spikenav.report.figures import svg_text

            raw = svg_text(image)
            self.save_svg(raw, caption)
            svg = unique_svg_ids(raw, f"f{self._n_fig}-")
            body = svg.replace("<svg ", f'<svg role="img" aria-label="{alt}" ', 1)
        else:
            raise ReportError("a report figure must be PNG or GIF data or a matplotlib figure")
        self._parts.append(
            f'<figure id="fig-{self._n_fig}">{body}<figcaption>{html.escape(caption)}</figcaption></figure>'
        )
        return self

    def save_svg(self, inline_svg: str, caption: str) -> None:
        """Write an inline SVG (from :func:`.figures.svg_text`) as a standalone file into ``figdir``."""
        if self.figdir is None:
            return
        standalone = inline_svg.replace(
            "<svg ", '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" ', 1
        )
        name = f"fig{self._n_fig:02d}_{slug(caption)[:40].rstrip('-')}.svg"
        write_text_atomic(self.figdir / name, '<?xml version="1.0" encoding="utf-8"?>\n' + standalone)

    def add_raw(self, markup: str, script_name: str | None = None, script: str | None = None) -> Report:
        """Trusted markup made by spikenav itself (the wave player), with an optional script added once."""
        self._parts.append(markup)
        if script_name and script:
            self._scripts.setdefault(script_name, script)
        return self

    def next_figure_id(self) -> int:
        """Return the next figure number (1, 2, ...)."""
        self._n_fig += 1
        return self._n_fig

    def _toc_html(self) -> str:
        if not self._toc:
            return ""
        out, level = ['<nav class="toc" aria-label="contents"><b>Contents</b><ol>'], 2
        for lv, a, text in self._toc:
            if lv > level:
                out.append("<ol>")
            elif lv < level:
                out.append("</li></ol></li>")
            elif len(out) > 1:
                out.append("</li>")
            level = lv
            out.append(f'<li><a href="#{a}">{html.escape(text)}</a>')
        out.append("</li>" + ("</ol></li>" if level == 3 else "") + "</ol></nav>")
        return "".join(out)

    def to_html(self) -> str:
        """Return the whole report as one self-contained HTML page (styles, contents, settings, parts, scripts)."""
        stamp = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
        head = (
            f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width,initial-scale=1"><link rel="icon" href="data:,">'
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body><main>"
            f'<h1>{html.escape(self.title)}</h1><p class="note">generated {stamp} by spikenav</p>'
        )
        settings = ""
        if self.settings:
            rows = "".join(
                f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(format_value(v, 6))}</td></tr>"
                for k, v in self.settings.items()
            )
            settings = f'<h2 id="settings">Settings</h2><div class="tablewrap"><table class="settings"><tbody>{rows}</tbody></table></div>'
        scripts = "".join(f"<script>{s}</script>" for s in self._scripts.values())
        return head + self._toc_html() + settings + "".join(self._parts) + "</main>" + scripts + "</body></html>\n"

    def write(self, path: str | Path) -> Path:
        """Write the HTML file atomically; returns its path."""
        path = Path(path)
        write_text_atomic(path, self.to_html())
        return path
