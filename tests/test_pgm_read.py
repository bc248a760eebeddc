"""map_saver's 8-bit PGM read straight into a buffer (spikenav.formats.nav2.pgm): the same pixels as Pillow."""

import numpy as np
import pytest
from PIL import Image

from spikenav.formats.nav2 import map_server as nav2
from spikenav.formats.nav2.pgm import read_pgm


def _no_check(w, h):
    return None


@pytest.mark.parametrize(
    "header",
    [b"P5\n7 5\n255\n", b"P5 7 5 255 ", b"P5\n# map_saver\n7\t5\n# two\n255\r", b"P5\n7 5\n# before maxval\n255\n"],
)
def test_p5_pixels_are_pillows(tmp_path, header):
    px = np.random.default_rng(1).integers(0, 256, (5, 7)).astype(np.uint8)
    p = tmp_path / "m.pgm"
    p.write_bytes(header + px.tobytes() + b"trailing")
    w, h, raw = read_pgm(p, _no_check)
    ours = np.frombuffer(raw, np.uint8).reshape(h, w)
    assert (ours == np.asarray(Image.open(p))).all() and (ours == px).all()
    assert (nav2.read_pixels(p).total == np.asarray(Image.open(p))).all()


def test_other_images_are_left_to_pillow(tmp_path):
    Image.fromarray(np.zeros((3, 4), np.uint8)).save(tmp_path / "w.png")
    (tmp_path / "t.pgm").write_bytes(b"P2\n2 1\n255\n0 255\n")  # text PGM
    (tmp_path / "m.pgm").write_bytes(b"P5\n2 1\n15\n\x00\x0f")  # maxval 15
    for name in ("w.png", "t.pgm", "m.pgm"):
        assert read_pgm(tmp_path / name, _no_check) is None
    assert (nav2.read_pixels(tmp_path / "m.pgm").total == np.asarray(Image.open(tmp_path / "m.pgm"))).all()


def test_truncated_or_oversized_pgm_is_one_line(tmp_path):
    p = tmp_path / "cut.pgm"
    p.write_bytes(b"P5\n100 100\n255\n" + bytes(500))
    with pytest.raises(nav2.MapError, match="cannot be decoded"):
        nav2.read_pixels(p)
    big = tmp_path / "big.pgm"
    big.write_bytes(b"P5\n9000 9000\n255\n")  # the size is refused before any pixel is read
    with pytest.raises(nav2.MapError, match="9000x9000"):
        nav2.read_pixels(big)
