"""MTS TestSuite's timed-data export (stretchcap.io.mts): a simulated campaign's tensile log
rewritten in the layouts of the two published TestSuite files (channels ``Crosshead, Load,
Time``, and ``Ch 1 Displacement, Ch 1 Force, …, Running Time``, each length counted from an
operator's zero, not from the test's start), recognised, read back to the same numbers (the
extension from its first reading), and placed by ``init`` from a folder per instrument.
The analyses of the rewritten campaign are ``tests/test_io_lab_variants.py``'s."""

from __future__ import annotations

import io as std_io
import shutil
import tomllib
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stretchcap import io
from stretchcap.cli import main
from stretchcap.errors import InputFileError
from stretchcap.io.formats import FORMATS, read_tensile, recognise
from stretchcap.io.mts import read_mts, sniff_mts
from test_io_tensile_formats import _original

SAMPLES = ("standard-1", "standard-2")
_HEAD = (
    "File Path: C:\\Data\\Run 1 10-23-2023 6 06 40 PM\\DAQ- Crosshead, … - (Timed).txt   \n"
    "Test: Elastomer tension\nTest Run: Test Run 1\nDate: 10/23/2023 3:06:55 PM\n\n\n"
)
CROSSHEAD_ZERO_MM = -2.99621466547251  # where the published run's crosshead starts
CHANNEL_ZERO_MM = -0.00835359060147312  # and the other run's channel 1 displacement


def mts_crosshead(t: pd.DataFrame) -> bytes:
    """``Crosshead``, ``Load``, ``Time`` (names with a trailing space)."""
    rows = ["\t".join([repr(float(x) + CROSSHEAD_ZERO_MM), f, s])
            for s, x, f in zip(t.Time, t.Extension, t.Load, strict=True)]  # fmt: skip
    return (_HEAD + "Crosshead \tLoad \tTime \nmm\tN\tsec\n" + "\n".join(rows) + "\n").encode()


def mts_channels(t: pd.DataFrame) -> bytes:
    """The displacement and the force (in kN) of channel 1, a torque and an auxiliary input
    not read, the running time last."""
    rows = ["\t".join([repr(float(x) + CHANNEL_ZERO_MM), repr(float(f) / 1000.0),
                       "0.000344647996826097", "-0.0174984335899353", s])
            for s, x, f in zip(t.Time, t.Extension, t.Load, strict=True)]  # fmt: skip
    names = "Ch 1 Displacement \tCh 1 Force \tCh 2 Torque \tAux Input 5 \tRunning Time "
    return (_HEAD + names + "\nmm\tkN\tkN·mm\tV\tsec\n" + "\n".join(rows) + "\n").encode()


LAYOUTS: dict[str, Callable[[pd.DataFrame], bytes]] = {
    "crosshead": mts_crosshead,
    "channels": mts_channels,
}


def rewrite(layout: str) -> Callable[[Path], None]:
    """An edit of a campaign copy: every sample's tensile log in ``layout``."""

    def edit(root: Path) -> None:
        for sample in SAMPLES:
            path = root / sample / "tensile.csv"
            path.write_bytes(LAYOUTS[layout](_original(root, sample)))

    return edit


def _bluehill(campaign: Path) -> pd.DataFrame:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        own, _ = io.read_bluehill(campaign / "standard-1" / "tensile.csv")
    own["extension_m"] -= own["extension_m"].iloc[0]  # from the first reading
    return own


