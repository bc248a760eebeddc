"""Nav2 map_server maps: a YAML file and an occupancy image, read into occupancy values and written back.

Reading follows map_server's ``loadMapFromFile`` (``nav2_map_server/src/map_io.cpp``), value for
value: the image's first row is the top of the map; a pixel's shade is the mean of its colour
channels in 0..1 (16-bit images over 65535), ``occ = 1 - shade`` (``negate: 0``) or ``shade``;

* ``trinary``: an image with an alpha channel averages the alpha (opaque = 1) in with the colour
  channels; ``occ > occupied_thresh`` occupied (100), ``occ < free_thresh`` free (0), else unknown (-1);
* ``scale``: a pixel that is not fully opaque is unknown; else occupied and free as in trinary,
  between them ``rint(100 * (occ - free) / (occupied - free))`` (0..100);
* ``raw``: ``round(255 * shade)`` is the cell value when it lies in 0..100, else unknown (-1);
  ``negate`` does not apply.

The image's header is read first and its size checked against :data:`MAX_MAP_CELLS` and the
memory a model of that size needs (:func:`check_size`) before any pixel is decoded.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spikenav.core.errors import SpikenavError
from spikenav.formats.nav2.pgm import read_pgm

MODES = ("trinary", "scale", "raw")
DEFAULT_OCCUPIED = 0.65
DEFAULT_FREE = 0.196
UNKNOWN = -1
OCCUPIED = 100
#: Largest map (pixels) that is imported: 8000 x 8000.
MAX_MAP_CELLS = 64_000_000
#: Memory an import needs per pixel (bytes): the decoded image and its channel sums, the
#: occupancy, the waypoint mask and the cost levels (the grid is stored as a grid:
#: :mod:`spikenav.formats.nav2.gridmap`), to refuse a map larger than the memory before decoding it.
BYTES_PER_CELL = 8


class MapError(SpikenavError, ValueError):
    """A map YAML, image or GeoJSON graph that cannot be read, or a model that cannot be written as one."""


@dataclass
class MapInfo:
    """A map_server map's YAML fields (paths resolved) and its decoded cells.

    ``cells`` is an (H, W) int8 array of occupancy values: -1 unknown, 0 free .. 100 occupied.

    Examples
    --------
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from spikenav.formats.nav2 import MapInfo
    >>> info = MapInfo(Path("map.yaml"), Path("map.pgm"), resolution=0.05, origin=(0.0, 0.0, 0.0))
    >>> info.mode, info.to_meta(shape=(2, 3))["shape"]
    ('trinary', [2, 3])
    >>> info.cells = np.zeros((2, 3), np.int8)
    >>> info.shape
    (2, 3)
    """

    yaml_path: Path
    image: Path
    resolution: float
    origin: tuple[float, float, float]
    negate: int = 0
    occupied_thresh: float = DEFAULT_OCCUPIED
    free_thresh: float = DEFAULT_FREE
    mode: str = "trinary"
    cells: np.ndarray | None = field(default=None, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        """The map's ``(rows, cols)``; raises MapError if its cells have not been read."""
        if self.cells is None:
            raise MapError(f"{self.image}: the map's cells have not been read")
        rows, cols = self.cells.shape
        return rows, cols

    def to_meta(self, shape: tuple[int, int] | None = None) -> dict:
        """JSON-able description (stored in an imported model's metadata); ``shape`` when the
        cells were not made (:func:`classify_planes`).
        """
        return {
            "yaml": str(Path(self.yaml_path).resolve()),
            "image": str(Path(self.image).resolve()),
            "resolution": self.resolution,
            "origin": list(self.origin),
            "negate": self.negate,
            "occupied_thresh": self.occupied_thresh,
            "free_thresh": self.free_thresh,
            "mode": self.mode,
            "shape": list(self.shape if shape is None else shape),
        }


def _number(doc: dict, key: str, default=None) -> float:
    if key not in doc:
        if default is None:
            raise MapError(f"map YAML has no {key!r}")
        return default
    from spikenav.core.limits import MAX_FLOAT_ABS, NumberError, bounded_float

    try:  # YAML 1.2 spellings too (1e-3 is a string to PyYAML); 400-digit integers refused
        return bounded_float(doc[key], f"map YAML: {key}", -MAX_FLOAT_ABS, MAX_FLOAT_ABS)
    except NumberError as exc:
        raise MapError(str(exc)) from None


