"""Lab files saved as ``.xlsx`` (issue 25): a simulated campaign's tensile and LCR logs
written into a workbook with openpyxl (numbers as numbers) read to the numbers of the text
files, through the same readers; without python-calamine one line names the extra; the
zip's declared size is capped before anything is inflated.
"""

from __future__ import annotations

import csv
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from stretchcap import _files
from stretchcap.cli import main
from stretchcap.errors import InputFileError
from stretchcap.io.formats import read_lcr, read_tensile


def _cell(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def write_sheet(path: Path, rows: list[list[str]]) -> Path:
    """``rows`` as the first sheet of a workbook at ``path``: numbers as numbers, text as
    text, an empty row as an empty row (openpyxl, as a spreadsheet program saves it)."""
    from openpyxl import Workbook

    book = Workbook()
    sheet = book.active
    for row in rows:
        sheet.append([_cell(c) for c in row] if any(row) else [None])
    book.save(path)
    return path


def csv_as_sheet(source: Path, path: Path) -> Path:
    """A comma-separated lab file rewritten as a workbook of one sheet."""
    with source.open(encoding="utf-8", newline="") as fh:
        return write_sheet(path, list(csv.reader(fh)))


def _same(a, b) -> None:
    assert list(a.columns) == list(b.columns)
    for col in b.columns:
        np.testing.assert_allclose(a[col], b[col], rtol=1e-12, atol=0, err_msg=col)


@pytest.mark.parametrize(("log", "read", "expected"), [
    ("tensile.csv", read_tensile, "bluehill"),
    ("lcr.csv", read_lcr, "e4980"),
])  # fmt: skip
def test_a_log_saved_as_xlsx_reads_to_the_numbers_of_its_text(
    log, read, expected, small_campaign, tmp_path
):
    source = small_campaign / "standard-1" / log
    path = csv_as_sheet(source, tmp_path / "log.xlsx")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data, meta = read(path)
        own, own_meta = read(source)
    assert meta["format"] == expected
    assert meta.get("header_line") == own_meta.get("header_line")  # a line is a sheet's row
    if expected == "bluehill":
        assert meta["results"] == own_meta["results"]
    _same(data, own)


def test_without_python_calamine_one_line_names_the_extra(
    small_campaign, tmp_path, monkeypatch, capsys
):
    path = csv_as_sheet(small_campaign / "standard-1" / "tensile.csv", tmp_path / "t.xlsx")
    monkeypatch.setitem(sys.modules, "python_calamine", None)  # import fails: not installed
    with pytest.raises(
        InputFileError, match=r"needs the xlsx extra \(pip install 'stretchcap\[xlsx\]'\)"
    ):
        read_tensile(path)
    code = main(["fit-material", str(path), "--model", "neo-hookean"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("stretchcap: error: ")
    assert "pip install 'stretchcap[xlsx]'" in err and "Traceback" not in err


def test_a_workbook_declaring_more_than_the_limit_is_not_inflated(
    small_campaign, tmp_path, monkeypatch
):
    path = csv_as_sheet(small_campaign / "standard-1" / "lcr.csv", tmp_path / "l.xlsx")
    import zipfile

    with zipfile.ZipFile(path) as z:
        declared = sum(i.file_size for i in z.infolist())
    monkeypatch.setattr(_files, "MAX_UNZIPPED_BYTES", declared - 1)
    with pytest.raises(InputFileError, match=rf"declares {declared} bytes uncompressed "
                       rf"\(limit {declared - 1}\)"):  # fmt: skip
        read_lcr(path)
    monkeypatch.setattr(_files, "MAX_UNZIPPED_BYTES", declared)
    data, _ = read_lcr(path)
    assert len(data) > 0


def test_a_zip_that_is_not_a_workbook_stays_a_binary_file(tmp_path):
    import zipfile

    path = tmp_path / "archive.csv"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data.csv", "time_s,cp_f\n0,1e-11\n")
    with pytest.raises(InputFileError, match="no tensile format recognises it"):
        read_tensile(path)
