"""Run a sweep: every missing cell as one task, results streamed into ``DIR/results.sqlite``.

``serial`` runs the cells one after another in this process (the reference); ``local`` or a
cluster address runs them as Dask futures and stores each as it completes. A cell is a pure
function of its parameters, so a task retried after a lost worker, or a cell computed by a
later ``--resume``, gives the same results: the numbers never depend on the scheduling.

A sweep directory holds::

    DIR/spec.toml        the SPEC, as given (``--resume`` refuses a different one)
    DIR/results.sqlite   one row per finished cell (:mod:`spikenav.sweep.store`)
    DIR/report.html      the summary report (:mod:`spikenav.report.sweep`)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from spikenav._util.atomic import write_text_atomic
from spikenav.core.errors import SpikenavError
from spikenav.sweep.cells import timed_cell
from spikenav.sweep.scheduler import SERIAL, check_scheduler, open_client, require_distributed
from spikenav.sweep.spec import Cell, SpecError, SweepSpec, parse_spec
from spikenav.sweep.store import SweepStore

SPEC_FILE = "spec.toml"
STORE_FILE = "results.sqlite"


class SweepError(SpikenavError):
    """A sweep cannot start or resume as asked, or a cell failed."""


@dataclass
class SweepOutcome:
    """What one invocation of :func:`run_sweep` did.

    Parameters
    ----------
    out : Path
        The sweep's directory.
    cells : list of dict
        Every finished cell (SPEC order), this call's and earlier ones', as stored.
    total : int
        The SPEC's number of cells.
    ran : list
        The cells this call ran.
    skipped : int
        Cells already stored (resumed).
    interrupted : bool
        Whether the call stopped before every cell was done.
    wall_s : float
    run_id : int
        This call's row in the store's ``runs`` table.

    Examples
    --------
    >>> from pathlib import Path
    >>> from spikenav.sweep import SweepOutcome
    >>> outcome = SweepOutcome(Path("sweep"), [{"params": {"seed": 0}, "results": {}, "key": "k"}], total=2)
    >>> outcome.to_dict()
    {'cells': [{'params': {'seed': 0}, 'results': {}}]}
    """

    out: Path
    cells: list
    total: int
    ran: list = field(default_factory=list)
    skipped: int = 0
    interrupted: bool = False
    wall_s: float = 0.0
    run_id: int = 0

    def to_dict(self) -> dict:
        """Return the finished cells' params and results as a JSON-able dict."""
        return {"cells": [{"params": c["params"], "results": c["results"]} for c in self.cells]}


