import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reproduce"))

#: Debian's chromium (`make browser`); Playwright drives it, it never downloads a browser of its own.
CHROMIUM = os.environ.get("SPIKENAV_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _unavailable() -> str | None:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright is not installed (pip install spikenav[viewer])"
    if not (Path(CHROMIUM).is_file() and os.access(CHROMIUM, os.X_OK)):
        return f"no chromium at {CHROMIUM} (run `make browser` as root: apt-get install chromium)"
    return None


@pytest.fixture(scope="session")
def browser():
    """A real headless Chromium (Debian's) with an empty profile, driven by Playwright.

    Skips with the reason when the browser cannot be had; with SPIKENAV_REQUIRE_BROWSER=1
    (set by .ci/run) that is a failure instead.
    """
    why = _unavailable()
    if why:
        if os.environ.get("SPIKENAV_REQUIRE_BROWSER") == "1":
            pytest.fail(f"SPIKENAV_REQUIRE_BROWSER=1 but {why}")
        pytest.skip(why)
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="spikenav-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(profile, executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
                                                  viewport={"width": 1280, "height": 800})
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(profile, ignore_errors=True)


class Watched:
    """A page plus every console error, page error, failed request and HTTP error it saw."""

    def __init__(self, page):
        self.page, self.problems = page, []
        page.on("console", lambda m: self.problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        page.on("requestfailed", lambda r: self.problems.append(f"request failed: {r.url} {r.failure}"))
        page.on("response", lambda r: self.problems.append(f"HTTP {r.status}: {r.url}") if r.status >= 400 else None)
        self.requests = []
        page.on("request", lambda r: self.requests.append(r.url))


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
