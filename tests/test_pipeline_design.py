"""stretchcap.pipeline.design: the design band's resampling through stats.bootstrap."""

import numpy as np
import pytest

from stretchcap.pipeline.design import predict_within_domain
from stretchcap.stats import bootstrap


def test_sequential_bootstrap_draws_resamples_in_order_and_drops_none():
    # the design band's loop before issue 9: one rng.integers(0, n, n) per resample, in order,
    # a resample the statistic refuses left out; the same seed must give the same numbers
    units = [np.array([float(i), 2.0 * i]) for i in range(5)]

    def statistic(pick):
        total = np.sum(pick, axis=0)
        return None if total[0] < 6 else total

    rng = np.random.default_rng(7)
    kept = []
    for _ in range(300):
        value = statistic([units[i] for i in rng.integers(0, 5, 5)])
        if value is not None:
            kept.append(value)
    expected = np.nanpercentile(np.vstack(kept), [2.5, 97.5], axis=0)
    res = bootstrap(units, statistic, 300, rng=7, method="sequential")
    np.testing.assert_array_equal(res.distribution, np.vstack(kept))  # exact: same draws
    np.testing.assert_array_equal([res.low, res.high], expected)
    np.testing.assert_array_equal(res.estimate, [10.0, 20.0])


def test_sequential_bootstrap_takes_the_callers_estimate_and_one_unit():
    calls = []

    def statistic(pick):
        calls.append(len(pick))
        return np.array([1.0])

    res = bootstrap([object()], statistic, 4, rng=0, method="sequential", estimate=[3.0])
    assert calls == [1, 1, 1, 1]  # the whole data is not evaluated again
    assert res.estimate == pytest.approx([3.0]) and res.low == pytest.approx([1.0])
    empty = bootstrap([1, 2], lambda pick: None, 3, rng=0, method="sequential")
    assert empty.distribution.shape[0] == 0 and np.isnan(empty.low)


def test_predict_within_domain_is_nan_past_a_pole():
    # Eq 4 (linear-elastic) has its pole at ε = 1/ν_t = 2 for ν_t = 0.5
    strain = np.array([0.0, 1.0, 2.5])
    params = {"model": "linear-elastic", "nu_w": 0.3, "nu_t": 0.5}
    c = predict_within_domain(strain, 50e-12, params)
    assert c[0] == pytest.approx(50e-12, rel=1e-12) and np.isfinite(c[1]) and np.isnan(c[2])


def test_summed_moments_fit_equals_pooled_fit_with_repeats():
    """The bootstrap's per-sample moments (issue 13): the fit of a resample with repeated
    samples equals numpy's polyfit and fit_polynomial of the pooled points, to 1e-10
    relative (rounding), covariance included."""
    import numpy as np

    from stretchcap.stats import fit_moments, fit_polynomial, polynomial_moments

    rng = np.random.default_rng(3)
    samples = []
    for k in range(4):
        x = np.sort(rng.uniform(0, 1.5, 30 + k))
        y = 0.3 + 0.06 * x + rng.normal(0, 0.01, x.size)
        y[k] = np.nan  # dropped, as PoissonCurve.fit drops them
        samples.append((x, y))
    pick = [0, 2, 2, 3]
    moments = [polynomial_moments(*samples[i], 1) for i in pick]
    ok = [np.isfinite(samples[i][1]) for i in pick]
    x = np.concatenate([samples[i][0][m] for i, m in zip(pick, ok, strict=True)])
    y = np.concatenate([samples[i][1][m] for i, m in zip(pick, ok, strict=True)])
    fit = fit_moments(moments)
    np.testing.assert_allclose(fit.coefficients, np.polynomial.polynomial.polyfit(x, y, 1), 1e-10)
    ref = fit_polynomial(x, y, 1)
    np.testing.assert_allclose(fit.covariance, ref.covariance, rtol=1e-8)
    assert (fit.n, fit.dof) == (ref.n, ref.dof)


# ---------------------------------------------------------------------------------------------
# fit_range = "auto": the design's fit range ends where the electrode resistance bends C


def _virtual_lab(root, sheet_resistance):
    """A virtual campaign (2 standard samples) whose electrodes have the given sheet
    resistance [Ω/sq] (the virtual lab's own is 220, ours); the truth keeps each reading's
    series resistance."""
    from types import MappingProxyType

    from stretchcap.virtual_lab import physics, simulate_campaign

    with pytest.MonkeyPatch.context() as mp:
        electrode = {**physics.ELECTRODE, "sheet_resistance": sheet_resistance}
        mp.setattr(physics, "ELECTRODE", MappingProxyType(electrode))
        return simulate_campaign(root, designs=["standard"], samples=2, frame_scale=0.5, workers=1)


