"""Issue 25, item 6: each other lab's layout of the shared small campaign, analysed.

Every variant rewrites the files of :func:`small_campaign` (a copy) into another vendor's
layout or container — the tensile log as testXpert II / III, Trapezium X (UTF-8 and
Shift-JIS), MTS TestSuite (both channel layouts), a described ``tensile-table``, Bluehill
Universal with its results table, a testXpert III log of the absolute position only
(described with ``extension_from_position``), either log as ``.xlsx``, the frames as a TIFF stack or
numbered ``f1.png`` … with a LabVIEW time file, frames with their times in their names and
no time file — and analyses it. It reads *by the rule of
the clean run* when the design's ν_w and ν_t (the Hencky fits at 0 and at the largest
strain, and at the constant-ν strain) and its gauge factor are within 0.5 % of
:func:`small_analysis`'s and the sample count is the same, none excluded.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest

from conftest import copy_of
from stretchcap.pipeline import analyze
from test_io_frames_sources import write_stack
from test_io_mts import LAYOUTS as MTS_LAYOUTS
from test_io_mts import rewrite as mts_rewrite
from test_io_spreadsheet import csv_as_sheet
from test_io_tensile_formats import (
    LAYOUTS,
    _describe,
    _original,
    _testxpert3_position_only,
)

pytestmark = [pytest.mark.slow, pytest.mark.filterwarnings("ignore::UserWarning")]

SAMPLES = ("standard-1", "standard-2")
RULE = 0.005  # the issue's: within 0.5 % of the clean run


def _manifest(root: Path, old: str, new: str) -> None:
    path = root / "experiment.toml"
    text = path.read_text(encoding="utf-8")
    assert old in text, old
    path.write_text(text.replace(old, new), encoding="utf-8")


def _tensile_layout(layout: str) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        write = LAYOUTS[layout][0]
        for sample in SAMPLES:
            (root / sample / "tensile.csv").write_bytes(write(_original(root, sample)))

    return edit


def _universal(root: Path) -> None:
    for sample in SAMPLES:
        path = root / sample / "tensile.csv"
        raw = path.read_text(encoding="utf-8").splitlines()
        data = raw[raw.index("Time,Extension,Load") :]
        results = ['"Results Table 1"',
                   '"Specimen label","Maximum Load","Extension at Maximum Load","Modulus"',
                   '"","(N)","(mm)","(MPa)"', '"1","2.66773","168.4","0.31"', ""]  # fmt: skip
        path.write_text("\n".join(results + data) + "\n", encoding="utf-8")


def _position_only(root: Path) -> None:
    for sample in SAMPLES:
        path = root / sample / "tensile.csv"
        path.write_bytes(_testxpert3_position_only(_original(root, sample)))
        _manifest(root, f'tensile = "{sample}/tensile.csv"',
                  f'tensile = "{sample}/tensile.csv"\ntensile_format = "t3"')  # fmt: skip
    with (root / "experiment.toml").open("a", encoding="utf-8") as fh:
        fh.write("\n[formats.t3]\nextension_from_position = true\n")


def _xlsx(log: str) -> Callable[[Path], None]:
    def edit(root: Path) -> None:
        for sample in SAMPLES:
            source = root / sample / f"{log}.csv"
            csv_as_sheet(source, root / sample / f"{log}.xlsx")
            source.unlink()
            _manifest(root, f'"{sample}/{log}.csv"', f'"{sample}/{log}.xlsx"')

    return edit


def _numbered(root: Path, sample: str) -> pd.DataFrame:
    times = pd.read_csv(root / sample / "frame_times.csv")
    return times.assign(frame=range(1, len(times) + 1))


def _tiff_stack(root: Path) -> None:
    for sample in SAMPLES:
        times = pd.read_csv(root / sample / "frame_times.csv")
        write_stack([root / sample / "frames" / f for f in times["frame"]],
                    root / sample / "frames.tif")  # fmt: skip
        _numbered(root, sample).to_csv(root / sample / "frame_times.csv", index=False)
        _manifest(root, f'"{sample}/frames"', f'"{sample}/frames.tif"')


def _unpadded_labview(root: Path) -> None:
    for sample in SAMPLES:
        times = pd.read_csv(root / sample / "frame_times.csv")
        folder = root / sample / "frames"
        for k, name in enumerate(times["frame"], start=1):
            (folder / name).rename(folder / f"f{k}.png")
        (root / sample / "frame_times.txt").write_text(
            "".join(
                f"{k}\t20260302-101500.000\t{t!r}\n" for k, t in enumerate(times["time_s"], start=1)
            )  # fmt: skip
        )
        _manifest(root, f'"{sample}/frame_times.csv"', f'"{sample}/frame_times.txt"')


def _times_in_names(name: str = "f_{t}s.png", pattern: str | None = None) -> Callable[[Path], None]:
    """Each frame renamed with its time (``f_15.677s.png``), the frame-time file deleted;
    ``pattern`` (a ``[camera]`` frame_time_pattern, a TOML literal string) reads names of
    another form."""

    def edit(root: Path) -> None:
        for sample in SAMPLES:
            times = pd.read_csv(root / sample / "frame_times.csv")
            folder = root / sample / "frames"
            for k, (frame, t) in enumerate(zip(times["frame"], times["time_s"], strict=True)):
                (folder / frame).rename(folder / name.format(k=k, t=repr(float(t))))
            (root / sample / "frame_times.csv").unlink()
            _manifest(root, f'frame_times = "{sample}/frame_times.csv"\n', "")
        if pattern is not None:
            _manifest(root, "[camera]\n", f"[camera]\nframe_time_pattern = '{pattern}'\n")

    return edit


VARIANTS: dict[str, Callable[[Path], None]] = {
    **{f"tensile-{name}": _tensile_layout(name) for name in LAYOUTS},
    **{f"tensile-mts-testsuite-{name}": mts_rewrite(name) for name in MTS_LAYOUTS},
    "tensile-table-described": _describe,
    "bluehill-universal-results-table": _universal,
    "testxpert3-position-only-described": _position_only,
    "tensile-xlsx": _xlsx("tensile"),
    "lcr-xlsx": _xlsx("lcr"),
    "frames-tiff-stack": _tiff_stack,
    "frames-unpadded-labview": _unpadded_labview,
    "frames-times-in-names": _times_in_names(),
    "frames-times-in-names-by-a-pattern": _times_in_names("cam{k}_t={t}.png", r"t=(?P<t>[\d.]+)$"),
}


def _published(results: dict) -> dict[str, float]:
    design = results["designs"]["standard"]
    out = {"gauge_factor": design["gauge_factor"]}
    top = design["max_strain"]
    for ratio in ("nu_w", "nu_t"):
        fit = design["poisson"][ratio]
        a, b = fit["hencky"]["coefficients"]
        out[f"{ratio}(0)"] = a
        out[f"{ratio}(max)"] = a + b * top
        out[f"{ratio} at constant strain"] = fit["at_constant_strain"]
    return out


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_a_variant_reads_by_the_rule_of_the_clean_run(variant, small_campaign, small_analysis,
                                                      tmp_path):  # fmt: skip
    clean = json.loads((small_analysis / "results.json").read_text(encoding="utf-8"))
    root = copy_of(small_campaign, tmp_path / "c")
    VARIANTS[variant](root)
    got = analyze(root).results
    design, want = got["designs"]["standard"], clean["designs"]["standard"]
    assert not got["excluded_samples"], got["excluded_samples"]
    assert design["n_samples"] == want["n_samples"] == len(SAMPLES)
    a, b = _published(got), _published(clean)
    off = {k: a[k] / b[k] - 1 for k in b if abs(a[k] / b[k] - 1) > RULE}
    assert not off, f"{variant}: outside 0.5 % of the clean run: {off}"
