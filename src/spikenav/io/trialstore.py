"""SQLite trial store: one row per trial and one per waypoint entered.

Schema (version 2)::

    meta(key TEXT PRIMARY KEY, value TEXT)                     -- format, version, settings
    trials(trial INTEGER PRIMARY KEY, start INTEGER, goal INTEGER,
           planned_path TEXT, driven_path TEXT,                -- JSON lists of [row, col]
           timed_out INTEGER, timeout_node INTEGER,
           delay_cost INTEGER, normalized_cost REAL, spikes INTEGER,
           sim_seconds REAL, sim_time_s REAL, mse_truth REAL,
           faults TEXT)                                        -- JSON {counter: count} (v2)
    visits(trial INTEGER, seq INTEGER, node INTEGER, row INTEGER, col INTEGER,
           from_node INTEGER, reached INTEGER, seconds REAL, ticks INTEGER,
           current_mean_A REAL, charge_As REAL, obstacle_fraction REAL, obstacle_ticks INTEGER,
           slope_mean_rad REAL, slope_sum_rad REAL, slope_readings INTEGER,
           cost_current REAL, cost_obstacle REAL, cost_slope REAL,
           PRIMARY KEY (trial, seq))

Each trial is written in one transaction, so the store never holds half a trial. The store
runs SQLite's rollback journal (``journal_mode=DELETE``) with ``synchronous=FULL``: a process
killed mid-transaction (SIGKILL, power loss) leaves a hot journal that the next connection
rolls back, so a trial is either all there or not at all. Version 1 stores are upgraded in
place on open (the ``faults`` column is added, empty for old trials).
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

SCHEMA_VERSION = 2

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS trials(
    trial INTEGER PRIMARY KEY, start INTEGER, goal INTEGER, planned_path TEXT, driven_path TEXT,
    timed_out INTEGER, timeout_node INTEGER, delay_cost INTEGER, normalized_cost REAL, spikes INTEGER,
    sim_seconds REAL, sim_time_s REAL, mse_truth REAL, faults TEXT);
CREATE TABLE IF NOT EXISTS visits(
    trial INTEGER, seq INTEGER, node INTEGER, row INTEGER, col INTEGER, from_node INTEGER, reached INTEGER,
    seconds REAL, ticks INTEGER, current_mean_A REAL, charge_As REAL, obstacle_fraction REAL,
    obstacle_ticks INTEGER, slope_mean_rad REAL, slope_sum_rad REAL, slope_readings INTEGER,
    cost_current REAL, cost_obstacle REAL, cost_slope REAL, PRIMARY KEY (trial, seq));
"""

VISIT_FIELDS = (
    "node", "row", "col", "from_node", "reached", "seconds", "ticks", "current_mean_A", "charge_As",
    "obstacle_fraction", "obstacle_ticks", "slope_mean_rad", "slope_sum_rad", "slope_readings",
    "cost_current", "cost_obstacle", "cost_slope",
)
TRIAL_FIELDS = (
    "start", "goal", "planned_path", "driven_path", "timed_out", "timeout_node", "delay_cost",
    "normalized_cost", "spikes", "sim_seconds", "sim_time_s", "mse_truth", "faults",
)


