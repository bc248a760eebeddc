"""Every package says what it is for and what it exports; every exported name shows how to use it.

A package's public API is what its ``__init__`` lists in ``__all__`` (``docs/architecture.md``).
Each exported function and class has a numpydoc docstring with an ``Examples`` section, and the
examples run here as doctests. The lists below hold what is still to be written; the tests fail
when an entry is done, so they only shrink.
"""

from __future__ import annotations

import ast
import doctest
import importlib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "spikenav"


def _packages() -> list[str]:
    out = []
    for init in sorted(SRC.rglob("__init__.py")):
        if "__pycache__" in init.parts or "_MOVED_TO = " in init.read_text():
            continue  # deprecated shims forward to the new place and export nothing of their own
        out.append(".".join(init.relative_to(SRC.parent).parent.parts))
    return out


PACKAGES = _packages()

#: Packages whose ``__init__`` has no ``__all__`` yet.
KNOWN_WITHOUT_ALL: set[str] = set()


def _init_tree(package: str) -> ast.Module:
    return ast.parse((SRC.parent / package.replace(".", "/") / "__init__.py").read_text())


def _declares_all(tree: ast.Module) -> bool:
    for node in tree.body:
        targets = (
            node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) else []
        )
        if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets):
            return True
    return False


def test_every_package_has_a_docstring():
    assert [p for p in PACKAGES if not ast.get_docstring(_init_tree(p))] == []


def test_every_package_declares_all():
    without = {p for p in PACKAGES if not _declares_all(_init_tree(p))}
    assert sorted(without - KNOWN_WITHOUT_ALL) == [], "packages without __all__"
    assert sorted(KNOWN_WITHOUT_ALL - without) == [], "now declared: remove them from KNOWN_WITHOUT_ALL"


def _exported(package: str):
    try:
        module = importlib.import_module(package)
    except ImportError as exc:  # an optional extra (rospy, mujoco, ...) that this machine lacks
        pytest.skip(f"{package} needs {exc.name}, not installed here")
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name)
        if isinstance(obj, type) and issubclass(obj, BaseException):
            continue  # an error class is documented by the functions that raise it
        if callable(obj) and (getattr(obj, "__module__", "") or "").startswith("spikenav"):
            yield name, obj


def _has_examples(obj) -> bool:
    doc = getattr(obj, "__doc__", None) or ""
    return "Examples\n" in doc and "--------" in doc.split("Examples\n", 1)[1][:40]


#: Exported functions and classes still without an Examples section, ``package:name``.
KNOWN_WITHOUT_EXAMPLES: set[str] = set()


@pytest.mark.parametrize("package", PACKAGES)
def test_exported_names_have_examples(package):
    missing = {f"{package}:{name}" for name, obj in _exported(package) if not _has_examples(obj)}
    known = {k for k in KNOWN_WITHOUT_EXAMPLES if k.split(":")[0] == package}
    assert sorted(missing - known) == [], "exported without an Examples section"
    assert sorted(known - missing) == [], "now documented: remove them from KNOWN_WITHOUT_EXAMPLES"


@pytest.mark.parametrize("package", PACKAGES)
def test_examples_run(package):
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    failures = []
    for name, obj in _exported(package):
        for test in finder.find(obj, name, globs={}):
            result = runner.run(test, out=lambda s: failures.append(s))
            assert result.failed == 0, "".join(failures)
