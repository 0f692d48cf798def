"""The corpus of campaigns that ``check`` and ``analyze`` must judge alike (trust round two,
item 6), as a registry of builders.

Each :class:`Case` edits a private copy of the shared ``small_campaign`` (the standard
design; samples ``standard-1``, a width view, and ``standard-2``, a thickness view) into
one campaign of the corpus. ``tests/test_trust4_check_analyze.py`` runs both commands over
every case and requires the same verdict for each sample. A new family (the other labs'
formats, say) registers its cases here with :func:`case`; it is then checked for free::

    @case("zwick export in place of the tensile log")
    def _zwick(root: Path) -> None:
        ...

The other labs' formats (issue 25, item 4) are registered at the end: every variant of
``tests/test_io_lab_variants.py`` (its builders, imported), every file of the other labs'
corpus of ``tests/test_io_lab_corpus.py`` that reads (each sample's log replaced by it, its
``[formats.NAME]`` table named where it has one), and a few that both commands must refuse
alike.

``fast`` cases run in the fast suite: keep them to the ones refused while the manifest is
read (no sample is analysed), the rest are ``slow`` (``analyze`` costs seconds a case).
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from test_io_lab_corpus import CORPUS as LAB_FILES
from test_io_lab_corpus import _use as use_lab_file
from test_io_lab_variants import SAMPLES as LAB_SAMPLES
from test_io_lab_variants import VARIANTS as LAB_VARIANTS
from test_io_tensile_formats import _original, _testxpert3_position_only


@dataclass(frozen=True)
class Case:
    """One campaign of the corpus: ``build(root)`` edits the copy at ``root`` in place."""

    name: str
    build: Callable[[Path], None]
    fast: bool = False
    shared_analysis: bool = False  # unedited: the session's analysis of it is analyze's
    gap: str | None = None  # why the commands still disagree (a strict xfail)


CORPUS: list[Case] = []
"""Every case, in the order registered (the test's parametrisation)."""


def case(
    name: str, fast: bool = False, shared_analysis: bool = False, gap: str | None = None
) -> Callable[[Callable[[Path], None]], Callable]:
    """Register ``build`` as the case ``name`` (unique); ``gap``: why check and analyze
    still judge it apart (the test then fails until they agree)."""

    def register(build: Callable[[Path], None]) -> Callable[[Path], None]:
        assert all(c.name != name for c in CORPUS), f"case {name!r} registered twice"
        CORPUS.append(Case(name, build, fast, shared_analysis, gap))
        return build

    return register


def edit_manifest(root: Path, old: str, new: str) -> None:
    """``old`` → ``new`` once in ``root/experiment.toml`` (``old`` must be there)."""
    path = root / "experiment.toml"
    text = path.read_text(encoding="utf-8")
    assert old in text, old
    path.write_text(text.replace(old, new, 1), encoding="utf-8")


def png_header(width: int, height: int) -> bytes:
    """A PNG whose IHDR declares ``width`` × ``height`` 8-bit gray pixels with one tiny IDAT:
    a decompression bomb's header, a few bytes on disk."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


def png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """The chunks of a sound PNG file, ``(type, data)`` each, in order."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    out, pos = [], 8
    while pos < len(data):
        (length,) = struct.unpack_from(">I", data, pos)
        out.append((data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]))
        pos += 12 + length
    return out


def png_of(chunks: list[tuple[bytes, bytes]]) -> bytes:
    """A PNG file of these chunks, each with its CRC computed."""
    body = b"".join(
        struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
        for kind, data in chunks
    )
    return b"\x89PNG\r\n\x1a\n" + body


