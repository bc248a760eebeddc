"""Shared fixtures. Data from ../shared is used only when present; tests skip otherwise."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ["SPIKENAV_SHARED"]) if os.environ.get("SPIKENAV_SHARED") else REPO.parent / "shared"
ALDRICH = SHARED / "data" / "aldrich"


def need_shared(rel: str = "") -> Path:
    p = ALDRICH / rel
    if not p.exists():
        pytest.skip(f"../shared not present ({p} missing): the authors' data is not in this checkout")
    return p


@pytest.fixture(scope="session")
def fixed_wgts_path() -> Path:
    return need_shared("fixed_wgts.pkl")


@pytest.fixture(scope="session")
def aldrich_model(fixed_wgts_path):
    import spikenav

    return spikenav.import_legacy(fixed_wgts_path)


def random_grid_graph(rng: np.random.Generator, rows: int, cols: int, p_remove: float = 0.1):
    from spikenav.graph import WaypointGraph

    cells = [(r, c) for r in range(rows) for c in range(cols)]
    removed = [cell for cell in cells if rng.random() < p_remove][: len(cells) - 2]
    return WaypointGraph.grid(rows, cols, 5.0, removed=removed)
