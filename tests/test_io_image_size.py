"""What an image's header declares (:mod:`stretchcap.io.image_size`): its size and its pixel
mode, read without decoding it (``check``'s frame headers)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from PIL import Image

from stretchcap.io.image_size import declared_header, declared_size

_SHAPE = (6, 10)  # rows × columns


@pytest.mark.parametrize(
    ("suffix", "pixels", "mode"),
    [
        (".png", np.zeros(_SHAPE, np.uint8), "8-bit grey"),
        (".png", np.zeros(_SHAPE, np.uint16), "16-bit grey"),
        (".png", np.zeros((*_SHAPE, 3), np.uint8), "8-bit RGB"),
        (".png", np.zeros((*_SHAPE, 3), np.uint16), "16-bit RGB"),
        (".png", np.zeros((*_SHAPE, 4), np.uint8), "8-bit RGBA"),
        (".tif", np.zeros(_SHAPE, np.uint8), "8-bit grey"),
        (".tif", np.zeros(_SHAPE, np.uint16), "16-bit grey"),
        (".tif", np.zeros((*_SHAPE, 3), np.uint16), "16-bit RGB"),
        (".bmp", np.zeros((*_SHAPE, 3), np.uint8), "8-bit RGB"),
        (".jpg", np.zeros(_SHAPE, np.uint8), "8-bit grey"),
    ],
)
def test_the_header_gives_the_size_and_the_mode(suffix, pixels, mode, tmp_path):
    path = tmp_path / f"frame{suffix}"
    assert cv2.imwrite(str(path), pixels)
    assert declared_header(path) == (_SHAPE[1], _SHAPE[0], mode)
    assert declared_size(path) == (_SHAPE[1], _SHAPE[0])


def test_a_palette_image_is_named_palette(tmp_path):
    path = tmp_path / "frame.png"
    Image.fromarray(np.zeros(_SHAPE, np.uint8)).convert("P").save(path)
    assert declared_header(path) == (_SHAPE[1], _SHAPE[0], "palette")


def test_a_file_that_is_no_image_has_no_header(tmp_path):
    path = tmp_path / "frame.png"
    path.write_bytes(b"not an image")
    assert declared_header(path) is None
