"""Round two: one bounded reader for every number from outside (spikenav.core.limits).

Checked against Python's own parsers (``float``, ``int``, PyYAML, json): every ASCII number in
range reads as they read it; everything else (400 digits, inf, nan, other scripts' digits,
out of range) is one line and exit 2 from the commands.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spikenav import Model
from spikenav.cli.main import main
from spikenav.core.limits import MAX_INT_ABS, NumberError, bounded_float, bounded_int


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e15, max_value=1e15))
def test_bounded_float_reads_what_python_reads(x):
    for text in (repr(x), f"{x:e}", f"{x:.3E}"):
        assert bounded_float(text, "x") == float(text)
    assert bounded_float(x, "x") == x


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.integers())
def test_bounded_int_accepts_exactly_the_64_bit_range(n):
    if abs(n) <= MAX_INT_ABS:
        assert bounded_int(str(n), "n") == n == bounded_int(n, "n")
    else:
        with pytest.raises(NumberError):
            bounded_int(n, "n")


@pytest.mark.parametrize(
    "text", ["inf", "nan", "-inf", "1e999", "9" * 400, "٣", "１２", "1_000", "0x10", "", "1e", "--1", "1.0e+300"]
)
def test_refused_spellings(text):
    with pytest.raises(NumberError):
        bounded_float(text, "x")
    with pytest.raises(NumberError):
        bounded_int(text, "x")


def test_yaml_1_2_floats_are_read_as_yaml_1_2_says():
    import yaml

    # PyYAML (YAML 1.1) reads 1e-3 as a string; YAML 1.2's core schema reads it as 0.001
    assert yaml.safe_load("r: 1e-3")["r"] == "1e-3"
    assert bounded_float(yaml.safe_load("r: 1e-3")["r"], "r") == json.loads("1e-3") == 0.001


@pytest.fixture()
def model(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    m = Model.grid(4, 4, 5.0)
    m.save(tmp_path / "m.npz")
    return tmp_path / "m.npz"


def one_line_2(argv, capsys):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:  # argparse's own one-line error
        code = e.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("start", ["99999999999999999999999999,0", "٣,٤", "1,1e3", "inf,0", "9" * 400])
def test_plan_waypoints_are_bounded_ascii_integers(model, capsys, start):
    one_line_2(["plan", "--model", model, "--start", start, "--goal", "0,0"], capsys)


def write_map(tmp_path, **fields):
    from PIL import Image

    Image.fromarray(np.full((5, 5), 254, np.uint8)).save(tmp_path / "a.pgm")
    doc = {
        "image": "a.pgm",
        "resolution": "0.5",
        "origin": "[0, 0, 0]",
        "occupied_thresh": "0.65",
        "free_thresh": "0.25",
        "negate": "0",
        **fields,
    }
    (tmp_path / "a.yaml").write_text("".join(f"{k}: {v}\n" for k, v in doc.items()))
    return tmp_path / "a.yaml"


@pytest.mark.parametrize(
    "field,value",
    [
        ("resolution", "9" * 400),
        ("resolution", "1.0e+300"),
        ("resolution", ".inf"),
        ("origin", f"[{'9' * 400}, 0, 0]"),
        ("occupied_thresh", "9" * 400),
        ("resolution", "0"),
    ],
)
def test_map_yaml_numbers_are_bounded(tmp_path, monkeypatch, capsys, field, value):
    monkeypatch.chdir(tmp_path)
    write_map(tmp_path, **{field: value})
    one_line_2(["import-map", "a.yaml", "-o", "m.npz"], capsys)
    assert not (tmp_path / "m.npz").exists()


def test_map_yaml_1_2_resolution_is_accepted(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write_map(tmp_path, resolution="1e-3")
    assert main(["import-map", "a.yaml", "-o", "m.npz", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["resolution"] == 0.001


def geojson(node_id=1, coord=0.0, cost=1.0) -> str:
    nodes = [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [float(k), 0.0]}, "properties": {"id": k}}
        for k in (0, 1)
    ]
    nodes[1]["properties"]["id"] = node_id
    nodes[1]["geometry"]["coordinates"][0] = coord
    edge = {
        "type": "Feature",
        "geometry": {"type": "MultiLineString", "coordinates": [[[0, 0], [1, 0]]]},
        "properties": {"id": 10, "startid": 0, "endid": node_id, "cost": cost},
    }
    text = json.dumps({"type": "FeatureCollection", "features": nodes + [edge]})
    return text.replace('"__BIG__"', "9" * 400)


@pytest.mark.parametrize(
    "kw",
    [{"node_id": 2**63}, {"node_id": 2**64 + 5}, {"coord": "__BIG__"}, {"cost": "__BIG__"}, {"node_id": "__BIG__"}],
)
def test_geojson_numbers_are_bounded(tmp_path, monkeypatch, capsys, kw):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "g.geojson").write_text(geojson(**kw))
    one_line_2(["import-graph", "g.geojson", "-o", "m.npz"], capsys)


@pytest.mark.parametrize(
    "toml",
    [
        "[frame]\norigin = [" + "9" * 400 + ", 0]\n",
        "[robot]\ntimeout_s = " + "9" * 400 + "\n",
        "[frame]\norigin = [inf, 0]\n",
    ],
)
def test_topic_toml_numbers_are_bounded(tmp_path, toml):
    from spikenav.formats.bags.topics import BagError, load_topic_map

    (tmp_path / "t.toml").write_text(toml)
    with pytest.raises(BagError):
        load_topic_map(tmp_path / "t.toml")


def test_finite_results_only(model, capsys):
    assert math.isfinite(bounded_float("1e15", "x"))
    with pytest.raises(NumberError):
        bounded_float("1e16", "x")


# ---------------------------------------------------------------------- imports load checks
def graph_with(layers=None, nested=None) -> str:
    nodes = [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [float(k), 0.0]}, "properties": {"id": k}}
        for k in (0, 1)
    ]
    md = {"layers": layers} if layers else {}
    if nested is not None:
        nodes[0]["properties"]["deep"] = nested
    edge = {
        "type": "Feature",
        "geometry": {"type": "MultiLineString", "coordinates": [[[0, 0], [1, 0]]]},
        "properties": {"id": 10, "startid": 0, "endid": 1, "cost": 1.0, "metadata": md},
    }
    return json.dumps({"type": "FeatureCollection", "features": nodes + [edge]})


def nested(depth: int):
    d: dict = {}
    for _ in range(depth):
        d = {"a": d}
    return d


@pytest.mark.parametrize("doc", [graph_with(layers={f"l{k}": 1.0 for k in range(70)}), graph_with(nested=nested(70))])
def test_import_graph_writes_only_what_load_reads(tmp_path, monkeypatch, capsys, doc):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "g.geojson").write_text(doc)
    code = main(["import-graph", "g.geojson", "-o", "m.npz"])
    err = capsys.readouterr().err.strip()
    if code == 0:  # then every command must read it
        assert main(["plan", "--model", "m.npz", "--start", "0", "--goal", "1"]) == 0
    else:
        assert code == 2 and len(err.splitlines()) == 1, err
        assert not list(tmp_path.glob("m.npz*")) and not list(tmp_path.glob(".m.npz*"))


def test_import_map_with_70_masks_is_refused_before_writing(tmp_path, monkeypatch, capsys):
    from PIL import Image

    monkeypatch.chdir(tmp_path)
    write_map(tmp_path)
    masks = []
    for k in range(70):
        Image.fromarray(np.full((5, 5), 254, np.uint8)).save(tmp_path / f"k{k}.pgm")
        (tmp_path / f"k{k}.yaml").write_text(f"image: k{k}.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n")
        masks += ["--mask", f"m{k}=k{k}.yaml"]
    err = one_line_2(["import-map", "a.yaml", "-o", "m.npz", *masks], capsys)
    assert "layers" in err
    assert not list(tmp_path.glob("*m.npz*"))
