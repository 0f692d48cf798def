"""stretchcap._output: the JSON values every file and --format json output is made of."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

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


# --- the atomic writer's errors (issue 24): the file as given, never a temporary name ---


def test_a_missing_folder_is_named_and_nothing_is_left(tmp_path, monkeypatch):
    from stretchcap._output import OutputWriteError, write_text_atomic

    monkeypatch.chdir(tmp_path)
    with pytest.raises(OutputWriteError) as info:
        write_text_atomic("cal/sub/../../x.json", "{}\n")
    assert str(info.value) == "cannot write cal/sub/../../x.json: folder cal does not exist"
    assert isinstance(info.value, OSError) and list(tmp_path.iterdir()) == []
    (tmp_path / "cal").mkdir()
    with pytest.raises(OutputWriteError, match="folder cal/sub does not exist"):
        write_text_atomic("cal/sub/../../x.json", "{}\n")
    write_text_atomic("cal/x.json", "{}\n")
    assert sorted(p.name for p in (tmp_path / "cal").iterdir()) == ["x.json"]


def test_a_write_that_fails_names_the_file_not_the_temporary_one(tmp_path):
    from stretchcap._output import OutputWriteError, write_text_atomic

    (tmp_path / "d").mkdir()  # the target is a folder: the rename fails
    with pytest.raises(OutputWriteError) as info:
        write_text_atomic(tmp_path / "d", "{}\n")
    assert str(info.value).startswith(f"cannot write {tmp_path / 'd'}: ")
    assert ".tmp" not in str(info.value) and [p.name for p in tmp_path.iterdir()] == ["d"]


def test_calibrate_names_a_missing_output_folder(capsys, tmp_path, monkeypatch):
    from stretchcap.cli import main

    monkeypatch.chdir(tmp_path)  # relative paths: the line's length is not tmp_path's
    Path("ok.csv").write_text("strain,capacitance_pf\n0,50\n0.5,75\n1,100\n1.5,125\n")
    out = Path("sub") / "m.json"
    assert main(["calibrate", "ok.csv", "--bootstrap", "0", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"stretchcap: error: cannot write {out}: folder sub does not exist\n"
