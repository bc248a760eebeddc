"""Run the cases, print the table (rich), write the JSON (and the scaling figure)."""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from spikenav.bench import cases, cases_maps, cases_park, cases_robot
from spikenav.bench.cases_goal import GOAL_CASES
from spikenav.bench.cases_import import IMPORT_CASES
from spikenav.bench.cases_memory import case_grid_memory
from spikenav.bench.cases_mujoco import case_mujoco
from spikenav.bench.cases_replan import case_replan
from spikenav.bench.cases_user import NAME as USER_CASE
from spikenav.bench.cases_user import case_user_map
from spikenav.bench.timing import machine_info

CASES: dict[str, Callable] = {
    "park query": cases_park.case_park_query,
    "plan command": cases_park.case_plan_command,
    "park reference": cases_park.case_park_reference,
    "Table II": cases_park.case_table2,
    "big wave": cases.case_big_wave,
    "big query": cases.case_big_query,
    "memory": cases.case_memory,
    "scaling": cases.case_scaling,
    "learning": cases.case_learning,
    "training": cases.case_training,
    "learn-bag": cases_robot.case_learn_bag,
    "mujoco": case_mujoco,
}
# large maps: grid engine, imported Nav2 map, replanning, the goal-directed wave (bench/cases_maps.py, cases_memory.py, ...)
CASES.update(
    {
        "grid query": cases_maps.case_grid_query,
        "grid wave": cases_maps.case_grid_wave,
        "grid memory": case_grid_memory,
        "grid scaling": cases_maps.case_grid_scaling,
        "map query": cases_maps.case_map_query,
        "replan": case_replan,
        **GOAL_CASES,
        "goal memory": lambda ctx: case_grid_memory(ctx, "goal", "goal memory"),
    }
)
CASES.update(IMPORT_CASES)  # import-map on a 4000 x 4000 map vs Pillow + numpy (bench/cases_import.py)

CASES[USER_CASE] = case_user_map  # only with a map of the user's (bench --model)


def _key(name: str) -> str:
    return name.lower().replace(" ", "-").replace("_", "-")


def select(names: str | None) -> list[str]:
    """Case names from a comma-separated list (``park-query``, ``park query``, ``table-ii``, ...)."""
    if not names:
        return [n for n in CASES if n != USER_CASE]
    by_key = {_key(n): n for n in CASES}
    out = []
    for raw in names.split(","):
        k = _key(raw.strip())
        if not k:
            continue
        if k not in by_key:
            raise KeyError(f"unknown case {raw.strip()!r}; choose from {', '.join(by_key)}")
        out.append(by_key[k])
    return out


def run_suite(
    names: list[str] | None = None,
    quick: bool = False,
    out: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    seed: int = 0,
    user_map=None,
) -> dict:
    """Run the chosen benchmark cases, each against its peers in the same run.

    Parameters
    ----------
    names : list of str, optional
        Keys of :data:`CASES` (default: every case).
    quick : bool
        Smaller maps and fewer repeats (seconds instead of minutes).
    out : path, optional
        Also write the report as JSON there (and each case's figure beside it).
    progress : callable, optional
        Called with each case's name before it runs.
    seed : int
        Drives every generated map and query.
    user_map : (path, Model, float), optional
        The user's own map and its load time in seconds, for the ``"your map"`` case.

    Returns
    -------
    dict
        ``{"machine", "quick", "wall_s", "skipped_peers", "cases"}``: one result per case with
        ``name, ours_s, peers, ratio, target, met, notes`` (a case that fails is reported as
        skipped with ``met`` False, so one broken case does not hide the others).

    Examples
    --------
    >>> from spikenav.bench import CASES, run_suite
    >>> "park query" in CASES and "replan" in CASES
    True

    A run times real work (seconds even with ``quick``), so it is not run here:

    >>> report = run_suite(["park reference"], quick=True)  # doctest: +SKIP
    >>> report["cases"][0]["verified"]  # doctest: +SKIP
    True
    """
    names = names or list(CASES)
    out_path = Path(out) if out else None
    ctx = cases.Context(
        quick=quick,
        out_dir=out_path.parent if out_path else None,
        out_stem=out_path.stem if out_path else "bench",
        seed=seed,
        user_map=user_map,
    )
    results = []
    t0 = time.perf_counter()
    for name in names:
        if progress:
            progress(name)
        try:
            r = CASES[name](ctx)
        except Exception as exc:  # a broken case must not hide the others
            r = cases.skipped(name, "", f"error: {type(exc).__name__}: {exc}")
            r["met"] = False
        results.append(r)
    skipped_peers = sorted(k for k, v in machine_info()["peers"].items() if v is None)
    report = {
        "machine": machine_info(),
        "quick": bool(quick),
        "wall_s": time.perf_counter() - t0,
        "skipped_peers": skipped_peers,
        "cases": results,
    }
    if out_path:
        from spikenav._util.atomic import write_text_atomic

        write_text_atomic(out_path, json.dumps(report, indent=2, default=_default))
        write_html(report, out_path.with_suffix(".html"))
    return report


