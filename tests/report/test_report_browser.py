"""The demo report in real headless Chromium: it loads clean, every figure is drawn, the wave spreads.

The report is the one `spikenav demo --quick` writes (a short run; the same code as the full demo),
without the authors' data blocks: those are drawn by the same block functions
(:mod:`spikenav.report.sections`), and their reproduction alone would double this file's time
(tests/test_demo.py writes the report with them where ../shared is present).
"""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image


@pytest.fixture(scope="module")
def report_page(tmp_path_factory):
    from spikenav.paper.pipeline import run_demo

    out = tmp_path_factory.mktemp("demo_report")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SPIKENAV_SHARED", str(out / "no-shared-data"))  # see the module docstring
        mp.setenv("SPIKENAV_DATA", str(out / "no-fetched-data"))
        results = run_demo(out, quick=True, seed=0)
    return out / "index.html", results


def _img(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"), dtype=np.int16)


def _colours(a: np.ndarray) -> int:
    """Distinct RGB colours (one int per pixel: a 1-D unique is ~50x cheaper than rows' unique)."""
    rgb = a.astype(np.int32)
    return len(np.unique((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]))


def _coloured(a: np.ndarray) -> int:
    """Pixels with a clear hue (not white, grey or black)."""
    return int(((a.max(axis=2) - a.min(axis=2)) > 60).sum())


def test_report_loads_clean_and_every_figure_is_drawn(report_page, open_page, shots):
    path, _ = report_page
    w = open_page(path.as_uri())
    page = w.page
    figures = page.locator("figure")
    n = figures.count()
    assert n >= 7  # Figs. 3 (map, learned vs true, wave), 4 (two curves), 5, 6
    for k in range(n):
        fig = figures.nth(k)
        fig.scroll_into_view_if_needed()
        assert fig.locator("svg, img").count() >= 1
        box = fig.locator("svg, img").first.bounding_box()
        assert box["width"] > 250 and box["height"] > 150, k
        a = _img(fig.locator("svg, img").first.screenshot())
        assert a.std() > 15 and _colours(a) > 50, k  # a picture, not a blank box
        assert fig.locator("figcaption").inner_text().strip()
    headings = page.eval_on_selector_all("h2", "hs => hs.map(h => h.textContent)")
    order = [
        next(i for i, h in enumerate(headings) if h.startswith(t))
        for t in ("Table I:", "Table II:", "Fig. 3:", "Fig. 4:", "Fig. 5:", "Fig. 6:")
    ]
    assert order == sorted(order)  # the paper's order
    toc = page.eval_on_selector_all("nav.toc a", "as => as.map(a => a.getAttribute('href'))")
    assert len(toc) >= 12 and all(page.locator(h).count() == 1 for h in toc)
    text = page.inner_text("main")
    assert "\t0.00\n" not in text and "tau" in text and "git commit" in text
    for heading in ("Table I from simulation (park)", "Table II from simulation (park)"):
        assert heading in text
    page.screenshot(path=str(shots / "report_top_1280.png"))
    assert not w.problems, w.problems
    assert all(u.startswith(("file:", "data:")) for u in w.requests), w.requests


def test_wave_spreads_frame_by_frame(report_page, open_page, shots):
    path, _ = report_page
    w = open_page(path.as_uri())
    page = w.page
    wave = page.locator("figure.wave").first
    wave.scroll_into_view_if_needed()
    t_end = int(wave.get_attribute("data-tend"))
    assert t_end >= 4
    slider = wave.locator("input[type=range]")
    frames, counts = [], []
    for t in np.unique(np.linspace(0, t_end, 5).round().astype(int)):
        slider.fill(str(t))
        assert wave.get_attribute("data-shown") == str(t)
        a = _img(wave.locator("svg").screenshot())
        frames.append(a)
        counts.append(_coloured(a))
        Image.fromarray(a.astype(np.uint8)).save(shots / f"report_wave_t{t:03d}.png")
    assert all(np.abs(b - a).sum() > 0 for a, b in zip(frames, frames[1:]))  # every frame differs
    assert all(b > a for a, b in zip(counts, counts[1:])), counts  # the coloured area grows
    # Play runs the animation by itself: the time shown moves on.
    slider.fill("0")
    wave.locator("button").click()
    page.wait_for_function("(el) => parseInt(el.getAttribute('data-shown'), 10) > 0", arg=wave.element_handle())
    assert not w.problems, w.problems


@pytest.mark.parametrize("width,height", [(1280, 800), (390, 844)])
def test_report_fits_desktop_and_phone(report_page, open_page, shots, width, height):
    path, _ = report_page
    w = open_page(path.as_uri(), width, height)
    page = w.page
    assert page.evaluate("document.documentElement.scrollWidth") <= width  # no horizontal scrolling of the page
    main_box = page.locator("main").bounding_box()
    assert main_box["x"] >= 0 and main_box["x"] + main_box["width"] <= width + 0.5
    # every paragraph and caption wraps inside the viewport (wide tables scroll in their own box)
    widest = page.evaluate("""Math.max(...Array.from(document.querySelectorAll('main p, main figcaption, main h2, main h3'))
                              .map(e => e.getBoundingClientRect().right))""")
    assert widest <= width + 0.5
    for fig in page.locator("figure svg").all()[:3]:
        assert fig.bounding_box()["width"] <= width
    page.screenshot(path=str(shots / f"report_{width}x{height}.png"))
    assert not w.problems, w.problems
