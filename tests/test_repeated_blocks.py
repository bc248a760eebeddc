"""No block of six or more lines in ``src/`` is repeated, except where a comment says why.

Lines are compared as the workplace's ``duplicates`` reads them: blank lines, comments, import
lines and lone punctuation are passed over and white space is folded. Every place a run of
:data:`MIN_LINES` such lines stands in must carry a comment saying why it is written out: one
with "not shared" in it, in the block, in the few lines above it, or in the function or class
that holds it (a compiled kernel says so once at its head).
"""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "spikenav"
MIN_LINES = 6
MARKER = "not shared"
ABOVE = 5  # raw lines above a block where its comment may stand
_PUNCTUATION = re.compile(r"^[()\[\]{},:;.]*$")
_HEAD = re.compile(r"^(\s*)(async\s+def|def|class)\s")


def _normalised(line: str) -> str | None:
    """The line as compared, or None when it is passed over."""
    code = line.split("#", 1)[0] if "#" in line and not ("'" in line or '"' in line) else line
    code = " ".join(code.split())
    if not code or code.startswith("#") or _PUNCTUATION.match(code):
        return None
    if code.startswith(("import ", "from ")) and " import " in f" {code} ":
        return None
    return code


def _windows(path: Path):
    """(first raw line, last raw line, the window's text) of every MIN_LINES compared lines."""
    kept = [(i, n) for i, raw in enumerate(path.read_text().splitlines()) if (n := _normalised(raw)) is not None]
    for k in range(len(kept) - MIN_LINES + 1):
        run = kept[k : k + MIN_LINES]
        yield run[0][0], run[-1][0], "\n".join(n for _i, n in run)


def _explained(lines: list[str], first: int, last: int) -> bool:
    """Whether a comment says why the block at raw lines first..last is written out."""
    if any(MARKER in lines[i].lower() and "#" in lines[i] for i in range(max(0, first - ABOVE), last + 1)):
        return True
    indent = len(lines[first]) - len(lines[first].lstrip())
    for i in range(first, -1, -1):  # up to the enclosing def/class, docstring included
        m = _HEAD.match(lines[i])
        if m and len(m.group(1)) < indent:
            body_end = last
            for j in range(max(0, i - ABOVE), body_end + 1):
                if MARKER in lines[j].lower():
                    return True
            indent = len(m.group(1))
            if indent == 0:
                break
    return False


def repeated_blocks() -> list[str]:
    """Repeated runs, each place it stands without a comment saying why."""
    places: dict[str, list[tuple[Path, int, int]]] = defaultdict(list)
    for path in sorted(SRC.rglob("*.py")):
        for first, last, text in _windows(path):
            places[text].append((path, first, last))
    unexplained: set[tuple[Path, int]] = set()
    shown: list[str] = []
    for text, where in places.items():
        distinct = []
        for p, a, b in where:  # a window overlapping an earlier one of the same file is itself
            if not any(p == q and a <= d for q, _c, d in distinct):
                distinct.append((p, a, b))
        if len(distinct) < 2:
            continue
        texts = {p: p.read_text().splitlines() for p, _a, _b in distinct}
        bad = [(p, a, b) for p, a, b in distinct if not _explained(texts[p], a, b)]
        for p, a, b in bad:
            if not any(p == q and abs(a - s) < MIN_LINES for q, s in unexplained):  # one row per block
                unexplained.add((p, a))
                others = ", ".join(f"{q.relative_to(SRC)}:{c + 1}" for q, c, _d in distinct if (q, c) != (p, a))
                shown.append(f"{p.relative_to(SRC)}:{a + 1}-{b + 1} (again at {others})")
    return sorted(shown)


def test_no_block_of_six_lines_is_repeated_without_a_comment_saying_why():
    shown = repeated_blocks()
    assert shown == [], f"{len(shown)} repeated blocks with no '{MARKER}' comment:\n" + "\n".join(shown)


def test_the_check_sees_a_repeat_and_its_comment(tmp_path, monkeypatch):
    block = "\n".join(f"    x{i} = f(y{i}, {i})" for i in range(MIN_LINES))
    (tmp_path / "a.py").write_text(f"def a():\n{block}\n")
    (tmp_path / "b.py").write_text(f"def b():\n    # unrelated\n{block}\n")
    monkeypatch.setattr(__import__(__name__), "SRC", tmp_path)
    assert [r.split(" ")[0] for r in repeated_blocks()] == ["a.py:2-7", "b.py:3-8"]
    (tmp_path / "b.py").write_text(f"def b():\n    # Written out, not shared: a reason.\n{block}\n")
    assert [r.split(" ")[0] for r in repeated_blocks()] == ["a.py:2-7"]
