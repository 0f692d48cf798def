"""stretchcap.io.analysis_table: the keys of ``[analysis]``, their checks and defaults."""

from __future__ import annotations

import dataclasses

import pytest

from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io.analysis_table import (
    ANALYSIS_KEYS,
    analysis_value,
    read_analysis_table,
    roi_centre,
)
from stretchcap.pipeline import AnalysisSettings


def test_every_key_is_a_setting_with_its_default():
    fields = {f.name: f.default for f in dataclasses.fields(AnalysisSettings)}
    assert list(fields) == list(ANALYSIS_KEYS)  # the same keys, in the same order
    for key, setting in ANALYSIS_KEYS.items():
        default = fields[key]
        expected = list(default) if isinstance(default, tuple) else default
        assert setting.default == expected, key
        assert setting.unit and setting.help, key
    assert ANALYSIS_KEYS["fit_range"].default == [0.0, 1.0]  # the paper's 0–100 %
    assert ANALYSIS_KEYS["width_roi_mm"].default == 40.0  # the paper's 40–45 mm, we take 40
    assert ANALYSIS_KEYS["lcr_frequency_hz"].default == 400.0  # the paper's E4980A at 400 Hz
    assert ANALYSIS_KEYS["nonlinearity_sigma"].default == paper.NONLINEARITY_SIGMA


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("fit_range", [0, 1.2], (0.0, 1.2)),
        ("fit_range", "auto", "auto"),
        ("cycle", "settled", "settled"),
        ("cycle", 2, 2),
        ("bootstrap", 0, 0),
        ("width_roi_centre_mm", -3, -3.0),
        ("incompressible_sum", None, None),
        ("rc_correction", False, False),
    ],
)
def test_values_normalised(key, value, expected):
    got = analysis_value(key, value)
    assert got == expected and type(got) is type(expected)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("fit_range", [1.0, 0.5], r"fit_range = \[1.0, 0.5\]: need 0 <= low < high"),
        ("fit_range", "full", r'fit_range = "full": expected \[low, high\]'),
        ("fit_range", [0, 1, 2], r"expected \[low, high\]"),
        ("constant_nu_strain", 0, "constant_nu_strain = 0: must be > 0"),
        ("width_roi_mm", "40", 'width_roi_mm = "40": expected a number'),
        ("width_roi_centre_mm", float("inf"), "must be finite"),
        ("bootstrap", 2.5, "bootstrap = 2.5: expected an integer"),
        ("bootstrap", -1, "must be between 0 and 100000"),
        ("seed", -2, "seed = -2: must be >= 0"),
        ("lcr_frequency_hz", True, "expected a number"),
        ("cycle", -1, "cycle numbers start at 0"),
        ("transition_factor", 1.5, r"must be in \(0, 1\]"),
        ("rc_correction", 1, "expected true or false"),
    ],
)
def test_bad_values_named(key, value, match):
    with pytest.raises(StretchcapError, match=match):
        analysis_value(key, value)


def test_unknown_key_lists_the_known_ones():
    with pytest.raises(StretchcapError, match="unknown setting 'fitrange' .known: fit_range, "):
        analysis_value("fitrange", [0, 1])
    with pytest.raises(InputFileError) as exc:
        read_analysis_table({"bootstrap": 10, "boostrap": 5}, "x.toml", lambda key: 7)
    message = str(exc.value)
    assert message.startswith("x.toml, line 7: unknown key(s) analysis.boostrap (allowed: ")
    assert all(key in message for key in ANALYSIS_KEYS)


def test_table_keeps_only_what_it_sets():
    got = read_analysis_table({"fit_range": [0, 0.8], "seed": 3}, "x.toml", lambda key: None)
    assert got == {"fit_range": (0.0, 0.8), "seed": 3}
    with pytest.raises(InputFileError, match="expected a table"):
        read_analysis_table([1], "x.toml", lambda key: None)


def test_docs_list_every_key_of_every_table():
    """docs/manifest.md's tables name every key the loader accepts (issue 11: defaults that
    applied silently were undocumented)."""
    from pathlib import Path

    from stretchcap.io import manifest

    text = (Path(__file__).resolve().parents[1] / "docs" / "manifest.md").read_text("utf-8")
    rows = [ln for ln in text.splitlines() if ln.startswith("|")]
    documented = " ".join(rows)
    top = [k for k, (kind, _, _) in manifest._TOP.items() if kind not in (dict, list)]
    tables = (
        top,
        manifest._CAMERA,
        manifest._DESIGN,
        manifest._PREDICTION,
        manifest._SAMPLE,
        ANALYSIS_KEYS,
    )  # fmt: skip (the sub-tables have sections of their own)
    missing = [key for table in tables for key in table if f"`{key}`" not in documented]
    assert not missing
    analysis_rows = [ln for ln in rows if ln.startswith("| `")]
    for key in ANALYSIS_KEYS:  # one row each in the [analysis] table
        assert sum(ln.startswith(f"| `{key}` |") for ln in analysis_rows) == 1, key


def test_roi_centre_one_check_for_both_views():
    """The window's centre: ``width_roi_centre_mm``'s check for a width view; a thickness view
    takes 0 only (its tracker follows the material), in the same ``key = value: why`` form."""
    assert roi_centre("width", -5) == -5.0 and roi_centre("thickness", 0) == 0.0
    with pytest.raises(StretchcapError, match="width_roi_centre_mm = nan: must be finite"):
        roi_centre("width", float("nan"))
    with pytest.raises(StretchcapError, match="width_roi_centre_mm = 1.5: width only"):
        roi_centre("thickness", 1.5)
