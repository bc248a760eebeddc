"""The old import paths README.md documented still work, and warn (written by relayout.py)."""

import importlib
import sys
import warnings
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
MARK = "_MOVED_TO = "


def _shims():
    for path in sorted((SRC / "spikenav").rglob("*.py")):
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.startswith(MARK) and line != MARK + "None":
                rel = path.relative_to(SRC).with_suffix("")
                parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
                yield ".".join(parts), line[len(MARK) :].strip('"')


SHIMS = list(_shims())


@pytest.mark.parametrize(("old", "new"), SHIMS, ids=[old for old, _ in SHIMS])
def test_old_path_reexports_the_new_module_and_warns(old, new):
    target = importlib.import_module(new)
    sys.modules.pop(old, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        shim = importlib.import_module(old)
    assert any(issubclass(w.category, DeprecationWarning) and new in str(w.message) for w in caught)
    public = [n for n in getattr(target, "__all__", dir(target)) if not n.startswith("_")]
    for name in public:
        assert getattr(shim, name) is getattr(target, name)
    with pytest.raises(AttributeError):
        _ = shim.no_such_name_here
