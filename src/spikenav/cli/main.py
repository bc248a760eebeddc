"""``spikenav <command>``: the command-line interface.

Each command lives in its own module under :mod:`spikenav.cli` and provides
``register(subparsers)``, which adds its parser and sets ``func`` (called with the parsed
arguments; returns an exit code or None). Errors spikenav raises on purpose, and bad input,
end as one line on stderr and exit code 2; never a traceback.

The registers look alike: each command's options are written out in its own module, as its
``--help`` reads; an option several commands define the same way is added by one helper here
(:func:`add_delay_resolution`).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import pkgutil
import sqlite3
import sys
from collections.abc import Callable
from typing import TypeVar

from spikenav._util.outpolicy import Declaration, Output, declare
from spikenav.core.errors import SpikenavError

EXIT_USAGE = 2
T = TypeVar("T")


class UsageError(SpikenavError):
    """Bad command-line input."""


def parse_cell(text: str) -> tuple[int, int]:
    """``"R,C"`` -> (R, C); argparse type for waypoints."""
    from spikenav.core.limits import MAX_GRID_SIDE, bounded_int

    try:  # ASCII digits only, bounded: "٣,٤" or a 26-digit row is refused (spikenav.core.limits)
        r, c = (
            bounded_int(v, "a waypoint", -MAX_GRID_SIDE, MAX_GRID_SIDE)
            for v in text.replace("(", "").replace(")", "").split(",")
        )
    except ValueError:
        raise argparse.ArgumentTypeError(f"a waypoint is ROW,COL (two integers), got {text!r}") from None
    return (r, c)


def int_in_range(lo: int, hi: int):
    """Argparse type: an integer in ``[lo, hi]`` (absurd counts are refused before any work starts)."""

    def parse(text: str) -> int:
        from spikenav.core.limits import bounded_int

        try:
            value = bounded_int(text, "the value")
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer in ASCII digits, got {text[:40]!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be between {lo} and {hi}, got {value}")
        return value

    return parse


def add_delay_resolution(p: argparse.ArgumentParser) -> None:
    """``--delay-resolution K``: the SWP's integer delays are ``round(K * cost)`` (default 1)."""
    from spikenav.core.limits import MAX_DELAY_RESOLUTION

    p.add_argument(
        "--delay-resolution",
        type=int_in_range(1, MAX_DELAY_RESOLUTION),
        default=1,
        metavar="K",
        help="SWP delays are round(K * cost)",
    )


def finish_parser(
    p: argparse.ArgumentParser,
    run: Callable[[argparse.Namespace], int | None],
    declared: Callable[[argparse.Namespace], Declaration],
) -> None:
    """What a command's parser ends with: ``--json``, the function it runs, and what it reads
    and writes (``declared(args)``, which also gives it ``--force``).
    """
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)
    declare(p, declared)


def sub_commands(
    p: argparse.ArgumentParser, dest: str = "what", metavar: str = "WHAT", missing: str | None = None
) -> argparse._SubParsersAction:
    """The sub-commands of a command (``spikenav data fetch``): without one, the command prints its
    help and exits 2, or with ``missing`` says that as a usage error.
    """
    group = p.add_subparsers(dest=dest, metavar=metavar, parser_class=type(p))

    def without_one(args: argparse.Namespace) -> int:
        if missing is not None:
            p.error(missing)
        p.print_help()
        return EXIT_USAGE

    p.set_defaults(func=without_one)
    return group


def reads_writes_o(source: str, out: str = "out") -> Callable[[argparse.Namespace], Declaration]:
    """The declaration of a command that reads the file ``args.<source>`` and writes ``-o`` (``args.<out>``)."""

    def declared(args: argparse.Namespace) -> Declaration:
        return Declaration([getattr(args, source)], [Output(getattr(args, out), "-o")])

    return declared


def run_closing(sink, work: Callable[[], T]) -> T:
    """``work()``, then ``sink.close()``; after an error ``sink.close(ok=False)`` (which drops what
    the sink left unfinished) and the error goes on. Without a sink (None), just ``work()``.
    """
    try:
        result = work()
    except BaseException:
        if sink is not None:
            sink.close(ok=False)
        raise
    if sink is not None:
        sink.close()
    return result


