"""Table I: RRT* vs A* vs SWP on routes the robot actually drove.

Input: the learned network (``fixed_wgts.pkl``) and a folder of route logs
(:mod:`spikenav.formats.authors.routes`). Logs are grouped by (start, goal); a pair counts only when all
three planners (file prefixes ``RRT``, ``astar``, ``spike``) drove it. Subfolders of the folder
are not routes (the release's ``INCOMPLETE/`` and ``too_short/``) and are not read.

**Repeated drives.** A log may hold the same route driven k times (2k lines, oldest first).
Table I uses the first drive of each route, as the paper did. ``_meta.repeats`` says how many
routes had repeated drives and gives, separately, each planner's figures averaged over the
later drives (every later drive of a route in the table counts once). Unusable logs (see
:mod:`spikenav.formats.authors.routes`; also unknown prefixes, and routes whose sensor sums are zero) are
skipped with a warning naming the file.

Per route (the released analysis' formulas, ``../shared/README.md``), over its records:

* ``length_m``       haversine sum over the waypoints' (lat, lon) from the network;
* ``normalized_cost`` sum over the path's edges of the combined map of layers [0, 1, 4, 5]
  (current, obstacle, slope, blocked; summed per edge, min-max rescaled to [1, 10], float);
* ``paper_current``  ``sum(current_readings) / sum(current_sum_amps) * sum(seconds)``: the
  paper's "current drawn" column. The readings field is the *count* (integers at 20 Hz) and
  the sum field the amps, so this is time divided by mean current, not a charge;
* ``mean_current_A`` ``sum(current_sum_amps) / sum(current_readings)``;
* ``charge_As``      ``sum_k seconds_k * current_sum_amps_k / current_readings_k`` (records
  without readings contribute 0);
* ``obstacle_pct``   ``100 * sum(blocked_ticks) / sum(control_ticks)``;
* ``slope_deg``      ``degrees(sum(slope_sum_rad) / sum(slope_readings))``.

**The start's record.** The first record of a log belongs to the start waypoint itself: it is
(near) zero when the robot was already there and otherwise the approach drive to the start
(``astar_0-0_11-3.txt``: 11.8 s), which is not part of the planned route. The released analysis
(``pathanalysis/realpaths.ipynb``) sums every record, the start's included, and so does the
default here (``include_start=True``); ``include_start=False`` is the named alternative that drops it.

Then each column is averaged over routes, per planner.

**The test.** By default (``test="released"``) the released analysis' test: SWP against each
other planner per column with :func:`scipy.stats.ttest_ind` (two-sample, equal variances,
two-sided), Bonferroni-corrected over the 2 comparisons (RRT* and A*), as ``statsmodels``
``multipletests(method="bonferroni")`` does. ``test="paired"`` is the named alternative: a
paired two-sided t-test (:func:`scipy.stats.ttest_rel`) over the same routes, same correction.
With fewer than two routes a p-value is ``None``. ``_meta.variants`` holds the alternatives
(start record dropped; paired tests) computed on the same routes, so a caller can show them
beside the released analysis where they differ.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from spikenav.formats.authors.legacy import LEGACY_QUERY
from spikenav.formats.authors.routes import (
    RouteLog,
    RouteLogError,
    RouteLogWarning,
    RouteSet,
    check_route_in_graph,
    read_route_logs,
)
from spikenav.paper import published as paper

#: Table I's columns as printed and reported: (key of a planner's row, label).
T1_COLUMNS = (
    ("length_m", "Path length (m)"),
    ("paper_current", "Current drawn (paper formula)"),
    ("obstacle_pct", "Obstacles (%)"),
    ("slope_deg", "Slope (deg)"),
    ("normalized_cost", "Normalized cost"),
    ("mean_current_A", "Mean current (A)"),
    ("charge_As", "Charge (A s)"),
)

#: Table I's planner labels: the routes are the authors' drives, so their SWP is theirs, not ours.
T1_LABELS = {"rrtstar": "RRT*", "astar": "A*", "swp": "SWP (authors')"}

#: File-name prefix -> planner key.
PREFIXES = {"RRT": "rrtstar", "astar": "astar", "spike": "swp"}
PLANNERS = ("rrtstar", "astar", "swp")
METRICS = ("length_m", "normalized_cost", "paper_current", "mean_current_A", "charge_As", "obstacle_pct", "slope_deg")


#: The tests ``reproduce_table1`` runs: name -> description.
TESTS = {
    "released": "two-sample two-sided t-test (scipy.stats.ttest_ind) SWP vs each planner, per column; "
    "Bonferroni x2 (the released analysis)",
    "paired": "paired two-sided t-test (scipy.stats.ttest_rel, same routes) SWP vs each planner, per column; "
    "Bonferroni x2",
}


def route_metrics(log: RouteLog, model, include_start: bool = True, layers=LEGACY_QUERY) -> dict:
    """Table I's columns for one driven route (see the module docstring).

    Raises
    ------
    RouteLogError
        If a waypoint or step is not in the network, or a sensor sum needed is zero.
    """
    graph = model.graph
    nodes = check_route_in_graph(log, graph)
    edges = graph.path_edges(nodes)
    values = model.costmap(list(layers)).values
    col = lambda name: log.column(name, include_start)  # noqa: E731
    sec, n_cur, amps = col("seconds"), col("current_readings"), col("current_sum_amps")
    blocked, ticks = col("blocked_ticks"), col("control_ticks")
    slope, n_slope = col("slope_sum_rad"), col("slope_readings")
    for name, total in (
        ("current_sum_amps", amps.sum()),
        ("current_readings", n_cur.sum()),
        ("control_ticks", ticks.sum()),
        ("slope_readings", n_slope.sum()),
    ):
        if not total > 0:
            raise RouteLogError(f"{log.path.name}: sum of {name} is zero over the route")
    with np.errstate(divide="ignore", invalid="ignore"):
        per_wp_mean = np.where(n_cur > 0, amps / np.where(n_cur > 0, n_cur, 1), 0.0)
    return {
        "length_m": float(graph.edge_length_m[edges].sum()),
        "normalized_cost": float(values[edges].sum()),
        "paper_current": float(n_cur.sum() / amps.sum() * sec.sum()),
        "mean_current_A": float(amps.sum() / n_cur.sum()),
        "charge_As": float((per_wp_mean * sec).sum()),
        "obstacle_pct": float(100.0 * blocked.sum() / ticks.sum()),
        "slope_deg": float(math.degrees(slope.sum() / n_slope.sum())),
        "seconds": float(sec.sum()),
        "steps": len(nodes) - 1,
    }


def ttest_bonferroni(a, b, n_comparisons: int, test: str = "released") -> float | None:
    """Two-sided t-test of ``b`` against ``a`` (``test``: see :data:`TESTS`), Bonferroni-corrected; None if undefined."""
    from scipy import stats

    from spikenav.paper.stats import bonferroni, ttest_vs

    if test == "paired":
        p = ttest_vs(a, b, n_comparisons, paired=True)["p_value"]
        return None if p is None or not np.isfinite(p) else float(p)
    a, b = np.asarray(a, float), np.asarray(b, float)
    if len(a) < 2 or len(b) < 2:
        return None
    if np.array_equal(a, b):
        return 1.0  # identical samples: no difference (scipy would return nan)
    p = float(stats.ttest_ind(b, a).pvalue)
    return float(bonferroni(p, n_comparisons)) if np.isfinite(p) else None


def reproduce_table1(
    model, routes: str | Path | RouteSet, include_start: bool = True, test: str = "released", variants: bool = True
) -> dict:
    """Table I from route logs.

    Parameters
    ----------
    model : Model
        The network the routes were planned on (``import_legacy(fixed_wgts.pkl)``).
    routes : folder of route logs, or an already read :class:`~spikenav.formats.authors.routes.RouteSet`.
    include_start : bool
        Count the start waypoint's own record (default True, as released; see the module docstring).
    test : ``"released"`` (ttest_ind) or ``"paired"`` (ttest_rel); see :data:`TESTS`.
    variants : bool
        Also compute the named alternatives into ``_meta.variants`` (see :func:`_variants`).

    Returns
    -------
    dict
        ``{"rrtstar": row, "astar": row, "swp": row, "_meta": {...}}`` where a row is
        ``{n, length_m, normalized_cost, p_value, p_values, paper_current, mean_current_A, charge_As,
        obstacle_pct, slope_deg, significant}``. ``p_value`` is ``None`` for ``swp`` and
        otherwise the Bonferroni-corrected p of the normalized cost; ``p_values`` maps every
        column to its corrected p (``test``; ``None`` if undefined);
        ``significant`` lists the columns with corrected p < 0.05. ``_meta`` holds
        ``routes`` (per-pair per-planner metrics), ``skipped`` (``{file, reason}``),
        ``incomplete_pairs`` (pairs not driven by all three planners), ``paper`` (published
        Table I) and ``settings``.

    Raises
    ------
    ValueError
        An unknown ``test``.
    RouteLogError
        No usable route log in ``routes``.

    Examples
    --------
    The route logs are the authors' (``spikenav data fetch``), so this is not run here:

    >>> from spikenav import import_legacy
    >>> from spikenav.paper import reproduce_table1
    >>> reproduce_table1(import_legacy("fixed_wgts.pkl"), "routes/")["swp"]["n"]  # doctest: +SKIP
    25
    """
    if test not in TESTS:
        raise ValueError(f"test must be one of {', '.join(TESTS)}, not {test!r}")
    routes = _usable_routes(routes, model)
    skipped = [{"file": f, "reason": r} for f, r in routes.skipped]
    by_pair, files, later = _drives(routes, model, include_start, skipped)
    complete = sorted(p for p, d in by_pair.items() if all(k in d for k in PLANNERS))
    incomplete = [
        {"start": list(p[0]), "goal": list(p[1]), "planners": sorted(by_pair[p])}
        for p in sorted(by_pair)
        if p not in complete
    ]
    cols = {k: {m: np.array([by_pair[p][k][m] for p in complete], float) for m in METRICS} for k in PLANNERS}
    table: dict[str, Any] = {k: _planner_row(k, cols, len(complete), test) for k in PLANNERS}
    table["_meta"] = {
        "repeats": _repeats(complete, later, files),
        "ignored_dirs": list(getattr(routes, "ignored_dirs", [])),
        "routes": [
            {"start": list(p[0]), "goal": list(p[1]), "files": files[p], **{k: by_pair[p][k] for k in PLANNERS}}
            for p in complete
        ],
        "skipped": skipped,
        "incomplete_pairs": incomplete,
        "paper": {"n": paper.TABLE1_N_ROUTES, **paper.TABLE1},
        "settings": _settings(include_start, test),
    }
    if variants:
        table["_meta"]["variants"] = _variants(model, routes, include_start, test, table)
    return table


def _usable_routes(routes: str | Path | RouteSet, model) -> RouteSet:
    """The route logs read from a folder (or given), refused when none is usable."""
    source = "the given route set" if isinstance(routes, RouteSet) else str(routes)
    if not isinstance(routes, RouteSet):
        routes = read_route_logs(routes, model.graph, planners=PREFIXES)
    if not routes.logs:
        first = f" (first: {routes.skipped[0][0]}: {routes.skipped[0][1]})" if routes.skipped else ""
        raise RouteLogError(f"no usable route logs in {source}: {len(routes.skipped)} skipped{first}")
    return routes


def _settings(include_start: bool, test: str) -> dict[str, Any]:
    """The ``_meta.settings`` of :func:`reproduce_table1`: how the table was computed."""
    return {
        "layers": list(LEGACY_QUERY),
        "include_start_record": bool(include_start),
        "test": TESTS[test],
        "test_name": test,
        "aggregation": "each column computed per route from that route's record sums, then averaged over routes",
        "drives": "Table I uses the first drive of each route; later drives are in repeats",
    }


Pair = tuple[tuple[int, int], tuple[int, int]]
_ROW_KEYS = (
    "n",
    "length_m",
    "normalized_cost",
    "p_value",
    "p_values",
    "paper_current",
    "mean_current_A",
    "charge_As",
    "obstacle_pct",
    "slope_deg",
    "significant",
)


def _skip(skipped: list[dict[str, str]], log: RouteLog, reason: str) -> None:
    """Record and warn about an unusable log (the warning points at reproduce_table1's caller)."""
    skipped.append({"file": log.path.name, "reason": reason})
    warnings.warn(f"skipped route log {log.path.name}: {reason}", RouteLogWarning, stacklevel=4)


def _drives(
    routes: RouteSet, model: Any, include_start: bool, skipped: list[dict[str, str]]
) -> tuple[
    dict[Pair, dict[str, dict[str, Any]]], dict[Pair, dict[str, str]], dict[Pair, dict[str, list[dict[str, Any]]]]
]:
    """Each usable log's metrics by (start, goal) and planner: the first drive, its file, the later drives."""
    by_pair: dict[Pair, dict[str, dict[str, Any]]] = {}
    files: dict[Pair, dict[str, str]] = {}
    later: dict[Pair, dict[str, list[dict[str, Any]]]] = {}
    for log in routes.logs:
        key = PREFIXES.get(log.planner)
        if key is None:
            _skip(skipped, log, f"planner prefix {log.planner!r} is not one of {', '.join(PREFIXES)}")
            continue
        try:
            m = route_metrics(log, model, include_start)
        except RouteLogError as exc:
            _skip(skipped, log, str(exc).removeprefix(log.path.name + ": "))
            continue
        try:
            later_m = [route_metrics(d, model, include_start) for d in log.later]
        except RouteLogError as exc:
            _skip(skipped, log, f"a later drive: {str(exc).removeprefix(log.path.name + ': ')}")
            continue
        pair = (log.start, log.goal)
        by_pair.setdefault(pair, {})[key] = m
        files.setdefault(pair, {})[key] = log.path.name
        later.setdefault(pair, {})[key] = later_m
    return by_pair, files, later


def _planner_row(k: str, cols: dict[str, dict[str, npt.NDArray[np.float64]]], n: int, test: str) -> dict[str, Any]:
    """One planner's row: the column means, and its tests against the SWP (none for the SWP)."""
    others = [p for p in PLANNERS if p != "swp"]
    row: dict[str, Any] = {"n": n}
    for m in METRICS:
        row[m] = float(cols[k][m].mean()) if n else None
    if k == "swp":
        row["p_value"] = row["p_values"] = None
        row["significant"] = []
    else:
        row["p_values"] = {m: ttest_bonferroni(cols["swp"][m], cols[k][m], len(others), test) for m in METRICS}
        row["p_value"] = row["p_values"]["normalized_cost"]
        row["significant"] = [m for m, p in row["p_values"].items() if p is not None and p < 0.05]
    return {key: row[key] for key in _ROW_KEYS}


#: Table I's columns of the paper (the ones a variant is compared on).
PAPER_COLUMNS = ("length_m", "paper_current", "obstacle_pct", "slope_deg", "normalized_cost")


def _variants(model, routes: RouteSet, include_start: bool, test: str, table: dict[str, Any]) -> dict[str, Any]:
    """The named alternatives on the same routes, each with the cells where it differs from ``table``.

    ``{name: {"settings": {...}, "rows": {planner: {column: mean, "significant": [...]}},
    "differs": [{planner, column, this, other}]}}``; a mean differs when it is not equal to 2
    decimals, a mark when the significant sets differ.
    """
    out: dict[str, Any] = {}
    variants: tuple[tuple[str, dict[str, Any]], ...] = (
        (f"start record {'dropped' if include_start else 'kept'}", {"include_start": not include_start, "test": test}),
        (
            "paired tests" if test != "paired" else "released test",
            {"include_start": include_start, "test": "released" if test == "paired" else "paired"},
        ),
    )
    for name, kw in variants:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # already reported by the main table
            alt = reproduce_table1(model, routes, variants=False, **kw)
        differs = []
        for k in PLANNERS:
            for m in PAPER_COLUMNS:
                a, b = table[k][m], alt[k][m]
                if a is not None and b is not None and round(a, 2) != round(b, 2):
                    differs.append({"planner": k, "column": m, "this": a, "variant": b})
            marks = [sorted(m for m in r[k]["significant"] if m in PAPER_COLUMNS) for r in (table, alt)]
            if marks[0] != marks[1]:
                differs.append({"planner": k, "column": "significant", "this": marks[0], "variant": marks[1]})
        out[name] = {
            "settings": {"include_start_record": kw["include_start"], "test": TESTS[kw["test"]]},
            "rows": {
                k: {**{m: alt[k][m] for m in PAPER_COLUMNS}, "significant": alt[k]["significant"]} for k in PLANNERS
            },
            "differs": differs,
        }
    return out


def _repeats(complete, later, files) -> dict:
    """How many routes (of the table) were driven more than once, and the later drives' figures."""
    logs = [
        {"file": files[p][k], "planner": k, "later_drives": len(later[p][k])}
        for p in complete
        for k in PLANNERS
        if later.get(p, {}).get(k)
    ]
    rows = {}
    for k in PLANNERS:
        ms = [m for p in complete for m in later.get(p, {}).get(k, [])]
        rows[k] = {"n_drives": len(ms), **{m: (float(np.mean([d[m] for d in ms])) if ms else None) for m in METRICS}}
    return {
        "n_routes_with_repeats": len(
            {(tuple(p[0]), tuple(p[1])) for p in complete if any(later.get(p, {}).get(k) for k in PLANNERS)}
        ),
        "n_logs_with_repeats": len(logs),
        "logs": logs,
        "later_drives": rows,
    }