def read_yaml(path: str | Path) -> MapInfo:
    """Parse and check a map_server YAML (``yaml.safe_load``); the image is not read yet."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise MapError(f"no map YAML at {path}")
    try:
        with open(path, "rb") as fh:
            raw = fh.read((1 << 20) + 1)
        if len(raw) > 1 << 20:
            raise MapError(f"{path}: a map YAML over 1 MB is not a map YAML")
        doc = yaml.load(raw.decode("utf-8"), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))  # C: ~10x faster
    except (yaml.YAMLError, UnicodeDecodeError, OSError) as exc:
        raise MapError(f"{path} is not a readable YAML file ({type(exc).__name__})") from None
    if not isinstance(doc, dict):
        raise MapError(f"{path}: a map YAML is a mapping with image, resolution, origin, ...")
    image = doc.get("image")
    if not isinstance(image, str) or not image.strip():
        raise MapError(f"{path}: map YAML has no image")
    from spikenav.core.limits import COORDINATE_RANGE, RESOLUTION_RANGE

    res = _number(doc, "resolution")
    if not RESOLUTION_RANGE[0] <= res <= RESOLUTION_RANGE[1]:
        raise MapError(
            f"{path}: resolution must be in [{RESOLUTION_RANGE[0]:g}, {RESOLUTION_RANGE[1]:g}] m, got {res:g}"
        )
    origin = doc.get("origin", [0.0, 0.0, 0.0])
    if not isinstance(origin, list) or len(origin) not in (2, 3):
        raise MapError(f"{path}: origin must be [x, y, yaw] in metres and radians, got {str(origin)[:60]}")
    origin = tuple(_number({"origin": v}, "origin") for v in origin) + ((0.0,) if len(origin) == 2 else ())
    if not all(COORDINATE_RANGE[0] <= v <= COORDINATE_RANGE[1] for v in origin):
        raise MapError(f"{path}: origin must be within {COORDINATE_RANGE[1]:g} m, got {origin}")
    negate = doc.get("negate", 0)
    if negate not in (0, 1) or isinstance(negate, float) and negate not in (0.0, 1.0):
        raise MapError(f"{path}: negate must be 0 or 1, got {negate!r}")
    occ = _number(doc, "occupied_thresh", DEFAULT_OCCUPIED)
    free = _number(doc, "free_thresh", DEFAULT_FREE)
    if not 0.0 <= free < occ <= 1.0:
        raise MapError(
            f"{path}: thresholds out of order: need 0 <= free_thresh < occupied_thresh <= 1, "
            f"got free_thresh={free} occupied_thresh={occ}"
        )
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise MapError(f"{path}: unknown mode {mode!r}; choose trinary, scale or raw")
    img = Path(image)
    if not img.is_absolute():
        img = path.parent / img
    x, y, yaw = origin
    return MapInfo(path, img, res, (x, y, yaw), int(negate), occ, free, mode)


def check_size(width: int, height: int, what: str) -> None:
    """Refuse a map too large to import (before any pixel is decoded)."""
    cells = int(width) * int(height)
    if cells <= 0:
        raise MapError(f"{what} has no pixels")
    if cells > MAX_MAP_CELLS:
        raise MapError(f"{what} is {width}x{height} = {cells} cells; at most {MAX_MAP_CELLS} are imported")
    avail = available_memory()
    if avail is not None and cells * BYTES_PER_CELL > avail:
        raise MapError(
            f"{what} is {width}x{height}: importing it needs about {cells * BYTES_PER_CELL / 1e9:.1f} GB, "
            f"more than the {avail / 1e9:.1f} GB of memory available (at most "
            f"{avail // BYTES_PER_CELL:,} pixels fit)"
        )


def available_memory() -> int | None:
    """Return the available memory in bytes (``MemAvailable``, else sysconf), or None if unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


@dataclass
class Pixels:
    """Decoded pixels as integers: ``total`` the sum of the ``channels`` colour channels (each
    0..``top``), ``alpha`` the alpha channel (0..``top``) or None. No float array per pixel: the
    conversion is a lookup table over the possible sums. An 8-bit grey image (Nav2's PGM) keeps
    its raw bytes in ``raw``, converted with ``bytes.translate`` (one byte per pixel, no index array).
    """

    total: np.ndarray
    channels: int
    top: int
    alpha: np.ndarray | None = None
    raw: bytes | None = None