def one_line(message: object) -> str:
    """``message`` with every run of whitespace (newlines included) folded to one space."""
    return " ".join(str(message).split())


def print_json(obj) -> None:
    """Print ``obj`` to stdout as indented JSON (numpy values and tuples as JSON numbers and lists), then a newline."""
    from spikenav._util.jsonio import json_default

    json.dump(obj, sys.stdout, indent=2, sort_keys=False, default=json_default)
    sys.stdout.write("\n")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2 (argparse's default prints usage too)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``spikenav`` argument parser, with the sub-command of every module in :mod:`spikenav.cli` that has ``register``."""
    from spikenav._version import __version__

    parser = _Parser(prog="spikenav", description="Spiking Wavefront Planner with E-prop delay learning.")
    parser.add_argument("--version", action="version", version=f"spikenav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    # every module beside this one is a command (found by path: this module is the package's own import)
    for mod in sorted(pkgutil.iter_modules([os.path.dirname(__file__)]), key=lambda m: m.name):
        module = importlib.import_module(f"{__package__}.{mod.name}")
        if hasattr(module, "register"):
            module.register(sub)
    return parser


def _quiet_broken_pipe() -> int:
    """The reader of our stdout went away (``spikenav plan ... | head``): exit quietly.

    Python would complain again when it flushes stdout at exit, so stdout is pointed at
    ``/dev/null`` first (the recipe of the Python docs, "Note on SIGPIPE").
    """
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run one ``spikenav`` command, as the console script does.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``spikenav`` (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code: 0 on success, 2 on bad input (one ``spikenav COMMAND: error: ...`` line
        on stderr, never a traceback). ``--help`` and argparse's own usage errors exit through
        :class:`SystemExit`, as argparse does.

    Examples
    --------
    >>> import tempfile
    >>> from spikenav.cli import main
    >>> from spikenav.model import Model
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = Model.grid(3, 3, layers=["cost"]).save(f"{tmp}/m.npz")
    ...     main(["plan", "--model", str(path), "--start", "0,0", "--goal", "2,2"])
    (0,0) -> (1,1) -> (2,2)
    2 steps, 14.14 m, normalized cost 2.00, delay cost 2, 9 spikes, 21 synaptic events
    0
    >>> main(["plan", "--model", "missing.npz", "--start", "0,0", "--goal", "1,1"])  # error line on stderr
    2
    """
    import warnings

    from spikenav._util import outpolicy
    from spikenav._util.outpath import clear_protected

    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    clear_protected()
    outpolicy.reset()
    failed = True
    try:
        with warnings.catch_warnings():
            # numpy's RuntimeWarnings (overflow, invalid value) on hostile numbers must not leak
            # beside the one-line error; the readers refuse those inputs themselves.
            warnings.simplefilter("ignore", RuntimeWarning)
            if getattr(args, "declare", None) is not None:  # one output policy (spikenav._util.outpolicy)
                outpolicy.enforce(args.declare(args), force=getattr(args, "force", False))
            code = args.func(args)
        sys.stdout.flush()
        failed = False
    except BrokenPipeError:  # before OSError, of which it is a subclass
        failed = False  # the outputs were written; only the reader of stdout left
        return _quiet_broken_pipe()
    except SpikenavError as exc:
        print(f"spikenav {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # unreadable input, unwritable output, full disk: say which file
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        print(f"spikenav {args.command}: error: {one_line(exc.strerror or exc)}{where}", file=sys.stderr)
        return EXIT_USAGE
    except sqlite3.Error as exc:
        print(f"spikenav {args.command}: error: trial store: {one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except (MemoryError, RecursionError) as exc:  # a limit missed somewhere: still one line, never a traceback
        print(
            f"spikenav {args.command}: error: input too large or too deeply nested ({type(exc).__name__})",
            file=sys.stderr,
        )
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"spikenav {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if failed:
            outpolicy.rollback()
        clear_protected()
        outpolicy.reset()
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
