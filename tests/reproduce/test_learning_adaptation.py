"""Fig. 4 (learning curve from synthetic wp_N.pkl) and Fig. 5 (adaptation on the released networks)."""

from __future__ import annotations

import ast
import json

import numpy as np
import pytest
from repro_helpers import shared, write_network_pickle

from spikenav.cli.main import main
from spikenav.paper.adaptation_authors import adaptation
from spikenav.paper.learning_authors import CheckpointError, learning_curve


def _checkpoints(tmp_path, trials=(1, 2, 5, 10)):
    d = tmp_path / "ckpt"
    d.mkdir()
    final = {}

    def w_final(r, c, r2, c2):
        return final.setdefault(
            (r, c, r2, c2), [1.0 + (3 * r + 5 * c + 7 * r2 + 11 * c2) % 9, 1.0, 1.0, 1.0, 1.0 + (r * c2) % 4, 1.0]
        )

    for n in trials:
        a = n / max(trials)

        def w(r, c, r2, c2, a=a):
            return [
                1.0 + a * (x - 1.0) if k != 5 else 1.0 + a * ((r + c2) % 2) for k, x in enumerate(w_final(r, c, r2, c2))
            ]

        write_network_pickle(d / f"wp_{n}.pkl", 3, 4, weight=w)
    (d / "notes.txt").write_text("ignored")
    return d


def _hand_mse(d, trials):
    from spikenav.formats.authors.legacy import read_legacy_network

    def comb(n):
        w = read_legacy_network(d / f"wp_{n}.pkl")["weights"][:, [0, 1, 4, 5]].sum(axis=1)
        return 1 + 9 * (w - w.min()) / (w.max() - w.min()) if w.max() > w.min() else np.ones_like(w)

    ref = comb(max(trials))
    return [float(np.mean((comb(n) - ref) ** 2)) for n in trials]


def test_learning_curve_matches_hand_mse(tmp_path):
    trials = (1, 2, 5, 10)
    d = _checkpoints(tmp_path, trials)
    res = learning_curve(d)
    assert res["trials"] == list(trials) and res["reference"] == "wp_10.pkl"
    assert res["mse"] == pytest.approx(_hand_mse(d, trials), rel=1e-12)
    assert res["mse"][-1] == 0.0 and res["mse"][0] > res["mse"][1] > 0


def test_learning_cli_json_and_bad_pickle(tmp_path, capsys):
    d = _checkpoints(tmp_path)
    (d / "wp_3.pkl").write_bytes(b"cos\nsystem\n(S'echo hi'\ntR.")  # forbidden global: skipped, never run
    assert main(["reproduce", "learning", "--checkpoints", str(d), "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["trials"] == [1, 2, 5, 10] and len(out["mse"]) == 4
    assert "wp_3.pkl" in cap.err and "warning" in cap.err


def test_learning_needs_checkpoints(tmp_path):
    with pytest.raises(CheckpointError):
        learning_curve(tmp_path)


def test_adaptation_routes_differ_between_the_three_networks():
    files = [shared("chkpt.pkl"), shared("adaptive/trial1.pkl"), shared("adaptive/trial2.pkl")]
    res = adaptation(files)
    paths = [tuple(map(tuple, n["path"])) for n in res["networks"]]
    assert len(set(paths)) == 3 and res["all_distinct"] and res["paths_differ"]
    assert all(p[0] == (12, 11) and p[-1] == (5, 11) for p in paths)
    # The legacy readout replans exactly the routes the robot drove next (trial1.txt, trial2.txt).
    for k, txt in ((0, "adaptive/trial1.txt"), (1, "adaptive/trial2.txt")):
        driven = ast.literal_eval(shared(txt).read_text().splitlines()[0])
        assert list(paths[k]) == driven
    for c in res["changes"]:
        assert c["n_changed"] > 0 and c["largest"]
        assert abs(c["largest"][0]["change"]) == pytest.approx(c["max_abs_change"])