def read_pixels(path: Path) -> Pixels:
    """An image's :class:`Pixels`; its header's size is checked before any pixel is decoded."""
    import warnings

    from PIL import Image, UnidentifiedImageError

    if not path.is_file():
        raise MapError(f"map image {path} does not exist")
    try:
        pgm = read_pgm(path, lambda w, h: check_size(w, h, f"map image {path.name}"))
        if pgm is not None:  # map_saver's 8-bit PGM: its bytes are the pixels (what Pillow gives, mode L)
            w, h, raw = pgm
            return Pixels(np.frombuffer(raw, np.uint8).reshape(h, w), 1, 255, raw=raw)
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            im = Image.open(path)
            with im:
                w, h = im.size
                check_size(w, h, f"map image {path.name}")
                old = Image.MAX_IMAGE_PIXELS
                Image.MAX_IMAGE_PIXELS = None  # our own limit was checked above
                try:
                    im.load()
                finally:
                    Image.MAX_IMAGE_PIXELS = old
                return _to_pixels(im)
    except MapError:
        raise
    except UnidentifiedImageError:
        raise MapError(f"map image {path} is not an image Pillow can read") from None
    except (
        OSError,
        ValueError,
        SyntaxError,
        EOFError,
        Image.DecompressionBombError,
        Image.DecompressionBombWarning,
        MemoryError,
    ) as exc:
        raise MapError(f"map image {path} cannot be decoded ({type(exc).__name__}: {str(exc)[:80]})") from None


def _to_pixels(im) -> Pixels:
    mode = im.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N", "I"):
        a = np.asarray(im)
        if a.size and (a.min() < 0 or a.max() > 65535):
            raise MapError(f"map image has {mode} values outside 0..65535")
        return Pixels(a.astype(np.uint16, copy=False), 1, 65535)
    if mode == "F":
        raise MapError("map images with floating-point pixels are not supported")
    if mode in ("1", "L"):
        if mode == "1":
            im = im.convert("L")
        raw = im.tobytes()
        return Pixels(np.frombuffer(raw, np.uint8).reshape(im.size[1], im.size[0]), 1, 255, raw=raw)
    if mode == "LA":
        a = np.asarray(im)
        return Pixels(a[..., 0].copy(), 1, 255, a[..., 1].copy())
    if mode in ("P", "PA") and (mode == "PA" or "transparency" in im.info):
        im, mode = im.convert("RGBA"), "RGBA"
    if mode in ("RGBA", "RGBa", "La"):
        a = np.asarray(im.convert("RGBA"))
        return Pixels(a[..., :3].sum(axis=2, dtype=np.uint16), 3, 255, a[..., 3].copy())
    a = np.asarray(im.convert("RGB"))
    return Pixels(a.sum(axis=2, dtype=np.uint16), 3, 255)


def _table(info: MapInfo, channels: int, top: int, with_alpha: bool) -> np.ndarray:
    """Occupancy (int8) of every possible channel sum, as map_io.cpp computes it per pixel; with
    ``with_alpha`` (trinary) the sum includes the alpha channel as one more channel.
    """
    n = channels + (1 if with_alpha else 0)
    total = np.arange(n * top + 1, dtype=np.float64)
    if info.mode == "raw":
        v = np.floor(total / (n * top) * 255 + 0.5)  # std::round of a non-negative value
        return np.where(v <= OCCUPIED, v, UNKNOWN).astype(np.int8)
    shade = (total / n) / top
    p = shade if info.negate else 1.0 - shade
    occ, free = info.occupied_thresh, info.free_thresh
    out: np.ndarray = np.full(total.shape, UNKNOWN, np.int8)
    if info.mode == "scale":
        out = np.rint((p - free) / (occ - free) * 100.0).clip(0, OCCUPIED).astype(np.int8)
    out[p > occ] = OCCUPIED
    out[p < free] = 0
    return out


