"""The docs site: built strictly once per session, then checked as a reader's browser sees it.

The build must pass ``mkdocs build --strict`` (no broken link, no docstring warning), hold one
API page per public module (the module list read independently with griffe), and show no raw
Sphinx role. Over http, crawled from the home page: every internal link returns 200 and its
anchor exists, and every built page is reached. In real headless Chromium (Debian's, as the
report's browser tests): the pages load without a console error and the search finds "E-prop".
"""

import os
import subprocess
import sys
import threading
from functools import partial
from html.parser import HTMLParser
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.error import HTTPError
from urllib.parse import urldefrag, urljoin, urlsplit
from urllib.request import urlopen

import pytest

REPO = Path(__file__).resolve().parents[2]
# One worker builds the site once and shares Chromium with the report's browser tests (the
# "browser" group of tests/conftest.py under pytest-xdist's loadgroup); minutes: slow.
pytestmark = [pytest.mark.xdist_group("browser"), pytest.mark.slow]
for _name in (
    "mkdocs",
    "material",
    "mkdocstrings_handlers.python",
    "mkdocs_gen_files",
    "mkdocs_literate_nav",
):
    pytest.importorskip(_name, reason=f"{_name} is not installed (pip install spikenav[docs])")

# The page watcher; the `browser` fixture itself is tests/conftest.py's (one per process).
from browser_pages import Watched  # noqa: E402


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Path:
    """The site built from this checkout by ``mkdocs build --strict`` (as ``make docs``)."""
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "-q",
            "-f",
            str(REPO / "mkdocs.yml"),
            "-d",
            str(out),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        env=os.environ | {"DISABLE_MKDOCS_2_WARNING": "true", "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stdout[-4000:]}\n{done.stderr[-4000:]}"
    return out


@pytest.fixture(scope="session")
def served(site):
    """The built site over http on 127.0.0.1 (a free port), as a base URL."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), partial(_QuietHandler, directory=str(site)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def _public_modules() -> set[str]:
    import griffe

    root = griffe.load("spikenav", search_paths=[str(REPO / "src")], resolve_aliases=False)
    found, todo = set(), [root]
    while todo:
        mod = todo.pop()
        if not any(part.startswith("_") for part in mod.path.split(".")):
            found.add(mod.path)
            todo.extend(m for m in mod.modules.values() if not m.is_alias)
    return found


def test_api_reference_has_a_page_per_public_module(site):
    modules = _public_modules()
    assert {"spikenav", "spikenav.swp", "spikenav.planners"} <= modules
    pages = {".".join(p.parent.relative_to(site / "reference").parts) for p in (site / "reference").rglob("index.html")}
    assert pages - {"SUMMARY"} == modules  # SUMMARY: the generated navigation, a page of its own
    page = (site / "reference" / "spikenav" / "index.html").read_text(encoding="utf-8")
    assert 'id="spikenav.Model"' in page or 'id="spikenav.load"' in page


def test_no_raw_sphinx_roles(site):
    roles = (":class:`", ":func:`", ":meth:`", ":mod:`", ":attr:`", ":data:`")
    raw = [
        f"{p.relative_to(site)}: {r}" for p in site.rglob("*.html") for r in roles if r in p.read_text(encoding="utf-8")
    ]
    assert not raw, raw[:10]


class _Page(HTMLParser):
    """The ids and link targets of one HTML page."""

    def __init__(self):
        super().__init__()
        self.ids, self.links = set(), []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a" and attrs.get("href"):
            self.links.append(attrs["href"])


def _crawl(base: str):
    """Fetch every page reachable from ``base`` over http: status, ids and links of each."""
    status, ids, links, todo = {}, {}, {}, [base]
    while todo:
        url = todo.pop()
        if url in status:
            continue
        try:
            with urlopen(url, timeout=30) as response:
                status[url], body = response.status, response.read()
        except HTTPError as e:
            status[url] = e.code
            continue
        if not url.endswith("/"):
            continue  # a file (objects.inv, an image): it is there, nothing to read in it
        parsed = _Page()
        parsed.feed(body.decode("utf-8"))
        ids[url], links[url] = parsed.ids, [urljoin(url, href) for href in parsed.links]
        todo.extend(u for u in (urldefrag(link).url for link in links[url]) if u.startswith(base) and u not in status)
    return status, ids, links


def test_every_internal_link_resolves_and_every_page_is_reached(served, site):
    status, ids, links = _crawl(served)
    broken = [f"{u}: HTTP {s}" for u, s in status.items() if s != 200]
    assert not broken, broken[:20]
    missing_anchor = []
    for page_url, hrefs in links.items():
        for href in hrefs:
            target, anchor = urldefrag(href)
            if target.startswith(served) and anchor and anchor not in ids.get(target, set()):
                missing_anchor.append(f"{page_url} -> {href}")
    assert not missing_anchor, missing_anchor[:20]
    built = {
        urljoin(served, p.parent.relative_to(site).as_posix() + "/").replace("/./", "/")
        for p in site.rglob("index.html")
    }
    assert sorted(built - set(ids) - {urljoin(served, "reference/SUMMARY/")}) == []
    assert any(urlsplit(u).path.startswith("/reference/spikenav/swp/") for u in ids)


def _browser_pages(site: Path, base: str) -> list[str]:
    """Every guide and design page, and the API page of every package (the module pages are the
    same template with other docstrings; all of them in Chromium would take minutes here)."""
    pages = []
    for index in sorted(site.rglob("index.html")):
        rel = index.parent.relative_to(site)
        in_api = rel.parts[:1] == ("reference",)
        if not in_api or rel.parts[-1] == "SUMMARY" or (REPO / "src" / Path(*rel.parts[1:]) / "__init__.py").is_file():
            pages.append(urljoin(base, rel.as_posix() + "/").replace("/./", "/"))
    return pages


def test_pages_load_without_console_errors(browser, served, site):
    pages = _browser_pages(site, served)
    assert len(pages) > 10 and any("/reference/spikenav/swp/" in u for u in pages)
    page = browser.new_page()
    watched = Watched(page)
    problems = []
    try:
        for url in pages:
            response = page.goto(url, wait_until="load")
            assert response is not None and response.status == 200, url
            assert page.locator("article h1").count() >= 1, f"{url}: no title"
            # requests cut short by going on to the next page are not the page's fault
            problems += [f"{url}: {p}" for p in watched.problems if "net::ERR_ABORTED" not in p]
            watched.problems.clear()
    finally:
        page.close()
    assert not problems, problems[:20]


def test_search_finds_eprop(browser, served):
    page = browser.new_page()
    watched = Watched(page)
    try:
        page.goto(served, wait_until="load")
        page.fill("input.md-search__input", "E-prop")
        result = page.locator(".md-search-result__item", has_text="E-prop").first
        result.wait_for(timeout=20000)
        assert "e-prop" in result.inner_text().lower()
    finally:
        page.close()
    assert not watched.problems, watched.problems
