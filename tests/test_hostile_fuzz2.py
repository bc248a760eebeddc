"""Round two fuzz: the classes, not the instances.

* **Output aliasing**, derived from the commands' own declarations (spikenav._util.outpolicy):
  for every command, every output (side outputs and a folder's files included) is pointed at
  every input and every other output, by the same path, a ``..`` detour, a symlink and a hard
  link; and every side output is pre-created as a user's file. Each must end with one line and
  exit 2 and leave every file unchanged (by sha256).
* **Numbers of every size in every format** (hypothesis, derandomized): integers up to 400
  digits, floats, exponents, ``inf``/``nan``, other scripts' digits, in argv, a map YAML, a
  GeoJSON graph and a topic TOML: exit 0 or one line and exit 2, never a traceback.

Every case runs in a forked child with a timeout and an address-space cap (``fuzz_server``).
Containers with flipped bytes and huge lengths: ``test_hostile_containers.py``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz_server import ForkServer
from spikenav import Model
from spikenav._util import outpolicy
from spikenav.cli.main import build_parser
from test_hostile_outputs import snapshot

#: Every command that writes, with every path it takes given (tokens in braces are files of BASE).
TEMPLATES = [
    [
        "learn-bag",
        "{bag}",
        "--model",
        "{m}",
        "-o",
        "o1.npz",
        "--topics",
        "{toml}",
        "--calibration",
        "{cal}",
        "--mcap",
        "o2.mcap",
    ],
    ["view", "{m}"],
    ["view", "{run}", "-o", "o1.html"],
    ["import-map", "{yaml}", "--mask", "k={mask}", "-o", "o1.npz"],
    ["export-map", "--model", "{m}", "-o", "o1.yaml"],
    ["import-graph", "{geo}", "-o", "o1.npz"],
    ["export-graph", "--model", "{m}", "-o", "o1.geojson"],
    ["export-nir", "--model", "{m}", "-o", "o1.nir"],
    ["import-legacy", "{pkl}", "-o", "o1.npz"],
    ["show", "--model", "{m}", "-o", "o1.svg"],
    ["plan", "--model", "{m}", "--start", "0,0", "--goal", "1,1", "--figure", "o1.svg"],
    ["train", "--trials", "1", "--out", "o1", "--bag", "o2.bag", "--mcap", "o3.mcap"],
    ["sweep", "{spec}", "--out", "o1"],
    ["report", "{m}", "-o", "o1"],
    ["reproduce", "table2", "--network", "{pkl}", "--figures", "o1"],
    ["bench", "--model", "{m}", "--out", "o1.json"],
    ["ros", "sim", "--topics", "{toml}", "--record", "o1.bag", "--write-model", "o2.npz"],
    [
        "ros",
        "run",
        "--model",
        "{m}",
        "--out",
        "o1",
        "--topics",
        "{toml}",
        "--calibration",
        "{cal}",
        "--record-inputs",
        "o2.bag",
        "--mcap",
        "o3.mcap",
    ],
]
FILES = {
    "bag": "drive.bag",
    "m": "m.npz",
    "toml": "topics.toml",
    "cal": "cal.json",
    "yaml": "base.yaml",
    "mask": "mask.yaml",
    "geo": "g.geojson",
    "pkl": "net.pkl",
    "spec": "spec.toml",
    "run": "run",
}


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> Path:
    from PIL import Image

    d = tmp_path_factory.mktemp("base")
    m = Model.grid(4, 4, 5.0)
    m.layers.values = np.random.default_rng(0).uniform(1, 10, m.layers.values.shape)
    m.save(d / "m.npz")
    (d / "run").mkdir()
    m.save(d / "run" / "model.npz")
    (d / "run" / "config.json").write_text('{"format": "spikenav-run"}')
    (d / "drive.bag").write_bytes(b"#ROSBAG V2.0\n" + bytes(64))
    (d / "topics.toml").write_text("[topics]\n")
    (d / "cal.json").write_text("{}\n")
    for name in ("base", "mask"):
        Image.fromarray(np.full((5, 5), 254, np.uint8)).save(d / f"{name}.pgm")
        (d / f"{name}.yaml").write_text(f"image: {name}.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n")
    (d / "g.geojson").write_text('{"type": "FeatureCollection", "features": []}')
    (d / "net.pkl").write_bytes(b"not a pickle")
    (d / "spec.toml").write_text("[sweep]\nseed = [0]\n")
    return d


def argv_of(template) -> list[str]:
    return [t.format(**FILES) if "{" in t else t for t in template]


def declared(argv, cwd: Path):
    """The inputs (files) and outputs ``(path, kind, named, owned_by_marker)`` the command declares."""
    old = os.getcwd()
    os.chdir(cwd)
    try:
        args = build_parser().parse_args(argv)
        decl = args.declare(args)
        inputs = [Path(os.path.relpath(p, cwd)) for p in outpolicy._input_files(decl.inputs)]
        outs = []
        for o in decl.outputs:
            outs.append((str(o.path), o.kind, o.named, None, o.option))
            # a file that marks a folder as the command's own (a run's config.json) may be replaced
            outs += [(str(Path(o.path) / f), "file", False, o, o.option) for f in o.files]
        return inputs, outs
    finally:
        os.chdir(old)


def _marks_folder(folder: Path, path: str, out) -> bool:
    """Whether a user's file at ``path`` would make its folder output "the command's own"."""
    if out is None or out.owned is None:
        return False
    probe = folder / "probe"
    shutil.rmtree(probe, ignore_errors=True)
    (probe / path).parent.mkdir(parents=True)
    (probe / path).write_text("x")
    try:
        return bool(out.owned(probe / out.path))
    finally:
        shutil.rmtree(probe)


