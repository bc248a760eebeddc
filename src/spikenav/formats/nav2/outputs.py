"""Output checks of the map commands: an output must not be an input nor a non-regular file."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from spikenav._util.outpath import check_output


def check_outputs(outputs: Iterable, inputs: Iterable, option: str = "-o") -> list[Path]:
    """Refuse outputs that are an input (same file) or exist as something other than a regular file
    (:func:`spikenav._util.outpath.check_output`, the project's output-path guard).
    """
    ins = [Path(p) for p in inputs if p is not None]
    return [Path(check_output(o, inputs=ins, kind="file", option=option)) for o in outputs]
