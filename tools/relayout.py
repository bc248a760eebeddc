#!/usr/bin/env python3
"""Move spikenav into the layout of issue 28 (git mv + reference rewrites), deterministically.

    python relayout.py /path/to/checkout          # apply (a second run is a no-op)
    python relayout.py /path/to/checkout --dry-run  # print the moves only
    python relayout.py /path/to/checkout --commit   # apply and commit (moves, then the shims)

Steps, in this order, on the checkout's tracked files:

1. Every relative import in ``src/spikenav`` becomes absolute (ast, the level resolved against
   the module's OLD package), so moving a file cannot change what it imports.
2. Every tracked file under ``src/spikenav`` gets its new place from the tables below: an
   explicit per-module rule first, else the longest package-prefix rule (a module added to an
   old package later moves with its package), else it stays. A move whose destination already
   exists counts as done (that is what makes a second run a no-op).
3. References to moved modules are rewritten in src/, tests/, docs/, README.md, CONTRIBUTING.md,
   Makefile, pyproject.toml, mkdocs.yml and .ci/: import statements through the ast
   (``from a import b`` where ``a.b`` moved becomes ``from new.parent import new_name [as b]``),
   every other dotted ``spikenav.x.y`` (mock.patch targets, ``module:Class`` entry points,
   ``python -m``, docstring roles) by its longest moved prefix, ``src/spikenav/....py`` paths, and
   ``Path(__file__).parents[N]`` in moved files by their change of depth.
4. The files move (``git mv``); package __init__ files that only held a docstring of a package
   that is split up are removed; every new package gets a docstring (table PACKAGE_DOCS).
5. The module paths README.md names (plus EXTRA_SHIMS) keep working through thin shims at the
   old place that re-export the new module and warn (DeprecationWarning). ``spikenav.cli`` is
   a package now: ``python -m spikenav.cli`` runs ``cli/__main__.py``; the console script is
   ``spikenav.cli.main:main``.
6. docs/architecture.md gets (or refreshes) its layout section, between markers.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

# --------------------------------------------------------------------------------------------
# The mapping. Module rules: one old module (a .py file, or a package's __init__ when the name
# is a package) -> its new dotted name. Package rules: every file under the old package (that
# no module rule names) moves to the same relative place under the new package.
# --------------------------------------------------------------------------------------------
MODULE_MOVES: dict[str, str] = {
    # core: the nouns
    "spikenav.graph": "spikenav.core.graph",
    "spikenav.layers": "spikenav.core.layers",
    "spikenav.errors": "spikenav.core.errors",
    "spikenav.limits": "spikenav.core.limits",
    # learning
    "spikenav.eprop": "spikenav.learning.eprop",
    "spikenav.explore": "spikenav.learning.explore",
    "spikenav.agent": "spikenav.learning.agent",
    "spikenav.learn_bag": "spikenav.learning.bags",
    # worlds: the registry on top, one package per world
    "spikenav.world": "spikenav.worlds",
    "spikenav.world.aldrich": "spikenav.worlds.aldrich.twin",
    "spikenav.world.aldrich_world": "spikenav.worlds.aldrich.world",
    "spikenav.world.aldrich_fit": "spikenav.worlds.aldrich.fit",
    "spikenav.world.aldrich_build": "spikenav.worlds.aldrich.build",
    "spikenav.learning.replay": "spikenav.paper.training_replay",
    "spikenav.world.aldrich_check": "spikenav.paper.twin_check",
    "spikenav.world.bench": "spikenav.bench.simulator",
    # formats: what we read and write
    "spikenav.io.modelfile": "spikenav.formats.modelfile",
    "spikenav.io.gridfile": "spikenav.formats.gridfile",
    "spikenav.io.loadcheck": "spikenav.formats.loadcheck",
    "spikenav.io.legacy": "spikenav.formats.authors.legacy",
    "spikenav.io.plainpickle": "spikenav.formats.authors.plainpickle",
    "spikenav.io.routes": "spikenav.formats.authors.routes",
    "spikenav.data": "spikenav.formats.authors.data",
    "spikenav.io.bag_check": "spikenav.formats.bags.check",
    "spikenav.io.bag_read": "spikenav.formats.bags.read",
    "spikenav.io.bag_topics": "spikenav.formats.bags.topics",
    "spikenav.io.bag_types": "spikenav.formats.bags.msgtypes",
    "spikenav.io.bag_write": "spikenav.formats.bags.write",
    "spikenav.io.foxglove_log": "spikenav.formats.foxglove.log",
    "spikenav.io.foxglove_ws": "spikenav.formats.foxglove.websocket",
    "spikenav.io.nir_export": "spikenav.formats.nir.exporter",
    "spikenav.io.nir_import": "spikenav.formats.nir.importer",
    "spikenav.maps.nav2": "spikenav.formats.nav2.map_server",
    # runs: the state of a run on disk
    "spikenav.io.runfolder": "spikenav.runs.folder",
    "spikenav.io.trialstore": "spikenav.runs.trialstore",
    "spikenav.recording": "spikenav.runs.recording",
    # _util: below everything
    "spikenav.io.atomic": "spikenav._util.atomic",
    "spikenav.io.outpath": "spikenav._util.outpath",
    "spikenav.io.jsonio": "spikenav._util.jsonio",
    "spikenav.io.outpolicy": "spikenav._util.outpolicy",
    "spikenav.io.download": "spikenav._util.download",
    # paper: simulation (_sim) and the authors' data (_authors) side by side
    "spikenav.paper": "spikenav.paper.published",
    "spikenav.experiments.table2": "spikenav.paper.evaluation",
    "spikenav.experiments.adaptation": "spikenav.paper.adaptation_sim",
    "spikenav.experiments.learning": "spikenav.paper.learning_sim",
    "spikenav.experiments.simroutes": "spikenav.paper.table1_sim",
    "spikenav.reproduce.adaptation": "spikenav.paper.adaptation_authors",
    "spikenav.reproduce.learning": "spikenav.paper.learning_authors",
    "spikenav.reproduce.table1": "spikenav.paper.table1_authors",
    "spikenav.reproduce.table2": "spikenav.paper.table2_authors",
    "spikenav.reproduce.training": "spikenav.paper.training_authors",
    # gym
    "spikenav.gym": "spikenav.gym.env",
    "spikenav._gym_registration": "spikenav.gym.registration",
    # cli
    "spikenav.cli": "spikenav.cli.main",
}

PACKAGE_MOVES: dict[str, str] = {
    "spikenav.world.mujoco": "spikenav.worlds.mujoco",
    "spikenav.world": "spikenav.worlds.park",
    "spikenav.io": "spikenav.formats",
    "spikenav.maps": "spikenav.formats.nav2",
    "spikenav.experiments": "spikenav.paper",
    "spikenav.reproduce": "spikenav.paper",
    "spikenav.ros": "spikenav.ros.ros1",
    "spikenav.ros2": "spikenav.ros.ros2",
    "spikenav.commands": "spikenav.cli",
}

#: Package __init__ files of packages that are split or merged: they hold only a docstring and
#: give way to the new package's generated one. Any code in them stops the script.
DROP_INITS = {
    "spikenav.io": "spikenav.formats",
    "spikenav.experiments": "spikenav.paper",
    "spikenav.reproduce": "spikenav.paper",
    "spikenav.commands": "spikenav.cli",
}

#: Package data that moves with the module reading it (path below src/spikenav).
DATA_MOVES = {"data_registry.tsv": "formats/authors/data_registry.tsv"}

#: A dotted name kept as is when it stands alone (not followed by ``.x`` or ``:x``): it is
#: still valid (``python -m spikenav.cli``, ``import spikenav.cli``).
KEEP_EXACT = {"spikenav.cli"}

#: Literal edits a rule cannot infer, by OLD path below src (applied before the move; a
#: missing text is skipped, so a re-run or an edited file is fine).
EXPLICIT_EDITS = {
    # the MuJoCo truth cache is keyed by a hash of these packages' sources
    "spikenav/world/mujoco/truth_cache.py": [('_CODE = ("robot", "world")', '_CODE = ("robot", "worlds")')],
}

#: Old paths that keep a deprecation shim although README.md does not name them.
EXTRA_SHIMS = ("spikenav.errors", "spikenav.limits", "spikenav.io.atomic")

PACKAGE_DOCS: dict[str, str] = {
    "spikenav.core": "The nouns every layer shares: the waypoint graph, the cost layers, "
    "the errors and the input limits.\n\nNothing here imports another spikenav package "
    "except :mod:`spikenav._util`.",
    "spikenav.worlds": None,  # keeps the old spikenav.world docstring (the registry)
    "spikenav.worlds.park": "The synthetic park: the kinematic simulator the agent trains in (config, "
    "terrain, faults, lidar, legs and its compiled kernels).",
    "spikenav.worlds.aldrich": "The Aldrich Park twin: the park rebuilt from the authors' learned network "
    "(:mod:`.twin`), fitted (:mod:`.fit`) and driven (:mod:`.world`).",
    "spikenav.formats": "File formats: our model files, the authors' files, Nav2 maps, bags, Foxglove "
    "logs and NIR.\n\nEvery reader checks its input and raises a "
    ":class:`~spikenav.core.errors.SpikenavError` subclass; every writer is atomic.",
    "spikenav.formats.authors": "The authors' released data, read safely: network pickles (never through "
    "``pickle``), route logs, and where the data is (``spikenav data fetch``).",
    "spikenav.formats.bags": "ROS bags (ROS 1 and ROS 2, through rosbags): topic mapping, reading into "
    "typed streams, writing, and checking a damaged file.",
    "spikenav.formats.foxglove": "Foxglove: MCAP logs of a run and the live WebSocket server.",
    "spikenav.formats.nir": "The SWP network in NIR (Neuromorphic Intermediate Representation): export, "
    "and the planner rebuilt from a NIR file.",
    "spikenav.runs": "The state of a run on disk: the run folder, the trial store and the recording of a training run.",
    "spikenav.paper": "The paper's tables and figures: the evaluation engine, the statistics, and each "
    "result from simulation (``*_sim``) next to the same result from the authors' "
    "data (``*_authors``).\n\nEvery function returns plain dicts of builtins "
    "(JSON-ready); figures are drawn by :mod:`spikenav.report.figures`.",
    "spikenav.gym": "``spikenav/Park-v0``, a Gymnasium environment over any world "
    "(:mod:`.env`), registered by ``import spikenav`` without importing Gymnasium "
    "(:mod:`.registration`).",
    "spikenav.ros": "spikenav on ROS: :mod:`.ros1` (rospy, a real roscore) and :mod:`.ros2` (DDS without rclpy).",
    "spikenav.ros.ros2": "spikenav on ROS 2 over DDS (Cyclone DDS), without rclpy: messages, topics, "
    "tf, the node and the simulated park.",
    "spikenav.cli": "``spikenav <command>``: the command-line interface.\n\n:mod:`.main` builds the "
    "parser and runs a command; every other module is one command and provides "
    "``register(subparsers)``. ``python -m spikenav.cli`` runs :mod:`.__main__`.",
    "spikenav._util": None,  # keeps its own
}

TEXT_FILES = ("README.md", "CONTRIBUTING.md", "Makefile", "pyproject.toml", "mkdocs.yml")
TEXT_DIRS = ("src", "tests", "docs", ".ci")
TEXT_SUFFIXES = {".py", ".md", ".toml", ".yml", ".yaml", ".cfg", ".ini", ".txt", ".sh", ".js", ""}
MARK = "_MOVED_TO = "  # a line every shim and stub carries; such files never move

ARCH_BEGIN = "<!-- relayout:begin (generated by relayout.py; edit the script, not this block) -->"
ARCH_END = "<!-- relayout:end -->"
ARCHITECTURE = """\
## Layout

