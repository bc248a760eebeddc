"""Reading the ``.npy`` members of an NPZ archive safely: each member checked before it is decompressed.

The model file (:mod:`spikenav.formats.modelfile`) and the run folder's arrays
(:mod:`spikenav.runs.folder`) are NPZ archives from files that may be hostile. A member is read
only when the zip directory says it is stored or deflated, unencrypted and within the size
limits, and when its ``.npy`` header (parsed under
:data:`~spikenav.core.limits.MAX_NPY_HEADER_BYTES`) declares a plain number dtype and a shape
that matches the member's size. Any failure is a :class:`~spikenav.core.errors.ModelFileError`.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np

from spikenav._util.jsonio import loads_bounded
from spikenav._util.outpath import sized_regular_file
from spikenav._util.text import one_line
from spikenav.core.errors import ModelFileError, SpikenavError
from spikenav.core.limits import (
    MAX_JSON_BYTES,
    MAX_LAYERS,
    MAX_MODEL_EDGES,
    MAX_MODEL_FILE_BYTES,
    MAX_MODEL_UNCOMPRESSED_BYTES,
    MAX_NPY_HEADER_BYTES,
)

_METHODS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)


def _member_info(zf: zipfile.ZipFile, path: Path, name: str) -> zipfile.ZipInfo:
    info = zf.getinfo(name)
    if info.flag_bits & 0x1:
        raise ModelFileError(f"{path}: member {name} is encrypted")
    if info.compress_type not in _METHODS:
        raise ModelFileError(
            f"{path}: member {name} uses zip compression method {info.compress_type} (only stored and deflate are read)"
        )
    return info


def _read_npy(
    zf: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path, kinds: str, ndim: int | None, max_elements: int
) -> np.ndarray:
    """One ``.npy`` member, its header checked before its data is read."""
    name = info.filename
    with zf.open(info) as fh:
        try:
            version = np.lib.format.read_magic(fh)
            # type ignores: numpy's stubs lack max_header_size, which numpy has had since 1.24
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(fh, max_header_size=MAX_NPY_HEADER_BYTES)  # type: ignore[call-arg]
            elif version in ((2, 0), (3, 0)):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(fh, max_header_size=MAX_NPY_HEADER_BYTES)  # type: ignore[call-arg]
            else:
                raise ValueError(f"unsupported .npy version {version}")
        except ModelFileError:
            raise
        except Exception as exc:  # numpy parses the (size-bounded) header with ast; any failure means garbage
            raise ModelFileError(
                f"{path}: {name} has no valid .npy header ({type(exc).__name__}: {one_line(exc)})"
            ) from None
        if (
            dtype.hasobject
            or dtype.fields is not None
            or dtype.subdtype is not None
            or dtype.kind not in kinds
            or dtype.itemsize > 8
        ):
            raise ModelFileError(f"{path}: {name} has dtype {dtype}, not a plain number type")
        if (
            not isinstance(shape, tuple)
            or (ndim is not None and len(shape) != ndim)
            or any(not isinstance(d, int) or d < 0 for d in shape)
        ):
            raise ModelFileError(f"{path}: {name} has shape {shape}, expected {ndim} dimensions")
        count = math.prod(shape)
        if count > max_elements:
            raise ModelFileError(f"{path}: {name} declares {count} values, over the limit of {max_elements}")
        nbytes = count * dtype.itemsize
        header = fh.tell()
        if header + nbytes != info.file_size:
            raise ModelFileError(
                f"{path}: {name} declares shape {shape} ({nbytes} bytes) but holds {info.file_size - header}"
            )
        data = fh.read(nbytes)
        if len(data) != nbytes:
            raise ModelFileError(f"{path}: {name} is truncated")
    arr = np.frombuffer(data, dtype=dtype)
    return arr.reshape(shape, order="F" if fortran else "C").copy()


def read_npy_members(
    path: str | Path,
    allowed: dict | None = None,
    *,
    json_members: tuple = (),
    max_members: int = 256,
    max_elements: int = MAX_MODEL_EDGES * MAX_LAYERS,
    max_file_bytes: int = MAX_MODEL_FILE_BYTES,
    required: tuple = (),
) -> dict:
    """The ``.npy`` (and JSON) members of an NPZ, each checked before it is decompressed.

    Parameters
    ----------
    path : str or Path
    allowed : dict, optional
        ``name -> (dtype kinds, ndim)`` of the members to read; others are not read. None:
        every ``.npy`` member, any plain number dtype, any shape.
    json_members : tuple of str
        Members parsed as bounded JSON (``"meta.json"``), returned under their file name.
    max_members, max_elements, max_file_bytes : int
        Limits on the member count, the values of one array and the file size.
    required : tuple of str
        Members that must be present.

    Raises
    ------
    ModelFileError
        Anything that does not fit (see the module notes).
    """
    path = Path(path)
    sized_regular_file(path, max_file_bytes, ModelFileError, "no model file at")
    out: dict = {}
    try:
        with open(path, "rb") as raw, zipfile.ZipFile(raw) as zf:
            infos = zf.infolist()
            if len(infos) > max_members:
                raise ModelFileError(f"{path} has {len(infos)} members, over the limit of {max_members}")
            names = {i.filename for i in infos}
            missing = [r for r in required if f"{r}.npy" not in names and r not in names]
            if missing:
                raise ModelFileError(f"{path} lacks {', '.join(missing)}")
            _read_members(zf, path, infos, allowed, json_members, max_elements, out)
    except ModelFileError:
        raise
    except (
        zipfile.BadZipFile,
        zipfile.LargeZipFile,
        NotImplementedError,
        RuntimeError,
        ValueError,
        OSError,
        EOFError,
        KeyError,
        OverflowError,
        UnicodeDecodeError,
    ) as exc:
        raise ModelFileError(f"{path} is not a readable spikenav model ({one_line(exc)})") from None
    return out


def _read_members(
    zf: zipfile.ZipFile,
    path: Path,
    infos: list[zipfile.ZipInfo],
    allowed: dict | None,
    json_members: tuple,
    max_elements: int,
    out: dict,
) -> None:
    """Read the wanted members into ``out``, their sizes summed against the uncompressed limit."""
    total = 0
    for info in infos:
        name = info.filename
        if name in json_members:
            info = _member_info(zf, path, name)
            if info.file_size > MAX_JSON_BYTES:
                raise ModelFileError(f"{path}: {name} is {info.file_size} bytes, over the limit of {MAX_JSON_BYTES}")
            total = _add_size(path, total, info)
            try:
                out[name] = loads_bounded(zf.read(info), what=f"{path.name}:{name}")
            except SpikenavError as exc:
                raise ModelFileError(f"{path}: {exc}") from None
            continue
        if not name.endswith(".npy"):
            continue
        key = name[:-4]
        if allowed is not None and key not in allowed:
            continue
        if key in out:
            raise ModelFileError(f"{path} holds member {name} twice")
        info = _member_info(zf, path, name)
        total = _add_size(path, total, info)
        kinds, ndim = allowed[key] if allowed is not None else ("biuf", None)
        out[key] = _read_npy(zf, info, path, kinds, ndim, max_elements)


def _add_size(path: Path, total: int, info: zipfile.ZipInfo) -> int:
    total += info.file_size
    if total > MAX_MODEL_UNCOMPRESSED_BYTES:
        raise ModelFileError(f"{path} would decompress to over {MAX_MODEL_UNCOMPRESSED_BYTES} bytes")
    return total
