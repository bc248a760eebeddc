"""The layout holds: no import cycles, library code never imports the CLI, layers import downward.

The import graph is grimp's (every ``import`` statement of every module, function-level
imports included), built from the source without importing it. The layers are those of
``docs/architecture.md``, bottom first; a module may import its own layer and those below.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

grimp = pytest.importorskip("grimp", reason="grimp (the `test` extra) builds the import graph")

#: Bottom to top. A module belongs to the layer of its longest matching prefix.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("util", ("spikenav._util", "spikenav._version", "spikenav.core.errors", "spikenav.core.limits")),
    ("core", ("spikenav.core",)),
    ("planning", ("spikenav.swp", "spikenav.planners")),
    ("robot", ("spikenav.robot",)),
    ("learning, worlds, formats", ("spikenav.learning", "spikenav.worlds", "spikenav.formats")),
    ("model", ("spikenav.model",)),
    (
        "runs, ros",
        (
            "spikenav.runs",
            "spikenav.learning.agent",
            "spikenav.learning.trial",
            "spikenav.learning.trainconfig",
            "spikenav.learning.bags",
            "spikenav.ros",
        ),
    ),
    (
        "paper, bench, report",
        ("spikenav.paper", "spikenav.bench", "spikenav.sweep", "spikenav.report", "spikenav.viewer", "spikenav.gym"),
    ),
    ("cli", ("spikenav.cli",)),
]
#: The package's own ``__init__`` is its public face: above every layer.
TOP = "spikenav"
CLI = ("spikenav.cli",)
SRC = Path(__file__).resolve().parents[1] / "src" / "spikenav"


def _deprecated_paths() -> set[str]:
    """The old import paths kept as shims (they carry ``_MOVED_TO``): above every layer, so
    nothing in the package may import them."""
    out = set()
    for p in SRC.rglob("*.py"):
        if "__pycache__" not in p.parts and "_MOVED_TO = " in p.read_text():
            parts = p.relative_to(SRC.parent).with_suffix("").parts
            out.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return out


SHIMS = _deprecated_paths()

#: Upward imports still in the tree, each to be removed (the test fails when one is gone, so
#: this list only shrinks).
KNOWN_UPWARD: set[tuple[str, str]] = set()


@pytest.fixture(scope="module")
def graph():
    return grimp.build_graph("spikenav", cache_dir=None)


def _edges(graph):
    return [(m, i) for m in sorted(graph.modules) for i in sorted(graph.find_modules_directly_imported_by(m))]


def layer_of(module: str) -> int | None:
    """Index of ``module``'s layer in :data:`LAYERS` (longest prefix), None if unassigned."""
    if module in SHIMS:
        return len(LAYERS)
    best = None
    for k, (_name, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and (best is None or len(p) > best[1]):
                best = (k, len(p))
    return None if best is None else best[0]


def test_every_module_has_a_layer(graph):
    assert sorted(m for m in graph.modules if m != TOP and layer_of(m) is None) == []
    assert len(SHIMS) > 0 and all(layer_of(m) == len(LAYERS) for m in SHIMS)


def test_no_import_cycles(graph):
    g = nx.DiGraph(_edges(graph))
    cycles = [sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1]
    assert cycles == []


def test_library_code_never_imports_the_cli(graph):
    def is_cli(m):
        return any(m == p or m.startswith(p + ".") for p in CLI)

    assert [(m, i) for m, i in _edges(graph) if not is_cli(m) and m != TOP and m not in SHIMS and is_cli(i)] == []


def test_layers_import_downward_only(graph):
    upward = set()
    for m, i in _edges(graph):
        if m == TOP or m in SHIMS:
            continue
        if i == TOP:
            upward.add((m, i))
            continue
        lm, li = layer_of(m), layer_of(i)
        if lm is not None and li is not None and li > lm:
            upward.add((m, i))
    assert sorted(upward - KNOWN_UPWARD) == [], "new imports from a lower layer to a higher one"
    assert sorted(KNOWN_UPWARD - upward) == [], "gone from the tree: remove them from KNOWN_UPWARD"


def test_the_checker_sees_an_upward_import():
    """The layer rule on a made-up edge: a core noun importing the CLI is upward; the reverse is not."""
    assert layer_of("spikenav.core.graph") < layer_of("spikenav.cli.plan")
    assert layer_of("spikenav.runs.folder") > layer_of("spikenav.formats.modelfile")  # longest prefix wins


# ---------------------------------------------------------------------------- size limits
#: Modules over MAX_MODULE_LINES still to be split (the test fails when one is split, so the list
#: only shrinks), by path below src/spikenav.
MAX_MODULE_LINES = 400
KNOWN_LONG_MODULES: set[str] = set()
#: Functions over MAX_FUNCTION_LINES still to be split, ``path:name``. Compiled kernels
#: (``@njit``) may be longer when their docstring says why (one loop the compiler keeps in registers).
MAX_FUNCTION_LINES = 80
KNOWN_LONG_FUNCTIONS: set[str] = set()


def _sources():
    return sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)


