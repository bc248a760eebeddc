"""``DIR/results.sqlite``: one row per finished sweep cell, written as each cell finishes.

Schema (version 1)::

    meta(key TEXT PRIMARY KEY, value TEXT)       -- format 'spikenav-sweep', version, spec (JSON)
    runs(run_id INTEGER PRIMARY KEY,             -- one per `spikenav sweep` invocation
         started_at TEXT, finished_at TEXT,      -- ISO 8601 UTC; finished_at NULL: interrupted
         scheduler TEXT, workers INTEGER,
         planned INTEGER)                        -- cells this run set out to compute
    cells(key TEXT PRIMARY KEY,                  -- canonical JSON of params
          position INTEGER,                      -- index in the SPEC's cell order
          params TEXT, results TEXT,             -- JSON
          run_id INTEGER,                        -- the run that computed the cell
          wall_s REAL, worker TEXT,              -- how long, where (not part of the results)
          finished_at TEXT)

Each cell is inserted in its own transaction, so an interrupted sweep keeps every finished cell
and nothing half-written.
"""

from __future__ import annotations

import datetime as _dt
import json
import sqlite3
from pathlib import Path

from spikenav._util.sqlitestore import SqliteStore
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_STORE_TEXT_BYTES

FORMAT = "spikenav-sweep"
SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS runs(run_id INTEGER PRIMARY KEY, started_at TEXT, finished_at TEXT, scheduler TEXT,
    workers INTEGER, planned INTEGER);
CREATE TABLE IF NOT EXISTS cells(key TEXT PRIMARY KEY, position INTEGER, params TEXT, results TEXT, run_id INTEGER,
    wall_s REAL, worker TEXT, finished_at TEXT);
"""


class SweepStoreError(SpikenavError):
    """The results store is not a spikenav sweep store, or of another version."""


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


class SweepStore(SqliteStore):
    """Open (or create) a sweep's results store.

    Parameters
    ----------
    path : path of ``results.sqlite``.
    readonly : bool
        Open an existing store for reading only (a report never writes into it, nor creates it).

    Raises
    ------
    SweepStoreError
        The file holds something else or a newer schema.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from spikenav.sweep import SweepStore
    >>> with tempfile.TemporaryDirectory() as tmp, SweepStore(Path(tmp) / "results.sqlite") as store:
    ...     run = store.begin_run("serial", None, planned=1)
    ...     store.add_cell('{"seed":0}', 0, {"seed": 0}, {"table2": {"n": 4}}, run, wall_s=1.5, worker="local")
    ...     [(c["params"], c["results"]) for c in store.cells()]
    [({'seed': 0}, {'table2': {'n': 4}})]
    """

    error = SweepStoreError
    text_limit = MAX_STORE_TEXT_BYTES

    def __init__(self, path: str | Path, readonly: bool = False):
        self.path = Path(path)
        if self.path.exists() and not self.path.is_file():  # a FIFO would hang SQLite's first read
            raise SweepStoreError(f"{self.path} is not a regular file")
        try:
            if readonly:  # a reader (report) never writes into the file, nor creates it
                self.db = sqlite3.connect(f"file:{self.path.resolve()}?mode=ro", uri=True)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.db = sqlite3.connect(str(self.path))
        except sqlite3.Error as exc:
            raise SweepStoreError(f"cannot open {self.path} ({exc})") from None
        try:
            if not readonly:
                self.db.executescript(_SCHEMA)
                with self.db:
                    self.db.execute("INSERT OR IGNORE INTO meta VALUES ('format', ?)", (FORMAT,))
                    self.db.execute("INSERT OR IGNORE INTO meta VALUES ('version', ?)", (str(SCHEMA_VERSION),))
            fmt = self.db.execute("SELECT value FROM meta WHERE key='format'").fetchone()[0]
            version = self.db.execute("SELECT value FROM meta WHERE key='version'").fetchone()[0]
        except (sqlite3.DatabaseError, TypeError) as exc:  # TypeError: no format/version row
            self.db.close()
            raise SweepStoreError(f"{self.path} is not a sweep results store ({exc})") from None
        if fmt != FORMAT or version != str(SCHEMA_VERSION):
            self.db.close()
            raise SweepStoreError(f"{self.path} is a {fmt!r} store version {version}, not {FORMAT} {SCHEMA_VERSION}")

    def set_meta(self, key: str, value) -> None:
        """Store ``value`` (JSON) under ``key`` in the meta table."""
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, json.dumps(value)))

    def begin_run(self, scheduler: str, workers: int | None, planned: int) -> int:
        """Record the start of one invocation; returns its ``run_id``."""
        with self.db:
            cur = self.db.execute(
                "INSERT INTO runs(started_at, scheduler, workers, planned) VALUES (?, ?, ?, ?)",
                (_now(), scheduler, workers, int(planned)),
            )
        assert cur.lastrowid is not None  # set by the INSERT
        return int(cur.lastrowid)

    def finish_run(self, run_id: int) -> None:
        """Record the end time of run ``run_id``."""
        with self.db:
            self.db.execute("UPDATE runs SET finished_at = ? WHERE run_id = ?", (_now(), int(run_id)))

    def add_cell(
        self, key: str, position: int, params: dict, results: dict, run_id: int, wall_s: float, worker: str
    ) -> None:
        """Insert one finished cell (one transaction)."""
        with self.db:
            self.db.execute(
                "INSERT INTO cells VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    key,
                    int(position),
                    json.dumps(params),
                    json.dumps(results),
                    int(run_id),
                    float(wall_s),
                    str(worker),
                    _now(),
                ),
            )

    def done_keys(self) -> set[str]:
        """Return the keys of the cells already finished."""
        return {r[0] for r in self.db.execute("SELECT key FROM cells")}

    def cells(self) -> list[dict]:
        """Finished cells in SPEC order: ``{key, position, params, results, run_id, wall_s, worker}``."""
        rows = self.db.execute(
            "SELECT key, position, params, results, run_id, wall_s, worker FROM cells ORDER BY position"
        )
        out = []
        for k, p, a, r, rid, w, wk in rows:
            where = f"cell {str(k)[:80]}"
            params, results = self.decode_json(a, f"{where} params"), self.decode_json(r, f"{where} results")
            if not isinstance(params, dict) or not isinstance(results, dict):
                raise SweepStoreError(f"{self.path}: {where} params and results must be JSON objects")
            if isinstance(p, bool) or not isinstance(p, int):
                raise SweepStoreError(f"{self.path}: {where} position is {p!r}, not an integer")
            if w is not None and (isinstance(w, bool) or not isinstance(w, (int, float))):
                raise SweepStoreError(f"{self.path}: {where} wall_s is {w!r}, not a number")
            out.append(
                {
                    "key": k,
                    "position": p,
                    "params": params,
                    "results": results,
                    "run_id": rid,
                    "wall_s": w,
                    "worker": wk,
                }
            )
        return out

    def runs(self) -> list[dict]:
        """Return every recorded invocation (run id, start and end times, scheduler, workers, cells planned)."""
        rows = self.db.execute(
            "SELECT run_id, started_at, finished_at, scheduler, workers, planned FROM runs ORDER BY run_id"
        )
        return [dict(zip(("run_id", "started_at", "finished_at", "scheduler", "workers", "planned"), r)) for r in rows]
