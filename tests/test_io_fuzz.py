"""Mangled fixtures (truncated, bytes flipped, lines deleted or repeated) into every reader:
the only exception that may escape is StretchcapError."""

from __future__ import annotations

import os
import warnings

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _shared import DATA
from stretchcap.errors import StretchcapError
from stretchcap.io import (
    parse_bluehill,
    parse_e4980,
    parse_frame_times,
    parse_manifest,
    parse_stretchsense,
)
from stretchcap.io.imada import parse_imada

HEAD_LINES = 80  # the large fixtures are cut to their first lines to keep the test fast

INLINE = {
    "e4980-records": (
        parse_e4980,
        b"+5.01E-11,+1.2E-03,+0\n+9.9E+37,+9.9E+37,+3\n+5.02E-11,+1.3E-03,+0,+1\n",
    ),
    "e4980-host": (
        parse_e4980,
        b"time_s,cp_f,d\n0.0,5.0e-11,0.001\n0.05,5.1e-11,0.001\n0.1,5.2e-11,0.002\n",
    ),
    "manifest": (
        parse_manifest,
        b'schema_version = 1\nname = "x"\n[designs.a]\nlength_mm = 1.0\nwidth_mm = 1.0\n'
        b'thickness_mm = 1.0\neps_r = 3.0\n[[samples]]\nid = "s"\ndesign = "a"\nview = "width"\n'
        b'l0_mm = 1.0\ntensile = "t.csv"\nlcr = "l.csv"\n',
    ),
}
FILES = {
    "bluehill": (parse_bluehill, sorted((DATA / "bluehill").glob("*.csv"))),
    "stretchsense": (parse_stretchsense, [DATA / "stretchsense" / "StretchTesting.csv"]),
    "frame_times": (parse_frame_times, [DATA / "imada_ut" / "img_png" / "_image_times.txt"]),
    "imada": (parse_imada, [DATA / "imada_ut" / "data_tensile" / "1mm_100 overlap infill.csv"]),
}


def _fixtures() -> list[tuple[str, object, bytes]]:
    out = [(name, parse, data) for name, (parse, data) in INLINE.items()]
    for name, (parse, paths) in FILES.items():
        for path in paths:
            if path.exists():
                head = b"\n".join(path.read_bytes().split(b"\n")[:HEAD_LINES])
                out.append((f"{name}:{path.name}", parse, head))
    return out


FIXTURES = _fixtures()


@st.composite
def mangled(draw, data: bytes) -> bytes:
    lines = data.split(b"\n")
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["delete", "repeat", "swap"]))
        i = draw(st.integers(0, len(lines) - 1))
        if op == "delete" and len(lines) > 1:
            del lines[i]
        elif op == "repeat":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
    out = bytearray(b"\n".join(lines))
    for _ in range(draw(st.integers(0, 4))):
        if out:
            k = draw(st.integers(0, len(out) - 1))
            out[k] = draw(st.integers(0, 255))
    cut = draw(st.integers(0, len(out)))
    return bytes(out[: cut if draw(st.booleans()) else len(out)])


def _check(parse, blob: bytes) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # default-unit warnings are fine here
        try:
            parse(blob)
        except StretchcapError:
            pass


@pytest.mark.parametrize(("name", "parse", "data"), FIXTURES, ids=[f[0] for f in FIXTURES])
def test_readers_refuse_mangled_fixtures_cleanly(name, parse, data):
    @settings(
        max_examples=int(os.environ.get("FUZZ_EXAMPLES", "40")),
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
    )
    @given(mangled(data))
    def run(blob: bytes) -> None:
        _check(parse, blob)

    run()


def test_fixtures_present():
    if len(FIXTURES) == len(INLINE):
        pytest.skip("reference data ../shared/data not present (see shared/data/README.md)")
    assert len(FIXTURES) > len(INLINE)
