"""map_server's pixel conversion, value for value.

The reference below is written from ``nav2_map_server/src/map_io.cpp`` (``loadMapFromFile``)
pixel by pixel with Pillow's ``getpixel`` and plain Python arithmetic; it shares no code with
:mod:`spikenav.formats.nav2.map_server`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from PIL import Image

from spikenav.formats.nav2.map_server import read_map


def reference_cell(px, has_alpha: bool, bits: int, mode: str, negate: int, occ_t: float, free_t: float) -> int:
    """One pixel as map_io.cpp reads it (channels as Magick reports them: grey = R = G = B)."""
    top = 65535.0 if bits == 16 else 255.0
    if isinstance(px, int):
        px = (px,)
    if len(px) in (1, 2):  # grey (+ alpha)
        rgb, alpha = [px[0]] * 3, (px[1] if len(px) == 2 else None)
    else:
        rgb, alpha = list(px[:3]), (px[3] if len(px) == 4 else None)
    channels = list(rgb)
    if mode == "trinary" and has_alpha:
        channels.append(alpha)
    shade = (sum(channels) / len(channels)) / top
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        return 100 if occ_t < occ else (0 if occ < free_t else -1)
    if mode == "scale":
        if has_alpha and alpha != top:
            return -1
        if occ_t < occ:
            return 100
        if occ < free_t:
            return 0
        x = (occ - free_t) / (occ_t - free_t) * 100.0
        return int(round(x))  # std::rint, round-half-even: Python's round
    pct = math.floor(shade * 255 + 0.5)  # std::round
    return int(pct) if 0 <= pct <= 100 else -1


def _write(tmp_path, img: Image.Image, name: str, mode: str, negate: int, occ_t: float, free_t: float):
    img.save(tmp_path / name)
    doc = {
        "image": name,
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "negate": negate,
        "occupied_thresh": occ_t,
        "free_thresh": free_t,
        "mode": mode,
    }
    y = tmp_path / (name + ".yaml")
    y.write_text(yaml.safe_dump(doc))
    return y


def _images(rng):
    h, w = 9, 13
    grey = rng.integers(0, 256, (h, w), dtype=np.uint8)
    grey.flat[:6] = [0, 50, 100, 101, 205, 254]  # raw-mode edges, map_saver's values
    alpha = rng.choice(np.array([0, 1, 128, 254, 255], np.uint8), (h, w))
    rgb = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    g16 = rng.integers(0, 65536, (h, w), dtype=np.uint16)
    return {
        "L.pgm": (Image.fromarray(grey, "L"), False, 8),
        "LA.png": (Image.fromarray(np.dstack([grey, alpha]), "LA"), True, 8),
        "RGB.png": (Image.fromarray(rgb, "RGB"), False, 8),
        "RGBA.png": (Image.fromarray(np.dstack([rgb, alpha]), "RGBA"), True, 8),
        "I16.png": (Image.fromarray(g16), False, 16),
    }


@pytest.mark.parametrize("mode", ["trinary", "scale", "raw"])
@pytest.mark.parametrize("negate", [0, 1])
@pytest.mark.parametrize("thresholds", [(0.65, 0.196), (0.9, 0.1), (0.5, 0.25)])
def test_conversion_matches_map_io_pixel_by_pixel(tmp_path, mode, negate, thresholds):
    occ_t, free_t = thresholds
    rng = np.random.default_rng(hash((mode, negate, thresholds)) % 2**32)
    for name, (img, has_alpha, bits) in _images(rng).items():
        y = _write(tmp_path, img, name, mode, negate, occ_t, free_t)
        got = read_map(y).cells
        back = Image.open(tmp_path / name)
        w, h = back.size
        want = np.array(
            [
                [reference_cell(back.getpixel((x, r)), has_alpha, bits, mode, negate, occ_t, free_t) for x in range(w)]
                for r in range(h)
            ]
        )
        assert got.shape == (h, w)
        np.testing.assert_array_equal(got, want, err_msg=f"{name} mode={mode} negate={negate}")


def test_scale_values_reach_100_and_raw_keeps_only_0_to_100(tmp_path):
    # occupancy exactly at the occupied threshold is not occupied (strict <) but scales to 100
    grey = np.array([[255 - 166, 255 - 50, 101, 255]], np.uint8)
    y = _write(tmp_path, Image.fromarray(grey, "L"), "e.pgm", "scale", 0, 166 / 255, 50 / 255)
    assert read_map(y).cells.tolist() == [[100, 0, 90, 0]]  # 101: occ 154/255 -> 100 * 104 / 116 = 89.7
    y = _write(tmp_path, Image.fromarray(grey, "L"), "r.pgm", "raw", 0, 0.65, 0.196)
    assert read_map(y).cells.tolist() == [[89, -1, -1, -1]]
