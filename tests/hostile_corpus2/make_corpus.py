"""The second hostile corpus (issue 29's findings), generated rather than stored as blobs.

``python tests/hostile_corpus2/make_corpus.py DIR`` writes one folder per case into DIR, each
with its files and ``case.json``: ``{"argv": [...], "expect": [codes], "may_create": [names]}``.
``tests/test_hostile_corpus2.py`` runs every case in a forked child with a timeout and checks
the exit code and, by sha256, that no file the command did not create changed.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np


def _model(path: Path) -> None:
    from spikenav import Model

    m = Model.grid(4, 4, 5.0)
    m.layers.values = np.random.default_rng(0).uniform(1, 10, m.layers.values.shape)
    m.save(path)


def _map(d: Path, name: str, **fields) -> None:
    from PIL import Image

    Image.fromarray(np.full((5, 5), 254, np.uint8)).save(d / f"{name}_img.pgm")
    doc = {"image": f"{name}_img.pgm", "resolution": "0.5", "origin": "[0, 0, 0]", **fields}
    (d / f"{name}.yaml").write_text("".join(f"{k}: {v}\n" for k, v in doc.items()))


def _graph(ids=(0, 1), layers=None) -> str:
    nodes = [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [float(k), 0.0]}, "properties": {"id": i}}
        for k, i in enumerate(ids)
    ]
    edge = {
        "type": "Feature",
        "geometry": {"type": "MultiLineString", "coordinates": [[[0, 0], [1, 0]]]},
        "properties": {
            "id": 99,
            "startid": ids[0],
            "endid": ids[1],
            "cost": 1.0,
            "metadata": {"layers": layers} if layers else {},
        },
    }
    return json.dumps({"type": "FeatureCollection", "features": nodes + [edge]})


def _common(d: Path) -> None:
    _model(d / "m.npz")
    (d / "drive.bag").write_bytes(b"#ROSBAG V2.0\n" + bytes(64))
    (d / "topics.toml").write_text("[topics]\n")
    (d / "cal.json").write_text("{}\n")
    run = d / "run"
    run.mkdir()
    _model(run / "model.npz")
    (run / "config.json").write_text('{"format": "spikenav-run"}\n')
    (run / "trials.sqlite").write_bytes(b"SQLite format 3\x00" + bytes(84))


LEARN = ["learn-bag", "drive.bag", "--model", "m.npz", "-o", "m2.npz"]


def _cases():
    """(name, argv, expect, setup) of every finding; setup(d) adds the case's own files."""

    def fifo(name):
        return lambda d: os.mkfifo(d / name)

    def users(name, text="the user's own file\n"):
        return lambda d: (d / name).write_text(text)

    def link_out(d):
        (d / "elsewhere").mkdir()
        (d / "elsewhere" / "precious.svg").write_text("not ours")
        (d / "fig.svg").symlink_to(d / "elsewhere" / "precious.svg")

    def user_folder(d):
        (d / "mine").mkdir()
        (d / "mine" / "model.npz").write_bytes(b"my model")
        (d / "mine" / "truth.npz").write_bytes(b"my truth")

    def masks70(d):
        for k in range(70):
            _map(d, f"k{k}")

    yield "table-is-bag", LEARN + ["--table", "drive.bag"], [2], None
    yield "table-is-model", LEARN + ["--table", "m.npz"], [2], None
    yield "mcap-is-out", LEARN + ["--mcap", "m2.npz"], [2], None
    yield "topics-is-table", LEARN + ["--topics", "topics.toml", "--table", "topics.toml"], [2], None
    yield "calibration-is-table", LEARN + ["--calibration", "cal.json", "--table", "cal.json"], [2], None
    for f in ("model.npz", "config.json", "trials.sqlite"):
        yield f"view-over-run-{f}", ["view", "run", "-o", f"run/{f}"], [2], None
    yield "import-map-over-image", ["import-map", "base.yaml", "-o", "base_img.pgm"], [2], lambda d: _map(d, "base")
    yield (
        "import-map-over-mask-image",
        ["import-map", "base.yaml", "--mask", "k=mask.yaml", "-o", "mask_img.pgm"],
        [2],
        lambda d: (_map(d, "base"), _map(d, "mask")),
    )
    yield "train-into-users-folder", ["train", "--trials", "1", "--out", "mine"], [2], user_folder
    yield "train-mcap-is-run-model", ["train", "--trials", "1", "--out", "run2", "--mcap", "run2/model.npz"], [2], None
    yield (
        "train-bag-is-mcap",
        ["train", "--trials", "1", "--out", "run2", "--bag", "x.bag", "--mcap", "x.bag"],
        [2],
        None,
    )
    yield (
        "train-bag-is-run-model",
        ["train", "--trials", "1", "--out", "run2", "--bag", "run2/model.npz", "--bag-format", "sqlite3"],
        [2],
        None,
    )
    yield "out-through-symlink", ["show", "--model", "m.npz", "-o", "fig.svg"], [2], link_out
    yield "view-default-page-users", ["view", "m.npz"], [2], users("m.html")
    yield "legs-table-users", LEARN, [2], users("m2.legs.csv")
    yield "export-map-pgm-users", ["export-map", "--model", "m.npz", "-o", "out.yaml"], [2], users("out.pgm")
    yield "fetch-timeout-inf", ["data", "fetch", "--timeout", "inf", "--dir", "cache"], [2], None
    yield (
        "fetch-target-fifo",
        ["data", "fetch", "--only", "network", "--dir", "cache", "--base-url", "http://127.0.0.1:9", "--timeout", "2"],
        [2],
        lambda d: ((d / "cache").mkdir(), os.mkfifo(d / "cache" / "fixed_wgts.pkl")),
    )
    yield "bag-is-fifo", ["learn-bag", "pipe.bag", "--model", "m.npz", "-o", "m2.npz"], [2], fifo("pipe.bag")
    yield "topics-is-fifo", LEARN + ["--topics", "pipe.toml"], [2], fifo("pipe.toml")
    yield "plan-start-26-digits", ["plan", "--model", "m.npz", "--start", "9" * 26 + ",0", "--goal", "1,1"], [2], None
    yield "plan-start-arabic-indic", ["plan", "--model", "m.npz", "--start", "٣,٤", "--goal", "1,1"], [2], None
    yield (
        "resolution-400-digits",
        ["import-map", "base.yaml", "-o", "o.npz"],
        [2],
        lambda d: _map(d, "base", resolution="9" * 400),
    )
    yield (
        "resolution-1e300",
        ["import-map", "base.yaml", "-o", "o.npz"],
        [2],
        lambda d: _map(d, "base", resolution="1.0e+300"),
    )
    yield (
        "origin-400-digits",
        ["import-map", "base.yaml", "-o", "o.npz"],
        [2],
        lambda d: _map(d, "base", origin=f"[{'9' * 400}, 0, 0]"),
    )
    yield (
        "threshold-400-digits",
        ["import-map", "base.yaml", "-o", "o.npz"],
        [2],
        lambda d: _map(d, "base", occupied_thresh="9" * 400),
    )
    yield (
        "graph-id-over-2-63",
        ["import-graph", "g.geojson", "-o", "o.npz"],
        [2],
        lambda d: (d / "g.geojson").write_text(_graph(ids=(0, 2**64))),
    )
    yield (
        "graph-70-layers",
        ["import-graph", "g.geojson", "-o", "o.npz"],
        [2],
        lambda d: (d / "g.geojson").write_text(_graph(layers={f"l{k}": 1.0 for k in range(70)})),
    )
    yield (
        "import-map-70-masks",
        ["import-map", "k0.yaml", "-o", "o.npz"] + [a for k in range(1, 70) for a in ("--mask", f"m{k}=k{k}.yaml")],
        [2],
        masks70,
    )
    yield (
        "toml-origin-400-digits",
        LEARN + ["--topics", "t.toml"],
        [2],
        lambda d: (d / "t.toml").write_text(f"[frame]\norigin = [{'9' * 400}, 0]\n"),
    )
    yield "long-output-name", ["show", "--model", "m.npz", "-o", "a" * 250 + ".svg"], [0], None
    yield (
        "comment-in-model-name",
        ["view", "<!--<script>.npz", "-o", "page.html"],
        [0],
        lambda d: _model(d / "<!--<script>.npz"),
    )


def build(root: Path) -> list[Path]:
    """Write every case under ``root``; returns the case folders."""
    out = []
    for name, argv, expect, setup in _cases():
        d = root / name
        d.mkdir(parents=True)
        _common(d)
        if setup is not None:
            setup(d)
        (d / "case.json").write_text(json.dumps({"argv": argv, "expect": expect}, ensure_ascii=False))
        out.append(d)
    return out


if __name__ == "__main__":
    for case in build(Path(sys.argv[1])):
        print(case)
