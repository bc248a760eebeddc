"""The common face of a store kept in one SQLite file: closing it and reading its ``meta`` table.

A store (:class:`spikenav.runs.trialstore.TrialStore`, :class:`spikenav.sweep.store.SweepStore`)
holds its connection in ``db`` and a ``meta`` table of ``key -> JSON text`` rows.
Each store names its own one-line error (``error``) and the size limit of one stored JSON
text (``text_limit``) for :meth:`SqliteStore.decode_json`.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path
from typing import Any

from spikenav._util.jsonio import loads_bounded
from spikenav.core.errors import SpikenavError
from spikenav.core.limits import MAX_JSON_BYTES


class SqliteStore:
    """Base of a store in one SQLite file: a context manager that closes ``db``, and :meth:`get_meta`.

    Examples
    --------
    >>> import sqlite3
    >>> from pathlib import Path
    >>> from spikenav._util.sqlitestore import SqliteStore
    >>> store = SqliteStore(sqlite3.connect(":memory:"), Path("memory"))
    >>> _ = store.db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT)")
    >>> _ = store.db.execute("INSERT INTO meta VALUES ('seed', '7')")
    >>> with store:
    ...     store.get_meta("seed"), store.get_meta("missing", "none")
    (7, 'none')
    """

    db: sqlite3.Connection
    path: Path
    #: The store's one-line refusal of a corrupt field.
    error: type[SpikenavError] = SpikenavError
    #: Most bytes of one stored JSON text.
    text_limit: int = MAX_JSON_BYTES

    def __init__(self, db: sqlite3.Connection, path: Path):
        self.db, self.path = db, path

    def close(self) -> None:
        """Close the connection."""
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def decode_json(self, text: Any, where: str) -> Any:
        """One stored JSON text (bounded by ``text_limit``), decoded; a corrupt one raises ``error``."""
        if not isinstance(text, (str, bytes)):
            raise self.error(f"{self.path}: {where} holds {type(text).__name__} {text!r}, not JSON text")
        try:
            return loads_bounded(text, max_bytes=self.text_limit, what=where)
        except SpikenavError as exc:
            raise self.error(f"{self.path}: {exc}") from None

    def get_meta(self, key: str, default: Any = None) -> Any:
        """The ``meta`` table's value of ``key``, ``default`` when there is none."""
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return default if row is None else self.decode_json(row[0], f"meta {key!r}")
