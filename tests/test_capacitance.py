"""Tests of stretchcap.capacitance: the paper's models (Eqs 4-6), their inverse and dispatch.

The paper's statements are checked from its own reported ratios (ν_w 0.30 → 0.39 and
ν_t 0.62 → 0.56, linear over 0–150 %; constant models take the values at 5 %).
"""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from stretchcap import capacitance as cap
from stretchcap.errors import ModelDomainError, StretchcapError
from stretchcap.laminate import solve, standard_stack
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, PoissonCurve

C0 = 50e-12
PAPER = cap.paper_model_set(PAPER_NU_W, PAPER_NU_T)

# every registered model with the paper's parameters, plus the transition-corrected variant
CASES = {name: {"c0": C0, **params} for name, params in PAPER.items()}
CASES["effective-exponent"] = {"c0": C0, "exponent": [1.32, -0.1]}  # = the paper's ratios
CASES["laminate"] = {"c0": C0, "stack": standard_stack()}
CASES["empirical+transition"] = {
    "c0": C0,
    **PAPER["empirical"],
    "length": 0.025,
    "transition_length": 0.005,
}


def _model(case):
    return case.split("+")[0]


def test_every_registered_model_is_covered():
    assert set(cap.MODELS) <= {_model(c) for c in CASES}


# --- the paper's statements -------------------------------------------------------------------


def test_isotropic_underestimates_c_at_150_by_almost_15_percent():
    # Results, Figure 2a: "underestimates the capacitance by almost 15% at 150% strain"
    err = cap.model_errors(1.5, cap.predict(1.5, "empirical", **CASES["empirical"]), C0, PAPER)
    assert -0.16 <= err["isotropic"]["capacitance_error"] <= -0.13
    # "overestimating the strain by about 30%"
    assert 0.25 <= err["isotropic"]["strain_error"] <= 0.32


def test_incompressible_hyperelastic_underestimates_strain():
    # Results, Figure 2a: "the incompressible hyperelastic model with constant [ν] underestimates
    # the strain by about 30%". From the paper's reported ratios (ν_w(5 %) = 0.303, the
    # empirical model as the reference) Eq 5's right side gives −22.8 %; the paper's "about
    # 30 %" is read against its measured fit, which its rounded ratios do not reproduce
    # exactly. The bound (−32 % to −20 %) checks the direction and the size, not that digit.
    err = cap.model_errors(1.5, cap.predict(1.5, "empirical", **CASES["empirical"]), C0, PAPER)
    assert -0.32 <= err["hyperelastic-incompressible"]["strain_error"] <= -0.20
    assert err["hyperelastic-incompressible"]["capacitance_error"] > 0.15


def test_linear_elastic_overestimates_at_large_strain_and_agrees_at_small():
    # Results: "performs similarly to the other models up to about 30% strain" then overestimates
    e = np.array([0.1, 0.3, 1.5])
    lin = cap.predict(e, "linear-elastic", **CASES["linear-elastic"])
    emp = cap.predict(e, "empirical", **CASES["empirical"])
    assert abs(lin[1] / emp[1] - 1) < 0.05  # within 5 % at 30 % strain
    assert lin[2] > 1.5 * emp[2]


def test_gauge_factor_exceeds_one():
    # Results: "The Gauge factor is larger than 1 for all sensor variations"
    e = np.linspace(0.05, 1.5, 30)
    gf = cap.gauge_factor(e, cap.predict(e, "empirical", **CASES["empirical"]), C0)
    assert np.all(gf > 1)
    # an isotropic incompressible sensor cannot exceed 1
    assert_allclose(cap.gauge_factor(e, cap.isotropic(e, C0), C0), 1.0)