The package is laid out so that its directories show the architecture. Layers run one way, from
the bottom up:

```
_util -> core -> swp / planners -> robot -> learning / worlds / formats -> runs / ros
      -> paper / bench / sweep / report / viewer / gym -> cli
```

| package | holds | came from |
|---|---|---|
| `_util/` | atomic writes, output paths and the one output policy, JSON, downloads, the progress bar | `io/atomic`, `io/outpath`, `io/outpolicy`, `io/jsonio`, `io/download` |
| `core/` | the nouns: `graph`, `layers`, `errors`, `limits` | top-level modules |
| `model` | `Model`, the learned map: planned on (planning) and saved (formats) | stays at the top level (see below) |
| `swp/`, `planners/` | the SWP engines and the peer planners | unchanged (the engine split is kernel surgery, a later step) |
| `robot/` | controller, measurement pipeline, units | unchanged |
| `learning/` | `eprop`, `explore` (Lévy), the learning `step`, `agent`, `bags` (learning from bags) | `eprop.py`, `explore.py`, `agent.py`, `learn_bag.py` joined what `learning/` had |
| `worlds/` | the registry (`make_world`) on top; `park/`, `aldrich/` (the twin: `twin`, `fit`, `world`), `mujoco/` | `world/*`; `world/aldrich*.py` |
| `formats/` | `modelfile`, `gridfile`, `loadcheck`; `authors/` (legacy, plainpickle, routes, data); `bags/`; `foxglove/`; `nir/`; `nav2/` | `io/*` without the run state and the utilities; `data.py`; `maps/*` (`maps/nav2` is `nav2/map_server`) |
| `runs/` | run folder, trial store, recording | `io/runfolder`, `io/trialstore`, `recording.py` |
| `paper/` | the evaluation engine (`evaluation`), `stats`, the pipeline, and each table/figure from simulation (`*_sim`) next to the authors' data (`*_authors`); `published` (the paper's numbers); `twin_check` | `experiments/*`, `reproduce/*`, `paper.py`, `world/aldrich_check.py` |
| `bench/`, `sweep/`, `report/`, `viewer/` | benchmarks (with `simulator`, the timing of the simulator alone), sweeps, the report, the viewer | unchanged; `world/bench.py` |
| `gym/` | `env` (the environment), `registration` (no Gymnasium import at `import spikenav`) | `gym.py`, `_gym_registration.py` |
| `ros/` | `ros1/` (rospy), `ros2/` (DDS without rclpy) | `ros/*`, `ros2/*` |
| `cli/` | `main` (parser, error handling), one module per command; `python -m spikenav.cli` | `cli.py`, `commands/*` |

