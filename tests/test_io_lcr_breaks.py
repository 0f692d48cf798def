"""The E4980A reader's fast path (rows handed to pandas unsplit) reads every line break as
Python's ``str.splitlines`` does, as the reader did when it split the whole text (issue 13
item 4). Expected: the same log written with plain ``\\n`` line ends (exact equality)."""

from __future__ import annotations

import warnings

import pandas as pd
import pytest

from stretchcap.errors import InputFileError
from stretchcap.io import parse_e4980

HOST = ["time_s,cp_f,d", "0.0,5.0e-11,0.001", "0.05,5.1e-11,0.001", "0.1,5.2e-11,0.002"]
RECORDS = ["+5.01E-11,+1.2E-03,+0", "+9.9E+37,+9.9E+37,+3", "+5.02E-11,+1.3E-03,+0,+1"]


def _read(text: str | bytes) -> pd.DataFrame:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # masked readings' notes
        return parse_e4980(text.encode() if isinstance(text, str) else text)[0]


@pytest.mark.parametrize("lines", [HOST, RECORDS], ids=["host-csv", "records"])
@pytest.mark.parametrize("brk", ["\r\n", "\r", "\x0c", "\x0b", "\x1c", "\x1e"])
@pytest.mark.parametrize("where", [1, 2], ids=["head", "rows"])
def test_line_breaks_read_as_splitlines(lines: list[str], brk: str, where: int) -> None:
    expected = _read("\n".join(lines) + "\n")
    text = "\n".join(lines[:where]) + brk + "\n".join(lines[where:]) + "\n"
    pd.testing.assert_frame_equal(_read(text), expected)


def test_form_feed_line_is_blank_and_unicode_breaks_split() -> None:
    expected = _read("\n".join(HOST) + "\n")
    pd.testing.assert_frame_equal(
        _read("\n".join(HOST[:2]) + "\n\x0c\n" + "\n".join(HOST[2:])), expected
    )
    pd.testing.assert_frame_equal(_read("\u2028".join(HOST).encode("utf-8")), expected)


def test_truncated_last_row_dropped_with_lone_cr() -> None:
    df = _read("\r".join(HOST) + "\r0.15,5.3e-1")
    pd.testing.assert_frame_equal(df, _read("\n".join(HOST) + "\n"))


def test_binary_content_still_refused_with_its_line() -> None:
    with pytest.raises(InputFileError, match=r"line 3.*binary content|binary content.*line 3"):
        _read(("\n".join(HOST[:2]) + "\n0.05,\x00,1\n").encode())
