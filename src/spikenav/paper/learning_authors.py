"""Fig. 4: how the learned map converges over training trials.

A folder holds one network pickle per trial, ``wp_N.pkl`` (N = trial number, the authors'
checkpoint format, read with the restricted unpickler of :mod:`spikenav.formats.authors.legacy`). For each
trial the combined map of layers [0, 1, 4, 5] (summed per edge, min-max rescaled to [1, 10];
float by default, the rounded integer delays with ``rounded=True``) is compared with that of
the highest N: ``mse = mean over edges (w_N - w_final)^2``.
Every pickle must have the same waypoints and directed edges. Files that do not match
``wp_N.pkl`` are ignored; unreadable pickles are skipped with a warning naming the file.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from spikenav.core.errors import LegacyFormatError, SpikenavError
from spikenav.formats.authors.legacy import LEGACY_QUERY
from spikenav.model import import_legacy

_NAME = re.compile(r"^wp_(\d+)\.pkl$")


class CheckpointError(SpikenavError, ValueError):
    """The checkpoint folder is missing, empty, or its networks do not share one graph."""


class CheckpointWarning(UserWarning):
    """A checkpoint pickle was skipped (the message names the file)."""


def checkpoint_files(directory: str | Path) -> list[tuple[int, Path]]:
    """``[(N, path), ...]`` of the ``wp_N.pkl`` files in ``directory``, by N."""
    directory = Path(directory)
    if not directory.is_dir():
        raise CheckpointError(f"checkpoint folder {directory} does not exist or is not a directory")
    found = []
    for p in directory.iterdir():
        m = _NAME.match(p.name)
        if m and p.is_file():
            found.append((int(m.group(1)), p))
    return sorted(found)


def same_graph(a, b) -> bool:
    """Whether models ``a`` and ``b`` have the same waypoint graph (cells and edges)."""
    ga, gb = a.graph, b.graph
    return (
        ga.n_nodes == gb.n_nodes
        and ga.n_edges == gb.n_edges
        and np.array_equal(ga.rowcol, gb.rowcol)
        and np.array_equal(ga.indptr, gb.indptr)
        and np.array_equal(ga.indices, gb.indices)
    )


def learning_curve(directory: str | Path, layers=LEGACY_QUERY, rounded: bool = False) -> dict:
    """MSE of each trial's combined map against the last trial's.

    ``rounded=False`` (default) compares the rescaled float values; ``rounded=True`` the
    integer SWP delays ``round()`` of them.

    Returns
    -------
    dict
        ``{"trials": [N...], "mse": [...], "reference": "wp_K.pkl", "layers": [...],
        "n_edges": E, "skipped": [{file, reason}]}``.

    Raises
    ------
    CheckpointError
        If no ``wp_N.pkl`` is readable, or the networks differ in waypoints or edges.
    """
    files = checkpoint_files(directory)
    models, skipped = [], []
    for n, path in files:
        try:
            models.append((n, path, import_legacy(path)))
        except LegacyFormatError as exc:
            skipped.append({"file": path.name, "reason": str(exc)})
            warnings.warn(f"skipped checkpoint {path.name}: {exc}", CheckpointWarning, stacklevel=2)
    if not models:
        raise CheckpointError(f"no readable wp_N.pkl network pickle in {directory}")
    ref_n, ref_path, ref = models[-1]
    pick = (lambda cm: cm.delays.astype(np.float64)) if rounded else (lambda cm: cm.values)
    ref_values = pick(ref.costmap(list(layers)))
    trials, mse = [], []
    for n, path, m in models:
        if not same_graph(m, ref):
            raise CheckpointError(f"{path.name} has other waypoints or edges than {ref_path.name}")
        v = pick(m.costmap(list(layers)))
        trials.append(n)
        mse.append(float(np.mean((v - ref_values) ** 2)))
    return {
        "trials": trials,
        "mse": mse,
        "reference": ref_path.name,
        "layers": list(layers),
        "n_edges": int(ref.graph.n_edges),
        "rounded": bool(rounded),
        "skipped": skipped,
    }