def _is_kernel(fn: ast.FunctionDef) -> bool:
    return any("jit" in ast.unparse(d) for d in fn.decorator_list)


def test_modules_stay_under_the_line_limit():
    long = {str(p.relative_to(SRC)) for p in _sources() if len(p.read_text().splitlines()) > MAX_MODULE_LINES}
    assert sorted(long - KNOWN_LONG_MODULES) == [], f"modules over {MAX_MODULE_LINES} lines"
    assert sorted(KNOWN_LONG_MODULES - long) == [], "split: remove them from KNOWN_LONG_MODULES"


def test_functions_stay_under_the_line_limit():
    long, unexplained_kernels = set(), []
    for p in _sources():
        for node in ast.walk(ast.parse(p.read_text())):
            if (
                isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
            ):
                name = f"{p.relative_to(SRC)}:{node.name}"
                if _is_kernel(node):
                    if not ast.get_docstring(node):
                        unexplained_kernels.append(name)
                else:
                    long.add(name)
    assert unexplained_kernels == [], "a long compiled kernel says in its docstring why it is one function"
    assert sorted(long - KNOWN_LONG_FUNCTIONS) == [], f"functions over {MAX_FUNCTION_LINES} lines"
    assert sorted(KNOWN_LONG_FUNCTIONS - long) == [], "split: remove them from KNOWN_LONG_FUNCTIONS"


def _is_module(dotted: str) -> bool:
    rel = Path(*dotted.split(".")[1:])
    return (SRC / rel).with_suffix(".py").is_file() or (SRC / rel / "__init__.py").is_file()


def _where(path: Path) -> str:
    return str(path.relative_to(SRC)) if path.is_relative_to(SRC) else path.name


def _private_uses(path: Path) -> list[str]:
    """Private names (``_name``, not a module) that ``path`` takes from another spikenav module."""
    tree = ast.parse(path.read_text())
    modules: dict[str, str] = {}  # local name -> the spikenav module it is bound to
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("spikenav"):
            for a in node.names:
                dotted = f"{node.module}.{a.name}"
                if _is_module(dotted):
                    modules[a.asname or a.name] = dotted
                elif a.name.startswith("_") and not a.name.startswith("__"):
                    found.append(f"{_where(path)}:{node.lineno} from {node.module} import {a.name}")
        elif isinstance(node, ast.Import):
            modules.update({a.asname: a.name for a in node.names if a.asname and a.name.startswith("spikenav")})
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in modules
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
            and not _is_module(f"{modules[node.value.id]}.{node.attr}")
        ):
            found.append(f"{_where(path)}:{node.lineno} {modules[node.value.id]}.{node.attr}")
    return found


def test_no_module_uses_another_modules_private_names():
    # A private module (``swp/grid/_kernels.py``) may be imported by its package; what it offers is
    # named without the underscore. A name with one is its own module's business.
    found = [use for p in _sources() for use in _private_uses(p)]
    assert found == [], "private names used outside their module (make them public, or keep them inside)"


def test_the_private_name_check_sees_one(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from spikenav.core import graph\nfrom spikenav.core.graph import _x\ngraph._y\nfrom spikenav.swp import _queue\n"
    )
    assert [use.split(" ", 1)[1] for use in _private_uses(bad)] == [
        "from spikenav.core.graph import _x",
        "spikenav.core.graph._y",
    ]


#: numpy, scipy.sparse, cyclonedds.idl.types: each library's own convention.
CONVENTIONAL_ALIASES = ("np", "sp", "t")


def test_modules_are_imported_under_their_own_names():
    # `K` meant a different module in each file that used it; a module's name says what it is.
    short = []
    for p in _sources():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for a in node.names:
                    if a.asname and len(a.asname) <= 2 and a.asname not in CONVENTIONAL_ALIASES:
                        short.append(f"{_where(p)}:{node.lineno} {a.name} as {a.asname}")
    assert short == [], "one- or two-letter aliases"