def test_one_half_turns_eq4_and_eq5_into_eq6():
    # Eq 6: "both the linear- and hyperelastic models reduce to C = C0(1 + ε)" for ν = 0.5
    e = np.linspace(0, 1.5, 16)
    iso = cap.isotropic(e, C0)
    assert_allclose(cap.linear_elastic(e, C0, 0.5, 0.5), iso, rtol=1e-14)
    assert_allclose(cap.hyperelastic(e, C0, 0.5, 0.5), iso, rtol=1e-14)
    assert_allclose(cap.hyperelastic_incompressible(e, C0, 0.5), iso, rtol=1e-14)
    assert_allclose(cap.empirical(e, C0, 0.5, 0.5), iso, rtol=1e-14)


def test_eq5_right_side_is_general_form_with_nu_t_one_minus_nu_w():
    e = np.linspace(0, 1.5, 16)
    assert_allclose(
        cap.hyperelastic_incompressible(e, C0, 0.3), cap.hyperelastic(e, C0, 0.3, 0.7), rtol=1e-14
    )


def test_empirical_incompressible_uses_k_minus_nu_w():
    e = np.linspace(0, 1.5, 16)
    nu_t = PoissonCurve((0.94 - 0.30, -0.06))
    assert_allclose(
        cap.empirical_incompressible(e, C0, PAPER_NU_W),
        cap.empirical(e, C0, PAPER_NU_W, nu_t),
        rtol=1e-14,
    )


def test_empirical_at_150_from_eq5_by_hand():
    # Eq 5 with ν_w(1.5) = 0.39, ν_t(1.5) = 0.56: C/C0 = 2.5^(1 - 0.39 + 0.56)
    assert_allclose(cap.empirical(1.5, 1.0, PAPER_NU_W, PAPER_NU_T), 2.5**1.17, rtol=1e-14)


def test_transition_area_conserves_extension_and_reduces_to_model():
    e = np.linspace(0, 1.5, 16)
    # no transition, or k = 1: the plain model
    plain = cap.predict(e, "empirical", **CASES["empirical"])
    assert_allclose(
        cap.transition_area(e, C0, 0.1, 0.0, "empirical", nu_w=PAPER_NU_W, nu_t=PAPER_NU_T), plain
    )
    assert_allclose(
        cap.transition_area(e, C0, 0.1, 0.01, "empirical", 1.0, nu_w=PAPER_NU_W, nu_t=PAPER_NU_T),
        plain,
    )
    # by hand for the isotropic model: each segment C ∝ its length, so C/C0 = 1 + ε for any k
    assert_allclose(cap.transition_area(e, C0, 0.025, 0.005, "isotropic"), cap.isotropic(e, C0))
    # 25 mm gauge, 2 x 5 mm transitions at k = 0.5: gauge strain = ε · 35/30
    k_case = cap.transition_area(1.5, 1.0, 0.025, 0.005, "hyperelastic", nu_w=0.3, nu_t=0.6)
    eg = 1.5 * 35 / 30
    by_hand = (25 * (1 + eg) ** 1.3 + 10 * (1 + 0.5 * eg) ** 1.3) / 35
    assert_allclose(k_case, by_hand, rtol=1e-13)


@pytest.mark.parametrize(
    "extra, name",
    [
        ({"transition_length": "5 mm"}, "transition_length"),
        ({"transition_factor": [0.5]}, "transition_factor"),
    ],
)
def test_a_transition_keyword_that_is_not_a_number_is_refused_by_name(extra, name):
    params = {"length": 0.025, "transition_length": 0.005, **extra}
    with pytest.raises(StretchcapError, match=f"{name} = .* is not a number"):
        cap.predict(0.5, "isotropic", c0=C0, **params)


# --- properties over every registered model ---------------------------------------------------

strains = st.floats(min_value=-0.5, max_value=1.55, allow_nan=False)


@pytest.mark.parametrize("case", sorted(CASES))
def test_c_of_zero_is_c0(case):
    assert cap.predict(
        0.0, _model(case), **{k: v for k, v in CASES[case].items()}
    ) == pytest.approx(C0, rel=1e-14)


