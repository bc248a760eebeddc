"""``ros run --model``: a model file, a run folder, or the authors' network pickle.

These need no master: the map is read before the node connects.
"""

from __future__ import annotations

import subprocess

import numpy as np

from spikenav.ros.ros1.node import load_start_model

from .conftest import SPIKENAV


def test_model_file_run_folder_and_the_authors_pickle(fixed_wgts_path, aldrich_model, tmp_path):
    from spikenav import load

    run = tmp_path / "run"
    run.mkdir()
    aldrich_model.save(run / "model.npz")
    for m in (load_start_model(fixed_wgts_path), load_start_model(run), load_start_model(run / "model.npz")):
        assert m.graph.n_nodes == aldrich_model.graph.n_nodes == 243
        np.testing.assert_array_equal(m.graph.latlon, aldrich_model.graph.latlon)
        np.testing.assert_array_equal(m.layers.values, aldrich_model.layers.values)
    assert load(run / "model.npz").layers.names == load_start_model(fixed_wgts_path).layers.names


def test_a_bad_pickle_is_one_line_and_exit_2(ros, tmp_path):
    bad = tmp_path / "net.pkl"
    bad.write_bytes(b"\x80\x04not a network")
    p = subprocess.run(
        [*SPIKENAV, "ros", "run", "--model", str(bad), "--out", str(tmp_path / "r")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "net.pkl" in p.stderr, p.stderr
    assert not (tmp_path / "r").exists()
