"""No block of six or more lines in ``src/`` is repeated, except where a comment says why.

Lines are compared as the workplace's ``duplicates`` reads them: blank lines, comments, import
lines and lone punctuation are passed over and white space is folded. Every place a run of
:data:`MIN_LINES` such lines stands in must carry a comment saying why it is written out (one of
:data:`MARKERS` in it): in the block, in the few lines above it, or in the function or class that
holds it, its docstring included (a compiled kernel says so once at its head).
"""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "spikenav"
MIN_LINES = 6
#: What a comment saying why says: "Written out, not shared: ...", "... repeats X's ...".
MARKERS = ("not shared", "repeat")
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


def _import_lines(text: str) -> set[int]:
    """0-based lines of import statements, the names of a multi-line one included."""
    out: set[int] = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.update(range(node.lineno - 1, node.end_lineno or node.lineno))
    return out


def _windows(path: Path):
    """(first raw line, last raw line, the window's text) of every MIN_LINES compared lines."""
    text = path.read_text()
    imports = _import_lines(text)
    kept = [
        (i, n) for i, raw in enumerate(text.splitlines()) if i not in imports and (n := _normalised(raw)) is not None
    ]
    for k in range(len(kept) - MIN_LINES + 1):
        run = kept[k : k + MIN_LINES]
        yield run[0][0], run[-1][0], "\n".join(n for _i, n in run)


def _comment(line: str) -> str:
    return line.split("#", 1)[1].lower() if "#" in line else ""


def _says_why(text: str) -> bool:
    return any(m in text for m in MARKERS)


def _scopes(path: Path) -> list[tuple[int, int, range]]:
    """(first line incl. decorators, last line, docstring lines) of every def and class, 0-based."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            first = min([node.lineno] + [d.lineno for d in node.decorator_list]) - 1
            body0 = node.body[0]
            doc = range(0)
            if isinstance(body0, ast.Expr) and isinstance(body0.value, ast.Constant):
                if isinstance(body0.value.value, str):
                    doc = range(body0.lineno - 1, (body0.end_lineno or body0.lineno))
            out.append((first, (node.end_lineno or node.lineno) - 1, doc))
    return out


def _explained(lines: list[str], scopes, first: int, last: int) -> bool:
    """Whether a comment (or the enclosing docstring) says why the block at first..last is written out."""
    if any(_says_why(_comment(lines[i])) for i in range(max(0, first - ABOVE), last + 1)):
        return True
    for a, b, doc in scopes:
        if a <= first <= b:
            if any(_says_why(_comment(lines[i])) for i in range(max(0, a - ABOVE), last + 1)):
                return True
            if any(_says_why(lines[i].lower()) for i in doc):
                return True
    return False


def repeated_blocks() -> list[str]:
    """Repeated runs, each place it stands without a comment saying why."""
    places: dict[str, list[tuple[Path, int, int]]] = defaultdict(list)
    for path in sorted(SRC.rglob("*.py")):
        for first, last, text in _windows(path):
            places[text].append((path, first, last))
    unexplained: set[tuple[Path, int]] = set()
    texts: dict[Path, tuple[list[str], list]] = {}
    shown: list[str] = []
    for text, where in places.items():
        distinct = []
        for p, a, b in where:  # a window overlapping an earlier one of the same file is itself
            if not any(p == q and a <= d for q, _c, d in distinct):
                distinct.append((p, a, b))
        if len(distinct) < 2:
            continue
        for p, _a, _b in distinct:
            if p not in texts:
                texts[p] = (p.read_text().splitlines(), _scopes(p))
        bad = [(p, a, b) for p, a, b in distinct if not _explained(*texts[p], a, b)]
        for p, a, b in bad:
            if not any(p == q and abs(a - s) < MIN_LINES for q, s in unexplained):  # one row per block
                unexplained.add((p, a))
                others = ", ".join(f"{q.relative_to(SRC)}:{c + 1}" for q, c, _d in distinct if (q, c) != (p, a))
                shown.append(f"{p.relative_to(SRC)}:{a + 1}-{b + 1} (again at {others})")
    return sorted(shown)


def test_no_block_of_six_lines_is_repeated_without_a_comment_saying_why():
    shown = repeated_blocks()
    assert shown == [], f"{len(shown)} repeated blocks with no comment saying why {MARKERS}:\n" + "\n".join(shown)


def test_the_check_sees_a_repeat_and_its_comment(tmp_path, monkeypatch):
    block = "\n".join(f"    x{i} = f(y{i}, {i})" for i in range(MIN_LINES))
    (tmp_path / "a.py").write_text(f"def a():\n{block}\n")
    (tmp_path / "b.py").write_text(f"def b():\n    # unrelated\n{block}\n")
    monkeypatch.setattr(__import__(__name__), "SRC", tmp_path)
    assert [r.split(" ")[0] for r in repeated_blocks()] == ["a.py:2-7", "b.py:3-8"]
    (tmp_path / "b.py").write_text(f"def b():\n    # Written out, not shared: a reason.\n{block}\n")
    assert [r.split(" ")[0] for r in repeated_blocks()] == ["a.py:2-7"]
