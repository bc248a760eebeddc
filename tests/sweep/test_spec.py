"""SPEC parsing and validation, cell order and identity."""

from __future__ import annotations

import json

import pytest

from spikenav.sweep import SpecError, load_spec, parse_spec
from spikenav.sweep.spec import cell_key

MINIMAL = '[sweep]\nexperiments = ["table2"]\ntrials = [20]\nseed = [0, 1]\ntau = [10, 25]\n'


def test_minimal_spec_has_four_cells_in_axis_order():
    spec = parse_spec(MINIMAL)
    cells = spec.cells()
    assert [c.params for c in cells] == [
        {"trials": 20, "seed": 0, "tau": 10.0},
        {"trials": 20, "seed": 0, "tau": 25.0},
        {"trials": 20, "seed": 1, "tau": 10.0},
        {"trials": 20, "seed": 1, "tau": 25.0},
    ]
    assert [c.position for c in cells] == [0, 1, 2, 3]
    assert spec.experiments == ("table2",)
    # the key is canonical: the same params in another order give the same key
    assert (
        cells[0].key
        == cell_key({"tau": 10.0, "seed": 0, "trials": 20})
        == json.dumps({"seed": 0, "tau": 10.0, "trials": 20}, separators=(",", ":"))
    )
    assert len({c.key for c in cells}) == 4


def test_axis_order_follows_the_file():
    spec = parse_spec('[sweep]\nexperiments = ["table2"]\ntau = [1, 2]\nseed = [5, 6]\n')
    assert [list(c.params.values()) for c in spec.cells()] == [[1.0, 5], [1.0, 6], [2.0, 5], [2.0, 6]]


def test_names_axes_accept_strings_or_lists():
    spec = parse_spec(
        '[sweep]\nexperiments = ["table2"]\nplanners = ["swp, astar", ["swp", "naive"]]\nlayers = ["current,blocked"]\n'
    )
    assert spec.axes["planners"] == [["swp", "astar"], ["swp", "naive"]]
    assert spec.axes["layers"] == [["current", "blocked"]]


def test_canonical_spec_ignores_formatting_but_not_values():
    a = parse_spec(MINIMAL)
    b = parse_spec('# comment\n[sweep]\nexperiments=["table2"]\ntrials=[20]\nseed=[0,1]\ntau=[10.0,25.0]\n')
    c = parse_spec(MINIMAL.replace("[10, 25]", "[10, 26]"))
    assert a.canonical() == b.canonical() != c.canonical()


@pytest.mark.parametrize(
    "text, match",
    [
        ("[sweep\n", "not valid TOML"),
        ('experiments = ["table2"]\n', "unknown table or key"),
        ("[other]\nx = 1\n", "unknown table or key"),
        ("[sweep]\nseed = [0]\n", "needs experiments"),
        ('[sweep]\nexperiments = ["table9"]\nseed = [0]\n', "unknown experiment"),
        ('[sweep]\nexperiments = ["table2"]\n', "names no axis"),
        ('[sweep]\nexperiments = ["table2"]\nseed = []\n', "axis seed is empty"),
        ('[sweep]\nexperiments = ["table2"]\nseed = 3\n', "is a list"),
        ('[sweep]\nexperiments = ["table2"]\nseed = [0.5]\n', "integers"),
        ('[sweep]\nexperiments = ["table2"]\ntrials = [0]\n', ">= 1"),
        ('[sweep]\nexperiments = ["table2"]\ntrials = [true]\n', "integers"),
        ('[sweep]\nexperiments = ["table2"]\ntau = [-1]\n', "positive"),
        ('[sweep]\nexperiments = ["table2"]\ntau = ["x"]\n', "positive"),
        ('[sweep]\nexperiments = ["table2"]\nseed = [1, 1]\n', "repeats"),
        ('[sweep]\nexperiments = ["table2"]\nplanners = ["swp,warp"]\n', "unknown planner 'warp'"),
        ('[sweep]\nexperiments = ["table2"]\nlayers = ["height"]\n', "unknown layer 'height'"),
        ('[sweep]\nexperiments = ["table2"]\nplanners = [3]\n', "comma-separated"),
        ('[sweep]\nexperiments = ["table2"]\ngrid = [2]\n', ">= 3"),
        ('[sweep]\nexperiments = ["table2"]\nwidth = [2]\n', "unknown key 'width'"),
        ('[sweep]\nexperiments = ["table2"]\nseed = [0]\nroutes = 0\n', ">= 1"),
    ],
)
def test_bad_specs_raise_one_line_errors(text, match):
    with pytest.raises(SpecError, match=match) as info:
        parse_spec(text)
    assert "\n" not in str(info.value)


def test_load_spec_errors(tmp_path):
    with pytest.raises(SpecError, match="no such SPEC"):
        load_spec(tmp_path / "missing.toml")
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SpecError, match="UTF-8"):
        load_spec(tmp_path / "bin.toml")
    (tmp_path / "ok.toml").write_text(MINIMAL)
    assert len(load_spec(tmp_path / "ok.toml").cells()) == 4
