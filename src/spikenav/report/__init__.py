"""Figures and self-contained HTML reports (shared by the reproduction and simulation experiments).

* :mod:`.figures` - matplotlib (Agg) plots taking plain arrays / graphs: cost map with paths
  (Fig. 3), learning curve (Fig. 4), adaptation (Fig. 5), cost vs distance (Fig. 6),
  learned-vs-true cost maps, and a spike-wave GIF.
* :mod:`.html` - :class:`~spikenav.report.html.Report`: one HTML file with settings, tables and
  figures embedded as data URIs (no external resources), written atomically.
"""

from spikenav.report.html import Report, render_table

__all__ = ["Report", "render_table"]