WAYS = ("same", "symlink", "dotdot", "hardlink")


def cases(base: Path):
    """Cases from the declarations: every file output pointed at every input and every other
    output (one of WAYS per pair, in turn, so every way is used), and every side output
    pre-created as a user's file."""
    found = []
    turn = 0
    for template in TEMPLATES:
        argv = argv_of(template)
        inputs, outs = declared(argv, base)
        for path, kind, named, folder_out, option in outs:
            if kind != "file":
                continue
            # a side output named after this output (its option "-o (its PGM)") moves with it
            targets = [str(i) for i in inputs] + [
                p for p, k, _, _, opt in outs if k == "file" and p != path and not opt.startswith(f"{option} (")
            ]
            for target in targets:
                ways = WAYS if named else ("symlink", "hardlink")
                found.append((argv, path, named, target, ways[turn % len(ways)]))
                turn += 1
            if not named and not _marks_folder(base, path, folder_out):
                found.append((argv, path, named, None, "users-file"))
    return found


def realise(folder: Path, argv, path, named, target, how) -> list[str]:
    out = folder / path
    if how == "users-file":
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text("the user's own file\n")
        return argv
    t = folder / target
    if not t.exists():  # another output: make it exist, so a hard link can name it
        t.parent.mkdir(parents=True, exist_ok=True)
        t.write_text("written earlier\n")
    if how == "same":
        return [target if a == path else a for a in argv]
    if how == "dotdot":
        (folder / "sub").mkdir(exist_ok=True)
        return [f"sub/../{target}" if a == path else a for a in argv]
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists() or out.is_symlink():
        return argv
    if how == "symlink":
        out.symlink_to(t.resolve())
    else:
        os.link(t, out)
    return argv


@pytest.fixture(scope="module")
def server():
    s = ForkServer(3 << 30, 60.0)
    yield s
    s.close()


