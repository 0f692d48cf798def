"""stretchcap._output: the JSON values every file and --format json output is made of."""

import json
import math

import numpy as np

from stretchcap._output import JSON_DIGITS, json_float, jsonable


def test_floats_are_written_to_12_significant_digits_with_a_short_repr():
    noisy = 0.1 * 3 - 0.25  # 0.050000000000000044: the arithmetic's noise past 16 digits
    assert json.dumps(jsonable({"x": noisy})) == '{"x": 0.05}'
    assert json.dumps(jsonable([np.float64(1) / 3])) == "[0.333333333333]"
    assert JSON_DIGITS == 12


def test_rounding_stays_within_the_written_precision_and_is_idempotent():
    rng = np.random.default_rng(0)
    values = rng.lognormal(0.0, 20.0, 2000) * rng.choice([-1, 1], 2000)
    for v in values:
        r = json_float(float(v))
        assert math.isclose(r, v, rel_tol=0.5 * 10.0 ** (1 - JSON_DIGITS))
        assert json_float(r) == r  # reading back and writing again changes nothing
        assert float(repr(r)) == r


def test_non_finite_numbers_become_null_and_other_values_pass():
    obj = {"nan": float("nan"), "inf": np.inf, 1: np.int64(3), "flag": True, "s": "a"}
    assert jsonable(obj) == {"nan": None, "inf": None, "1": 3, "flag": True, "s": "a"}
    assert isinstance(jsonable(np.int64(3)), int) and jsonable(True) is True
