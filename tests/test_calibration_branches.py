"""Strain read back on both branches (stretchcap.calibration.branches, calibrate_branches of
stretchcap.calibration.fit) on the real StretchSense trials.

Calibrate on trials T1–T10, check on T11–T20 (the issue's split). Measured here (report):
loading-only calibration on the unloading readings: RMS 1.49 % strain (max 2.97 %); the
unloading model: RMS 1.26 % (max 2.82 %); over the streams of T11–T20 read in time order,
loading-only 1.34 % RMS, branch chosen from the direction of change 1.22 % RMS.
"""

import numpy as np
import pytest
from tests._shared import shared_data

from stretchcap.calibration import calibrate, calibrate_branches, stream_branches
from stretchcap.errors import StretchcapError


@pytest.fixture(scope="module")
def split():
    from stretchcap.io import read_stretchsense

    data, _ = read_stretchsense(shared_data("stretchsense", "StretchTesting.csv"))
    data["strain"] = data["length_m"] / data["length_m"].min() - 1
    number = data["trial"].str[1:].astype(int)
    return data[number <= 10], data[number > 10]


def rms(e):
    return float(np.sqrt(np.mean(np.square(e))))


def streams(check):
    """(capacitance, strain) of each check trial in time order: IN 10→16 mm, then DE 16→10 mm."""
    for _, g in check.groupby("trial", sort=False):
        up = g[g.direction == "loading"].sort_values("step")
        down = g[g.direction == "unloading"].sort_values("step", ascending=False)
        yield (
            np.r_[up.capacitance_f, down.capacitance_f],
            np.r_[up.strain, down.strain],
        )


def test_branch_models_read_unloading_better_than_loading_only(split):
    cal, check = split
    load = cal[cal.direction == "loading"]
    loading_only = calibrate(load.strain, load.capacitance_f, groups=load.trial, n_boot=50)
    both = calibrate_branches(cal.strain, cal.capacitance_f, cal.direction, cal.trial, n_boot=50)
    down = check[check.direction == "unloading"]
    c, eps = down.capacitance_f.to_numpy(), down.strain.to_numpy()
    err_loading_only = rms(loading_only.exact_strain(c) - eps)
    err_branch = rms(both.strain(c, "unloading").strain - eps)
    # measured 1.49 % and 1.26 % strain (module notes); the trials' drift dominates both
    assert err_branch < err_loading_only < 0.02
    ups = check[check.direction == "loading"]
    same = both.strain(ups.capacitance_f.to_numpy(), "loading").strain
    assert np.allclose(same, loading_only.exact_strain(ups.capacitance_f.to_numpy()))


def test_stream_reader_chooses_the_branch(split):
    cal, check = split
    both = calibrate_branches(cal.strain, cal.capacitance_f, cal.direction, cal.trial, n_boot=0)
    load = cal[cal.direction == "loading"]
    loading_only = calibrate(load.strain, load.capacitance_f, n_boot=0)
    e_auto, e_load = [], []
    for c, eps in streams(check):
        read, branch = both.read_stream(c)
        assert list(branch[:4]) == ["loading"] * 4 and list(branch[5:]) == ["unloading"] * 3
        e_auto.append(read - eps)
        e_load.append(loading_only.exact_strain(c) - eps)
    assert rms(np.concatenate(e_auto)) < rms(np.concatenate(e_load))  # 1.22 % vs 1.34 %


def test_stream_branches_deadband_and_bad_branch(split):
    c = np.array([1.0, 2.0, 3.0, 2.95, 3.0, 2.0, 1.0]) * 1e-12
    assert list(stream_branches(c, deadband=0.1e-12)) == ["loading"] * 5 + ["unloading"] * 2
    assert stream_branches(c)[3] == "unloading"  # no deadband: any fall is unloading
    cal, _ = split
    both = calibrate_branches(cal.strain, cal.capacitance_f, cal.direction, n_boot=0)
    with pytest.raises(StretchcapError, match="branch = 'auto'"):
        both.strain(250e-12, "auto")
    with pytest.raises(StretchcapError, match="no unloading readings"):
        calibrate_branches([0, 0.1, 0.2], [1e-12, 2e-12, 3e-12], ["loading"] * 3)
