"""Route logs of the authors' robot runs (``routes/*.txt``, ``adaptive/trial*.txt``).

Format (``../shared/README.md``)
--------------------------------
File name ``PLANNER_R-C_R-C.txt`` (start, goal). One drive is two lines, each one Python
literal:

1. a list of ``(row, col)`` waypoints, start first, goal last;
2. a list with one record per waypoint driven (the first is the start itself)::

       [seconds, current_readings, current_sum_amps, blocked_ticks, control_ticks,
        slope_sum_rad, slope_readings]

A log of the same route driven k times has 2k lines: k (waypoints, records) pairs, oldest
first. Every drive is read (:attr:`RouteLog.drives`); the first is the log's own
``waypoints``/``records`` (the paper's Table I uses the first drive of each route).

Lines are parsed with :func:`ast.literal_eval` only: nothing in a log is ever executed.
A log is *unusable* (:class:`RouteLogError`, which names the file) when its name does not
follow the pattern, it is empty or has an odd number of lines, a line is not a literal (truncated, or code such as
``__import__('os')...``), has the wrong type, a record does not have 7 finite non-negative
numbers, the number of records differs from the number of waypoints, the path does not run
from the start to the goal in the name (for every drive: a later drive with another start or goal
makes the log unusable), or (given a graph) a waypoint is not in the network or
two consecutive waypoints are not connected by an edge.

:func:`read_route_logs` reads the logs at the top of a folder (subfolders are not routes: they
are listed in :attr:`RouteSet.ignored_dirs`, not read), skips unusable logs with a
:class:`RouteLogWarning` naming the file, and returns the usable ones.
"""

from __future__ import annotations

import ast
import re
import warnings
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spikenav._util.numbers import is_finite_number
from spikenav.core.errors import SpikenavError

Cell = tuple[int, int]

#: Field order of one per-waypoint record.
RECORD_FIELDS = (
    "seconds",
    "current_readings",
    "current_sum_amps",
    "blocked_ticks",
    "control_ticks",
    "slope_sum_rad",
    "slope_readings",
)
#: Largest log we parse (the released logs are ~2 kB); bigger files are refused unread.
MAX_LOG_BYTES = 1 << 20

_NAME = re.compile(
    r"^(?P<planner>[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z][A-Za-z0-9]*)*)_(?P<r0>\d+)-(?P<c0>\d+)_(?P<r1>\d+)-(?P<c1>\d+)\.txt$"
)


class RouteLogError(SpikenavError, ValueError):
    """A route log is unusable; the message names the file and the reason."""


class RouteLogWarning(UserWarning):
    """An unusable route log was skipped (the message names the file)."""


@dataclass(frozen=True)
class RouteLog:
    """One driven route.

    Attributes
    ----------
    path : Path
        The log file.
    planner : str
        File-name prefix as written (``RRT``, ``astar``, ``spike``, ...).
    start, goal : (row, col)
    waypoints : list of (row, col)
        Start first, goal last (of this drive).
    records : (n_waypoints, 7) float array
        One row per waypoint, columns :data:`RECORD_FIELDS`; row 0 is the start itself.
    drive : int
        Index of this drive in the file (0 = the first, oldest).
    later : tuple of RouteLog
        The file's later drives of the same route (only on the first drive; oldest first).
    """

    path: Path
    planner: str
    start: Cell
    goal: Cell
    waypoints: list[Cell]
    records: np.ndarray = field(repr=False)
    drive: int = 0
    later: tuple = field(default=(), repr=False)

    @property
    def drives(self) -> tuple[RouteLog, ...]:
        """Every drive of the file, oldest first (this one, then :attr:`later`)."""
        return (self, *self.later)

    def column(self, name: str, include_start: bool = False) -> np.ndarray:
        """One record field over the route (without the start's record unless asked)."""
        col = self.records[:, RECORD_FIELDS.index(name)]
        return col if include_start else col[1:]

    def nodes(self, graph) -> list[int]:
        """Node ids of the waypoints in ``graph`` (raises :class:`RouteLogError` if one is missing)."""
        from spikenav.core.graph import GraphError

        try:
            return [graph.node(rc) for rc in self.waypoints]
        except GraphError as exc:
            raise RouteLogError(f"{self.path.name}: {exc}") from None


