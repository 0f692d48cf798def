"""Tests of the Imada force-log reader on ../shared/data/imada_ut and on bad input."""

from __future__ import annotations

from pathlib import Path

import pytest
from numpy.testing import assert_allclose

from _shared import shared_data
from stretchcap.errors import InputFileError
from stretchcap.io.imada import parse_imada, read_imada

LOG = "data_tensile/1mm_100 overlap infill.csv"


def _log() -> Path:
    return shared_data("imada_ut", LOG)


def test_imada_log():
    df, md = read_imada(_log())
    # SOURCE.md: 38 668 rows at 0.0005 s, 0–19.33 s, force −6…152 N, displacement up to 3.026 mm
    assert len(df) == 38668 and md["sample_interval_s"] == 0.0005
    assert_allclose(df["time_s"].iloc[-1], 38667 * 0.0005)
    assert_allclose(df["load_n"].agg(["min", "max"]), [-6.0, 152.0])
    assert_allclose(df["extension_m"].max(), 3.026e-3)
    assert md["header"]["MAX FORCE"] == [152.0, 1.864]
    assert md["header"]["MARK POINT ON"] == [None, None]
    assert md["file_date"] == "2/10/2023 1:36:06 PM" and md["units"] == ["N", "mm"]
    peak = df["load_n"].idxmax()
    assert_allclose(df["time_s"].iloc[peak], 12.36, atol=0.01)  # SOURCE.md: peak at 12.36 s


HEAD = "UNIT = N,mm\nDATA COUNT = 3,\nRECORDING RATE = 0.01,\n"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "no 'KEY = value' header"),
        ("UNIT = N,mm\n1,0.1\n", "RECORDING RATE"),
        (HEAD + "1,0.1\n2,0.2\n", "truncated: DATA COUNT = 3 but 2 rows"),
        (HEAD + "1,0.1\n2,x\n3,0.3\n", "'x' is not a number"),
        (HEAD + "1,0.1\n2\n3,0.3\n", "incomplete row"),
        ("UNIT = N,kg\nRECORDING RATE = 0.01,\n1,0.1\n", "not a length unit"),
    ],
)
def test_bad_imada(text, match):
    with pytest.raises(InputFileError, match=match):
        parse_imada(text if text else b"")


def test_imada_other_units():
    df, _ = parse_imada("UNIT = kN,in\nRECORDING RATE = 0.5,\n1,1\n2,2\n")
    assert_allclose(df["load_n"], [1e3, 2e3])
    assert_allclose(df["extension_m"], [0.0254, 0.0508])
    assert_allclose(df["time_s"], [0.0, 0.5])
