import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reproduce"))

# The `browser` fixture (one Chromium per test process) is in tests/conftest.py, the page watcher
# in tests/browser_pages.py (tests/ is on sys.path: pytest puts the root conftest's folder there).
from browser_pages import Watched


@pytest.fixture
def open_page(browser):
    """``open_page(url, width=1280, height=800)`` -> :class:`Watched` (closed after the test)."""
    pages = []

    def _open(url: str, width: int = 1280, height: int = 800) -> Watched:
        page = browser.new_page()
        page.set_viewport_size({"width": width, "height": height})
        pages.append(page)
        w = Watched(page)
        page.goto(url)
        page.wait_for_load_state("load")
        return w

    yield _open
    for p in pages:
        p.close()


@pytest.fixture
def shots(tmp_path):
    """Where screenshots go: $SPIKENAV_SCREENSHOTS (kept, out of git) or the test's tmp dir."""
    d = Path(os.environ.get("SPIKENAV_SCREENSHOTS") or tmp_path / "screenshots")
    d.mkdir(parents=True, exist_ok=True)
    return d