def _default(o):
    from spikenav._util.jsonio import json_default

    return str(o) if isinstance(o, Path) else json_default(o)


def table_rows(report: dict) -> list[dict]:
    """The printed table as rows (for the HTML report)."""
    rows = []
    for r in report["cases"]:
        met = r.get("met")
        rows.append(
            {
                "case": r["name"],
                "ours (median)": _ours(r),
                "spread": "-" if not r.get("spread") else f"±{100 * r['spread'] / 2:.1f}% ({r.get('repeats', 0)}x)",
                "peers (median)": _peers(r),
                "ratio": _ratios(r),
                "target": r.get("target", ""),
                "met": "skipped"
                if r.get("skipped") and met is None
                else ("yes" if met else ("-" if met is None else "NO")),
            }
        )
    return rows


def write_html(report: dict, path: Path) -> Path:
    """A self-contained HTML page: the table, the notes and the scaling figure (log-log)."""
    from spikenav.report.html import Report

    m = report["machine"]
    page = Report(
        "spikenav bench",
        settings={
            "numpy": f"{m['numpy']} ({m['numpy_config'].get('blas', '?')})",
            "numba": f"{m['numba']} (threading {m['numba_threading_layer']}, {m['numba_threads']} threads)",
            "scipy": m["scipy"],
            "cpu": f"{m.get('cpu_model', m['processor'])}, {m['cpu_count']} CPUs",
            "quick": report.get("quick"),
            "peers skipped": ", ".join(report.get("skipped_peers", [])) or "none",
        },
    )
    page.add_table("Benchmarks (each case against its peers in the same run)", table_rows(report))
    notes = [f"[{r['name']}] {n}" for r in report["cases"] for n in r.get("notes", [])]
    if notes:
        page.add_text("\n".join(notes), heading="Notes")
    for r in report["cases"]:
        fig = r.get("figure")
        if fig and Path(fig).is_file():
            page.add_figure(f"{r['name']}: full-wave time against grid size (log-log)", Path(fig))
    return page.write(path)


def fmt_time(s) -> str:
    """Format seconds ``s`` for the table in us, ms or s (``-`` for None)."""
    if s is None:
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.2f} us"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.3f} s"


def _ours(r) -> str:
    if r.get("unit") == "GB":
        return f"{r['ours_gb']:.3f} GB"
    if r["name"] == "scaling" and "slope" in r:
        return f"slope {r['slope']:.3f}"
    return fmt_time(r.get("ours_s"))


def _peers(r) -> str:
    if r.get("unit") == "GB":
        return ", ".join(f"{k} {v:.3f} GB" for k, v in r["peers"].items()) or "-"
    return ", ".join(f"{k} {fmt_time(v)}" for k, v in r["peers"].items()) or "-"


def _ratios(r) -> str:
    extra = [f"{k[6:]} {v:.2f}x" for k, v in r.items() if k.startswith("ratio_")]
    if extra:
        return ", ".join(extra)
    return "-" if r.get("ratio") is None else f"{r['ratio']:.3f}x"


def print_table(report: dict, file=None) -> None:
    """Print the report as a rich table, then the machine it ran on, to ``file`` (stdout if None)."""
    from rich.console import Console
    from rich.table import Table

    console = Console(file=file or sys.stdout, width=160)
    t = Table(title="spikenav bench" + (" (--quick)" if report.get("quick") else ""))
    for col in ("case", "ours (median)", "spread", "peers (median)", "ratio", "target", "met"):
        t.add_column(col)
    for row in table_rows(report):
        t.add_row(*row.values())
    console.print(t)
    m = report["machine"]
    console.print(
        f"numpy {m['numpy']} ({m['numpy_config'].get('blas', '?')}), numba {m['numba']} "
        f"(threading {m['numba_threading_layer']}, {m['numba_threads']} threads), scipy {m['scipy']}, "
        f"{m.get('cpu_model', m['processor'])}, {m['cpu_count']} CPUs"
    )
    if report.get("skipped_peers"):
        console.print(f"peers not installed (skipped): {', '.join(report['skipped_peers'])}")
    for r in report["cases"]:
        for n in r.get("notes", []):
            console.print(f"  [{r['name']}] {n}", markup=False, highlight=False)
