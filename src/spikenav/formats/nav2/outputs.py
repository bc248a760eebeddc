"""Output checks of the map commands: an output must not be an input nor a non-regular file.

Uses the project's output-path guard (:func:`spikenav._util.outpath.check_output`) when it is
there, else the same two checks locally.
"""

from __future__ import annotations

import os
from pathlib import Path

from spikenav.formats.nav2.map_server import MapError


def check_outputs(outputs, inputs, option: str = "-o") -> list[Path]:
    """Refuse outputs that are an input (same file) or exist as something other than a regular file."""
    try:
        from spikenav._util.outpath import check_output
    except ImportError:
        check_output = None
    ins = [Path(p) for p in inputs if p is not None]
    out = []
    for o in outputs:
        if check_output is not None:
            out.append(Path(check_output(o, inputs=ins, kind="file", option=option)))
            continue
        p = Path(o)
        if p.exists() or p.is_symlink():
            if not p.is_file():
                raise MapError(f"{option} {p} exists and is not a regular file")
            for i in ins:
                if i.exists() and os.path.samefile(p, i):
                    raise MapError(f"{option} {p} is an input of this command; choose another output")
        out.append(p)
    return out