def parse_route_name(name: str) -> tuple[str, Cell, Cell]:
    """``"astar_0-0_11-3.txt"`` -> ``("astar", (0, 0), (11, 3))``.

    Raises
    ------
    RouteLogError
        If the name does not follow ``PLANNER_R-C_R-C.txt``.
    """
    m = _NAME.match(name)
    if not m:
        raise RouteLogError(f"{name}: file name is not PLANNER_R-C_R-C.txt")
    r0, c0, r1, c1 = (int(m.group(k)) for k in ("r0", "c0", "r1", "c1"))
    return m.group("planner"), (r0, c0), (r1, c1)


def _literal(text: str, what: str, name: str):
    try:
        return ast.literal_eval(text)
    except (SyntaxError, ValueError, TypeError, MemoryError, RecursionError) as exc:
        reason = "truncated or not a Python literal" if isinstance(exc, SyntaxError) else "not a plain Python literal"
        raise RouteLogError(f"{name}: {what} is {reason} ({type(exc).__name__})") from None


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def parse_route_text(
    text: str, name: str, start: Cell | None = None, goal: Cell | None = None
) -> tuple[list[Cell], np.ndarray]:
    """Parse a one-drive log (exactly two lines); ``name`` is used in error messages.

    Returns ``(waypoints, records)``; see :class:`RouteLog`. :func:`parse_route_drives` reads
    logs of several drives.
    """
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if len(lines) > 2:
        raise RouteLogError(f"{name}: expected 2 lines, found {len(lines)}")
    return parse_route_drives(text, name, start, goal)[0]


def parse_route_drives(
    text: str, name: str, start: Cell | None = None, goal: Cell | None = None
) -> list[tuple[list[Cell], np.ndarray]]:
    """Parse every drive of a log (2k non-blank lines: k drives, oldest first).

    Every drive must run from ``start`` to ``goal`` (the first drive's, when not given).

    Raises
    ------
    RouteLogError
        If the log is empty, has an odd number of lines, or any drive is unusable.
    """
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise RouteLogError(f"{name}: empty file")
    if len(lines) == 1:
        raise RouteLogError(f"{name}: the second line (per-waypoint records) is missing")
    if len(lines) % 2:
        raise RouteLogError(f"{name}: {len(lines)} lines is an odd count (a drive is 2 lines: waypoints, records)")
    drives = []
    for k in range(0, len(lines), 2):
        where = name if k == 0 else f"{name} (drive {k // 2 + 1}, lines {k + 1}-{k + 2})"
        wps, recs = _parse_drive(lines[k], lines[k + 1], where, start, goal)
        if k == 0:
            start, goal = wps[0], wps[-1]
        drives.append((wps, recs))
    return drives


def _parse_drive(line1: str, line2: str, name: str, start, goal) -> tuple[list[Cell], np.ndarray]:
    wps = _literal(line1.strip(), "line 1 (waypoints)", name)
    recs = _literal(line2.strip(), "line 2 (records)", name)
    if not isinstance(wps, (list, tuple)) or len(wps) < 2:
        raise RouteLogError(f"{name}: line 1 is not a list of at least two (row, col) waypoints")
    waypoints: list[Cell] = []
    for k, wp in enumerate(wps):
        if not isinstance(wp, (list, tuple)) or len(wp) != 2 or not all(_is_int(v) for v in wp):
            raise RouteLogError(f"{name}: waypoint {k} is not (row, col) integers: {wp!r:.60}")
        waypoints.append((int(wp[0]), int(wp[1])))
    if not isinstance(recs, list):
        raise RouteLogError(f"{name}: line 2 is not a list (the run is unusable)")
    if len(recs) != len(waypoints):
        raise RouteLogError(f"{name}: {len(recs)} records for {len(waypoints)} waypoints (truncated run)")
    rows = []
    for k, rec in enumerate(recs):
        if not isinstance(rec, (list, tuple)) or len(rec) != len(RECORD_FIELDS):
            n = len(rec) if isinstance(rec, (list, tuple)) else type(rec).__name__
            raise RouteLogError(f"{name}: record {k} has {n} fields, expected {len(RECORD_FIELDS)}")
        if not all(is_finite_number(v) for v in rec):
            raise RouteLogError(f"{name}: record {k} holds a non-numeric or non-finite value")
        if any(v < 0 for v in rec):
            raise RouteLogError(f"{name}: record {k} holds a negative value")
        rows.append([float(v) for v in rec])
    if start is not None and waypoints[0] != tuple(start):
        raise RouteLogError(f"{name}: path starts at {waypoints[0]}, the file name says {tuple(start)}")
    if goal is not None and waypoints[-1] != tuple(goal):
        raise RouteLogError(f"{name}: path ends at {waypoints[-1]}, the file name says {tuple(goal)} (incomplete run)")
    return waypoints, np.array(rows, dtype=np.float64).reshape(-1, len(RECORD_FIELDS))


