"""What every benchmark case shares: the :class:`Context` of a run, the result record, and the park map.

Each case takes a :class:`Context` and returns one JSON-able result dict (:func:`case_result`):
``name, ours_s, peers {name: seconds}, ratio (ours / main peer, or None), target, met`` plus
``spread, repeats, notes, build_s`` and case-specific extras.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np

from spikenav.bench.timing import Stats

if TYPE_CHECKING:  # the model is imported when the park is first built (a case that needs no map stays light)
    from spikenav.core.graph import WaypointGraph
    from spikenav.core.layers import CostMap
    from spikenav.model import Model


class Park(TypedDict):
    """The park map a run shares: the model, its graph and combined cost map, and the query pairs."""

    model: Model
    graph: WaypointGraph
    costmap: CostMap
    pairs: list[tuple[int, int]]
    source: str
    build_s: float


def shared_dir() -> Path:
    """Return where the authors' data sits: ``$SPIKENAV_SHARED`` if set, else ``<repo>/../shared``."""
    env = os.environ.get("SPIKENAV_SHARED")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[3].parent / "shared"


@dataclass
class Context:
    """The settings of one bench run (quick sizes, output place, seed, the user's map) and the lazily built park map."""

    quick: bool = False
    out_dir: Path | None = None
    out_stem: str = "bench"
    seed: int = 0
    user_map: tuple[str | Path, Model, float] | None = (
        None  # the user's map (spikenav bench --model): path, Model, load s
    )
    _park: Park | None = field(default=None, repr=False)

    # sizes
    @property
    def big_side(self) -> int:
        """Side of the big square grid: 1000 cells (60 with ``--quick``)."""
        return 60 if self.quick else 1000

    @property
    def scaling_sides(self) -> tuple[int, ...]:
        """Grid sides the scaling case runs over."""
        return (30, 60, 120) if self.quick else (100, 200, 500, 1000, 2000)

    def park(self) -> Park:
        """The park map (authors' fixed_wgts.pkl, or a generated 17x17 map) and its query pairs."""
        if self._park is None:
            self._park = load_park(self.seed)
        return self._park


def case_result(
    name: str,
    ours: Stats | None,
    peers: dict[str, float],
    main_peer: str | None,
    target: str,
    met: bool | None,
    notes: list[str],
    **extra: Any,
) -> dict[str, Any]:
    """A case's result record: our stats, the peers' medians, the ratio to ``main_peer``, the target
    and whether it was met, the notes, and any ``extra`` fields.
    """
    ratio: float | None = None
    if ours is not None and main_peer and peers.get(main_peer):
        ratio = ours.median / peers[main_peer]
    out = {
        "name": name,
        "ours_s": ours.median if ours else None,
        "peers": peers,
        "ratio": ratio,
        "target": target,
        "met": met,
        "spread": ours.spread if ours else None,
        "repeats": ours.repeats if ours else 0,
        "notes": notes,
    }
    if ours:
        out["ours_stats"] = ours.to_dict()
    out.update(extra)
    return out


def child_env() -> dict[str, str]:
    """The environment of a child Python that imports this spikenav (its ``src`` first on the path)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2]) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def child_json(script: str, *args: object) -> Any:
    """Run ``python -c script args...`` in a fresh process; its last stdout line, parsed as JSON.

    A fresh process measures what one run costs (peak memory, start-up) without this one's state.
    """
    out = subprocess.run(
        [sys.executable, "-c", script, *map(str, args)], capture_output=True, text=True, env=child_env(), timeout=600
    )
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "child failed")
    return json.loads(out.stdout.strip().splitlines()[-1])


def skipped(name: str, target: str, reason: str) -> dict:
    """Return the result dict of a case that did not run, with ``reason`` as its ``skipped`` field and only note."""
    return {
        "name": name,
        "ours_s": None,
        "peers": {},
        "ratio": None,
        "target": target,
        "met": None,
        "skipped": reason,
        "notes": [reason],
        "repeats": 0,
    }


def park_pickle() -> Path | None:
    """The authors' learned network: fetched (``spikenav data fetch``) first, then ``../shared``."""
    from spikenav.formats.authors.data import locate

    loc = locate("network")
    return loc.path if loc is not None else None


# ============================================================================ park map
def load_park(seed: int) -> Park:
    """The park map (the authors' learned network, else a generated 17 x 17 map) and 1000 query pairs."""
    from spikenav.model import Model

    t0 = time.perf_counter()
    pkl = park_pickle() or shared_dir() / "data" / "aldrich" / "fixed_wgts.pkl"
    if pkl.exists():
        from spikenav.model import import_legacy

        model = import_legacy(pkl)
        source = f"authors' map {pkl.name} (layers current,obstacle,slope,blocked)"
    else:
        from spikenav.core.graph import WaypointGraph
        from spikenav.core.layers import STANDARD_LAYERS, CostLayers

        rng = np.random.default_rng(seed)
        g = WaypointGraph.grid(17, 17, 5.0)
        layers = CostLayers(g.n_edges, STANDARD_LAYERS)
        layers.values = rng.uniform(1.0, 10.0, size=layers.values.shape)
        model = Model(g, layers)
        source = f"generated 17x17 map with random costs ({pkl} not found)"
    cm = model.costmap(None)
    g = model.graph
    rng = np.random.default_rng(seed)
    a = rng.integers(0, g.n_nodes, 4000)
    b = rng.integers(0, g.n_nodes, 4000)
    keep = g.grid_distance(a, b) >= 2
    pairs = [(int(x), int(y)) for x, y in zip(a[keep], b[keep])][:1000]
    return {
        "model": model,
        "graph": g,
        "costmap": cm,
        "pairs": pairs,
        "source": source,
        "build_s": time.perf_counter() - t0,
    }
