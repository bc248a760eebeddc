"""HTML reports parse, inline figures as SVG or embed valid PNG/GIF data URIs, escape text; figures draw."""

from __future__ import annotations

import base64
import io
import re
from html.parser import HTMLParser

import numpy as np
import pytest
from PIL import Image
from repro_helpers import shared, write_network_pickle

from spikenav.cli.main import main
from spikenav.model import import_legacy
from spikenav.report import figures
from spikenav.report.html import Report, ReportError


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.tags, self.text, self.svgs, self.scripts = [], [], [], 0, []
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "img":
            self.imgs.append(dict(attrs))
        self.svgs += tag == "svg"
        if tag == "script":
            self._in_script = True
            self.scripts.append("")

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts[-1] += data
        else:
            self.text.append(data)


def check_html(text: str) -> _Collect:
    p = _Collect()
    p.feed(text)
    p.close()
    assert p.imgs or p.svgs, "the report has figures"
    for img in p.imgs:
        src = img["src"]
        assert src.startswith(("data:image/png;base64,", "data:image/gif;base64,"))
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        im = Image.open(io.BytesIO(data))
        im.verify()
        assert im.format == ("PNG" if src.startswith("data:image/png") else "GIF")
    for tag, attrs in p.tags:  # self-contained: nothing is fetched
        assert tag not in ("link", "iframe") or (tag == "link" and attrs.get("href") == "data:,")
        assert tag != "script" or "src" not in attrs
        for k in ("src", "href", "xlink:href"):
            v = attrs.get(k, "data:").lower()
            assert v.startswith(("data:", "#")), (tag, k, v[:60])
    assert "http://" not in text and "https://" not in text
    return p


@pytest.fixture
def model(tmp_path):
    rng = np.random.default_rng(0)
    return import_legacy(
        write_network_pickle(tmp_path / "net.pkl", 5, 6, weight=lambda *a: list(1 + 9 * rng.random(6)))
    )


def test_report_with_all_figures(tmp_path, model):
    g = model.graph
    v = model.costmap(["current", "obstacle", "slope", "blocked"]).values
    r = model.plan((0, 0), (4, 5), planner="swp", readout="legacy")
    figs = {
        "costmap": figures.plot_costmap(g, v, [("min", r.path, "tab:green"), ("ids", r.nodes, "tab:red")], "t"),
        "learning": figures.plot_learning_curve([1, 2, 3], [0.5, 0.2, 0.0]),
        "adaptation": figures.plot_adaptation(g, v, [r.path, r.nodes], [v - 1.0], obstacle=(2, 2)),
        "edges": figures.plot_edge_changes(g, np.where(np.arange(len(v)) % 7 == 0, 1.0, 0.0)),
        "cvd": figures.plot_cost_vs_distance(
            {
                "swp": {"x": [1, 2, 3], "mean": [3, 4, 5], "lo": [2, 3, 4], "hi": [4, 5, 6]},
                "astar": {"x": [1, 2, 3], "mean": [3.5, 4.5, 5.5]},
            }
        ),
        "lvt": figures.plot_learned_vs_true(g, v, np.ones_like(v), paths=[("p", r.path, "k")]),
    }
    gif = figures.animate_wave(g, r.first_spike, r.nodes, tmp_path / "wave.gif", max_frames=12)
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames >= 2
    rep = Report('Test <report> & "quotes"', settings={"network": "<b>x</b>", "n": 3})
    rep.add_table("Table <I>", [{"planner": "<script>alert(1)</script>", "ours": 1.23456, "paper": None}])
    rep.add_text("note with <tags> & ampersands", heading="Notes")
    for name, fig in figs.items():
        rep.add_figure(f"{name} <fig>", fig)
    rep.add_figure("png bytes", figures.png_bytes(figures.plot_learning_curve([0, 1], [1, 0])))
    rep.add_figure("wave", gif)
    out = rep.write(tmp_path / "r" / "report.html")
    text = out.read_text()
    p = check_html(text)
    assert len(p.imgs) == 2 and p.svgs >= len(figs)  # matplotlib figures inline as SVG, bytes as data URIs
    assert "<script>alert" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "Test &lt;report&gt; &amp; &quot;quotes&quot;" in text
    assert "1.23" in "".join(p.text)


def test_report_rejects_non_images(tmp_path):
    with pytest.raises(ReportError):
        Report("x").add_figure("bad", b"<svg></svg>")  # raw markup is not trusted
    with pytest.raises(ReportError):
        Report("x").add_figure("bad", object())


