"""Progress display shared by long-running commands (rich; silent when not on a terminal)."""

from __future__ import annotations

import sys
from contextlib import contextmanager

#: The rich Progress on screen now: rich shows one live display at a time, so a bar opened
#: while another is shown (e.g. the MuJoCo truth inside ``train``'s bar) becomes a second line of it.
_ACTIVE: list = []


@contextmanager
def progress_bar(description: str, total: int | None, enabled: bool = True):
    """Yield ``update(advance=1, **fields)``; a rich bar on a TTY (stderr), a no-op otherwise.

    Nested calls add a line to the bar already shown, removed again when the inner one ends.
    """
    if not enabled or not sys.stderr.isatty():
        yield lambda advance=1, **fields: None
        return
    if _ACTIVE:
        prog = _ACTIVE[-1]
        task = prog.add_task(description, total=total, status="")
        try:
            yield _updater(prog, task)
        finally:
            prog.remove_task(task)
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    cols = [
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[status]}"),
    ]
    with Progress(*cols, console=Console(stderr=True), transient=False) as prog:
        task = prog.add_task(description, total=total, status="")
        _ACTIVE.append(prog)
        try:
            yield _updater(prog, task)
        finally:
            _ACTIVE.pop()


def _updater(prog, task):
    def update(advance=1, **fields):
        status = "  ".join(f"{k} {v}" for k, v in fields.items())
        prog.update(task, advance=advance, status=status)

    return update