@pytest.mark.parametrize("case", sorted(CASES))
@settings(max_examples=60, deadline=None)
@given(e=strains)
def test_inverse_round_trip(case, e):
    params = CASES[case]
    model = _model(case)
    rng = cap.invertible_range(model, **params)
    if not rng["strain_min"] < e < rng["strain_max"]:
        return
    c = cap.predict(e, model, **params)
    assert abs(cap.strain_from_capacitance(c, model, **params) - e) <= 1e-10


@pytest.mark.parametrize("case", sorted(CASES))
def test_monotone_where_valid_and_inverse_exact_on_a_dense_grid(case):
    params = CASES[case]
    model = _model(case)
    rng = cap.invertible_range(model, **params)
    e = np.linspace(max(-0.5, rng["strain_min"]), min(4.0, rng["strain_max"]), 200_001)[1:-1]
    c = cap.predict(e, model, **params)
    assert np.all(np.diff(c) > 0)
    back = cap.strain_from_capacitance(c, model, **params)
    assert np.max(np.abs(back - e)) <= 1e-10


@pytest.mark.parametrize("case", sorted(set(CASES) - {"laminate"}))
def test_strains_of_parameter_sets_match_one_inverse_each(case, monkeypatch):
    """The band's inversion over many parameter sets (issue 13 item 3: no table per set)
    gives the strains strain_from_capacitance gives set by set, NaN where it gives NaN: to
    1e-9 relative (1e-12 absolute near ε = 0, the inverse's own accuracy being 1e-10),
    whether the sets' tables are cached or not."""
    from stretchcap.capacitance import inverse

    params, model = CASES[case], _model(case)
    sets = []
    for k in range(4):
        s = {n: v * (1 + 0.01 * k) if isinstance(v, float) else v for n, v in params.items()}
        if isinstance(s.get("exponent"), list):
            s["exponent"] = [s["exponent"][0] + 0.01 * k, *s["exponent"][1:]]
        sets.append(s)
    rng = cap.invertible_range(model, **params)
    ratios = np.geomspace(rng["ratio_min"] / 1.2, rng["ratio_max"] * 1.2, 801)
    everywhere = np.r_[C0 * ratios, np.nan, 0.0]
    near_rest = C0 * np.array([0.97, 1.0, 1.2, 1.5])  # the branch found only as far as needed
    for c in (everywhere, near_rest):
        one_each = np.stack(
            [cap.strain_from_capacitance(c, model, errors="nan", **s) for s in sets]
        )
        assert np.isnan(one_each).any() == (c is everywhere)  # beyond the branch: NaN
        for cache in ({}, dict(inverse._BRANCHES)):  # not tabulated; tabulated
            monkeypatch.setattr(inverse, "_BRANCHES", cache)
            together = cap.strains_of_parameter_sets(c, model, sets)
            assert together.shape == (4, c.size)
            assert_allclose(together, one_each, rtol=1e-9, atol=1e-12)  # NaN where NaN


@pytest.mark.parametrize("case", sorted(CASES))
def test_type_in_is_type_out(case):
    params, model = CASES[case], _model(case)
    s = pd.Series([0.1, 0.5, 1.2], index=[3, 4, 5], name="strain")
    out = cap.predict(s, model, **params)
    assert isinstance(out, pd.Series) and list(out.index) == [3, 4, 5]
    assert isinstance(cap.predict(0.5, model, **params), float)
    assert isinstance(cap.predict(np.array([0.5]), model, **params), np.ndarray)
    back = cap.strain_from_capacitance(out, model, **params)
    assert isinstance(back, pd.Series) and list(back.index) == [3, 4, 5]
    assert isinstance(cap.strain_from_capacitance(float(out.iloc[0]), model, **params), float)


# --- where a model cannot be inverted ----------------------------------------------------------


def test_eq4_pole_is_refused_in_both_directions():
    params = {"c0": C0, "nu_w": 0.3, "nu_t": 0.625}  # pole at ε = 1.6
    with pytest.raises(ModelDomainError, match="1.6"):
        cap.predict(1.6, "linear-elastic", **params)
    with pytest.raises(ModelDomainError, match="domain"):
        cap.predict([1.0, 1.7], "linear-elastic", **params)
    assert cap.invertible_range("linear-elastic", **params)["strain_max"] == pytest.approx(
        1.6, rel=1e-6
    )


