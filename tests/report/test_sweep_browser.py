"""The sweep summary in real headless Chromium: human headers, no page overflow, figures drawn."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

SPEC = """
[sweep]
experiments = ["table2"]
trials = [3]
seed = [0, 1]
tau = [10, 25]
grid = [6]
planners = ["swp,astar,naive"]
"""


@pytest.fixture(scope="module")
def sweep_report(tmp_path_factory):
    from spikenav.report.sweep import build_sweep_report
    from spikenav.sweep import parse_spec, run_sweep

    spec = parse_spec(SPEC)
    out = tmp_path_factory.mktemp("sweep") / "sweep"
    outcome = run_sweep(spec, out, scheduler="serial")
    return build_sweep_report(out, outcome.cells, list(spec.axes))


@pytest.mark.parametrize("width", [1280, 390])
def test_sweep_report_reads_well(sweep_report, open_page, shots, width):
    html = sweep_report.read_text()
    assert "table2/swp/normalized_cost" not in html  # no raw keys as headers
    w = open_page(sweep_report.as_uri(), width, 844)
    page = w.page
    headers = page.eval_on_selector_all("table:not(.settings) th", "ths => ths.map(t => t.textContent)")
    assert {"metric", "planner", "mean", "95% interval", "seeds"} <= set(headers)
    cells = page.eval_on_selector_all("table:not(.settings) td", "tds => tds.map(t => t.textContent)")
    assert "Table II mean normalized cost" in cells and "SWP" in cells and "A* (correct)" in cells
    assert page.evaluate("document.documentElement.scrollWidth") <= width
    figs = page.locator("figure svg")
    assert figs.count() >= 2
    a = np.asarray(Image.open(io.BytesIO(figs.first.screenshot())).convert("RGB"), dtype=int)
    assert a.std() > 15
    page.screenshot(path=str(shots / f"sweep_{width}.png"), full_page=True)
    assert not w.problems, w.problems
