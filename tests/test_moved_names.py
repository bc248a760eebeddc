"""Names that build a Model moved from the formats up to spikenav.model: the old ones warn and forward,
and nothing inside the package uses them (so the formats layer carries no dependency on the model)."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import spikenav.model as model_layer

SRC = Path(__file__).resolve().parents[1] / "src" / "spikenav"
MOVED = {
    "spikenav.formats.nav2": ("model_from_map", "model_from_geojson", "load_map"),
    "spikenav.formats.authors.legacy": ("import_legacy",),
}


@pytest.mark.parametrize("old, name", [(m, n) for m, names in MOVED.items() for n in names])
def test_an_old_name_warns_and_is_the_new_one(old, name):
    module = importlib.import_module(old)
    with pytest.warns(DeprecationWarning, match=rf"{old}\.{name} is deprecated; use spikenav\.model\.{name}"):
        got = getattr(module, name)
    assert got is getattr(model_layer, name)


def test_an_unknown_name_is_still_an_attribute_error():
    import spikenav.formats.nav2 as nav2

    with pytest.raises(AttributeError, match="no attribute 'model_from_nowhere'"):
        nav2.model_from_nowhere  # noqa: B018


def test_the_old_name_gives_the_same_model(tmp_path):
    import spikenav.formats.nav2 as nav2

    (tmp_path / "map.pgm").write_bytes(b"P5 3 2 255 " + bytes([254, 254, 254, 254, 0, 254]))
    (tmp_path / "map.yaml").write_text(
        "image: map.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    with pytest.warns(DeprecationWarning):
        old = nav2.model_from_map(tmp_path / "map.yaml")
    new = model_layer.model_from_map(tmp_path / "map.yaml")
    assert type(old) is model_layer.Model
    assert old.graph.n_nodes == new.graph.n_nodes == 5
    assert old.plan((0, 0), (1, 2)).path == new.plan((0, 0), (1, 2)).path


def test_nothing_inside_spikenav_uses_an_old_name():
    used = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module in MOVED:
                used += [
                    f"{path.relative_to(SRC)}: {node.module}.{a.name}"
                    for a in node.names
                    if a.name in MOVED[node.module]
                ]
    assert used == []