def test_non_monotonic_range_gives_nan_or_error_never_a_wrong_number():
    # ν_w = 0.5 + 0.3 ε with ν_t = 0.5: n(ε) = 1 - 0.3 ε, C(ε) peaks and falls
    params = {"c0": C0, "nu_w": [0.5, 0.3], "nu_t": 0.5}
    rng = cap.invertible_range("empirical", **params)
    c_max = rng["ratio_max"] * C0
    assert np.isnan(cap.strain_from_capacitance(1.01 * c_max, "empirical", errors="nan", **params))
    with pytest.raises(ModelDomainError, match="monotone"):
        cap.strain_from_capacitance(1.01 * c_max, "empirical", **params)
    # below the peak the answer is on the rising branch
    e = cap.strain_from_capacitance(0.99 * c_max, "empirical", **params)
    assert e < rng["strain_max"]
    assert cap.predict(e, "empirical", **params) == pytest.approx(0.99 * c_max, rel=1e-12)


def test_nan_capacitance():
    out = cap.strain_from_capacitance(np.array([np.nan, C0]), "isotropic", errors="nan", c0=C0)
    assert np.isnan(out[0]) and out[1] == 0
    with pytest.raises(StretchcapError, match="capacitance"):
        cap.strain_from_capacitance(np.array([np.nan, C0]), "isotropic", c0=C0)


# --- bad input ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"strain": -1.0}, "strain"),
        ({"strain": np.nan}, "strain"),
        ({"c0": 0.0}, "c0"),
        ({"c0": -1e-12}, "c0"),
        ({"model": "bogus"}, "invalid model selection 'bogus'; valid names: isotropic"),
        ({"model": "hyperelastic", "nu_w": [0.3, 0.06]}, "nu_w.*constant"),
        ({"model": "linear-elastic", "nu_w": 0.7}, "outside the domain"),  # width vanishes at 1/0.7
    ],
)
def test_bad_input_names_parameter_and_value(kwargs, match):
    args = {"strain": 1.5, "model": "linear-elastic", "c0": C0, "nu_w": 0.3, "nu_t": 0.6}
    args.update(kwargs)
    if args["model"] == "hyperelastic":
        args["nu_t"] = 0.6
    strain = args.pop("strain")
    model = args.pop("model")
    with pytest.raises(StretchcapError, match=match):
        cap.predict(strain, model, **args)


def test_predict_accepts_a_callable():
    assert cap.predict(0.5, lambda e, k: k * e, k=2.0) == 1.0


def test_local_gauge_factor_matches_finite_difference():
    e = np.array([0.0, 0.5, 1.4])
    h = 1e-6
    fd = (
        cap.predict(e + h, "empirical", **CASES["empirical"])
        - cap.predict(e - h, "empirical", **CASES["empirical"])
    ) / (2 * h * C0)
    assert_allclose(cap.local_gauge_factor(e, "empirical", **CASES["empirical"]), fd, rtol=1e-7)


def test_laminate_model_is_the_stack_solution():
    stack = standard_stack()
    e = np.array([0.0, 0.5, 1.5])
    assert_allclose(
        cap.predict(e, "laminate", c0=C0, stack=stack),
        C0 * solve(stack, e).capacitance_ratio,
        rtol=1e-14,
    )


# --- the registry: declared parameters, one public way in ---------------------------------------


@pytest.mark.parametrize("name", sorted(cap.MODELS))
def test_parameter_table_matches_the_model_function(name):
    # register_model checks this at import; here the table is also what predict() refuses by
    import inspect

    spec = cap.MODELS[name]
    signature = list(inspect.signature(spec.function).parameters.values())[2:]
    assert [p.name for p in signature] == list(spec.parameter_names)
    for p, row in zip(signature, spec.parameters, strict=True):
        assert row.required == (p.default is inspect.Parameter.empty)
        assert row.required or row.default == p.default
        assert row.unit and row.description and row.kind in ("constant", "curve", "stack")