def test_every_declared_alias_is_refused_and_nothing_changes(base, server, tmp_path):
    all_cases = cases(base)
    assert len(all_cases) > 60  # derived from the declarations: every command's outputs x inputs x ways
    failures = []
    assert {c[4] for c in all_cases} == {*WAYS, "users-file"}
    for k, (argv, path, named, target, how) in enumerate(all_cases):
        folder = tmp_path / f"c{k}"
        shutil.copytree(base, folder, symlinks=True)
        run_argv = realise(folder, argv, path, named, target, how)
        before = snapshot(folder)
        res = server.run(run_argv, folder)
        err = res["stderr"].strip()
        ok = res["code"] == 2 and len(err.splitlines()) == 1 and "Traceback" not in err and snapshot(folder) == before
        if not ok:
            failures.append(f"{' '.join(run_argv)} [{path} -> {target} by {how}]: exit {res['code']} {err[-300:]}")
        shutil.rmtree(folder)
    assert not failures, f"{len(failures)} of {len(all_cases)}:\n" + "\n".join(failures[:20])


# ---------------------------------------------------------------------- numbers
def number_texts():
    ints = st.integers(min_value=-(10**400), max_value=10**400).map(str)
    floats = st.floats(allow_nan=True, allow_infinity=True).map(repr)
    odd = st.sampled_from(
        [
            "inf",
            "-inf",
            "nan",
            ".inf",
            "1e999",
            "-1e-999",
            "1.0e+300",
            "1e-3",
            "٣",
            "１２",
            "1_0",
            "0x1f",
            "+.5",
            "9" * 400,
            "1e" + "9" * 30,
            "",
        ]
    )
    exps = st.tuples(st.integers(-9999, 9999), st.integers(-400, 400)).map(lambda t: f"{t[0]}e{t[1]}")
    return st.one_of(ints, floats, odd, exps)


def _number_case(folder: Path, fmt: str, text: str) -> list[str]:
    if fmt == "argv":
        return ["plan", "--model", "m.npz", "--start", f"{text},0", "--goal", "1,1"]
    if fmt == "yaml":
        (folder / "base.yaml").write_text(f"image: base.pgm\nresolution: {text}\norigin: [{text}, 0, 0]\n")
        return ["import-map", "base.yaml", "-o", "o.npz"]
    if fmt == "geojson":
        doc = (
            '{"type": "FeatureCollection", "features": [{"type": "Feature", "geometry": {"type": "Point", '
            f'"coordinates": [{text}, 0]}}, "properties": {{"id": {text}}}}}]}}'
        )
        (folder / "g.geojson").write_text(doc)
        return ["import-graph", "g.geojson", "-o", "o.npz"]
    (folder / "topics.toml").write_text(f"[frame]\norigin = [{text}, 0]\n[robot]\ntimeout_s = {text}\n")
    return ["learn-bag", "drive.bag", "--model", "m.npz", "-o", "o.npz", "--topics", "topics.toml"]


@settings(max_examples=50, deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
@given(fmt=st.sampled_from(["argv", "yaml", "geojson", "toml"]), text=number_texts())
def test_numbers_of_every_size_in_every_format(base, server, tmp_path_factory, fmt, text):
    folder = tmp_path_factory.mktemp("num")
    shutil.copytree(base, folder, dirs_exist_ok=True)
    argv = _number_case(folder, fmt, text)
    keep = {k: v for k, v in snapshot(folder).items() if not k.startswith("o.")}
    res = server.run(argv, folder)
    err = res["stderr"].strip()
    assert res["code"] in (0, 2), (argv, err[-2000:])
    assert "Traceback" not in err, err[-2000:]
    assert res["code"] == 0 or len(err.splitlines()) == 1, err
    after = snapshot(folder)
    assert {k: after.get(k) for k in keep} == keep
    if res["code"] == 0 and fmt == "yaml":
        meta = json.loads(__import__("zipfile").ZipFile(folder / "o.npz").read("meta.json"))
        assert np.isfinite(meta["meta"]["map"]["resolution"])
    shutil.rmtree(folder)
