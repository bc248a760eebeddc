"""import-graph refuses a graph whose features cannot fit a model's metadata, before building it.

The model keeps every feature to write the graph back, so ``meta.json`` is at least the
features' compact JSON; the reader stops at ``limits.MAX_JSON_BYTES``. A file with more than
4x that many non-blank bytes is refused before parsing; one between is refused after parsing,
before the graph is built; one that fits imports and plans. The limit is lowered here so that the
files stay small (the two checks read it at call time; the model file's reader keeps its own).
"""

from __future__ import annotations

import json

import pytest

from spikenav.cli.main import main
from spikenav.core import limits
from spikenav.formats import modelfile  # noqa: F401  (they bind the limit at import: loaded before it is lowered)


def _chain(path, n: int) -> None:
    feats = [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [float(i), 0.0]}, "properties": {"id": i}}
        for i in range(n)
    ]
    feats += [
        {
            "type": "Feature",
            "geometry": {"type": "MultiLineString", "coordinates": [[[float(i), 0.0], [float(i + 1), 0.0]]]},
            "properties": {"id": n + i, "startid": i, "endid": i + 1},
        }
        for i in range(n - 1)
    ]
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}, separators=(",", ":")))


@pytest.mark.parametrize("nodes, refused", [(20, None), (200, "metadata"), (800, "of JSON")])
def test_graph_too_large_for_a_model_is_refused_early(tmp_path, monkeypatch, capsys, nodes, refused):
    monkeypatch.setattr(limits, "MAX_JSON_BYTES", 40_000)
    src, out = tmp_path / "g.geojson", tmp_path / "m.npz"
    _chain(src, nodes)
    features = len(json.dumps(json.loads(src.read_text())["features"], separators=(",", ":")))
    assert (features > 40_000) == (refused is not None)  # the case is what its name says
    assert (src.stat().st_size > 4 * 40_000) == (refused == "of JSON")
    code = main(["import-graph", str(src), "-o", str(out)])
    err = capsys.readouterr().err
    if refused is None:
        assert code == 0 and out.exists()
        assert main(["plan", "--model", str(out), "--start", "0", "--goal", str(nodes - 1)]) == 0
    else:
        assert code == 2 and refused in err and len(err.splitlines()) == 1, err
        assert not list(tmp_path.glob("*m.npz*"))