def test_predict_names_a_missing_or_unknown_parameter():
    with pytest.raises(StretchcapError, match="'linear-elastic' needs nu_t"):
        cap.predict(0.5, "linear-elastic", c0=C0, nu_w=0.3)
    with pytest.raises(StretchcapError, match="no parameter 'nu_t'.*nu_w, incompressible_sum"):
        cap.predict(0.5, "empirical-incompressible", c0=C0, nu_w=0.3, nu_t=0.6)


def _power(strain, c0, n, k=0.0):
    return c0 * (1 + strain) ** (n + k * strain)


_POWER_TABLE = (
    cap.ModelParameter("n", "-", "exponent of (1 + ε) at rest"),
    cap.ModelParameter("k", "-", "slope of the exponent", default=0.0),
)


@pytest.fixture
def power_model():
    spec = cap.register_model("test-power", _power, _POWER_TABLE, equation="ours")
    try:
        yield spec
    finally:
        cap.MODELS.pop("test-power")


def test_a_registered_model_is_predicted_and_inverted(power_model):
    assert cap.MODELS["test-power"] is power_model
    e = np.linspace(-0.3, 2.0, 24)
    c = cap.predict(e, "test-power", c0=C0, n=1.3, k=0.02)
    assert_allclose(c, _power(e, C0, 1.3, 0.02), rtol=1e-15)
    # the inverse of a function-only model: numerical derivative, same exactness
    assert (
        np.max(np.abs(cap.strain_from_capacitance(c, "test-power", c0=C0, n=1.3, k=0.02) - e))
        <= 1e-10
    )
    # same closed form as the built-in constant-exponent model, to rounding (1e-13)
    assert_allclose(
        c, cap.predict(e, "effective-exponent", c0=C0, exponent=[1.3, 0.02]), rtol=1e-13
    )
    tc = cap.transition_area(1.0, C0, 0.025, 0.005, "test-power", n=1.3)
    assert tc == pytest.approx(
        cap.transition_area(1.0, C0, 0.025, 0.005, "hyperelastic", nu_w=0.0, nu_t=0.3), rel=1e-13
    )
    with pytest.raises(StretchcapError, match="'test-power' needs n"):
        cap.predict(0.5, "test-power", c0=C0)


def test_register_model_refuses_an_existing_name(power_model):
    with pytest.raises(StretchcapError, match="'test-power' is already registered"):
        cap.register_model("test-power", _power, _POWER_TABLE)
    with pytest.raises(ValueError, match="'empirical' is already registered"):
        cap.register_model("empirical", _power, _POWER_TABLE)
    assert cap.MODELS["empirical"].function is cap.empirical


@pytest.mark.parametrize(
    "table, match",
    [
        (_POWER_TABLE[:1], r"takes \(n, k=0.0\) after strain, c0.*declares \(n\)"),
        ((_POWER_TABLE[0], cap.ModelParameter("k", "-", "slope", default=1.0)), "k=1.0"),
        ((cap.ModelParameter("c0", "F", "at rest"),), "'c0' is reserved"),
        ((_POWER_TABLE[0], _POWER_TABLE[0]), "parameter 'n' twice"),
    ],
)
def test_register_model_refuses_a_table_that_does_not_match(table, match):
    with pytest.raises(StretchcapError, match=match):
        cap.register_model("test-bad", _power, table)
    assert "test-bad" not in cap.MODELS


def test_import_is_light():
    # a script that only predicts starts fast: no pandas, SciPy, OpenCV or matplotlib
    import subprocess
    import sys

    heavy = ("pandas", "scipy", "cv2", "matplotlib")
    code = (
        "import sys, stretchcap.capacitance; "
        f"print(','.join(m for m in {heavy!r} if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == ""
