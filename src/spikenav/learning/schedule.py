"""The authors' training schedule, recovered from their per-trial snapshots ``wps/wp_N.pkl``.

Between consecutive snapshots (``wp_0`` is the untrained network: every delay 1, no visits)
the delays that changed form the trial's driven chain; each waypoint reached has its visit
counter up by one; a timed-out leg shows as a changed blocked delay into a waypoint without a
visit (``../shared/README.md``, "How the authors trained"). A transition that changes nothing
(``wp_21`` equals ``wp_20``) or whose changes are not one chain (``wp_89`` merges several
trials) is kept with the reason it cannot be read as one trial.

Bad input: a folder without snapshots, a gap in the numbering, a snapshot of another map or a
file that is not a network pickle is a :class:`ScheduleError` naming the file; the recovery
goes on with the snapshots it can read (:func:`read_snapshots` returns the problems).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from spikenav.core.errors import SpikenavError
from spikenav.core.graph import WaypointGraph
from spikenav.learning.fillin import FillableModel

_NAME = re.compile(r"^wp_(\d+)\.pkl$")
#: Two delays differ when they differ by more than this (the files hold float64 values).
TOL = 1e-12


_M = TypeVar("_M", bound=FillableModel)


class ScheduleError(SpikenavError, ValueError):
    """A snapshot folder or file that cannot be read as the authors' schedule."""


@dataclass
class RecoveredTrial:
    """One transition ``wp_{snapshot-1} -> wp_snapshot``: the driven chain (node ids, start first),
    the waypoint not reached (or None), the changed edges and visits, or why it is not one trial.
    """

    snapshot: int
    chain: list[int] = field(default_factory=list)
    timeout_node: int | None = None
    changed: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    visits: dict[int, int] = field(default_factory=dict)
    problem: str | None = None

    @property
    def ok(self) -> bool:
        """Whether the transition was recovered as one trial (no ``problem``)."""
        return self.problem is None


