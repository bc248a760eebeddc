"""HTML reports parse, embed every image as a valid PNG/GIF data URI, escape text; figures draw."""

from __future__ import annotations

import base64
import io
from html.parser import HTMLParser

import numpy as np
import pytest
from PIL import Image
from repro_helpers import shared, write_network_pickle

from spikenav.cli import main
from spikenav.io.legacy import import_legacy
from spikenav.report import figures as F
from spikenav.report.html import Report, ReportError


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.tags, self.text = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "img":
            self.imgs.append(dict(attrs))

    def handle_data(self, data):
        self.text.append(data)


def check_html(text: str) -> _Collect:
    p = _Collect()
    p.feed(text)
    p.close()
    assert p.imgs, "the report has figures"
    for img in p.imgs:
        src = img["src"]
        assert src.startswith(("data:image/png;base64,", "data:image/gif;base64,"))
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        im = Image.open(io.BytesIO(data))
        im.verify()
        assert im.format == ("PNG" if src.startswith("data:image/png") else "GIF")
    for tag, attrs in p.tags:  # self-contained: nothing is fetched
        assert tag not in ("script", "link", "iframe")
        for k in ("src", "href"):
            assert not attrs.get(k, "data:").lower().startswith(("http", "//", "file:"))
    return p


@pytest.fixture
def model(tmp_path):
    rng = np.random.default_rng(0)
    return import_legacy(write_network_pickle(tmp_path / "net.pkl", 5, 6, weight=lambda *a: list(1 + 9 * rng.random(6))))


def test_report_with_all_figures(tmp_path, model):
    g = model.graph
    v = model.costmap(["current", "obstacle", "slope", "blocked"]).values
    r = model.plan((0, 0), (4, 5), planner="swp", readout="legacy")
    figs = {
        "costmap": F.plot_costmap(g, v, [("min", r.path, "tab:green"), ("ids", r.nodes, "tab:red")], "t"),
        "learning": F.plot_learning_curve([1, 2, 3], [0.5, 0.2, 0.0]),
        "adaptation": F.plot_adaptation(g, v, [r.path, r.nodes], [v - 1.0], obstacle=(2, 2)),
        "edges": F.plot_edge_changes(g, np.where(np.arange(len(v)) % 7 == 0, 1.0, 0.0)),
        "cvd": F.plot_cost_vs_distance({"swp": {"x": [1, 2, 3], "mean": [3, 4, 5], "lo": [2, 3, 4], "hi": [4, 5, 6]},
                                        "astar": {"x": [1, 2, 3], "mean": [3.5, 4.5, 5.5]}}),
        "lvt": F.plot_learned_vs_true(g, v, np.ones_like(v), paths=[("p", r.path, "k")]),
    }
    gif = F.animate_wave(g, r.first_spike, r.nodes, tmp_path / "wave.gif", max_frames=12)
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames >= 2
    rep = Report("Test <report> & \"quotes\"", settings={"network": "<b>x</b>", "n": 3})
    rep.add_table("Table <I>", [{"planner": "<script>alert(1)</script>", "ours": 1.23456, "paper": None}])
    rep.add_text("note with <tags> & ampersands", heading="Notes")
    for name, fig in figs.items():
        rep.add_figure(f"{name} <fig>", fig)
    rep.add_figure("png bytes", F.png_bytes(F.plot_learning_curve([0, 1], [1, 0])))
    rep.add_figure("wave", gif)
    out = rep.write(tmp_path / "r" / "report.html")
    text = out.read_text()
    p = check_html(text)
    assert len(p.imgs) == len(figs) + 2
    assert "<script>" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "Test &lt;report&gt; &amp; &quot;quotes&quot;" in text
    assert "1.23" in "".join(p.text)


def test_report_rejects_non_images(tmp_path):
    with pytest.raises(ReportError):
        Report("x").add_figure("bad", b"<svg></svg>")


def test_save_png_atomic(tmp_path):
    p = F.save_png(F.plot_learning_curve([0, 1], [1, 0]), tmp_path / "a" / "c.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [q.name for q in p.parent.iterdir()] == ["c.png"]


def test_cli_reports_on_released_data(tmp_path, capsys):
    d = shared()
    assert main(["reproduce", "table1", "--network", str(d / "fixed_wgts.pkl"), "--routes", str(d / "routes"),
                 "--report", str(tmp_path / "rep"), "--figures", str(tmp_path / "fig")]) == 0
    assert main(["reproduce", "adaptation", "--before", str(d / "chkpt.pkl"), "--after", str(d / "adaptive/trial1.pkl"),
                 str(d / "adaptive/trial2.pkl"), "--report", str(tmp_path / "rep")]) == 0
    for name in ("table1", "adaptation"):
        check_html((tmp_path / "rep" / f"{name}.html").read_text())
    names = {p.name for p in (tmp_path / "fig").iterdir()}
    assert {"fig3_costmap.png", "swp_wave.gif", "table1_route_0-0_11-3.png"} <= names


def test_cli_learning_report(tmp_path):
    d = tmp_path / "ck"
    d.mkdir()
    for n in (1, 4):
        write_network_pickle(d / f"wp_{n}.pkl", 3, 3, weight=lambda r, c, r2, c2, n=n: [1.0 + (n * (r + c2)) % 9] * 6)
    assert main(["reproduce", "learning", "--checkpoints", str(d), "--report", str(tmp_path / "rep"),
                 "--figures", str(tmp_path / "fig")]) == 0
    check_html((tmp_path / "rep" / "learning.html").read_text())
    assert (tmp_path / "fig" / "fig4_learning_curve.png").exists()
