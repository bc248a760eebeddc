"""Imports write only models that ``load`` reads back: the same checks, the same limits table.

An import (a Nav2 map, a route graph, an authors' pickle) can build a model that the model
file's reader then refuses: more than :data:`~spikenav.core.limits.MAX_LAYERS` layers, metadata
nested deeper than :data:`~spikenav.core.limits.MAX_JSON_DEPTH` or larger than
:data:`~spikenav.core.limits.MAX_JSON_BYTES`, ... :func:`save_loadable` writes the file to its
temporary name beside the target, reads it back with :func:`spikenav.formats.modelfile.load` (the
reader every command uses), and moves it into place only when that succeeds; otherwise the
import ends with the reader's reason and nothing is written.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from spikenav._util.atomic import atomic_path
from spikenav.core.errors import ModelFileError, SpikenavError
from spikenav.formats.gridfile import write_grid_to
from spikenav.formats.modelfile import FORMAT, VERSION, dumps, load, read_grid_members


class UnloadableImportError(SpikenavError):
    """The imported model would exceed a limit of the model file's reader; nothing was written."""


def save_loadable(model, path: str | os.PathLike) -> Path:
    """Write ``model`` to ``path`` only if :func:`spikenav.formats.modelfile.load` reads it back."""
    data = dumps(model)
    return _written_if_read_back(Path(path), lambda tmp: Path(tmp).write_bytes(data), load)


def save_grid_loadable(gm, path: str | os.PathLike) -> Path:
    """Write a :class:`~spikenav.formats.nav2.gridmap.GridMap` to ``path`` only if the model file's reader
    accepts its members and metadata (the same checks as :func:`save_loadable`, without building
    the waypoint graph of a map of millions of cells).
    """

    def write(tmp: str) -> None:
        with open(tmp, "wb") as raw:
            write_grid_to(gm, raw, FORMAT, VERSION)

    return _written_if_read_back(Path(path), write, read_grid_members)


def _written_if_read_back(path: Path, write: Callable[[str], object], read_back: Callable[[str], object]) -> Path:
    """``write`` the file under its temporary name, ``read_back`` it, and move it to ``path`` only
    when the reader accepts it (the reader's reason, naming ``path``, otherwise).
    """
    with atomic_path(path) as tmp:
        write(tmp)
        try:
            read_back(tmp)
        except ModelFileError as exc:
            why = str(exc).replace(str(tmp), path.name).replace(Path(tmp).name, path.name)
            raise UnloadableImportError(f"the imported model could not be read back ({why}); nothing written") from None
    return path
