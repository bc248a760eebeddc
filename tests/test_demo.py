"""The main job end to end (`demo --quick`), and the report it writes."""

from __future__ import annotations

import base64
import json
import subprocess
import sys
from html.parser import HTMLParser

import pytest

PLANNERS = ("swp", "astar", "rrtstar", "naive", "dijkstra", "dstar_lite")


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.tables, self.figures, self.svgs = [], 0, 0, 0

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.srcs.append(dict(attrs).get("src", ""))
        self.tables += tag == "table"
        self.figures += tag == "figure"
        self.svgs += tag == "svg"


@pytest.fixture(scope="module")
def demo_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    r = subprocess.run(
        [sys.executable, "-m", "spikenav.cli", "demo", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().splitlines()[-1] == f"report: {out / 'index.html'}"
    return out


def test_results_json_shape(demo_out):
    res = json.loads((demo_out / "results.json").read_text())
    for key in ("table1", "table2", "adaptation", "learning", "settings"):
        assert key in res
    for table in ("table1", "table2"):
        for p in PLANNERS:
            row = res[table][p]
            for k in ("n", "length_m", "normalized_cost", "p_value"):
                assert k in row, (table, p, k)
            assert (row["p_value"] is None) == (p == "swp")
    for p in PLANNERS:
        for k in ("charge_As", "mean_current_A", "obstacle_pct", "slope_deg"):
            assert k in res["table1"][p]
    # The optimum bounds everyone on Table II's cost.
    opt = res["table2"]["dijkstra"]["normalized_cost"]
    for p in PLANNERS:
        assert res["table2"][p]["normalized_cost"] >= opt - 1e-9
    ad = res["adaptation"]
    assert len(ad["paths"]) == 3 and ad["paths"][0][0] == ad["start"] and ad["paths"][0][-1] == ad["goal"]


def test_report_has_every_figure_and_table(demo_out):
    html = (demo_out / "index.html").read_text()
    p = _Images()
    p.feed(html)
    assert p.tables >= 4  # settings, Table II, Table I, adaptation
    assert p.figures >= 7 and p.svgs >= 7  # Figs. 3-6, learned vs true, second learning curve, the wave (inline SVG)
    for src in p.srcs:
        assert src.startswith("data:image/"), src[:40]
        head, data = src.split(",", 1)
        raw = base64.b64decode(data)
        assert raw[:8] == b"\x89PNG\r\n\x1a\n" or raw[:6] in (b"GIF87a", b"GIF89a")
    for caption in ("Fig. 3", "Fig. 4", "Fig. 5", "Fig. 6", "Table I", "Table II", "spike wave"):
        assert caption in html
    assert "http://" not in html and "https://" not in html  # self-contained
