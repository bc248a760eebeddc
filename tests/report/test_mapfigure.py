"""`spikenav show` and `spikenav plan --figure`: what a reader sees on the map; refusals."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from PIL import Image

from spikenav.cli.main import main
from spikenav.model import Model


@pytest.fixture
def model_file(tmp_path):
    rng = np.random.default_rng(2)
    m = Model.grid(7, 8, spacing_m=5.0, removed=[(3, 3), (3, 4)])
    for name in m.layers.names:
        m.layers[name] = 1 + 9 * rng.random(m.graph.n_edges)
    m.layers["blocked"] = np.ones(m.graph.n_edges)  # "never driven" only where every layer is still 1
    for name in ("current", "obstacle", "slope"):
        m.layers.set(name, slice(0, 5), 1.0)
    return m.save(tmp_path / "m.npz")


def test_show_svg_has_scale_bar_units_legend_and_coloured_edges(model_file, tmp_path, capsys):
    out = tmp_path / "map.svg"
    assert main(["show", "--model", str(model_file), "-o", str(out)]) == 0
    svg = out.read_text()
    assert svg.startswith("<?xml") and 'xmlns="http://www.w3.org/2000/svg"' in svg
    texts = re.findall(r">([^<>]+)</text>", svg)
    assert "east (m)" in texts and "north (m)" in texts
    assert any(re.fullmatch(r"\d+ m", t.strip()) for t in texts)  # the metre scale bar
    assert any("never driven" in t for t in texts) and any("rescaled to 1-10" in t for t in texts)
    assert len(set(re.findall(r"stroke: (#[0-9a-f]{6})", svg))) > 20  # edges in many colours of the scale
    assert "#c7c7c7" in svg  # the never-driven (grey) edges
    assert "figure:" in capsys.readouterr().out


def test_show_png_one_layer_and_refusals(model_file, tmp_path, capsys):
    out = tmp_path / "slope.png"
    assert main(["show", "--model", str(model_file), "--layer", "slope", "-o", str(out)]) == 0
    a = np.asarray(Image.open(out).convert("RGB"), dtype=int)
    assert a.std() > 20 and ((a.max(axis=2) - a.min(axis=2)) > 60).sum() > 2000
    for bad, msg in (
        (["--layer", "nope", "-o", str(tmp_path / "x.svg")], "unknown cost layer"),
        (["-o", str(tmp_path / "x.pdf")], ".svg or .png"),
        (["-o", str(tmp_path)], "is a directory"),
    ):
        capsys.readouterr()
        assert main(["show", "--model", str(model_file), *bad]) == 2
        err = capsys.readouterr().err
        assert msg in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz", "slope.png"]


def test_plan_figure_draws_the_route(model_file, tmp_path, capsys):
    out = tmp_path / "route.svg"
    assert (
        main(
            [
                "plan",
                "--model",
                str(model_file),
                "--start",
                "0,0",
                "--goal",
                "6,7",
                "--layers",
                "slope",
                "--figure",
                str(out),
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert f"figure: {out}" in printed
    svg = out.read_text()
    assert "stroke: #e4007c" in svg  # the route
    texts = re.findall(r">([^<>]+)</text>", svg)
    assert any("slope" in t for t in texts) and "start" in texts and "goal" in texts
    steps = int(re.search(r"(\d+) steps", printed).group(1))
    route = re.search(r'<path d="([^"]+)"[^>]*style="fill: none; stroke: #e4007c', svg).group(1)
    assert route.count("L") == steps  # one segment per step of the planned path
    png = tmp_path / "route.png"
    assert main(["plan", "--model", str(model_file), "--start", "0,0", "--goal", "6,7", "--figure", str(png)]) == 0
    assert Image.open(png).size[0] > 600


def test_start_or_goal_on_a_removed_cell_names_the_nearest_waypoints(model_file, tmp_path, capsys):
    assert (
        main(
            ["plan", "--model", str(model_file), "--start", "3,3", "--goal", "0,0", "--figure", str(tmp_path / "f.svg")]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "no waypoint at (3, 3)" in err and "removed cell" in err
    assert "nearest waypoints: (2, 3), (3, 2), (4, 3)" in err
    assert not (tmp_path / "f.svg").exists()
    assert main(["plan", "--model", str(model_file), "--start", "0,0", "--goal", "20,1"]) == 2
    assert "(outside the grid); nearest waypoints: (6, 1)" in capsys.readouterr().err


def test_large_maps_draw_with_one_collection_per_kind():
    """An imported map with ~10^4 edges: edges are one LineCollection, not one artist per edge."""
    from spikenav.report.mapfigure import show_figure

    m = Model.grid(40, 40, spacing_m=1.0)
    assert m.graph.n_edges > 12000
    fig = show_figure(m)
    ax = fig.axes[0]
    assert len(ax.lines) == 0 and len(ax.collections) <= 4
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60)
    assert Image.open(buf).size[0] > 300
