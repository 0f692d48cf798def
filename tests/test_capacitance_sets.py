"""ParameterSets: many parameter sets of one model, predicted and inverted together, against
predict and strain_from_capacitance called set by set (the reference: one table and Newton
solve per set, tested to 1e-10 in tests/test_capacitance.py)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from stretchcap import capacitance as cap
from stretchcap.capacitance import ParameterSets, inverse
from stretchcap.errors import ModelDomainError, StretchcapError

C0 = 50e-12


def _draws(degree: int, count: int, spread: float, seed: int) -> list[dict]:
    """Draws of an effective exponent n(ε) of ``degree`` about 1.3 − 0.1 ε + 0.02 ε² …"""
    rng = np.random.default_rng(seed)
    centre = np.array([1.3, -0.1, 0.02, -0.003])[: degree + 1]
    return [
        {
            "c0": C0 * (1 + rng.normal(0, spread)),
            "exponent": tuple(centre + rng.normal(0, spread, centre.size) * np.abs(centre)),
        }
        for _ in range(count)
    ]


def _one_by_one(c: np.ndarray, model: str, sets: list[dict]) -> np.ndarray:
    return np.stack([cap.strain_from_capacitance(c, model, errors="nan", **s) for s in sets])


@pytest.mark.parametrize("degree", [0, 1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_strains_of_exponent_draws_match_one_inverse_each(degree, seed, monkeypatch):
    """200 draws (5 % spread) read together give each draw's own inverse, to 1e-9 relative
    (1e-12 absolute): over the whole branch and beyond it (NaN where a draw's branch does
    not reach), at NaN, zero and infinite capacitance, and near rest only (where the
    branch is walked only a short way)."""
    monkeypatch.setattr(inverse, "_BRANCHES", {})  # the reference tabulates each set anew
    sets = _draws(degree, 200, 0.05, seed)
    everywhere = C0 * np.r_[np.geomspace(0.05, 40.0, 301), np.nan, 0.0, np.inf]
    near_rest = C0 * np.array([0.99, 1.0, 1.01, 1.05])
    for c in (everywhere, near_rest):
        together = ParameterSets("effective-exponent", sets).strains(c)
        assert together.shape == (200, c.size)
        assert_allclose(together, _one_by_one(c, "effective-exponent", sets), rtol=1e-9, atol=1e-12)
    assert np.isnan(together[:, 1]).sum() == 0  # C = C0: every draw reads a strain


def test_a_non_monotone_draw_has_its_own_branch():
    """A draw whose n(ε) falls steeply turns C(ε) over within the grid: its branch ends
    there and a reading beyond its maximum is NaN for it alone, as set by set."""
    sets = [{"c0": C0, "exponent": (1.3, -0.1)}, {"c0": C0, "exponent": (1.3, -0.6)}]
    c = C0 * np.array([1.2, 1.6, 2.2, 3.0])
    together = ParameterSets("effective-exponent", sets).strains(c)
    reference = _one_by_one(c, "effective-exponent", sets)
    assert_allclose(together, reference, rtol=1e-9, atol=1e-12)
    assert np.isnan(together[1]).any() and not np.isnan(together[0]).any()


def test_sets_of_other_models_are_read_one_by_one():
    sets = [{"c0": C0, "nu_w": 0.3 + 0.01 * k, "nu_t": 0.62} for k in range(3)]
    c = C0 * np.array([0.8, 1.0, 1.7, 2.5])
    together = ParameterSets("linear-elastic", sets).strains(c)
    assert_allclose(together, _one_by_one(c, "linear-elastic", sets), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    ("model", "sets"),
    [
        ("effective-exponent", _draws(2, 50, 0.05, 3)),
        (
            "empirical",
            [{"c0": C0, "nu_w": (0.3, 0.06), "nu_t": (0.62 + 0.01 * k, -0.04)} for k in range(4)],
        ),
        (
            "linear-elastic",
            [{"c0": C0 * (1 + 0.01 * k), "nu_w": 0.3, "nu_t": 0.6} for k in range(3)],
        ),
    ],
)
def test_predict_matches_predict_set_by_set(model, sets):
    eps = np.array([[0.0, 0.3], [1.2, 1.5]])
    together = ParameterSets(model, sets).predict(eps)
    one_each = np.stack([cap.predict(eps, model, **s) for s in sets])
    assert together.shape == (len(sets), 2, 2)
    assert_allclose(together, one_each, rtol=1e-13)


def test_predict_passes_nan_and_refuses_a_strain_outside_the_domain():
    sets = ParameterSets("effective-exponent", _draws(1, 5, 0.05, 4))
    out = sets.predict(np.array([0.5, np.nan]))
    assert np.isfinite(out[:, 0]).all() and np.isnan(out[:, 1]).all()
    with pytest.raises(StretchcapError, match="-1.5"):
        sets.predict(-1.5)
    with pytest.raises(StretchcapError, match=r"strain\[1\] = inf"):  # its index in the input
        sets.predict([np.nan, np.inf])
    eq4 = ParameterSets("linear-elastic", [{"c0": C0, "nu_w": 0.3, "nu_t": 0.6}])
    with pytest.raises(ModelDomainError, match="outside the domain"):
        eq4.predict(2.0)  # past the pole of Eq 4 at 1/ν_t


def test_sets_are_checked_when_built():
    with pytest.raises(StretchcapError, match="set 1 .* no c0"):
        ParameterSets("effective-exponent", [{"c0": C0, "exponent": 1.3}, {"exponent": 1.3}])
    with pytest.raises(StretchcapError, match="needs exponent"):
        ParameterSets("effective-exponent", [{"c0": C0}])
    empty = ParameterSets("effective-exponent", [])
    assert len(empty) == 0 and empty.strains(np.ones(3) * C0).shape == (0, 3)


def test_strains_of_parameter_sets_is_parameter_sets():
    sets = _draws(1, 20, 0.05, 5)
    c = C0 * np.array([1.1, 1.9])
    assert_allclose(
        cap.strains_of_parameter_sets(c, "effective-exponent", sets),
        ParameterSets("effective-exponent", sets).strains(c),
        rtol=0,
    )


def test_sets_of_different_degrees_are_read_together(monkeypatch):
    """Draws of degree 0 to 3 mixed (their coefficients padded with zeros): each reads as
    its own inverse, negative and zero capacitance included (NaN)."""
    monkeypatch.setattr(inverse, "_BRANCHES", {})
    sets = [s for degree in range(4) for s in _draws(degree, 10, 0.05, 10 + degree)]
    c = C0 * np.r_[np.geomspace(0.1, 20.0, 101), -1.0, 0.0]
    together = ParameterSets("effective-exponent", sets).strains(c)
    assert_allclose(together, _one_by_one(c, "effective-exponent", sets), rtol=1e-9, atol=1e-12)
    assert np.isnan(together[:, -2:]).all()


def test_a_draw_that_falls_at_rest_is_refused():
    """A draw whose capacitance falls with strain at rest (n(0) < 0) has no branch to read:
    refused as strain_from_capacitance refuses it alone."""
    sets = [{"c0": C0, "exponent": (1.3, 0.0)}, {"c0": C0, "exponent": (-0.2, 0.1)}]
    with pytest.raises(ModelDomainError, match="does not increase with strain at 0"):
        ParameterSets("effective-exponent", sets).strains(C0 * np.array([1.1]))
    with pytest.raises(ModelDomainError, match="does not increase with strain at 0"):
        cap.strain_from_capacitance(1.1 * C0, "effective-exponent", c0=C0, exponent=(-0.2, 0.1))


def test_many_readings_are_read_in_blocks_of_bounded_memory():
    """8000 readings through 200 draws: the result is every reading's own (a block at a
    time), and the temporary memory stays a small multiple of the result's."""
    import tracemalloc

    sets = _draws(1, 200, 0.05, 20)
    c = C0 * np.geomspace(0.8, 3.0, 8000)
    tracemalloc.start()
    together = ParameterSets("effective-exponent", sets).strains(c)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 3 * together.nbytes  # the result, ln(C/C0) of the same size, and blocks
    few = np.r_[0, 4321, 7999]
    assert_allclose(
        together[:, few], _one_by_one(c[few], "effective-exponent", sets), rtol=1e-9, atol=1e-12
    )