def _true_onset(lab, sample_id, scatter, n_sigma):
    """The strain where the RC effect of the virtual lab's known resistance (Eq S2 of
    stretchcap.virtual_lab.physics: D = tan δ + ωR_sC_s, C_p = C_s/(1 + D²)) leaves
    ``n_sigma`` × ``scatter`` of its line over the low strains; None where it never does."""
    import json

    import pandas as pd

    from stretchcap import paper
    from stretchcap.virtual_lab.physics import ELECTRODE

    truth = json.loads((lab / "truth" / "campaign.json").read_text(encoding="utf-8"))
    rows = pd.read_csv(lab / "truth" / f"{sample_id}.csv")
    rows = rows[(rows["kind"] == "lcr") & np.isfinite(rows["nominal_strain"])]
    rows = rows.iloc[: int(np.argmax(rows["nominal_strain"].to_numpy())) + 1]  # loading
    strain = rows["nominal_strain"].to_numpy()
    cs = rows["capacitance_pf"].to_numpy() + truth["samples"][sample_id]["tab_capacitance_pf"]
    cs = cs * 1e-12
    omega = 2 * np.pi * ELECTRODE["frequency"]
    d = ELECTRODE["tan_delta"] + omega * rows["series_resistance_ohm"].to_numpy() * cs
    effect = cs * d**2 / (1.0 + d**2)
    low = strain <= paper.NONLINEARITY_LOW_STRAIN
    residual = effect - np.polyval(np.polyfit(strain[low], effect[low], 1), strain)
    order = np.argsort(strain)
    beyond = strain[order][residual[order] > n_sigma * scatter]
    return float(beyond[0]) if beyond.size else None


@pytest.mark.parametrize("n_sigma", [3.0, 8.0])
def test_auto_fit_range_ends_where_the_known_resistance_reaches_n_sigma(tmp_path, n_sigma):
    from stretchcap.measurement import rc_nonlinearity_onset
    from stretchcap.pipeline import analyze

    lab = _virtual_lab(tmp_path / "lab", 2200.0)  # 10 × the virtual lab's own electrodes
    result = analyze(lab, settings={"fit_range": "auto", "nonlinearity_sigma": n_sigma})
    onsets = []
    for r in result.samples:
        cap = r.capacitance  # the readings the pipeline fed the detector (tabs subtracted:
        found = rc_nonlinearity_onset(  # a constant the low-strain line absorbs)
            cap["strain"], cap["c_raw_f"], cap["c_active_f"], n_sigma=n_sigma
        )
        assert found.onset_strain == r.rc_onset_strain
        expected = _true_onset(lab, r.id, found.scatter, n_sigma)
        # measured strain (synced clocks, L0 from the manifest) against the true one: a
        # sync error of ≈ 0.03 s at ≈ 0.09 /s moves the strain by ≈ 0.3 %; 1 % allowed
        assert expected is not None and 0.3 < expected < 1.4
        assert r.rc_onset_strain == pytest.approx(expected, abs=0.01)
        assert result.results["samples"][r.id]["rc_onset_strain"] == r.rc_onset_strain
        onsets.append(r.rc_onset_strain)
    fit = result.results["designs"]["standard"]["capacitance_fit"]
    assert fit["fit_range_found"] == fit["fit_range"] == [0.0, min(onsets)]
    assert result.results["settings"]["fit_range"] == "auto"
    assert result.results["settings"]["nonlinearity_sigma"] == n_sigma


def test_auto_fit_range_is_the_whole_range_without_electrode_resistance(tmp_path):
    from stretchcap.pipeline import analyze

    lab = _virtual_lab(tmp_path / "lab", 0.0)
    result = analyze(lab, settings={"fit_range": "auto"})
    assert all(np.isnan(r.rc_onset_strain) for r in result.samples)
    assert all(result.results["samples"][r.id]["rc_onset_strain"] is None for r in result.samples)
    fit = result.results["designs"]["standard"]["capacitance_fit"]
    assert fit["fit_range_found"] == [0.0, max(r.max_strain for r in result.samples)]
    # every reading from 0 strain up (a few at rest read slightly below 0)
    assert fit["n_points"] == sum(int((r.capacitance["strain"] >= 0).sum()) for r in result.samples)


def test_a_sample_without_a_systematic_part_leaves_it_to_the_others():
    """The design's gauge u of its mean ν: a sample whose u_sys(ν) is unknown (NaN, with its
    note) gives its random part (u alone) and no systematic part, which the samples that have
    one give (not 0 averaged in); where no sample has one, u is the random part alone and its
    systematic part NaN."""
    import pandas as pd

    from stretchcap.pipeline.design import _gauge_u
    from stretchcap.pipeline.results import SampleResult

    strain = np.linspace(0.05, 1.0, 20)

    def result(sid, u, s):
        frames = pd.DataFrame({"strain": strain, "nu_hencky_u": np.full(20, u),
                               "nu_hencky_u_sys": np.full(20, s)})  # fmt: skip
        return SampleResult(sid, "d", "width", frames=frames)

    grid = np.array([0.2, 0.5])
    u, s = _gauge_u([result("a", 0.02, 0.01), result("b", 0.03, np.nan)], "width", "nu_hencky",
                    grid)  # fmt: skip
    np.testing.assert_allclose(s, 0.01)
    random = np.sqrt((0.02**2 - 0.01**2 + 0.03**2) / 2 / 2)
    np.testing.assert_allclose(u, np.hypot(random, 0.01))
    u, s = _gauge_u([result("b", 0.03, np.nan)], "width", "nu_hencky", grid)
    assert np.all(np.isnan(s))
    np.testing.assert_allclose(u, 0.03)
