"""SQLite trial store: one row per trial and one per waypoint entered.

Schema (version 3)::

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
rolls back, so a trial is either all there or not at all.

Values SQLite cannot hold (version 3): SQLite stores a NaN ``REAL`` as NULL, which would come
back as "no value". So a non-finite float is written as the TEXT ``'nan'``, ``'inf'`` or
``'-inf'`` and read back as that float. Version 1 and 2 stores are read as they are (a NULL in
a float column reads as NaN); the first write upgrades them to version 3 (version 1 also gets
the ``faults`` column, empty for old trials). Opening a store never writes to it.

Every row read is checked against the schema's types; a corrupt row (NULL or text where a
number belongs, JSON that does not decode) is a one-line :class:`TrialStoreError` naming the
trial and column.
"""

from __future__ import annotations

import json
import math
import sqlite3
from pathlib import Path

from spikenav._util.sqlitestore import SqliteStore
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_STORE_TEXT_BYTES

SCHEMA_VERSION = 3
FORMAT = "spikenav-trials"


class TrialStoreError(SpikenavError):
    """A trial store that is not ours, of a newer version, or holds a corrupt row."""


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
    "node",
    "row",
    "col",
    "from_node",
    "reached",
    "seconds",
    "ticks",
    "current_mean_A",
    "charge_As",
    "obstacle_fraction",
    "obstacle_ticks",
    "slope_mean_rad",
    "slope_sum_rad",
    "slope_readings",
    "cost_current",
    "cost_obstacle",
    "cost_slope",
)
TRIAL_FIELDS = (
    "start",
    "goal",
    "planned_path",
    "driven_path",
    "timed_out",
    "timeout_node",
    "delay_cost",
    "normalized_cost",
    "spikes",
    "sim_seconds",
    "sim_time_s",
    "mse_truth",
    "faults",
)
#: Column kinds: "int", "int?" (NULL allowed), "float", "float?" (NULL stays None), "path", "faults".
_KINDS = {
    "trial": "int",
    "start": "int",
    "goal": "int",
    "planned_path": "path",
    "driven_path": "path",
    "timed_out": "int",
    "timeout_node": "int?",
    "delay_cost": "int",
    "normalized_cost": "float",
    "spikes": "int",
    "sim_seconds": "float",
    "sim_time_s": "float",
    "mse_truth": "float",
    "faults": "faults",
    "seq": "int",
    "node": "int",
    "row": "int",
    "col": "int",
    "from_node": "int?",
    "reached": "int",
    "seconds": "float",
    "ticks": "int?",
    "current_mean_A": "float",
    "charge_As": "float",
    "obstacle_fraction": "float",
    "obstacle_ticks": "int?",
    "slope_mean_rad": "float",
    "slope_sum_rad": "float",
    "slope_readings": "int?",
    "cost_current": "float?",
    "cost_obstacle": "float?",
    "cost_slope": "float?",
}
_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


def encode_value(v):
    """A value as stored: numpy scalars as Python numbers, non-finite floats as 'nan'/'inf'/'-inf'."""
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return v


class _Decoder:
    def __init__(self, path: Path):
        self.path = path

    def bad(self, where: str, column: str, v, expected: str):
        shown = repr(v)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        return TrialStoreError(f"{self.path}: {where}, column {column} holds {shown}, expected {expected}")

    def value(self, where: str, column: str, v):
        kind = _KINDS.get(column, "any")
        if kind.startswith("int"):
            if v is None and kind == "int?":
                return None
            if isinstance(v, bool) or not isinstance(v, int):
                raise self.bad(where, column, v, "an integer")
            return v
        if kind.startswith("float"):
            if v is None:
                return None if kind == "float?" else math.nan  # NULL: a NaN a version 1-2 store could not hold
            if isinstance(v, str) and v in _NONFINITE:
                return _NONFINITE[v]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise self.bad(where, column, v, "a number")
            return float(v)
        if kind in ("path", "faults"):
            if v is None and kind == "faults":
                return {}
            if not isinstance(v, str) or len(v) > MAX_STORE_TEXT_BYTES:
                raise self.bad(where, column, v, "JSON text")
            from spikenav._util.jsonio import loads_bounded

            try:
                data = loads_bounded(v, max_bytes=MAX_STORE_TEXT_BYTES, what=f"{column} of {where}")
            except SpikenavError as exc:
                raise TrialStoreError(f"{self.path}: {exc}") from None
            if kind == "path":
                if not isinstance(data, list) or not all(
                    isinstance(p, list)
                    and len(p) == 2
                    and all(isinstance(x, int) and not isinstance(x, bool) for x in p)
                    for p in data
                ):
                    raise self.bad(where, column, v, "a JSON list of [row, col]")
            elif not isinstance(data, dict) or not all(
                isinstance(x, int) and not isinstance(x, bool) for x in data.values()
            ):
                raise self.bad(where, column, v, "a JSON object of counts")
            return data
        return v

    def row(self, names, row, where_key: str = "trial") -> dict:
        d = dict(zip(names, row))
        where = f"{where_key} {d.get('trial')!r}" + (f" visit {d['seq']!r}" if "seq" in d else "")
        return {k: self.value(where, k, v) for k, v in d.items()}