| layer (bottom up) | packages | holds |
|---|---|---|
| utilities | `_util/` | atomic writes, output guards and policy, JSON, downloads, progress |
| core | `core/` | the nouns: waypoint graph, cost layers (errors and limits sit with the utilities) |
| planning | `swp/`, `planners/` | the SWP engines and the peer planners |
| robot | `robot/` | controller and measurement pipeline |
| learning, worlds, formats | `learning/`, `worlds/`, `formats/` | the learning step, the simulated worlds, files |
| model | `model` | `Model`: planned on and saved through the layers below |
| runs, middleware | `runs/`, `learning/agent`, `learning/bags`, `ros/` | the loop, run state; ROS 1 and ROS 2 |
| evaluation | `paper/`, `bench/`, `sweep/`, `report/`, `viewer/`, `gym/` | tables, figures, benchmarks |
| interface | `cli/` | the command line; nothing below imports it |

A module may import only from its own layer or below. The move kept every import's meaning
(relative imports were made absolute first). `tests/test_architecture.py` holds the rule with
grimp's import graph (function-level imports included): no cycles between modules, nothing
below the CLI imports it, no module imports a deprecated path, and no import goes up a layer
except the five it lists, which may only be removed: the importers that build a `Model` (the
authors' pickle, Nav2 maps, Route Server graphs) sit in `formats/` beside the codecs the
model's own file format needs. `Model` stays at the top level, not in `core/`, because
`Model.plan` runs the planners and `Model.save` the model file format: a noun in `core/` could
do neither without importing upward.

Heavy optional dependencies (mujoco, brian2, rosbags, mcap, foxglove-sdk, dask, playwright)
are imported lazily, where they are used, so that `import spikenav` and the core commands need
only numpy, scipy and numba.

Why these names:

* `experiments/` and `reproduce/` were named the wrong way round (`reproduce/table2.py` called
  `experiments.table2`), and three names existed in both. In `paper/` the source is in the name:
  `table1_sim` / `table1_authors`, `learning_sim` / `learning_authors`, `adaptation_sim` /
  `adaptation_authors`. `experiments/table2.py`, which five packages import, is the evaluation
  engine and is named so (`paper/evaluation.py`); the Table II of the authors' data is
  `paper/table2_authors.py`.
* The registry of worlds (`make_world`) sits in `worlds/__init__.py` because it picks among all
  worlds; each world is its own package.
* `io/` was a grab bag: what every layer needs (atomic writes, output paths, JSON) went down to
  `_util/`, the run state up to `runs/`, and the file formats to `formats/`, one package per
  family. Inside a family package the family prefix is dropped (`io/bag_read.py` is
  `formats/bags/read.py`; `bag_types` is `msgtypes`, `nir_import` is `nir/importer`, since
  `types` shadows nothing but reads badly and `import` is a keyword).
* The old import paths that README.md documented keep working through shim modules that warn
  (`DeprecationWarning`); internal paths moved without shims.
* Model files store no module names, so files written before the move load unchanged.
"""


ARCH_EDITS = [
    (
        "Around the loop: file formats (`io/`, `maps/`), runs and their trial store (`io/runfolder.py`,\n"
        "`io/trialstore.py`), the evaluation of the paper's tables and figures (`experiments/`,\n"
        "`reproduce/`), the report and viewer (`report/`, `viewer/`), benchmarks (`bench/`), sweeps\n"
        "(`sweep/`), and the command line (`cli.py`, `commands/`, one module per command).",
        "Around the loop: file formats (`formats/`), runs and their trial store (`runs/`), the\n"
        "evaluation of the paper's tables and figures (`paper/`), the report and viewer (`report/`,\n"
        "`viewer/`), benchmarks (`bench/`), sweeps (`sweep/`), and the command line (`cli/`, one module\n"
        "per command). The layout below says where each piece lives.",
    )
]


# --------------------------------------------------------------------------------------------
def run(cmd: list[str], root: Path) -> str:
    return subprocess.run(cmd, cwd=root, check=True, capture_output=True, text=True).stdout


def module_of(rel: str) -> tuple[str, bool] | None:
    """``spikenav/io/atomic.py`` -> (``spikenav.io.atomic``, False); ``__init__.py`` -> package."""
    if not rel.endswith(".py"):
        return None
    parts = rel[:-3].split("/")
    if parts[-1] == "__init__":
        return ".".join(parts[:-1]), True
    return ".".join(parts), False


def path_of(module: str, is_pkg: bool) -> str:
    base = module.replace(".", "/")
    return f"{base}/__init__.py" if is_pkg else f"{base}.py"


def is_stub(path: Path) -> bool:
    return path.suffix == ".py" and MARK in path.read_text(encoding="utf-8")


def generated_init(dotted: str) -> str:
    return f'"""{PACKAGE_DOCS.get(dotted) or "Part of spikenav."}"""\n'


def is_generated_init(path: Path) -> bool:
    """A package __init__ this script wrote (``spikenav/ros/__init__.py`` after the move)."""
    if path.name != "__init__.py":
        return False
    dotted = ".".join(path.parent.parts[path.parent.parts.index("spikenav") :])
    return path.read_text(encoding="utf-8") == generated_init(dotted)


def new_place(rel: str) -> str | None:
    """The new path (below src/) of tracked file ``rel`` (below src/), or None if it stays."""
    if rel.removeprefix("spikenav/") in DATA_MOVES:
        return "spikenav/" + DATA_MOVES[rel.removeprefix("spikenav/")]
    mod = module_of(rel)
    if mod is not None:
        name, is_pkg = mod
        if name in MODULE_MOVES:
            target = MODULE_MOVES[name]
            # the package spikenav.cli (after the move) is not the module spikenav.cli
            old_kind_is_pkg = name in PACKAGE_MOVES or name in DROP_INITS
            if is_pkg == old_kind_is_pkg:
                return path_of(target, is_pkg)
    dotted_dir = rel.rsplit("/", 1)[0].replace("/", ".")
    if any(dotted_dir == new or dotted_dir.startswith(new + ".") for new in PACKAGE_MOVES.values()):
        return None  # already in a new package (spikenav.ros.ros2 is not an old spikenav.ros module)
    for old in sorted(PACKAGE_MOVES, key=len, reverse=True):
        new = PACKAGE_MOVES[old]
        if (dotted_dir == old or dotted_dir.startswith(old + ".")) and not (
            dotted_dir == new or dotted_dir.startswith(new + ".")
        ):
            return new.replace(".", "/") + rel[len(old.replace(".", "/")) :]
    return None


def plan_moves(root: Path) -> tuple[dict[str, str], list[str]]:
    """{old path below src: new path below src} for this run, and the __init__ files to drop."""
    src = root / "src"
    files = [f.removeprefix("src/") for f in run(["git", "ls-files", "src/spikenav"], root).split("\n") if f]
    moves, drops = {}, []
    for rel in files:
        if not (src / rel).exists() or is_stub(src / rel):
            continue
        mod = module_of(rel)
        if mod and mod[1] and mod[0] in DROP_INITS:
            tree = ast.parse((src / rel).read_text(encoding="utf-8"))
            if any(not (isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)) for n in tree.body):
                sys.exit(f"relayout: {rel} holds code; give it a module rule")
            drops.append(rel)
            continue
        target = new_place(rel)
        if target is None or target == rel:
            continue
        if (src / target).exists():  # moved by an earlier run, or a clash to resolve by hand
            if not is_generated_init(src / rel):
                print(f"relayout: warning: {rel} stays, {target} exists (a new rule or a rename is needed)")
            continue
        moves[rel] = target
    seen: dict[str, str] = {}
    for old, new in moves.items():
        if new in seen:
            sys.exit(f"relayout: {old} and {seen[new]} both move to {new}")
        seen[new] = old
    return moves, drops


def dotted_map(moves: dict[str, str], drops: list[str]) -> dict[str, str]:
    out = {}
    for old, new in moves.items():
        a, b = module_of(old), module_of(new)
        if a and b:
            out[a[0]] = b[0]
    for rel in drops:
        name = module_of(rel)[0]
        out.setdefault(name, DROP_INITS[name])
    return out


# --------------------------------------------------------------------------------------------
# Rewriting references
# --------------------------------------------------------------------------------------------
TOKEN = re.compile(r"(?<![\w./-])spikenav(?:\.[A-Za-z_]\w*)+")
SRC_PATH = re.compile(r"(?<![\w.])((?:src/)?)(spikenav/(?:\w+/)*\w+\.py)\b")
#: ``from spikenav.x import a, b as c`` anywhere (a code string), else a dotted name.
TEXT_REF = re.compile(
    r"(?<![\w.])from[ \t]+(?P<fmod>spikenav[\w.]*)[ \t]+import[ \t]+"
    r"(?P<fnames>\w+(?:[ \t]+as[ \t]+\w+)?(?:[ \t]*,[ \t]*\w+(?:[ \t]+as[ \t]+\w+)?)*)"
    r"|" + TOKEN.pattern
)
#: A whole ``from spikenav.x import a, b as c`` on one line (docs, doctests); others are plain text.
FROM_LINE = re.compile(r"^([ \t>]*)from\s+(spikenav[\w.]*)\s+import\s+([\w ,]+?)([ \t]*(?:#.*)?)$", re.M)
PARENTS = re.compile(r"(Path\(__file__\)(?:\.resolve\(\))?\.parents\[)(\d+)(\])")


class Rewriter:
    def __init__(self, names: dict[str, str], files: dict[str, str], modules: dict[str, bool]):
        self.names = names  # old dotted -> new dotted (moved this run)
        self.files = files  # old path below src -> new path below src
        self.modules = modules  # every module name of the old tree -> is it a package

    def dotted(self, name: str, exact_ok: bool = False) -> str:
        """Longest moved prefix of dotted ``name`` replaced."""
        parts = name.split(".")
        for k in range(len(parts), 1, -1):
            prefix = ".".join(parts[:k])
            if prefix in self.names:
                if k == len(parts) and prefix in KEEP_EXACT and not exact_ok:
                    return name
                return ".".join([self.names[prefix], *parts[k:]])
        return name

    def text(self, s: str) -> str:
        def tok(m: re.Match) -> str:
            if m.group("fmod"):  # ``from spikenav.x import y`` inside a string or prose: one line
                items = [
                    (b[0], b[2] if len(b) == 3 else None) for b in (p.split() for p in m.group("fnames").split(","))
                ]
                return "; ".join(
                    f"from {mod} import " + ", ".join(f"{n} as {a}" if a else n for n, a in its)
                    for mod, its in self.from_import(m.group("fmod"), items)
                )
            following = s[m.end() : m.end() + 1]
            return self.dotted(m.group(0), exact_ok=following == ":")

        s = TEXT_REF.sub(tok, s)
        return SRC_PATH.sub(lambda m: m.group(1) + self.files.get(m.group(2), m.group(2)), s)

    # -- import statements ------------------------------------------------------------------
    def from_import(self, module: str, names: list[tuple[str, str | None]]) -> list[tuple[str, list]]:
        """``from module import names`` -> [(module', names')...], the moved submodules split off."""
        groups: dict[str, list] = {}
        rest_module = self.dotted(module, exact_ok=True)
        for name, alias in names:
            full = f"{module}.{name}"
            if name != "*" and full in self.names:
                parent, leaf = self.names[full].rsplit(".", 1)
                groups.setdefault(parent, []).append((leaf, alias or (name if leaf != name else None)))
            else:
                groups.setdefault(rest_module, []).append((name, alias))
        return list(groups.items())

    def python(self, source: str, old_module: str | None, is_pkg: bool) -> str:
        tree = ast.parse(source)
        lines = source.splitlines(keepends=True)
        starts = [0]
        for line in lines:
            starts.append(starts[-1] + len(line))

        def offset(lineno: int, col: int) -> int:
            return starts[lineno - 1] + len(lines[lineno - 1].encode()[:col].decode())

        edits = []
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                a, b = offset(node.lineno, node.col_offset), offset(node.end_lineno, node.end_col_offset)
                new = self.statement(node, source[a:b], old_module, is_pkg, lines[node.lineno - 1], node.col_offset)
                if new is not None:
                    edits.append((a, b, new))
        out, pos = [], 0
        for a, b, new in sorted(edits):
            out.append(self.outside(source[pos:a], old_module))
            out.append(new)
            pos = b
        out.append(self.outside(source[pos:], old_module))
        return "".join(out)

    def outside(self, chunk: str, old_module: str | None) -> str:
        return self.markdown(chunk)  # docstrings' doctests (``>>> from spikenav.x import y``) too

    def statement(self, node, text: str, old_module, is_pkg, first_line: str, col: int) -> str | None:
        line_start = first_line.encode()[:col].decode()
        sep = "\n" + line_start if not line_start.strip() else "; "
        if isinstance(node, ast.Import):
            parts, changed = [], False
            for alias in node.names:
                new = self.dotted(alias.name, exact_ok=True)
                if new != alias.name:
                    changed = True
                    # `import a.b` binds a; usages `a.b.x` are rewritten as text
                parts.append(f"{new} as {alias.asname}" if alias.asname else new)
            return f"import {', '.join(parts)}" if changed else None
        module = node.module or ""
        if node.level:
            if old_module is None:
                return None
            base = old_module.split(".") if is_pkg else old_module.split(".")[:-1]
            base = base[: len(base) - node.level + 1]
            module = ".".join(base + ([module] if module else []))
        if not module.startswith("spikenav"):
            return None
        names = [(a.name, a.asname) for a in node.names]
        groups = self.from_import(module, names)
        if len(groups) == 1 and groups[0][1] == names:
            new_module = groups[0][0]
            if new_module == node.module and not node.level:
                return None
            return re.sub(r"^from\s+[.\w]*(\s+import)", lambda m: f"from {new_module}{m.group(1)}", text, count=1)
        stmts = []
        for mod, items in groups:
            listed = ", ".join(f"{n} as {a}" if a else n for n, a in items)
            stmt = f"from {mod} import {listed}"
            if len(line_start) + len(stmt) > 110:
                inner = "".join(f"{line_start}    {n} as {a},\n" if a else f"{line_start}    {n},\n" for n, a in items)
                stmt = f"from {mod} import (\n{inner}{line_start})"
            stmts.append(stmt)
        return sep.join(stmts)

    def short_paths(self, s: str) -> str:
        """Docs: backticked paths below spikenav/ (```world/leg.py```, ```io/```) to their new place."""

        def sub(m: re.Match) -> str:
            short = m.group(1)
            if short.endswith("/"):
                old = "spikenav." + short[:-1].replace("/", ".")
                new = self.names.get(old) if self.modules.get(old) else None  # a package, not cli.py
                return f"`{new.removeprefix('spikenav.').replace('.', '/')}/`" if new else m.group(0)
            new = self.files.get("spikenav/" + short)
            return f"`{new.removeprefix('spikenav/')}`" if new else m.group(0)

        return re.sub(r"`((?:\w+/)*\w+(?:\.py|/))`", sub, s)

    def markdown(self, s: str) -> str:
        """Text files: ``from x import y`` lines through the import rules, the rest as text."""

        def line(m: re.Match) -> str:
            indent, module, names = m.group(1), m.group(2), m.group(3)
            items = []
            for part in names.split(","):
                bits = part.split()
                if len(bits) == 1:
                    items.append((bits[0], None))
                elif len(bits) == 3 and bits[1] == "as":
                    items.append((bits[0], bits[2]))
                else:
                    return self.text(m.group(0))
            groups = self.from_import(module, items)
            return "\n".join(
                indent + f"from {mod} import " + ", ".join(f"{n} as {a}" if a else n for n, a in its)
                for mod, its in groups
            ) + m.group(4)

        return FROM_LINE.sub(line, self.text_keep(s))

    def text_keep(self, s: str) -> str:
        """Text rewrite of every line that is not a ``from spikenav... import`` line."""
        out = []
        for ln in s.splitlines(keepends=True):
            out.append(ln if FROM_LINE.match(ln.rstrip("\n")) else self.text(ln))
        return "".join(out)


def fix_parents(source: str, old_rel: str, new_rel: str) -> str:
    """``Path(__file__).parents[N]`` that reach the spikenav dir or above follow the change of depth."""
    old_top = len(old_rel.split("/")) - 2  # index of src/spikenav in parents of the old file
    delta = len(new_rel.split("/")) - len(old_rel.split("/"))

    def sub(m: re.Match) -> str:
        n = int(m.group(2))
        return f"{m.group(1)}{n + delta if n >= old_top else n}{m.group(3)}"

    return PARENTS.sub(sub, source) if delta else source


# --------------------------------------------------------------------------------------------
def shim_source(old: str, new: str, is_pkg: bool) -> str:
    # The forwarding itself is spikenav._util.moved.forward (python -m old.path runs the new module).
    return f'''"""Deprecated: moved to :mod:`{new}` (see docs/architecture.md, "Layout")."""

from spikenav._util.moved import forward

{MARK}"{new}"
forward(globals(), _MOVED_TO)
'''


def stub_package_source(old: str) -> str:
    return f'''"""Deprecated package: only the old import paths README.md named live here (see docs/architecture.md)."""

{MARK}None
'''


SHIM_TEST = '''"""The old import paths README.md documented still work, and warn (written by relayout.py)."""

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
                yield ".".join(parts), line[len(MARK):].strip('"')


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
'''


def write(path: Path, text: str) -> bool:
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return True


CHANGELOG_ENTRY = """### Changed
- **Layout** (issue 28, by `relayout.py`): the package's directories show its layers: `_util/`,
  `core/`, `learning/`, `worlds/` (`park/`, `aldrich/`, `mujoco/`), `formats/` (`authors/`, `bags/`,
  `foxglove/`, `nir/`, `nav2/`), `runs/`, `paper/`, `gym/`, `ros/` (`ros1/`, `ros2/`), `cli/`; the
  table and the reasons are in docs/architecture.md, "Layout". Relative imports are absolute. The
  old import paths README.md documented still work and warn (`DeprecationWarning`). The console
  script's entry point is `spikenav.cli.main:main` (an editable install needs `pip install -e .`
  again); `python -m spikenav.cli` is unchanged. Results and model files are unchanged.