def test_p_values_and_toc():
    from spikenav.report.html import PValue, format_p

    assert format_p(0.0) == "< 1e-300" and format_p(1e-320) == "< 1e-300"
    assert format_p(3.1e-38) == "3.1e-38" and format_p(0.0123) == "0.012" and format_p(None) == "\u2014"
    r = Report("t")
    r.add_section("Table I")
    r.add_subsection("Table I from simulation (park)")
    r.add_section("Table II")
    r.add_table("x", [{"p": PValue(0.0)}])
    text = r.to_html()
    assert '<a href="#table-i">Table I</a><ol><li><a href="#table-i-from-simulation-park">' in text
    assert 'id="table-ii"' in text and "&lt; 1e-300" in text and "0.00<" not in text


def test_svg_ids_unique_across_figures():
    r = Report("t")
    for _ in range(2):
        r.add_figure("same figure twice", figures.plot_learning_curve([0, 1], [1, 0]))
    ids = re.findall(r'\bid="([^"]+)"', r.to_html())
    assert len(ids) == len(set(ids))


def _coloured(im) -> int:
    a = np.asarray(im.convert("RGB"), dtype=int)
    return int(((a.max(axis=2) - a.min(axis=2)) > 60).sum())


def test_wave_gif_spreads(tmp_path, model):
    """The GIF's frames differ and the coloured (fired) area grows frame by frame."""
    r = model.plan((0, 0), (4, 5))
    gif = figures.animate_wave(model.graph, r.first_spike, r.nodes, tmp_path / "w.gif", max_frames=8)
    with Image.open(gif) as im:
        assert im.size[0] >= 500
        frames = []
        for k in range(im.n_frames):
            im.seek(k)
            frames.append(im.convert("RGB").copy())
    counts = [_coloured(f) for f in frames[:-1]]
    # the colour bar and legend are coloured in every frame; the fired waypoints add to them
    assert all(b >= a for a, b in zip(counts, counts[1:])) and counts[-1] > counts[0] + 500
    assert np.abs(np.asarray(frames[0], int) - np.asarray(frames[-2], int)).sum() > 0


def test_save_png_atomic(tmp_path):
    p = figures.save_png(figures.plot_learning_curve([0, 1], [1, 0]), tmp_path / "a" / "c.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [q.name for q in p.parent.iterdir()] == ["c.png"]


def test_cli_reports_on_released_data(tmp_path, capsys):
    d = shared()
    assert (
        main(
            [
                "reproduce",
                "table1",
                "--network",
                str(d / "fixed_wgts.pkl"),
                "--routes",
                str(d / "routes"),
                "--report",
                str(tmp_path / "rep"),
                "--figures",
                str(tmp_path / "fig"),
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "reproduce",
                "adaptation",
                "--before",
                str(d / "chkpt.pkl"),
                "--after",
                str(d / "adaptive/trial1.pkl"),
                str(d / "adaptive/trial2.pkl"),
                "--report",
                str(tmp_path / "rep"),
            ]
        )
        == 0
    )
    for name in ("table1", "adaptation"):
        check_html((tmp_path / "rep" / f"{name}.html").read_text())
    names = {p.name for p in (tmp_path / "fig").iterdir()}
    assert {"fig3_costmap.png", "swp_wave.gif", "table1_route_0-0_11-3.png"} <= names


def test_cli_learning_report(tmp_path):
    d = tmp_path / "ck"
    d.mkdir()
    for n in (1, 4):
        write_network_pickle(d / f"wp_{n}.pkl", 3, 3, weight=lambda r, c, r2, c2, n=n: [1.0 + (n * (r + c2)) % 9] * 6)
    assert (
        main(
            [
                "reproduce",
                "learning",
                "--checkpoints",
                str(d),
                "--report",
                str(tmp_path / "rep"),
                "--figures",
                str(tmp_path / "fig"),
            ]
        )
        == 0
    )
    check_html((tmp_path / "rep" / "learning.html").read_text())
    assert (tmp_path / "fig" / "fig4_learning_curve.png").exists()


def test_figures_also_written_as_standalone_svg(tmp_path):
    import xml.etree.ElementTree as ET

    r = Report("t", figdir=tmp_path / "figs")
    r.add_figure("a curve", figures.plot_learning_curve([0, 1, 2], [2, 1, 0]))
    (f,) = (tmp_path / "figs").iterdir()
    root = ET.parse(f).getroot()  # a well-formed SVG document on its own
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert "trial" in ET.tostring(root, encoding="unicode")


def test_authors_source_labels():
    from spikenav.report.simulation import authors_label

    assert authors_label({"source": "authors' data (fetched)"}) == "authors' data (fetched)"
    assert (
        authors_label(
            {
                "sources": {
                    "network": {"path": "/x/a.pkl", "source": "fetched"},
                    "routes": {"path": "/y", "source": "shared"},
                }
            }
        )
        == "authors' data (fetched)"
    )
    assert (
        authors_label({"sources": {"network": {"path": "/y/a.pkl", "source": "shared"}}}) == "authors' data (../shared)"
    )
    assert authors_label({"path": "/somewhere/else"}) == "authors' data (fetched)"