class TrialStore:
    """Append-only store of trials (see module docstring)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(self.path), timeout=30.0)
        self.db.execute("PRAGMA journal_mode=DELETE")
        self.db.execute("PRAGMA synchronous=FULL")
        self.db.executescript(_SCHEMA)
        with self.db:
            columns = {row[1] for row in self.db.execute("PRAGMA table_info(trials)")}
            if "faults" not in columns:  # a version 1 store
                self.db.execute("ALTER TABLE trials ADD COLUMN faults TEXT")
            self.db.execute("INSERT OR IGNORE INTO meta VALUES ('format', 'spikenav-trials')")
            self.db.execute("INSERT OR REPLACE INTO meta VALUES ('version', ?)", (str(SCHEMA_VERSION),))

    def close(self) -> None:
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def set_meta(self, key: str, value) -> None:
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))

    def get_meta(self, key: str, default=None):
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return default if row is None else json.loads(row[0])

    def add_trial(self, trial: int, record: dict, visits: list[dict]) -> None:
        rec = dict(record)
        for k in ("planned_path", "driven_path"):
            rec[k] = json.dumps([list(map(int, p)) for p in rec[k]])
        rec["faults"] = json.dumps({k: int(v) for k, v in (rec.get("faults") or {}).items()}, sort_keys=True)
        with self.db:
            self.db.execute(
                f"INSERT OR REPLACE INTO trials (trial, {', '.join(TRIAL_FIELDS)}) VALUES ({', '.join('?' * (len(TRIAL_FIELDS) + 1))})",
                (trial, *(rec[k] for k in TRIAL_FIELDS)),
            )
            self.db.execute("DELETE FROM visits WHERE trial = ?", (trial,))
            self.db.executemany(
                f"INSERT INTO visits (trial, seq, {', '.join(VISIT_FIELDS)}) VALUES ({', '.join('?' * (len(VISIT_FIELDS) + 2))})",
                [(trial, seq, *(v[k] for k in VISIT_FIELDS)) for seq, v in enumerate(visits)],
            )

    def truncate_after(self, trial: int) -> None:
        """Forget trials after ``trial`` (used on resume, if the store got ahead of the checkpoint)."""
        with self.db:
            self.db.execute("DELETE FROM trials WHERE trial > ?", (trial,))
            self.db.execute("DELETE FROM visits WHERE trial > ?", (trial,))

    def trials(self) -> list[dict]:
        cur = self.db.execute(f"SELECT trial, {', '.join(TRIAL_FIELDS)} FROM trials ORDER BY trial")
        out = []
        for row in cur.fetchall():
            d = dict(zip(("trial", *TRIAL_FIELDS), row))
            d["planned_path"] = json.loads(d["planned_path"])
            d["driven_path"] = json.loads(d["driven_path"])
            d["faults"] = json.loads(d["faults"]) if d["faults"] else {}
            out.append(d)
        return out

    def last_trial(self) -> int:
        """Number of the last trial stored (0 when none)."""
        return int(self.db.execute("SELECT COALESCE(MAX(trial), 0) FROM trials").fetchone()[0])

    def fault_totals(self) -> dict[str, int]:
        """Sensor-fault and handling counters summed over all trials, by name (zeros omitted)."""
        total: dict[str, int] = {}
        for (text,) in self.db.execute("SELECT faults FROM trials WHERE faults IS NOT NULL"):
            for k, v in json.loads(text).items():
                total[k] = total.get(k, 0) + int(v)
        return {k: v for k, v in sorted(total.items()) if v}

    def integrity_check(self) -> str:
        """SQLite's ``PRAGMA integrity_check`` verdict: ``"ok"`` for a sound file."""
        return "; ".join(str(r[0]) for r in self.db.execute("PRAGMA integrity_check").fetchall())

    def summary(self) -> dict:
        """Trials, timeouts, simulated hours, and the MSE against truth after the first and last trial.

        Returns
        -------
        dict
            ``trials``, ``timeouts``, ``sim_hours``, ``mse_truth_first``, ``mse_truth_last``, and
            ``faults``: :meth:`fault_totals`.
        """
        rows = self.db.execute("SELECT timed_out, sim_seconds, mse_truth FROM trials ORDER BY trial").fetchall()
        return {"trials": len(rows), "timeouts": int(sum(r[0] for r in rows)),
                "sim_hours": float(sum(r[1] for r in rows) / 3600.0),
                "mse_truth_first": rows[0][2] if rows else float("nan"),
                "mse_truth_last": rows[-1][2] if rows else float("nan"), "faults": self.fault_totals()}

    def visits(self, trial: int | None = None) -> list[dict]:
        q = f"SELECT trial, seq, {', '.join(VISIT_FIELDS)} FROM visits"
        args: tuple = ()
        if trial is not None:
            q += " WHERE trial = ?"
            args = (trial,)
        cur = self.db.execute(q + " ORDER BY trial, seq", args)
        return [dict(zip(("trial", "seq", *VISIT_FIELDS), row)) for row in cur.fetchall()]