def snapshot_files(folder: str | Path) -> dict[int, Path]:
    """``{N: path}`` of the ``wp_N.pkl`` files in ``folder``; ScheduleError if there are none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ScheduleError(f"{folder} is not a folder of per-trial snapshots wp_N.pkl")
    found = {int(m.group(1)): p for p in folder.iterdir() if (m := _NAME.match(p.name)) and p.is_file()}
    if not found:
        raise ScheduleError(f"{folder} holds no per-trial snapshots wp_N.pkl (not a schedule folder)")
    return dict(sorted(found.items()))


def read_snapshots(
    folder: str | Path, on_file: Callable[[int], None] | None = None
) -> tuple[dict[int, FillableModel], list[str]]:
    """The readable snapshots as model parts, ``{N: ModelParts}``, and one line per problem (file named).

    A gap in 1..max, a file that is not a network pickle, or a map unlike ``wp_1``'s (the
    first readable one) is a problem; such snapshots are left out and the rest are read.
    """
    from spikenav.formats.authors.legacy import LegacyFormatError, legacy_parts

    files = snapshot_files(folder)
    problems = [
        f"{Path(folder) / f'wp_{n}.pkl'}: missing (the snapshots jump from wp_{n - 1} to a later one)"
        for n in range(1, max(files) + 1)
        if n not in files
    ]
    models: dict[int, FillableModel] = {}
    ref: tuple[int, WaypointGraph] | None = None
    for n, path in files.items():
        if on_file:
            on_file(n)
        try:
            m = legacy_parts(path)
        except LegacyFormatError as exc:
            problems.append(f"{path}: not a network pickle ({str(exc).removeprefix(str(path) + ': ')})")
            continue
        if ref is None:
            ref = (n, m.graph)
        elif not _same_map(m.graph, ref[1]):
            rows, cols = m.graph.shape or ("?", "?")  # legacy networks are grids; "?" only if one is not
            problems.append(
                f"{path}: a map of {m.graph.n_nodes} waypoints / {m.graph.n_edges} edges "
                f"({rows}x{cols}), not wp_{ref[0]}.pkl's "
                f"{ref[1].n_nodes} / {ref[1].n_edges}"
            )
            continue
        models[n] = m
    return models, problems


def _same_map(a: WaypointGraph, b: WaypointGraph) -> bool:
    return (
        a.n_nodes == b.n_nodes
        and a.n_edges == b.n_edges
        and a.shape == b.shape
        and np.array_equal(a.rowcol, b.rowcol)
        and np.array_equal(a.indices, b.indices)
    )


def untrained(model: _M) -> _M:
    """The network before the first trial: the same map, every delay 1, no visits."""
    out = model.copy()
    for name in out.layers.names:
        out.layers[name] = np.ones(out.graph.n_edges)
    out.meta = {**out.meta, "visits": [0] * out.graph.n_nodes, "source": "untrained"}
    return out


def changed_edges(before: FillableModel, after: FillableModel) -> npt.NDArray[np.int64]:
    """Edges whose delay changed in any layer."""
    diff = np.zeros(before.graph.n_edges, dtype=bool)
    for name in before.layers.names:
        diff |= np.abs(after.layers[name] - before.layers[name]) > TOL
    return np.flatnonzero(diff)


def recover_trial(snapshot: int, before: FillableModel, after: FillableModel) -> RecoveredTrial:
    """The trial between two snapshots (see the module docstring)."""
    g = before.graph
    changed = changed_edges(before, after)
    dv = np.asarray(after.meta.get("visits", [0] * g.n_nodes)) - np.asarray(before.meta.get("visits", [0] * g.n_nodes))
    visits = {int(i): int(dv[i]) for i in np.flatnonzero(dv)}
    trial = RecoveredTrial(snapshot, changed=changed, visits=visits)
    if not len(changed):
        trial.problem = (
            "the snapshot equals its predecessor (no delay changed)"
            if not visits
            else "visit counters changed but no delay did"
        )
        return trial
    blocked = "blocked" in before.layers.names
    bchanged = (
        set(changed[np.abs(after.layers["blocked"][changed] - before.layers["blocked"][changed]) > TOL])
        if blocked
        else set()
    )
    legs = [(int(g.edge_src[e]), int(g.edge_dst[e])) for e in changed if e not in bchanged]
    timeouts = [(int(g.edge_src[e]), int(g.edge_dst[e])) for e in changed if e in bchanged]
    chain, why = _walk(legs)
    if why is None and len(timeouts) > 1:
        why = f"{len(timeouts)} timed-out legs"
    if why is None and timeouts:
        if chain and chain[-1] != timeouts[0][0]:
            why = "the timed-out leg does not start where the driven chain ends"
        chain = chain or [timeouts[0][0]]
        trial.timeout_node = timeouts[0][1]
    if why is None:
        want: dict[int, int] = {}
        for n in chain[1:]:
            want[n] = want.get(n, 0) + 1
        if want != visits:
            why = (
                f"visit counters rose by {sum(visits.values())} on {len(visits)} waypoints, the chain enters "
                f"{len(chain) - 1}"
            )
    if why is not None:
        trial.problem = f"not one trial: {why} (several trials merged?)"
        return trial
    trial.chain = chain
    return trial


def _walk(legs: list[tuple[int, int]]) -> tuple[list[int], str | None]:
    """The one path through ``legs`` (each used once), or why there is none."""
    if not legs:
        return [], None
    out: dict[int, list[int]] = {}
    deg: dict[int, int] = {}
    for a, b in legs:
        out.setdefault(a, []).append(b)
        deg[a] = deg.get(a, 0) + 1
        deg[b] = deg.get(b, 0) - 1
    starts = [n for n, d in deg.items() if d == 1]
    if len(starts) != 1 or any(d not in (-1, 0, 1) for d in deg.values()):
        return [], f"the {len(legs)} changed edges are not one path"
    chain = [starts[0]]
    while out.get(chain[-1]):
        nxt = out[chain[-1]]
        if len(nxt) > 1:
            return [], "the changed edges branch"
        chain.append(nxt.pop())
    if len(chain) - 1 != len(legs):
        return [], f"the {len(legs)} changed edges are not one path"
    return chain, None


def recover_schedule(models: dict[int, FillableModel]) -> list[RecoveredTrial]:
    """Every transition between consecutive readable snapshots (``wp_0``: :func:`untrained`)."""
    if not models:
        return []
    first = min(models)
    seq = dict(models)
    if first == 1:
        seq[0] = untrained(models[1])
    out = []
    for n in sorted(seq):
        if n == 0:
            continue
        if n - 1 not in seq:
            out.append(RecoveredTrial(n, problem=f"wp_{n - 1}.pkl is missing or unreadable"))
            continue
        out.append(recover_trial(n, seq[n - 1], seq[n]))
    return out
