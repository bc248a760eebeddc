"""CLI contract of the experiment commands: --help everywhere, JSON shapes, exit code 2 on bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from spikenav import Model
from spikenav.cli.main import build_parser, main


def all_commands():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return sorted(sub.choices)


@pytest.mark.parametrize("cmd", all_commands())
def test_every_command_has_help(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    assert "usage:" in capsys.readouterr().out


@pytest.fixture
def small_model(tmp_path):
    m = Model.grid(6, 6, 5.0, removed=[(2, 2)])
    m.layers.values = np.random.default_rng(1).uniform(1, 10, m.layers.values.shape)
    return m.save(tmp_path / "m.npz")


def test_evaluate_json_matches_brute_force_optimum(small_model, capsys):
    import networkx as nx

    assert main(["evaluate", "--model", str(small_model), "--planners", "swp,astar,dijkstra", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"swp", "astar", "dijkstra"}
    for row in out.values():
        assert {"n", "length_m", "normalized_cost", "p_value"} <= set(row)
    assert out["swp"]["p_value"] is None
    # Dijkstra's mean equals networkx's least-cost mean over the same pairs.
    from spikenav import load

    m = load(small_model)
    g, v = m.graph, m.costmap().values
    G = nx.DiGraph()
    for e, (a, b) in enumerate(zip(g.edge_src, g.indices)):
        G.add_edge(int(a), int(b), w=float(v[e]))
    costs = [
        nx.dijkstra_path_length(G, s, t, weight="w")
        for s in range(g.n_nodes)
        for t in range(g.n_nodes)
        if g.grid_distance(s, t) >= 2
    ]
    assert out["dijkstra"]["n"] == len(costs)
    assert out["dijkstra"]["normalized_cost"] == pytest.approx(np.mean(costs), rel=1e-9)


@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", "--model", "/nonexistent.npz"],
        ["evaluate", "--model", "MODEL", "--planners", "nope"],
        ["routes", "--run", "/nonexistent"],
        ["report", "/nonexistent", "-o", "/tmp/x"],
        ["train", "--out", "OUT", "--trials", "-1"],
        ["plan", "--model", "MODEL", "--start", "0,0", "--goal", "0,0,0"],
        ["train", "--out", "/proc/spikenav-cannot-write-here/run", "--trials", "1"],
    ],
)
def test_bad_input_exits_2_with_one_line(argv, small_model, tmp_path, capsys):
    argv = [str(small_model) if a == "MODEL" else str(tmp_path / "run") if a == "OUT" else a for a in argv]
    try:
        code = main(argv)
    except SystemExit as e:  # argparse errors
        code = e.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.strip() and len(err.strip().splitlines()) == 1 and "Traceback" not in err
