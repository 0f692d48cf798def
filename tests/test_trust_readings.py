"""Issue 10, item 3: one bad reading in a lab file never changes a result silently.

A small simulated campaign (two samples of the standard design) is analyzed clean; then one
value of one column of one of sample 1's lab files is rewritten (the meter's overflow
``9.9E37``, a spike ×10, ``NaN``, and the issue's Bluehill ``-1e5``) and the campaign analyzed
again. Either the sample is left out with its reason, or its clock offset moves by < 10 ms
(the issue's bound) and the design's C0, gauge factor and ν fits stay within their bootstrap
band (the fit's own spread on the clean run: the band at 150 % and 3 standard errors).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from stretchcap.pipeline import analyze
from stretchcap.virtual_lab import simulate_campaign

SAMPLE = "standard-1"
OFFSET_BOUND_S = 0.010  # issue 10: a single spike moves the clock offset by < 10 ms


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    folder = simulate_campaign(
        tmp_path_factory.mktemp("clean") / "c", designs=["standard"], samples=2, seed=3
    )
    return folder, analyze(folder)


def _inject(folder: Path, file: str, column: int, kind: str) -> None:
    """Rewrite one value (40 % into the data rows, while loading) of ``column``."""
    path = folder / SAMPLE / file
    lines = path.read_text().splitlines()
    data = [i for i, ln in enumerate(lines) if _number(ln.split(",")[column : column + 1])]
    row = data[int(0.4 * len(data))]
    cells = lines[row].split(",")
    quoted = cells[column].startswith('"')
    value = float(cells[column].strip('"'))
    new = {"overflow": "9.9E37", "nan": "NaN", "spike": f"{10 * value + 1e-3:g}", "-1e5": "-1e5"}
    cells[column] = f'"{new[kind]}"' if quoted else new[kind]
    lines[row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


def _number(cells: list[str]) -> bool:
    try:
        float(cells[0].strip('"'))
    except (IndexError, ValueError):
        return False
    return True


def _check(clean, tmp_path, file, column, kind):
    folder, base = clean
    bad = tmp_path / "c"
    shutil.copytree(folder, bad)
    _inject(bad, file, column, kind)
    result = analyze(bad)
    before = {s.id: s for s in base.samples}
    after = {s.id: s for s in result.samples}
    if after[SAMPLE].error is not None:  # left out, with its reason
        assert SAMPLE in after[SAMPLE].error or file in after[SAMPLE].error
        return "excluded"
    for sid, s in after.items():
        assert abs(s.offset_s - before[sid].offset_s) < OFFSET_BOUND_S, (sid, s.offset_s)
    d0 = base.results["designs"]["standard"]
    d1 = result.results["designs"]["standard"]
    lo, hi = d0["capacitance_fit"]["band_at_max_pf"]
    width = hi - lo
    assert abs(d1["capacitance_fit"]["at_max_pf"] - d0["capacitance_fit"]["at_max_pf"]) < width
    assert abs(d1["c0_pf"] - d0["c0_pf"]) < width
    # gauge factor = slope / C0: its band follows the band at 150 % relative to C0
    assert abs(d1["gauge_factor"] - d0["gauge_factor"]) < width / d0["c0_pf"]
    for view in ("nu_w", "nu_t"):
        fit0, fit1 = d0["poisson"][view]["hencky"], d1["poisson"][view]["hencky"]
        diff = np.abs(np.subtract(fit1["coefficients"], fit0["coefficients"]))
        assert np.all(diff < 3 * np.asarray(fit0["stderr"])), (view, diff)
    return "kept"


# the issue's two reproduced cases, always run
@pytest.mark.parametrize(
    ("file", "column", "kind"), [("lcr.csv", 1, "overflow"), ("tensile.csv", 1, "-1e5")]
)
def test_issue_cases(clean, tmp_path, file, column, kind):
    assert _check(clean, tmp_path, file, column, kind) == "kept"


CASES = [
    (file, column, kind)
    for file, columns in (("lcr.csv", 3), ("tensile.csv", 3), ("frame_times.csv", 2))
    for column in range(columns)
    for kind in ("overflow", "spike", "nan")
    if not (file == "frame_times.csv" and column == 0)  # the frame name: a text column
]


@pytest.mark.slow
@pytest.mark.parametrize(("file", "column", "kind"), CASES)
def test_single_bad_value(clean, tmp_path, file, column, kind):
    _check(clean, tmp_path, file, column, kind)