def lookup(px: Pixels, info: MapInfo) -> tuple[np.ndarray, np.ndarray, bool]:
    """``(total, table, alpha_unknown)``: the per-pixel sums, the occupancy of every sum and
    whether a non-opaque pixel is unknown (scale mode), as map_io.cpp reads them.
    """
    with_alpha = info.mode == "trinary" and px.alpha is not None
    table = _table(info, 3 if with_alpha else px.channels, px.top, with_alpha)
    total = px.total
    if with_alpha:  # alpha (opaque = top) is a fourth channel of the average (grey counts as R = G = B)
        total = px.total.astype(np.uint32) * (3 // px.channels) + px.alpha
    return total, table, info.mode == "scale" and px.alpha is not None


def classify(px: Pixels, info: MapInfo, unknown_free: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(cells, nodes)`` of decoded pixels: occupancy (int8 -1..100) and waypoints (not
    occupied; unknown cells only with ``unknown_free``).
    """
    total, table, alpha_unknown = lookup(px, info)
    node_table = _node_table(table, unknown_free)
    if px.raw is not None and not alpha_unknown:  # one byte per pixel through a 256-byte table
        shape = px.total.shape
        cells = np.frombuffer(px.raw.translate(table.view(np.uint8).tobytes()), np.int8).reshape(shape)
        return cells, _interval(px.total, node_table)
    cells = table[total]
    if alpha_unknown:
        cells[px.alpha != px.top] = UNKNOWN
        return cells, (cells != OCCUPIED) & ((cells != UNKNOWN) | unknown_free)
    return cells, node_table[total]


def classify_planes(px: Pixels, info: MapInfo, unknown_free: bool = False):
    """``(cells, nodes, planes)``. For an 8-bit image whose cells are all -1, 0 or 100 (trinary,
    opaque) ``cells`` is None and ``planes`` holds the free and the occupied cells as
    ``numpy.packbits`` bit planes (what the model file stores), each from one comparison of the
    pixel values: the cells are not made at all. Otherwise :func:`classify` and None.
    """
    total, table, alpha_unknown = lookup(px, info)
    if px.raw is None or alpha_unknown or not np.isin(table, (UNKNOWN, 0, OCCUPIED)).all():
        return (*classify(px, info, unknown_free), None)
    node_table, free_table = _node_table(table, unknown_free), table == 0
    nodes = _interval(px.total, node_table)
    planes = np.empty((2, (nodes.size + 7) // 8), np.uint8)
    planes[0] = np.packbits(nodes if np.array_equal(free_table, node_table) else _interval(px.total, free_table))
    planes[1] = np.packbits(_interval(px.total, table == OCCUPIED))
    return None, nodes, planes


def _node_table(table: np.ndarray, unknown_free: bool) -> np.ndarray:
    return (table != OCCUPIED) & ((table != UNKNOWN) | unknown_free)


def _interval(values: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``table[values]`` for a boolean table that is True on one run of values (map_server's
    rules make it so: occupancy is monotone in the shade), as two comparisons.
    """
    idx = np.flatnonzero(table)
    if len(idx) == 0:
        return np.zeros(values.shape, np.bool_)
    lo, hi = int(idx[0]), int(idx[-1])
    if hi - lo + 1 != len(idx):
        return table[values]
    if lo == 0:
        return values <= hi
    out = values >= lo
    if hi < len(table) - 1:
        out &= values <= hi
    return out


def occupancy(px: Pixels, info: MapInfo) -> np.ndarray:
    """Occupancy values (int8: -1 unknown, 0..100) of decoded pixels, as map_server's
    ``loadMapFromFile`` computes them (see the module notes).
    """
    return classify(px, info)[0]


def read_map(path: str | Path) -> MapInfo:
    r"""Read a map_server map (YAML and image) into :class:`MapInfo` with its ``cells``.

    Raises
    ------
    MapError
        On a bad YAML (no image, a non-positive resolution, an unknown mode, thresholds out of
        order), or an image that is missing, truncated, not an image, or too large.

    Examples
    --------
    A 3 x 2 trinary map, one occupied pixel (black) and one unknown (grey):

    >>> import tempfile, pathlib
    >>> from spikenav.formats.nav2 import read_map
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "map.pgm").write_bytes(b"P5 3 2 255 " + bytes([254, 0, 254, 205, 254, 254]))
    >>> _ = (d / "map.yaml").write_text("image: map.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n"
    ...                                 "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    >>> info = read_map(d / "map.yaml")
    >>> info.resolution, info.cells.tolist()
    (0.5, [[0, 100, 0], [-1, 0, 0]])
    """
    info = read_yaml(path)
    info.cells = occupancy(read_pixels(info.image), info)
    return info