"""


def changelog_edit(text: str) -> str:
    """The layout entry at the end of the Unreleased section (once)."""
    if "**Layout** (issue 28, by `relayout.py`)" in text or "## [Unreleased]" not in text:
        return text
    start = text.index("## [Unreleased]")
    end = text.find("\n## [", start + 1)
    end = len(text) if end < 0 else end + 1
    body = text[:end].rstrip("\n") + "\n"
    return body + CHANGELOG_ENTRY + ("\n" + text[end:] if text[end:] else "")


def architecture_edits(text: str) -> str:
    """The old layer table and the plan for this move give way to the layout block (it holds both)."""
    for heading in ("## Layers of the code", "## Where this is going"):
        text = re.sub(
            re.escape(heading) + r"\n.*?(?=^## |^" + re.escape(ARCH_BEGIN) + r"|\Z)", "", text, flags=re.S | re.M
        )
    for before, after in ARCH_EDITS:
        text = text.replace(before, after)
    return text


def git_commit(root: Path, message: str) -> None:
    """Commit the result (two commits: the moves stay renames in git's eyes, the shims come after)."""
    subprocess.run(
        ["find", "src", "-name", "__pycache__", "-prune", "-exec", "rm", "-rf", "{}", "+"], cwd=root, check=True
    )
    run(["git", "add", "-A", *(p for p in (*TEXT_DIRS, *TEXT_FILES, "CHANGELOG.md") if (root / p).exists())], root)
    run(["git", "commit", "-q", "--no-verify", "-m", message], root)


def text_files(root: Path) -> list[Path]:
    listed = run(["git", "ls-files", *TEXT_DIRS, *TEXT_FILES], root).split("\n")
    out = []
    for rel in listed:
        p = root / rel
        if rel and p.is_file() and (p.suffix in TEXT_SUFFIXES or p.name in TEXT_FILES):
            if "hostile_corpus" in rel:
                continue
            try:
                p.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                continue
            out.append(p)
    return out


def readme_shims(root: Path, names: dict[str, str], old_modules: dict[str, bool]) -> dict[str, str]:
    """Old module paths README.md names (plus EXTRA_SHIMS) that moved: {old: new}."""
    readme = (root / "README.md").read_text(encoding="utf-8")
    wanted = set(EXTRA_SHIMS)
    for tok in TOKEN.findall(readme):
        parts = tok.split(".")
        for k in range(len(parts), 1, -1):
            if ".".join(parts[:k]) in old_modules:
                wanted.add(".".join(parts[:k]))
                break
    return {old: names[old] for old in sorted(wanted) if old in names and old not in KEEP_EXACT}


def main(argv: list[str]) -> int:
    root = Path(argv[0]).resolve()
    dry = "--dry-run" in argv
    commit = "--commit" in argv
    src = root / "src"
    moves, drops = plan_moves(root)
    if dry:
        for old, new in sorted(moves.items()):
            print(f"{old} -> {new}")
        for rel in drops:
            print(f"{rel} -> (removed)")
        return 0
    names = dotted_map(moves, drops)
    old_modules = {}
    for f in run(["git", "ls-files", "src/spikenav"], root).split("\n"):
        mod = module_of(f.removeprefix("src/"))
        if mod:
            old_modules[mod[0]] = mod[1]
    rw = Rewriter(names, moves, old_modules)
    shims = readme_shims(root, names, old_modules)

    # 1 + 3: rewrite in place, before moving (relative imports resolve against the old names)
    changed = 0
    for path in text_files(root):
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(root).as_posix()
        if path.suffix == ".py":
            if is_stub(path):
                continue
            mod = module_of(rel.removeprefix("src/")) if rel.startswith("src/") else None
            new = rw.python(text, mod[0] if mod else None, bool(mod and mod[1]))
            below = rel.removeprefix("src/")
            for before, after in EXPLICIT_EDITS.get(below, ()):
                new = new.replace(before, after)
            if below in moves:
                new = fix_parents(new, below, moves[below])
        else:
            if rel == "docs/architecture.md":
                text = architecture_edits(text)
            new = rw.markdown(text)
            if path.suffix == ".md":
                new = rw.short_paths(new)
        if rel == "pyproject.toml":
            new = new.replace('spikenav = ["data_registry.tsv"]', '"spikenav.formats.authors" = ["data_registry.tsv"]')
        if new != text:
            path.write_text(new, encoding="utf-8")
            changed += 1

    # 2 + 4: move, drop split packages' __init__
    for old, new in sorted(moves.items()):
        (src / new).parent.mkdir(parents=True, exist_ok=True)
        run(["git", "mv", f"src/{old}", f"src/{new}"], root)
    for rel in drops:
        run(["git", "rm", "-q", "-f", f"src/{rel}"], root)

    # new packages: every directory with .py files is a package with a docstring
    for d in sorted({p.parent for p in (src / "spikenav").rglob("*.py") if "__pycache__" not in p.parts}):
        init = d / "__init__.py"
        dotted = d.relative_to(src).as_posix().replace("/", ".")
        doc = PACKAGE_DOCS.get(dotted)
        if not init.exists():
            write(init, generated_init(dotted))
        elif doc and not init.read_text(encoding="utf-8").lstrip().startswith(('"""', "'''", 'r"""')):
            write(init, f'"""{doc}"""\n' + init.read_text(encoding="utf-8"))
    write(
        src / "spikenav/cli/__main__.py",
        '"""``python -m spikenav.cli``: the same as the ``spikenav`` command."""\n\n'
        "from spikenav.cli.main import main\n\n"
        'if __name__ == "__main__":\n    raise SystemExit(main())\n',
    )

    # 6: the layout section of docs/architecture.md
    arch = root / "docs/architecture.md"
    if arch.exists():
        text = arch.read_text(encoding="utf-8")
        block = f"{ARCH_BEGIN}\n{ARCHITECTURE}{ARCH_END}"
        if ARCH_BEGIN in text:
            text = re.sub(re.escape(ARCH_BEGIN) + r".*?" + re.escape(ARCH_END), lambda m: block, text, flags=re.S)
        else:
            text = text.rstrip("\n") + "\n\n" + block + "\n"
        write(arch, text)

    changelog = root / "CHANGELOG.md"
    if moves and changelog.exists():
        write(changelog, changelog_edit(changelog.read_text(encoding="utf-8")))

    if commit and moves:
        git_commit(
            root,
            "relayout: the package in the layout of issue 28 (moves and rewrites by relayout.py)\n\n"
            "Relative imports made absolute, modules moved with git mv, references rewritten; see\n"
            "docs/architecture.md, Layout. Nothing else changes.",
        )

    # 5: shims at the old README-named paths (their parent packages become stubs)
    for old, new in shims.items():
        old_is_pkg = old_modules[old]
        path = src / path_of(old, old_is_pkg)
        write(path, shim_source(old, new, old_is_pkg))
        parts = old.split(".")
        for k in range(len(parts) - 1, 1, -1):
            parent_init = src / path_of(".".join(parts[:k]), True)
            parent = ".".join(parts[:k])
            if not parent_init.exists():
                forwards = parent in names and parent not in DROP_INITS
                write(
                    parent_init, shim_source(parent, names[parent], True) if forwards else stub_package_source(parent)
                )
    if shims or (root / "tests/test_layout_shims.py").exists():
        write(root / "tests/test_layout_shims.py", SHIM_TEST)

    if commit and shims:
        git_commit(root, "relayout: old import paths README.md documented keep working, with a DeprecationWarning")

    run(["git", "add", "-A", "src", "tests", "docs"], root)
    subprocess.run(
        ["find", "src", "-name", "__pycache__", "-prune", "-exec", "rm", "-rf", "{}", "+"], cwd=root, check=True
    )
    subprocess.run(["find", "src", "-mindepth", "1", "-type", "d", "-empty", "-delete"], cwd=root, check=True)
    unmapped = sorted(
        f
        for f in run(["git", "ls-files", "src/spikenav"], root).split("\n")
        if f.count("/") == 2 and f.endswith(".py") and not is_stub(root / f) and f.rsplit("/", 1)[1] != "__init__.py"
    )
    print(
        f"relayout: {len(moves)} files moved, {len(drops)} removed, {changed} files rewritten, "
        f"{len(shims)} shims; top-level modules left: {', '.join(unmapped) or 'none'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]) if sys.argv[1:] else "usage: relayout.py CHECKOUT [--dry-run | --commit]")
