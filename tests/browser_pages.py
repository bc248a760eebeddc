"""What the browser tests share besides the `browser` fixture (tests/conftest.py): a watched page."""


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
