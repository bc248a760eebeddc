"""Terminal tables for experiment results (rich)."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from spikenav.paper.published import LABELS

#: Table I's columns in simulation: ``(result key, heading)``.
TABLE1_COLUMNS = [
    ("n", "n"),
    ("length_m", "length m"),
    ("normalized_cost", "norm. cost"),
    ("charge_As", "charge A s"),
    ("mean_current_A", "current A"),
    ("obstacle_pct", "obstacle %"),
    ("slope_deg", "slope deg"),
    ("p_value", "p vs SWP"),
]


def _f(v, d=2):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 0.01 and v != 0 else f"{v:.{d}f}"
    return str(v)


def planner_table(title: str, rows: dict, columns: list[tuple[str, str]], paper: dict | None = None) -> Table:
    """A table of one row per planner, one column per result.

    Parameters
    ----------
    title : str
        The table's title.
    rows : dict
        Planner key -> its results; keys starting with ``_`` and non-dict values are skipped.
    columns : list of (str, str)
        ``(result key, heading)`` of each column, in order.
    paper : dict, optional
        Planner key -> published results; a published value is shown in brackets after ours.

    Returns
    -------
    rich.table.Table
    """
    t = Table(title=title)
    t.add_column("planner")
    for _, head in columns:
        t.add_column(head, justify="right")
    for key, row in rows.items():
        if key.startswith("_") or not isinstance(row, dict):
            continue
        cells = []
        for k, _ in columns:
            cell = _f(row.get(k))
            if paper and key in paper and k in paper[key]:
                cell += f" ({paper[key][k]})"
            cells.append(cell)
        t.add_row(LABELS.get(key, key), *cells)
    return t


def console() -> Console:
    """A console that does not squeeze tables when output is piped (e.g. `make demo | tee`)."""
    import sys

    return Console() if sys.stdout.isatty() else Console(width=160)


def print_summary(results: dict) -> None:
    """Print a run's ``results.json`` content: the training line, Tables II and I, and any reproduction from the authors' data."""
    con = console()
    tr = results.get("training", {})
    s = results.get("settings", {})
    con.print(
        f"trained {tr.get('trials')} trials ({tr.get('timeouts')} timeouts, {_f(tr.get('sim_hours'))} h simulated); "
        f"MSE vs truth {_f(tr.get('mse_truth_first'))} -> {_f(tr.get('mse_truth_last'))}"
    )
    paper = results.get("paper", {})
    if "table2" in results:
        con.print(
            planner_table(
                "Table II: all pairs on the learned map (paper's value in brackets)",
                results["table2"],
                [("n", "n"), ("length_m", "length m"), ("normalized_cost", "norm. cost"), ("p_value", "p vs SWP")],
                paper.get("table2"),
            )
        )
    if "table1" in results:
        con.print(
            planner_table(
                "Table I: routes driven in simulation (paper's value in brackets)",
                results["table1"],
                TABLE1_COLUMNS,
                paper.get("table1"),
            )
        )
    rep = results.get("reproduction")
    if rep:
        con.print(
            planner_table(
                "Table II reproduced from the authors' fixed_wgts.pkl (paper's value in brackets)",
                rep["table2"],
                [("n", "n"), ("length_m", "length m"), ("normalized_cost", "norm. cost"), ("p_value", "p vs SWP")],
                paper.get("table2"),
            )
        )
        if rep.get("table1"):
            con.print(
                planner_table(
                    "Table I from the authors' route logs (paper's value in brackets)",
                    rep["table1"],
                    [
                        ("n", "n"),
                        ("length_m", "length m"),
                        ("normalized_cost", "norm. cost"),
                        ("paper_current", "paper current"),
                        ("mean_current_A", "current A"),
                        ("obstacle_pct", "obstacle %"),
                        ("slope_deg", "slope deg"),
                    ],
                    paper.get("table1"),
                )
            )
    ad = results.get("adaptation")
    if ad:
        con.print(f"adaptation: obstacle at {tuple(ad['obstacle'])} on {tuple(ad['start'])} -> {tuple(ad['goal'])}")
        for k, (p, av) in enumerate(zip(ad["paths"], ad["avoids_obstacle"])):
            con.print(
                f"  after {k} update(s): {' '.join(f'({r},{c})' for r, c in p)}"
                + ("" if av else "  [through obstacle]")
            )
    tm = s.get("timings", {})
    if tm:
        con.print("wall time: " + ", ".join(f"{k[:-2]} {v:.1f} s" for k, v in tm.items()))