class TrialStore(SqliteStore):
    """Append-only store of trials (see module docstring).

    Parameters
    ----------
    path : str or Path
        The SQLite file (created if missing; an existing store is checked, and upgraded on its first write).

    Raises
    ------
    TrialStoreError
        Not a trial store, of a newer version, or damaged.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from spikenav.runs import TrialStore
    >>> store = TrialStore(pathlib.Path(tempfile.mkdtemp()) / "trials.sqlite")
    >>> store.set_meta("seed", 7)
    >>> store.get_meta("seed"), store.last_trial(), store.trials()
    (7, 0, [])
    >>> store.close()
    """

    error = TrialStoreError

    def __init__(self, path: str | Path):  # connects itself (the base's db and path), after its checks
        self.path = Path(path)
        self._decode = _Decoder(self.path)
        if self.path.exists() and not self.path.is_file():  # a FIFO would hang SQLite's first read
            raise TrialStoreError(f"{self.path} is not a regular file")
        new = not self.path.exists() or self.path.stat().st_size == 0
        if new:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.db = sqlite3.connect(str(self.path), timeout=30.0)
            self.db.execute("PRAGMA journal_mode=DELETE")
            self.db.execute("PRAGMA synchronous=FULL")
            if new:
                self.db.executescript(_SCHEMA)
                with self.db:
                    self.db.execute("INSERT OR IGNORE INTO meta VALUES ('format', ?)", (FORMAT,))
                    self.db.execute("INSERT OR REPLACE INTO meta VALUES ('version', ?)", (str(SCHEMA_VERSION),))
                self.version = SCHEMA_VERSION
            else:
                self.version = self._check_existing()
        except sqlite3.DatabaseError as exc:
            self.db.close() if hasattr(self, "db") else None
            raise TrialStoreError(f"{self.path} is not a readable trial store ({exc})") from None
        except TrialStoreError:
            self.db.close()
            raise

    def _check_existing(self) -> int:
        """Format and version of an existing store, without writing to it."""
        tables = {r[0] for r in self.db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if not {"meta", "trials"} <= tables:
            raise TrialStoreError(f"{self.path} is not a spikenav trial store (tables {sorted(tables)})")
        meta = dict(self.db.execute("SELECT key, value FROM meta WHERE key IN ('format', 'version')").fetchall())
        if meta.get("format", FORMAT) != FORMAT:
            raise TrialStoreError(f"{self.path} is a {meta.get('format')!r} store, not a spikenav trial store")
        try:
            version = int(meta.get("version", 1))
        except (TypeError, ValueError):
            raise TrialStoreError(f"{self.path} has store version {meta.get('version')!r}") from None
        if not 1 <= version <= SCHEMA_VERSION:
            raise TrialStoreError(
                f"{self.path} has trial store version {version}; this spikenav reads 1 to {SCHEMA_VERSION}"
            )
        return version

    def _writable(self) -> None:
        """Upgrade an older store to this version before its first write (one transaction)."""
        if self.version == SCHEMA_VERSION:
            return
        with self.db:
            for statement in _SCHEMA.split(";"):  # tables an old store may lack (IF NOT EXISTS)
                if statement.strip():
                    self.db.execute(statement)
            columns = {row[1] for row in self.db.execute("PRAGMA table_info(trials)")}
            if "faults" not in columns:  # a version 1 store
                self.db.execute("ALTER TABLE trials ADD COLUMN faults TEXT")
            self.db.execute("INSERT OR IGNORE INTO meta VALUES ('format', ?)", (FORMAT,))
            self.db.execute("INSERT OR REPLACE INTO meta VALUES ('version', ?)", (str(SCHEMA_VERSION),))
        self.version = SCHEMA_VERSION

    def set_meta(self, key: str, value) -> None:
        """Store ``value`` (JSON) under ``key`` in the meta table."""
        self._writable()
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))

    def add_trial(self, trial: int, record: dict, visits: list[dict]) -> None:
        """Store one trial's record and its visits, replacing any earlier row of that trial (one transaction)."""
        rec = dict(record)
        for k in ("planned_path", "driven_path"):
            rec[k] = json.dumps([list(map(int, p)) for p in rec[k]])
        rec["faults"] = json.dumps({k: int(v) for k, v in (rec.get("faults") or {}).items()}, sort_keys=True)
        self._writable()
        with self.db:
            self.db.execute(
                f"INSERT OR REPLACE INTO trials (trial, {', '.join(TRIAL_FIELDS)}) VALUES ({', '.join('?' * (len(TRIAL_FIELDS) + 1))})",
                (int(trial), *(encode_value(rec[k]) for k in TRIAL_FIELDS)),
            )
            self.db.execute("DELETE FROM visits WHERE trial = ?", (int(trial),))
            self.db.executemany(
                f"INSERT INTO visits (trial, seq, {', '.join(VISIT_FIELDS)}) VALUES ({', '.join('?' * (len(VISIT_FIELDS) + 2))})",
                [(int(trial), seq, *(encode_value(v[k]) for k in VISIT_FIELDS)) for seq, v in enumerate(visits)],
            )

    def truncate_after(self, trial: int) -> None:
        """Forget trials after ``trial`` (used on resume, if the store got ahead of the checkpoint)."""
        if self.last_trial() <= trial:
            return  # nothing to forget: the store stays untouched
        self._writable()
        with self.db:
            self.db.execute("DELETE FROM trials WHERE trial > ?", (trial,))
            self.db.execute("DELETE FROM visits WHERE trial > ?", (trial,))

    def trials(self) -> list[dict]:
        """Return every trial's record, by trial number (missing newer columns read as None)."""
        columns = {row[1] for row in self.db.execute("PRAGMA table_info(trials)")}
        select = ", ".join(k if k in columns else f"NULL AS {k}" for k in TRIAL_FIELDS)  # a version 1 store: no faults
        cur = self.db.execute(f"SELECT trial, {select} FROM trials ORDER BY trial")
        return [self._decode.row(("trial", *TRIAL_FIELDS), row) for row in cur.fetchall()]

    def check(self) -> int:
        """Decode every row (trials, visits, meta) against the schema; returns the number of trials.

        Raises
        ------
        TrialStoreError
            The first corrupt row, by trial and column.
        """
        for (key,) in self.db.execute("SELECT key FROM meta").fetchall():
            if key not in ("format", "version"):
                self.get_meta(key)
        self.fault_totals()
        self.visits()
        return len(self.trials())

    def last_trial(self) -> int:
        """Number of the last trial stored (0 when none)."""
        return int(self.db.execute("SELECT COALESCE(MAX(trial), 0) FROM trials").fetchone()[0])

    def fault_totals(self) -> dict[str, int]:
        """Sensor-fault and handling counters summed over all trials, by name (zeros omitted)."""
        total: dict[str, int] = {}
        if "faults" not in {row[1] for row in self.db.execute("PRAGMA table_info(trials)")}:
            return {}  # a version 1 store
        for trial, text in self.db.execute("SELECT trial, faults FROM trials WHERE faults IS NOT NULL"):
            for k, v in self._decode.value(f"trial {trial!r}", "faults", text).items():
                total[k] = total.get(k, 0) + v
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
        names = ("trial", "timed_out", "sim_seconds", "mse_truth")
        rows = [
            self._decode.row(names, r)
            for r in self.db.execute("SELECT trial, timed_out, sim_seconds, mse_truth FROM trials ORDER BY trial")
        ]
        return {
            "trials": len(rows),
            "timeouts": int(sum(r["timed_out"] for r in rows)),
            "sim_hours": float(sum(r["sim_seconds"] for r in rows) / 3600.0),
            "mse_truth_first": rows[0]["mse_truth"] if rows else float("nan"),
            "mse_truth_last": rows[-1]["mse_truth"] if rows else float("nan"),
            "faults": self.fault_totals(),
        }

    def visits(self, trial: int | None = None) -> list[dict]:
        """Return the visits of ``trial`` (all trials if None) in order; [] for an old store without visits."""
        if not self.db.execute("SELECT 1 FROM sqlite_master WHERE type='table' AND name='visits'").fetchone():
            return []  # an old store without visits
        q = f"SELECT trial, seq, {', '.join(VISIT_FIELDS)} FROM visits"
        args: tuple = ()
        if trial is not None:
            q += " WHERE trial = ?"
            args = (trial,)
        cur = self.db.execute(q + " ORDER BY trial, seq", args)
        return [self._decode.row(("trial", "seq", *VISIT_FIELDS), row) for row in cur.fetchall()]