def damaged_pngs(sound: bytes) -> dict[str, bytes]:
    """The damage kinds of a PNG file, each made from the ``sound`` one: what libpng under
    OpenCV printed a ``libpng error`` line on stderr for."""
    chunks = png_chunks(sound)
    idat = next(data for kind, data in chunks if kind == b"IDAT")
    start = sound.index(b"IDAT") + 4  # the first IDAT chunk's data, then its CRC
    flipped = bytearray(sound)
    flipped[start + 10] ^= 0xFF  # a bit flip in the image data: its CRC no longer holds
    ihdr = bytearray(chunks[0][1])
    ihdr[8] = 3  # bit depth 3: no such PNG (its CRC computed over it)
    return {
        "a bad CRC in the image data": bytes(flipped),
        "a bad header (bit depth 3)": png_of([(b"IHDR", bytes(ihdr)), *chunks[1:]]),
        "a bad header CRC": sound[:29] + bytes([sound[29] ^ 0xFF]) + sound[30:],
        "a truncated IDAT (the file cut inside it)": sound[: start + len(idat) // 2],
        "a truncated IDAT, the rest of the file after it": (  # half its data gone
            sound[: start + len(idat) // 2] + sound[start + len(idat) :]
        ),
        "no IEND (cut short)": sound[: len(sound) - 12],
        "no IDAT": png_of([chunks[0], (b"IEND", b"")]),
        "too little image data for its size": png_header(4000, 4000),
    }


DAMAGED_FRAMES = {  # standard-1's frames damaged by damage_frames: the kind of each
    "frame_0010.png": "a bad CRC in the image data",
    "frame_0011.png": "no IEND (cut short)",
    "frame_0012.png": "a bad header (bit depth 3)",
}


def damage_frames(root: Path) -> None:
    """:data:`DAMAGED_FRAMES` made in the campaign at ``root``, each from the sound frame."""
    for name, kind in DAMAGED_FRAMES.items():
        path = root / "standard-1" / "frames" / name
        path.write_bytes(damaged_pngs(path.read_bytes())[kind])


# --- refused while the manifest is read: fast -----------------------------------------------


@case("the campaign as simulated", fast=True, shared_analysis=True)
def _as_is(root: Path) -> None:
    """Nothing changed: both commands accept both samples."""


@case("px_per_mm = 1e308 (analyze crashed, check passed)", fast=True)
def _huge_scale(root: Path) -> None:
    edit_manifest(root, "px_per_mm = 30.0", "px_per_mm = 1e308")


@case("grid_step = 1e-9 (analyze ran out of memory)", fast=True)
def _tiny_grid_step(root: Path) -> None:
    path = root / "experiment.toml"
    path.write_text(path.read_text(encoding="utf-8") + "\n[analysis]\ngrid_step = 1e-9\n")


@case("an l0_mm of 5000 digits", fast=True)
def _long_integer(root: Path) -> None:
    edit_manifest(root, "l0_mm = 112.3", "l0_mm = " + "9" * 5000)


@case("an LCR log named that is not there", fast=True)
def _missing_log(root: Path) -> None:
    (root / "standard-2" / "lcr.csv").unlink()


# --- refused or accepted per sample: analyze runs (slow) ------------------------------------


@case("a frame whose header declares 400 MP (a decompression bomb)")
def _bomb(root: Path) -> None:
    (root / "standard-1" / "frames" / "frame_0005.png").write_bytes(png_header(20_000, 20_000))


@case("three frames damaged (a bad CRC, no IEND, a bad header): flagged, the sample kept")
def _damaged_frames(root: Path) -> None:
    damage_frames(root)


@case("a listed frame missing from the folder")
def _missing_frame(root: Path) -> None:
    (root / "standard-2" / "frames" / "frame_0003.png").unlink()


@case("L0 in metres (0.1123 for 112.3 mm)")
def _l0_in_metres(root: Path) -> None:
    edit_manifest(root, "l0_mm = 112.3", "l0_mm = 0.1123")


@case("a tab longer than the gauge")
def _long_tab(root: Path) -> None:
    edit_manifest(root, "tab_length_mm = 15.0", "tab_length_mm = 150.0")


@case("an LCR log cut to its first 5 readings")
def _short_log(root: Path) -> None:
    path = root / "standard-1" / "lcr.csv"
    path.write_text("".join(path.read_text().splitlines(keepends=True)[:6]))


@case("a tensile log whose numbers are text")
def _text_in_tensile(root: Path) -> None:
    path = root / "standard-2" / "tensile.csv"
    lines = path.read_text().splitlines(keepends=True)
    lines[-3] = "x,y,z\n"
    path.write_text("".join(lines))


# --- the other labs' formats (issue 25, item 4) ---------------------------------------------

for _name, _build in LAB_VARIANTS.items():  # each reads: both commands accept both samples
    case(f"lab format: {_name}")(_build)

for _name, _entry in LAB_FILES.items():  # the samples' logs replaced by the lab's file
    if _entry.gap is None:
        case(f"lab file: {_name}", gap=_entry.campaign_gap)(partial(use_lab_file, name=_name))


@case("a frame_time_pattern without a group t (the manifest refused)", fast=True)
def _pattern_without_t(root: Path) -> None:
    LAB_VARIANTS["frames-times-in-names"](root)
    edit_manifest(root, "[camera]\n", "[camera]\nframe_time_pattern = '(?P<time>\\d+)s'\n")


@case("testXpert III of the absolute position only, not described (refused)", fast=True)
def _position_undescribed(root: Path) -> None:
    for sample in LAB_SAMPLES:
        path = root / sample / "tensile.csv"
        path.write_bytes(_testxpert3_position_only(_original(root, sample)))


@case("frames timed by their names, one name without a time")
def _a_name_without_time(root: Path) -> None:
    LAB_VARIANTS["frames-times-in-names"](root)
    frames = root / "standard-2" / "frames"
    first = sorted(frames.iterdir())[0]
    first.rename(frames / "rest.png")