def _prepare(spec: SweepSpec, out: Path, resume: bool) -> None:
    """Check ``out`` (new, or the same sweep on resume) and copy the SPEC into it."""
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out} is a file, not a directory")
    holds_sweep = (out / SPEC_FILE).exists() or (out / STORE_FILE).exists()
    if holds_sweep:
        if not resume:
            raise SweepError(f"{out} already holds a sweep; pass --resume to finish it or choose another --out")
        try:
            saved = parse_spec((out / SPEC_FILE).read_text(encoding="utf-8"), str(out / SPEC_FILE))
        except (FileNotFoundError, SpecError) as exc:
            raise SweepError(f"{out} holds no readable {SPEC_FILE} to resume ({exc})") from None
        if saved.canonical() != spec.canonical():
            raise SweepError(
                f"{out} holds a different sweep (its {SPEC_FILE} differs from this SPEC); "
                "resume with the same SPEC or choose another --out"
            )
        return
    if out.exists() and any(out.iterdir()):
        raise SweepError(f"--out {out} is not empty and holds no sweep; choose a new directory")
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / SPEC_FILE, spec.text if spec.text.endswith("\n") else spec.text + "\n")


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    scheduler: str = "local",
    workers: int | None = None,
    resume: bool = False,
    client=None,
    on_cell: Callable[[int, int, dict], None] | None = None,
    stop_after: int | None = None,
    retries: int = 2,
) -> SweepOutcome:
    r"""Run the cells of ``spec`` not yet in ``out/results.sqlite``.

    Parameters
    ----------
    spec : SweepSpec
    out : directory of the sweep (new, or an existing one with ``resume``).
    scheduler : ``"serial"``, ``"local"`` (a new LocalCluster) or a scheduler address.
    workers : workers of a ``local`` cluster (default: one per core).
    resume : finish an existing sweep in ``out`` (same SPEC): only missing cells run.
    client : an existing ``distributed.Client`` to use instead of ``scheduler``.
    on_cell : ``on_cell(done, total, cell_row)`` after each stored cell (progress bars).
    stop_after : stop after storing this many cells in this call (an interruption, for tests).
    retries : Dask retries of a failed cell task (cells are pure, so a retry is harmless).

    Returns
    -------
    SweepOutcome

    Raises
    ------
    SweepError
        ``out`` holds a sweep and ``resume`` is false, holds a different SPEC, or a cell failed.
    SchedulerError
        Bad scheduler, Dask missing, cluster unreachable.

    Examples
    --------
    Every cell trains in the park (minutes), so this is not run here:

    >>> from spikenav.sweep import parse_spec, run_sweep
    >>> spec = parse_spec('[sweep]\nexperiments = ["table2"]\nseed = [0, 1]')
    >>> outcome = run_sweep(spec, "sweep-out", scheduler="serial")  # doctest: +SKIP
    >>> len(outcome.cells), outcome.total  # doctest: +SKIP
    (2, 2)
    """
    t0 = time.perf_counter()
    out = Path(out)
    if client is None:
        check_scheduler(scheduler, workers)
    _prepare(spec, out, resume)
    cells = spec.cells()
    with SweepStore(out / STORE_FILE) as store:
        _claim(store, spec)
        done = store.done_keys()
        missing = [c for c in cells if c.key not in done]
        label = "client" if client is not None else scheduler
        run_id = store.begin_run(label, workers, len(missing))
        outcome = SweepOutcome(out, [], len(cells), skipped=len(cells) - len(missing), run_id=run_id)
        finished = len(cells) - len(missing)

        def record(cell: Cell, task: dict) -> bool:
            """Store one finished cell; True when this call should stop (``stop_after``)."""
            nonlocal finished
            store.add_cell(
                cell.key, cell.position, cell.params, task["results"], run_id, task["wall_s"], task["worker"]
            )
            outcome.ran.append(cell.key)
            finished += 1
            if on_cell:
                on_cell(finished, len(cells), {"params": cell.params, "wall_s": task["wall_s"]})
            return stop_after is not None and len(outcome.ran) >= stop_after

        if missing:
            _run_cells(spec, missing, client, scheduler, workers, record, outcome, retries)
        if not outcome.interrupted:
            store.finish_run(run_id)
        outcome.cells = store.cells()
    outcome.wall_s = time.perf_counter() - t0
    return outcome


def _claim(store: SweepStore, spec: SweepSpec) -> None:
    """Check that the store can be read, and record the SPEC it holds the cells of."""
    store.cells()  # a corrupt store fails here, before anything is written to it
    if store.get_meta("spec") != spec.canonical():
        store.set_meta("spec", spec.canonical())


def _run_cells(spec: SweepSpec, missing: list[Cell], client, scheduler: str, workers, record, outcome, retries: int):
    """Run the missing cells in this process, on ``client``, or on a client of ``scheduler`` opened here."""
    experiments = list(spec.experiments)
    if client is None and scheduler == SERIAL:
        _run_serial(missing, experiments, spec.settings, record, outcome)
    elif client is not None:
        _run_dask(client, missing, experiments, spec.settings, record, outcome, retries)
    else:
        with open_client(scheduler, workers) as own:
            _run_dask(own, missing, experiments, spec.settings, record, outcome, retries)


def _failed(cell: Cell, exc: BaseException) -> SweepError:
    return SweepError(f"cell {cell.params} failed: {type(exc).__name__}: {exc}")


def _run_serial(missing, experiments, settings, record, outcome) -> None:
    for cell in missing:
        try:
            task = timed_cell(cell.params, experiments, settings)
        except SpikenavError as exc:
            raise _failed(cell, exc) from None
        if record(cell, task):
            outcome.interrupted = cell is not missing[-1]
            return


def _run_dask(client, missing, experiments, settings, record, outcome, retries) -> None:
    as_completed = require_distributed().as_completed
    futures = {
        client.submit(timed_cell, c.params, experiments, settings, pure=False, retries=int(retries)): c for c in missing
    }
    pending = set(futures)
    try:
        for fut in as_completed(list(futures)):
            cell = futures[fut]
            pending.discard(fut)
            try:
                task = fut.result()
            except Exception as exc:  # a cell raised in the worker (after its retries)
                raise _failed(cell, exc) from None
            if record(cell, task):
                outcome.interrupted = bool(pending)
                return
    finally:
        if pending:
            client.cancel(list(pending))
