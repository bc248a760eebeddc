"""Import of the authors' network pickles: structure, and refusal of every foreign global."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import spikenav
from spikenav.core.errors import LegacyFormatError
from spikenav.formats.authors.legacy import LEGACY_LAYERS, safe_load_pickle


def test_fixed_wgts_structure(aldrich_model):
    g = aldrich_model.graph
    assert g.n_nodes == 243
    assert g.n_edges == 1720
    assert aldrich_model.layers.names == LEGACY_LAYERS and len(LEGACY_LAYERS) == 6
    assert g.shape == (17, 17)
    assert g.latlon is not None and np.all(np.abs(g.latlon[:, 0] - 33.646) < 0.01)
    # Waypoints about 5 m apart: cardinal edges ~5.1 m, diagonals ~7.2 m, all under 7.75 m.
    assert 4.0 < np.median(g.edge_length_m) < 7.75 and g.edge_length_m.max() < 7.75
    # Every edge has its reverse.
    assert np.all(g.reverse_edge >= 0)


def test_fixed_wgts_values_match_raw_pickle(fixed_wgts_path, aldrich_model):
    # Independent read with the standard unpickler (trusted file, test only).
    raw = pickle.loads(fixed_wgts_path.read_bytes())
    points, cells = raw[2], raw[3]
    g = aldrich_model.graph
    for cell in cells[:40]:
        cid, _, weights = cell[0], cell[1], cell[2]
        i = g.node(points[cid])
        for nb, w in weights.items():
            e = g.edge_id(i, g.node(points[nb]))
            np.testing.assert_allclose(aldrich_model.layers.values[:, e], np.clip(np.array(w, float), 1, 10))


class _Evil:
    def __reduce__(self):
        import os

        return (os.system, ("echo pwned > /tmp/spikenav_pwned",))


@pytest.mark.parametrize("payload", [_Evil(), [[17, 17], 6, {}, [_Evil()]]])
def test_crafted_pickle_is_refused_and_runs_nothing(tmp_path, payload):
    import os

    marker = "/tmp/spikenav_pwned"
    if os.path.exists(marker):
        os.unlink(marker)
    f = tmp_path / "evil.pkl"
    f.write_bytes(pickle.dumps(payload))
    with pytest.raises(LegacyFormatError, match="refusing"):
        spikenav.import_legacy(f)
    assert not os.path.exists(marker)


def test_other_globals_refused():
    for obj in (np.array([1.0, 2.0]), {"a": __import__("collections").OrderedDict()}, eval):
        with pytest.raises(LegacyFormatError):
            safe_load_pickle(pickle.dumps(obj))
    # numpy scalars and builtins are fine.
    assert safe_load_pickle(pickle.dumps([np.float64(1.5), (1, 2), {3: "x"}])) == [1.5, (1, 2), {3: "x"}]


def test_malformed_files(tmp_path):
    f = tmp_path / "t.pkl"
    f.write_bytes(pickle.dumps([[17, 17], 6, {}, [_Evil()]])[:20])
    with pytest.raises(LegacyFormatError):
        spikenav.import_legacy(f)
    f.write_bytes(pickle.dumps({"not": "a list"}))
    with pytest.raises(LegacyFormatError):
        spikenav.import_legacy(f)
    with pytest.raises(LegacyFormatError):
        spikenav.import_legacy(tmp_path / "missing.pkl")