def read_route_log(path: str | Path, graph=None) -> RouteLog:
    """Read and validate one log; with ``graph`` also check waypoints and steps exist in it.

    Raises
    ------
    RouteLogError
        If the log is unusable (the message names the file).
    """
    path = Path(path)
    planner, start, goal = parse_route_name(path.name)
    try:
        size = path.stat().st_size
        if size > MAX_LOG_BYTES:
            raise RouteLogError(f"{path.name}: {size} bytes is too large for a route log")
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise RouteLogError(f"{path.name}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise RouteLogError(f"{path.name}: not UTF-8 text") from None
    drives = parse_route_drives(text, path.name, start, goal)
    later = tuple(RouteLog(path, planner, start, goal, w, r, drive=k) for k, (w, r) in enumerate(drives) if k)
    log = RouteLog(path, planner, start, goal, drives[0][0], drives[0][1], later=later)
    if graph is not None:
        for d in log.drives:
            check_route_in_graph(d, graph)
    return log


def check_route_in_graph(log: RouteLog, graph) -> list[int]:
    """Node ids of the route; raises :class:`RouteLogError` on a missing waypoint or edge."""
    nodes = log.nodes(graph)
    where = "" if log.drive == 0 else f" of drive {log.drive + 1}"
    for k, (a, b) in enumerate(zip(nodes[:-1], nodes[1:])):
        lo, hi = graph.indptr[a], graph.indptr[a + 1]
        if b not in graph.indices[lo:hi]:
            raise RouteLogError(
                f"{log.path.name}: step {k}{where} {log.waypoints[k]} -> {log.waypoints[k + 1]} is not an edge of the network"
            )
    return nodes


@dataclass
class RouteSet:
    """Usable logs of a folder, the files that were skipped (``(file name, reason)``) and the
    subfolders that were not read (their names; subfolders are not routes).
    """

    logs: list[RouteLog]
    skipped: list[tuple[str, str]]
    ignored_dirs: list[str] = field(default_factory=list)

    @property
    def repeated(self) -> list[RouteLog]:
        """Logs holding more than one drive of their route."""
        return [log for log in self.logs if log.later]


def read_route_logs(
    directory: str | Path, graph=None, planners: Iterable[str] | None = None, pattern: str = "*.txt"
) -> RouteSet:
    """Read every ``*.txt`` log at the top of ``directory`` (sorted by name), every drive of each.

    Subfolders are not routes (the release sets runs aside in ``INCOMPLETE/`` and
    ``too_short/``): they are not read, and their names are in ``ignored_dirs``. Unusable logs, and logs whose planner prefix is not in ``planners`` (when given), are
    skipped with a :class:`RouteLogWarning` naming the file.

    Raises
    ------
    RouteLogError
        If ``directory`` is not a readable folder.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise RouteLogError(f"route folder {directory} does not exist or is not a directory")
    wanted = None if planners is None else set(planners)
    logs, skipped = [], []
    try:
        ignored = sorted(p.name for p in directory.iterdir() if p.is_dir())
    except OSError as exc:
        raise RouteLogError(f"cannot list route folder {directory}: {exc.strerror or exc}") from None
    seen: dict[tuple, str] = {}
    for path in sorted(p for p in directory.glob(pattern) if p.is_file()):
        try:
            log = read_route_log(path, graph)
            if wanted is not None and log.planner not in wanted:
                raise RouteLogError(
                    f"{path.name}: planner prefix {log.planner!r} is not one of {', '.join(sorted(wanted))}"
                )
            key = (log.planner, log.start, log.goal)
            if key in seen:
                raise RouteLogError(f"{path.name}: duplicate of {seen[key]} (same planner, start and goal)")
            seen[key] = path.name
        except RouteLogError as exc:
            reason = str(exc)
            if reason.startswith(path.name + ": "):
                reason = reason[len(path.name) + 2 :]
            skipped.append((path.name, reason))
            warnings.warn(f"skipped route log {path.name}: {reason}", RouteLogWarning, stacklevel=2)
            continue
        logs.append(log)
    return RouteSet(logs, skipped, ignored)
