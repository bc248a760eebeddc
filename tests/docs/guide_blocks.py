"""The runnable code blocks of the guides (docs/guides/*.md), and the folder they run in.

Convention (docs/index.md, "Writing guides"): a fenced block whose language is ``bash`` or
``python`` runs; any other language (``console``, ``text``, ``yaml``, ...) is shown only. An HTML
comment ``<!-- needs: NAME -->`` on the line before a block names what it needs (see
:data:`NEEDS`); without it the block is skipped with the reason. ``spikenav`` in a ``bash`` block
is this checkout's CLI (``python -m spikenav.cli``), ``python`` the tests' interpreter.
"""

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
GUIDES = REPO / "docs" / "guides"
RUNNABLE = {"bash", "python"}
FENCE = re.compile(r"^(?P<indent>\s*)(?P<fence>`{3,}|~{3,})\s*(?P<lang>[\w+-]*)")
NEEDS_MARK = re.compile(r"<!--\s*needs:\s*(?P<names>[\w, -]+?)\s*-->")


def _module(name: str) -> bool:
    return importlib.util.find_spec(name) is not None


def _shared() -> bool:
    return (REPO.parent / "shared" / "data" / "aldrich" / "fixed_wgts.pkl").is_file()


#: What a block may need -> (is it here?, the reason it is skipped without it).
NEEDS = {
    "shared": (_shared, "the authors' data in ../shared/data/aldrich is absent"),
    "ros1": (
        lambda: _module("rospy") and shutil.which("roscore") is not None,
        "ROS 1 is not installed (make ros)",
    ),
    "ros2": (lambda: _module("cyclonedds"), "cyclonedds is not installed (make ros2)"),
    "bags": (lambda: _module("rosbags"), "rosbags is not installed (pip install spikenav[bags])"),
    "nir": (lambda: _module("nir"), "nir is not installed (pip install spikenav[nir])"),
}


@dataclass(frozen=True)
class Block:
    guide: str
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    needs: tuple[str, ...]

    def missing(self) -> str | None:
        """Why this block cannot run here, or None."""
        for name in self.needs:
            if name not in NEEDS:
                raise ValueError(f"{self.guide}:{self.line}: unknown need {name!r} (known: {sorted(NEEDS)})")
            here, why = NEEDS[name]
            if not here():
                return why
        return None


def blocks(path: Path) -> list[Block]:
    """Every fenced block of a Markdown file whose language is runnable, in order."""
    found, lines, i = [], path.read_text(encoding="utf-8").splitlines(), 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, fence, indent = i, m["fence"], len(m["indent"])
        i += 1
        body = []
        while i < len(lines) and not lines[i].strip().startswith(fence):
            body.append(lines[i][indent:])
            i += 1
        i += 1
        if m["lang"] in RUNNABLE:
            before = next((ln for ln in reversed(lines[:start]) if ln.strip()), "")
            mark = NEEDS_MARK.search(before)
            needs = tuple(n.strip() for n in mark["names"].split(",")) if mark else ()
            found.append(Block(path.name, start + 1, m["lang"], "\n".join(body) + "\n", needs))
    return found


def guide_env(bindir: Path) -> dict[str, str]:
    """The blocks' environment: ``spikenav`` and ``python`` on PATH are this checkout's."""
    bindir.mkdir(parents=True, exist_ok=True)
    for name, command in (
        ("spikenav", f'"{sys.executable}" -m spikenav.cli'),
        ("python", f'"{sys.executable}"'),
    ):
        shim = bindir / name
        shim.write_text(f'#!/bin/sh\nexec {command} "$@"\n')
        shim.chmod(0o755)
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PATH"] = f"{bindir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(REPO / "src"), env.get("PYTHONPATH")) if p)
    return env


def run_block(block: Block, cwd: Path, env: dict[str, str], timeout: float = 600) -> subprocess.CompletedProcess:
    """Run one block in ``cwd`` (bash with -euo pipefail; python with this interpreter)."""
    script = cwd / f".block_{block.line}.{'sh' if block.lang == 'bash' else 'py'}"
    script.write_text(block.code, encoding="utf-8")
    cmd = ["bash", "-euo", "pipefail", str(script)] if block.lang == "bash" else [sys.executable, str(script)]
    try:
        return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    finally:
        script.unlink(missing_ok=True)
