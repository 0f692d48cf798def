"""The PNG chunk walk (:mod:`stretchcap.io.png_chunks`): every damage kind of
``tests/_check_corpus.damaged_pngs`` named, a sound PNG of every mode passed (and decoded
from its pixel chunks only, in silence), and a damaged frame read as unreadable with
nothing from libpng on stderr: by the reader, and by ``measure``, ``check`` and ``analyze``
with and without workers (trust round two, item 5)."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from _check_corpus import damaged_pngs
from stretchcap.errors import InputFileError
from stretchcap.io.frames import read_gray, read_image
from stretchcap.io.png_chunks import png_damage, png_pixels

_WHAT = {
    "a bad CRC in the image data": "a bad CRC in its IDAT chunk",
    "a bad header (bit depth 3)": "a header of colour type 0 and bit depth 3 (no such PNG)",
    "a bad header CRC": "a bad CRC in its IHDR chunk",
    "a truncated IDAT (the file cut inside it)": "cut short in its IDAT chunk",
    "a truncated IDAT, the rest of the file after it": "",  # a bad CRC, or cut short
    "no IEND (cut short)": "cut short (no IEND chunk)",
    "no IDAT": "no image data (no IDAT chunk)",
    "too little image data for its size": "too few for 4000 × 4000 pixels",
}


def _sound() -> bytes:
    rng = np.random.default_rng(3)
    ok, data = cv2.imencode(".png", rng.integers(0, 255, (60, 80), dtype=np.uint8))
    assert ok
    return data.tobytes()


def test_every_damage_kind_is_named():
    damaged = damaged_pngs(_sound())
    assert set(damaged) == set(_WHAT)
    for kind, data in damaged.items():
        found = png_damage(data)
        assert found is not None and _WHAT[kind] in found, (kind, found)


@pytest.mark.parametrize(
    "pixels",
    [np.zeros((5, 7), np.uint8), np.zeros((5, 7), np.uint16), np.zeros((5, 7, 3), np.uint8),
     np.zeros((5, 7, 3), np.uint16), np.zeros((5, 7, 4), np.uint8)],
    ids=["8-bit grey", "16-bit grey", "RGB", "16-bit RGB", "RGBA"],
)  # fmt: skip
def test_a_sound_png_passes(pixels):
    ok, data = cv2.imencode(".png", pixels)
    assert ok and png_damage(data) is None and png_damage(data.tobytes() + b"junk") is None


def test_a_palette_png_passes_and_one_without_its_palette_is_named(tmp_path):
    from _check_corpus import png_chunks, png_of

    path = tmp_path / "p.png"
    Image.fromarray(np.arange(35, dtype=np.uint8).reshape(5, 7)).convert("P").save(path)
    data = path.read_bytes()
    assert png_damage(data) is None
    chunks = [c for c in png_chunks(data) if c[0] != b"PLTE"]
    assert "without a PLTE chunk" in (png_damage(png_of(chunks)) or "")


def test_what_is_not_a_png_is_left_to_the_decoders():
    assert png_damage(b"BM not a png") is None and png_damage(b"") is None


@pytest.mark.parametrize("kind", list(_WHAT))
def test_a_damaged_frame_is_unreadable_and_libpng_prints_nothing(kind, tmp_path, capfd):
    path = tmp_path / "frame.png"
    path.write_bytes(damaged_pngs(_sound())[kind])
    assert read_gray(path) is None
    with pytest.raises(InputFileError, match=r"frame.png: not a readable image: a damaged PNG"):
        read_image(path)
    out, err = capfd.readouterr()
    assert out == err == ""


def test_png_pixels_keeps_the_pixel_chunks_only():
    from _check_corpus import png_chunks, png_of

    sound = _sound()
    assert png_pixels(sound) is sound  # nothing to drop: nothing copied
    chunks = png_chunks(sound)
    text = (b"tEXt", b"Software\0a camera")
    kept = png_pixels(png_of([chunks[0], text, *chunks[1:]]))
    assert [kind for kind, _ in png_chunks(kept.tobytes())] == [kind for kind, _ in chunks]
    assert png_pixels(b"BM not a png") == b"BM not a png"


_ODD_CHUNKS = [  # each one libpng checks and OpenCV does not use
    (b"iCCP", b"icc\0\0" + zlib.compress(b"not a profile" * 10)),  # libpng: "iCCP: too short"
    (b"gAMA", struct.pack(">I", 10000)),
    (b"cHRM", struct.pack(">8I", *[1000] * 8)),
    (b"sBIT", b"\x03"),
    (b"pHYs", struct.pack(">IIB", 1, 1, 0)),
]


@pytest.mark.parametrize(
    "pixels", [np.arange(48, dtype=np.uint8).reshape(6, 8), np.arange(48, dtype=np.uint16) * 999],
    ids=["8-bit", "16-bit"],
)  # fmt: skip
def test_a_sound_png_with_odd_chunks_decodes_to_its_pixels_in_silence(pixels, tmp_path, capfd):
    from _check_corpus import png_chunks, png_of

    ok, data = cv2.imencode(".png", pixels.reshape(6, 8))
    chunks = png_chunks(data.tobytes())
    path = tmp_path / "odd.png"
    path.write_bytes(png_of([chunks[0], *_ODD_CHUNKS, *chunks[1:]]))
    assert np.array_equal(read_image(path), pixels.reshape(6, 8))
    assert np.array_equal(read_image(path), np.asarray(Image.open(path)))  # as Pillow decodes it
    assert capfd.readouterr().err == ""


# --- the commands: our own line, never libpng's ----------------------------------------------


def _damaged_folder(folder: Path) -> Path:
    image = np.full((80, 120), 200, np.uint8)
    image[:, 40:80] = 40
    ok, data = cv2.imencode(".png", image)
    damaged = damaged_pngs(data.tobytes())
    folder.mkdir()
    for i in range(6):
        (folder / f"f_{i}.png").write_bytes(data.tobytes())
    for i, kind in enumerate(sorted(_WHAT)):
        (folder / f"f_{6 + i}.png").write_bytes(damaged[kind])
    return folder


@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_measure_flags_damaged_frames_without_a_libpng_line(workers, tmp_path, capfd):
    from stretchcap.cli import main

    folder = _damaged_folder(tmp_path / "frames")
    out = tmp_path / "w.csv"
    args = ["measure", "width", str(folder), "--px-per-mm", "10", "--roi-mm", "4"]
    assert main([*args, "--workers", str(workers), "--out", str(out)]) == 0
    rows = out.read_text().splitlines()
    flagged = [r.split(",")[0] for r in rows if "unreadable" in r]
    assert sorted(flagged) == sorted(f"f_{6 + i}.png" for i in range(len(_WHAT)))
    err = capfd.readouterr().err
    assert "libpng" not in err and "WARN" not in err, err


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_check_and_analyze_of_damaged_frames_print_no_libpng_line(
    workers, tmp_path, capfd, small_campaign
):
    """check reads headers only (Pillow), analyze decodes: the damaged frames are flagged
    and left out with our note, and neither command lets libpng or OpenCV speak."""
    from _check_corpus import DAMAGED_FRAMES, damage_frames
    from conftest import copy_of
    from stretchcap.cli import main

    root = copy_of(small_campaign, tmp_path / "campaign")
    damage_frames(root)
    assert main(["check", str(root)]) == 0
    err = capfd.readouterr().err
    assert "libpng" not in err and "WARN" not in err, err
    out = tmp_path / "out"
    assert main(["analyze", str(root), "--out", str(out), "--workers", str(workers)]) == 0
    err = capfd.readouterr().err
    assert "libpng" not in err and "WARN" not in err, err
    assert f"standard-1: {len(DAMAGED_FRAMES)} of " in err and "flagged and left out" in err
