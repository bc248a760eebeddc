"""The report's twin-vs-paper blocks: what a reader sees (labels, values, bars, verdicts)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np

from spikenav.paper import published as paper
from spikenav.report.figures import png_bytes, svg_text
from spikenav.report.html import Report
from spikenav.report.twin import plot_twin_vs_paper, twin_block, twin_extra


def rows_of(twin_swp_cost: float) -> list[dict]:
    out = []
    for key, label, twin in (("swp", "SWP (ours)", twin_swp_cost), ("astar", "A*", 21.43), ("naive", "Naive", 24.2)):
        for m, v in (("length_m", round(1.01 * paper.TABLE2[key]["length_m"], 2)), ("normalized_cost", twin)):
            p = paper.TABLE2[key][m]
            out.append(
                {
                    "table": "II",
                    "planner": label,
                    "key": key,
                    "metric": m,
                    "twin": v,
                    "paper": p,
                    "diff_pct": 100 * (v - p) / p,
                    "source": "run: 57086 ordered pairs",
                }
            )
    return out


def texts(svg: str) -> list[str]:
    root = ET.fromstring(svg)
    return ["".join(t.itertext()).strip() for t in root.iter("{http://www.w3.org/2000/svg}text")]


def test_figure_labels_every_bar_with_its_value_and_names_planners_and_sources():
    seen = texts(svg_text(plot_twin_vs_paper(rows_of(20.93), "Table II"), inline=False))
    for label in ("SWP (ours)", "A*", "Naive", "twin", "paper", "normalized cost", "length (m)"):
        assert any(label in t for t in seen), label
    for value in ("20.93", "19.36", "19.55", "21.85", "21.43", "24.20", "50.91", "51.42"):  # twin and paper values
        assert value in seen, value


def test_figure_bar_follows_the_twin_value():
    a = png_bytes(plot_twin_vs_paper(rows_of(20.93), "Table II"))
    b = png_bytes(plot_twin_vs_paper(rows_of(12.0), "Table II"))
    assert a != b
    import io

    import matplotlib.image as mpimg

    pa, pb = (mpimg.imread(io.BytesIO(x)) for x in (a, b))
    assert pa.shape == pb.shape and np.abs(pa - pb).sum() > 100  # the bar and its label moved, not one pixel


def test_block_table_has_side_by_side_values_and_tolerance_verdicts(tmp_path):
    rows = rows_of(20.93)
    rep = Report("t", figdir=tmp_path / "f")
    ((source, result),) = twin_extra({"rows": rows, "layers": {}})["table2"]
    twin_block(rep, result, source)
    html = rep.write(tmp_path / "index.html").read_text()
    text = re.sub(r"<[^>]+>", " ", re.sub(r"<svg.*?</svg>", "", html, flags=re.S))
    assert "Table II, Aldrich twin and paper: 3 of 6 values within 5 %" in re.sub(r"\s+", " ", text)
    cells = re.findall(r"<tr>(.*?)</tr>", html, flags=re.S)
    swp_cost = next(c for c in cells if "SWP (ours)" in c and "normalized cost" in c)
    vals = [re.sub(r"<[^>]+>", "", v).strip() for v in re.findall(r"<td[^>]*>(.*?)</td>", swp_cost, flags=re.S)]
    assert vals[2:4] == ["20.93", "19.36"] and vals[-1] == "no"  # 8.1 % above the paper: outside 5 %
    naive_len = next(c for c in cells if "Naive" in c and "length" in c)
    vals = [re.sub(r"<[^>]+>", "", v).strip() for v in re.findall(r"<td[^>]*>(.*?)</td>", naive_len, flags=re.S)]
    assert vals[2:] == ["48.21", "47.73", "1.01", "yes"]


def test_layers_block_reports_r_against_the_target(tmp_path):
    rep = Report("t")
    layers = {"edges_both": 1500, "current": {"r": 0.39, "n_edges": 1500}, "slope": {"r": 0.74, "n_edges": 1500}}
    ((source, result),) = twin_extra({"rows": [], "layers": layers})["fig3"]
    twin_block(rep, result, source)
    html = rep.write(tmp_path / "i.html").read_text()
    cur = next(c for c in re.findall(r"<tr>(.*?)</tr>", html, flags=re.S) if "current" in c)
    slo = next(c for c in re.findall(r"<tr>(.*?)</tr>", html, flags=re.S) if "slope" in c)
    assert "0.39" in cur and "no" in cur and "0.74" in slo and "yes" in slo
