"""One self-contained HTML report: title, settings, tables, figures as data URIs.

No external resources (no scripts, stylesheets, fonts or image links): figures are embedded
as base64 ``data:image/png`` / ``data:image/gif`` URIs, the CSS is inline. Every piece of text
is escaped with :func:`html.escape`. :meth:`Report.write` writes atomically.

>>> r = Report("Table I", settings={"network": "fixed_wgts.pkl"})
>>> r.add_table("Table I", [{"planner": "SWP", "ours": 46.6, "paper": 46.6}])
>>> "<table" in r.to_html()
True
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..errors import SpikenavError
from ..io.atomic import write_text_atomic

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:2em auto;max-width:1100px;color:#222;padding:0 1em}
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:1.6em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}
caption{caption-side:top;text-align:left;font-weight:600;padding:.3em 0}
figure{margin:1em 0}figcaption{font-size:.9em;color:#444;max-width:900px}
img{max-width:100%;height:auto;border:1px solid #eee}
.settings td{text-align:left}.note{color:#555;font-size:.9em;white-space:pre-wrap}
"""


class ReportError(SpikenavError, ValueError):
    """A figure is not PNG/GIF data, or a table is malformed."""


def sniff_image(data: bytes) -> str:
    """MIME type of PNG or GIF bytes (raises :class:`ReportError` otherwise)."""
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return "image/png"
    if data[:6] in (b"GIF87a", b"GIF89a"):
        return "image/gif"
    raise ReportError("a report figure must be PNG or GIF data")


def data_uri(data: bytes) -> str:
    return f"data:{sniff_image(data)};base64,{base64.b64encode(data).decode('ascii')}"


def format_value(v: Any, digits: int = 2) -> str:
    """Cell text: floats rounded to ``digits``, None as an em dash, lists joined."""
    if v is None:
        return "\u2014"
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


def render_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None, caption: str | None = None,
                 digits: int = 2) -> str:
    """An escaped HTML ``<table>`` from a list of dict rows (columns: the union, in first-seen order)."""
    if columns is None:
        columns = []
        for r in rows:
            for k in r:
                if k not in columns:
                    columns.append(k)
    out = ["<table>"]
    if caption:
        out.append(f"<caption>{html.escape(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{html.escape(str(c))}</th>" for c in columns) + "</tr></thead><tbody>")
    for r in rows:
        if not isinstance(r, Mapping):
            raise ReportError("table rows must be mappings of column -> value")
        out.append("<tr>" + "".join(f"<td>{html.escape(format_value(r.get(c), digits))}</td>" for c in columns) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


class Report:
    """Build a report section by section, then :meth:`write` it.

    Parameters
    ----------
    title : str
    settings : mapping, optional
        Shown as a two-column table at the top (command, files, options, ...).
    """

    def __init__(self, title: str, settings: Mapping[str, Any] | None = None):
        self.title = str(title)
        self.settings = dict(settings or {})
        self._parts: list[str] = []

    def add_heading(self, text: str) -> "Report":
        self._parts.append(f"<h2>{html.escape(str(text))}</h2>")
        return self

    def add_text(self, text: str, heading: str | None = None) -> "Report":
        if heading:
            self.add_heading(heading)
        self._parts.append(f'<p class="note">{html.escape(str(text))}</p>')
        return self

    def add_table(self, caption: str, rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None,
                  digits: int = 2, note: str | None = None) -> "Report":
        """A table of dict rows (e.g. our numbers beside the published ones)."""
        self._parts.append(render_table(rows, columns, caption, digits))
        if note:
            self._parts.append(f'<p class="note">{html.escape(note)}</p>')
        return self

    def add_figure(self, caption: str, image, alt: str | None = None) -> "Report":
        """Embed a figure: PNG/GIF bytes, a path to such a file, or a matplotlib Figure."""
        if isinstance(image, (bytes, bytearray)):
            data = bytes(image)
        elif isinstance(image, (str, Path)):
            data = Path(image).read_bytes()
        else:
            from .figures import png_bytes

            data = png_bytes(image)
        uri = data_uri(data)
        alt = html.escape(alt if alt is not None else caption, quote=True)
        self._parts.append(f'<figure><img src="{uri}" alt="{alt}"><figcaption>{html.escape(caption)}</figcaption></figure>')
        return self

    def to_html(self) -> str:
        stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        head = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
                f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body>"
                f"<h1>{html.escape(self.title)}</h1><p class=\"note\">generated {stamp} by spikenav</p>")
        settings = ""
        if self.settings:
            rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(format_value(v, 6))}</td></tr>"
                           for k, v in self.settings.items())
            settings = f'<h2>Settings</h2><table class="settings"><tbody>{rows}</tbody></table>'
        return head + settings + "".join(self._parts) + "</body></html>\n"

    def write(self, path: str | Path) -> Path:
        """Write the HTML file atomically; returns its path."""
        path = Path(path)
        write_text_atomic(path, self.to_html())
        return path
