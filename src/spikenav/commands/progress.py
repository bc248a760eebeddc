"""Progress display shared by long-running commands (rich; silent when not on a terminal)."""

from __future__ import annotations

import sys
from contextlib import contextmanager


@contextmanager
def progress_bar(description: str, total: int, enabled: bool = True):
    """Yield ``update(advance=1, **fields)``; a rich bar on a TTY (stderr), a no-op otherwise."""
    if not enabled or not sys.stderr.isatty():
        yield lambda advance=1, **fields: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    cols = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
            TextColumn("{task.fields[status]}")]
    with Progress(*cols, console=Console(stderr=True), transient=False) as prog:
        task = prog.add_task(description, total=total, status="")

        def update(advance=1, **fields):
            status = "  ".join(f"{k} {v}" for k, v in fields.items())
            prog.update(task, advance=advance, status=status)

        yield update