@pytest.mark.parametrize("layout", list(LAYOUTS))
def test_a_testsuite_export_is_recognised_and_reads_to_the_same_numbers(layout, small_campaign,
                                                                        tmp_path):  # fmt: skip
    path = tmp_path / "DAQ- Crosshead, … - (Timed).txt"
    path.write_bytes(LAYOUTS[layout](_original(small_campaign)))
    assert "mts" in [f.name for f in recognise(path, "tensile")]
    data, meta = read_tensile(path)
    assert meta["format"] == "mts"
    own = _bluehill(small_campaign)
    assert len(data) == len(own)
    for col in ("time_s", "extension_m", "load_n"):
        np.testing.assert_allclose(data[col], own[col], rtol=1e-6, atol=1e-9, err_msg=col)
    named = {"crosshead": ("Time", "Crosshead", "Load"),
             "channels": ("Running Time", "Ch 1 Displacement", "Ch 1 Force")}[layout]  # fmt: skip
    assert tuple(meta["columns"][k] for k in ("time_s", "extension_m", "load_n")) == named
    assert (meta["header_line"], meta["units_line"], meta["delimiter"]) == (7, 8, "\t")
    assert meta["description"]["extension_from_position"] is True  # check prints it
    assert meta["results"]["Test Run"] == "Test Run 1"
    assert meta["results"]["Date"] == "10/23/2023 3:06:55 PM"


def test_an_open_file_and_bytes_read_as_the_path_does(small_campaign, tmp_path):
    blob = mts_crosshead(_original(small_campaign))
    path = tmp_path / "run.txt"
    path.write_bytes(blob)
    want, _ = read_mts(path)
    for source in (blob, std_io.BytesIO(blob)):
        got, _ = read_mts(source)
        pd.testing.assert_frame_equal(got, want)


def test_what_is_not_a_testsuite_export_is_refused_and_not_recognised(small_campaign, tmp_path):
    bluehill = small_campaign / "standard-1" / "tensile.csv"
    assert not sniff_mts(bluehill.read_bytes()[:65536])
    with pytest.raises(InputFileError, match=r"tensile.csv: not an MTS TestSuite export: .*"
                       r"'Test Run:' line"):  # fmt: skip
        read_mts(bluehill)
    no_run = mts_crosshead(_original(small_campaign)).replace(b"Test Run: Test Run 1\n", b"")
    assert not sniff_mts(no_run)
    no_time = mts_crosshead(_original(small_campaign)).replace(b"\tTime ", b"\tClock ")
    assert not sniff_mts(no_time)
    path = tmp_path / "no-time.txt"
    path.write_bytes(no_time)
    with pytest.raises(InputFileError, match=r"no time column .* set `\[formats.mts\] time"):
        read_mts(path)


def test_mts_comes_before_the_plain_table_in_the_registry():
    names = list(FORMATS)
    assert names.index("trapezium") < names.index("mts") < names.index("tensile-table")


def test_init_places_testsuite_exports_from_a_folder_per_instrument(small_campaign, tmp_path,
                                                                    capsys):  # fmt: skip
    lab = tmp_path / "lab"
    for folder in ("mts", "lcr", "camera"):
        (lab / folder).mkdir(parents=True)
    for sid in SAMPLES:
        src = small_campaign / sid
        (lab / "mts" / f"{sid}.txt").write_bytes(mts_crosshead(_original(small_campaign, sid)))
        shutil.copy(src / "lcr.csv", lab / "lcr" / f"{sid}.csv")
        shutil.copytree(src / "frames", lab / "camera" / sid)
        shutil.copy(src / "frame_times.csv", lab / "camera" / f"{sid}.csv")
    options = ["--view", "standard-1=width", "--view", "standard-2=thickness",
               "--px-per-mm", "standard-1=5", "--px-per-mm", "standard-2=30"]  # fmt: skip
    assert main(["init", str(lab), *options]) == 0
    capsys.readouterr()
    doc = tomllib.loads((lab / "experiment.toml").read_text(encoding="utf-8"))
    samples = {s["id"]: s for s in doc["samples"]}
    assert sorted(samples) == list(SAMPLES)
    for sid in SAMPLES:
        assert samples[sid]["tensile"] == f"mts/{sid}.txt"
        table = doc["formats"][samples[sid]["tensile_format"]]
        assert table["extension"] == {"column": "Crosshead", "unit": "mm"}
        assert table["extension_from_position"] is True and table["header_row"] == 7
    assert main(["check", str(lab)]) == 0, capsys.readouterr()
