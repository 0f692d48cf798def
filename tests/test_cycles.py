"""Cycle segmentation (stretchcap.cycles.segment) and the onset-anchored clock offset.

Synthetic profiles are made here with their cycles known; the real cyclic Bluehill test's
cycle-count column is the ground truth for a real record.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from tests._shared import shared_data

from stretchcap.cycles import anchored_offset, noise_level, segment
from stretchcap.errors import StretchcapError

RNG_SEED = 14


def profile(kind, n_cycles=3, amp=0.5, period=20.0, dwell=4.0, dt=0.1, preload=0.0):
    """(t [s], strain) of ``n_cycles`` of a triangle, sine or ramp-hold-ramp after a dwell."""
    t = np.arange(0.0, dwell + n_cycles * (period + dwell) + dwell, dt)
    tau = t - dwell
    cycle_t = period + dwell
    phase = np.where(tau > 0, np.mod(tau, cycle_t), -1.0)
    inside = (tau > 0) & (tau < n_cycles * cycle_t) & (phase < period)
    u = np.clip(phase / period, 0, 1)
    if kind == "triangle":
        shape = 1 - np.abs(2 * u - 1)
    elif kind == "sine":
        shape = 0.5 * (1 - np.cos(2 * np.pi * u))
    else:  # ramp-hold-ramp: a third up, a third held, a third down
        shape = np.clip(np.minimum(3 * u, 3 - 3 * u), 0, 1)
    eps = preload + np.where(inside, amp * shape, 0.0)
    if preload:
        eps = np.where(t < dwell / 2, preload * t / (dwell / 2), eps)
    return t, eps


@pytest.mark.parametrize("kind", ["triangle", "sine", "ramp-hold-ramp"])
def test_three_profiles_give_their_cycles_with_noise(kind):
    t, eps = profile(kind)
    rng = np.random.default_rng(RNG_SEED)
    noisy = eps + rng.normal(0, 5e-4, eps.size)  # 0.05 % strain noise: 0.1 % of the amplitude
    seg = segment(noisy)
    assert len(seg.cycles) == 3
    for c in seg.cycles:
        # each branch climbs (falls) over most of the amplitude, within the noise tolerance
        assert eps[c.loading[-1]] - eps[c.loading[0]] > 0.45
        assert eps[c.unloading[0]] - eps[c.unloading[-1]] > 0.45
        assert np.all(np.diff(c.loading) == 1) and c.loading[-1] <= c.unloading[0]
        assert c.rest.size > 0  # the dwell before each cycle gives C0


def test_noise_level_recovers_white_noise():
    t, eps = profile("sine")
    rng = np.random.default_rng(RNG_SEED)
    sigma = noise_level(eps + rng.normal(0, 1e-3, eps.size))
    assert_allclose(sigma, 1e-3, rtol=0.1)  # MAD estimate of 1 000+ points: ≈ 3 % scatter


def test_preload_is_not_a_cycle():
    t, eps = profile("triangle", preload=0.05)
    seg = segment(eps)
    assert len(seg.cycles) == 3
    assert any("pre-load" in n for n in seg.notes)
    first = seg.cycles[0]
    assert_allclose(eps[first.loading[0]], 0.05, atol=1e-6)  # starts at the pre-load level


def test_incomplete_last_cycle_is_a_note():
    t, eps = profile("triangle")
    cut = eps[: int(np.flatnonzero(eps > 0.49)[-1]) + 5]  # stop just after the last peak
    seg = segment(cut)
    assert len(seg.cycles) == 2
    assert any("incomplete" in n for n in seg.notes)


def test_no_cycle_and_flat_records():
    assert segment(np.linspace(0, 1, 50)).cycles == []  # one pull: no complete cycle
    with pytest.raises(StretchcapError, match="does not change"):
        segment(np.zeros(20))
    with pytest.raises(StretchcapError, match="strain\\[3\\]"):
        segment([0, 0.1, 0.2, np.nan, 0.1])


def test_non_monotonic_branch_is_refused():
    t, eps = profile("triangle", n_cycles=1)
    up = np.flatnonzero((eps > 0.2) & (np.gradient(eps) > 0))
    bent = eps.copy()
    bent[up[10:30]] = eps[up[10]] - np.linspace(0, 0.06, 20)  # turns back 6 % while loading
    with pytest.raises(StretchcapError, match="not monotonic"):
        segment(bent)


def test_segmentation_matches_bluehill_cycle_count():
    from stretchcap.io import read_bluehill

    path = shared_data("bluehill", "zh-qiu-cyclic.csv")
    data, _ = read_bluehill(path)
    count = data["cycle"].to_numpy()
    seg = segment(data["strain"].to_numpy())
    assert len(seg.cycles) == 20  # SOURCE.md: 20 load/unload cycles, count 0 … 19.5
    for c in seg.cycles:
        # inside each branch (its end readings are the reversal, which the count marks either
        # way) every reading carries the count of its half-cycle: k loading, k + 0.5 unloading
        assert np.all(count[c.loading[1:-1]] == c.index)
        assert np.all(count[c.unloading[1:-1]] == c.index + 0.5)
        assert c.loading.size > 500 and c.unloading.size > 500  # ≈ 617 rows a half-cycle


def test_offset_anchored_by_first_dwell_on_identical_cycles():
    """≥ 3 identical cycles: the correlation has a peak a period; the dwell fixes τ to 10 ms."""
    t, eps = profile("triangle", n_cycles=4, dt=0.1, dwell=5.0)  # Bluehill's 10 Hz
    rng = np.random.default_rng(RNG_SEED)
    tau = 3.217  # [s], the host time at tensile time 0
    t_host = np.arange(0.0, t[-1], 0.05) + tau  # an LCR at 20 Hz on the host clock
    c = 50e-12 * (1 + np.interp(t_host - tau, t, eps)) ** 1.2
    c += rng.normal(0, 0.01e-12, c.size)  # 0.01 pF
    est = anchored_offset(t, eps + rng.normal(0, 1e-4, eps.size), t_host, c)
    assert abs(est.offset_s - tau) < 0.010  # the requirement: within 10 ms
    assert est.offset_std_s < 0.010 and est.method == "onset"


@pytest.mark.parametrize(
    ("rows", "said", "line"),
    [
        (  # farads in a pF column, as strain and calibrate refuse it
            "strain,capacitance_pf\n0,5e-11\n0.1,5.5e-11\n0,5e-11\n",
            "holds 5e-11 pF: every reading is below 0.001 pF",
            2,
        ),
        (
            "time_s,strain,capacitance_pf\n0,0,50\n1,0.1,55\n0.5,0,50\n3,0.1,55\n",
            "time_s: time goes back (1 then 0.5)",
            4,
        ),
        (  # the overflow row left out: the line is still the file's
            "time_s,strain,capacitance_pf\n0,0,50\n1,0.1,9.9e37\n2,0,50\n2,0.1,55\n",
            "time_s: time repeats (2 then 2)",
            5,
        ),
    ],
)
def test_read_cycle_file_refuses_farads_in_pf_and_a_time_that_does_not_increase(
    tmp_path, rows, said, line
):
    import re

    from stretchcap.cycles.files import read_cycle_file
    from stretchcap.errors import InputFileError

    path = tmp_path / "c.csv"
    path.write_text(rows)
    with pytest.raises(InputFileError, match=re.escape(said)) as caught:
        read_cycle_file(path)
    assert caught.value.line == line
