"""stretchcap.pipeline.results: the typed decisions and the SI records."""

import numpy as np
import pandas as pd
import pytest

from stretchcap import paper
from stretchcap.pipeline.results import (
    AnalysisSettings,
    DesignRole,
    RatioSource,
    SampleResult,
    SourceKind,
)


@pytest.mark.parametrize(
    ("source", "value", "text", "measured"),
    [
        (RatioSource.measured(), "measured", "measured", True),
        (RatioSource.complement("nu_w", 0.94), "complement",
         "measured (ν_w = 0.94 − ν_t: no width view)", True),
        (RatioSource.complement("nu_t", 0.9), "complement",
         "measured (ν_t = 0.9 − ν_w: no thickness view)", True),
        (RatioSource.from_design("standard"), "from:standard", "from standard", False),
    ],
)  # fmt: skip
def test_ratio_source_value_and_text(source, value, text, measured):
    # the texts are those the CLI printed before the source was typed (issue 9)
    assert source.value == value
    assert source.text == text
    assert source.is_measured is measured


def test_decision_values_are_stable_strings():
    assert [str(k) for k in SourceKind] == ["measured", "complement", "from"]
    assert [str(r) for r in DesignRole] == ["measured", "predicted", "reference"]
    with pytest.raises(ValueError, match="derived"):
        RatioSource.complement("width", 0.94)


def test_settings_regions_in_metres():
    s = AnalysisSettings()
    assert s.width_roi == pytest.approx(paper.WIDTH_ROI, rel=1e-12)
    assert s.thickness_roi == pytest.approx(paper.THICKNESS_ROI, rel=1e-12)


def test_sample_arrays_are_si_and_finite_nu_only():
    frames = pd.DataFrame({"frame": ["a", "b"], "strain": [0.0, 0.5], "dimension_m": [1e-2, 9e-3],
                           "nu_hencky": [np.nan, 0.3], "nu_cauchy": [np.nan, 0.2], "flags": ""})  # fmt: skip
    cap = pd.DataFrame({"time_s": [0.0, 1.0], "strain": [0.0, 0.5], "c_raw_f": [5e-11, 6e-11],
                        "c_active_f": [4e-11, 5e-11]})  # fmt: skip
    r = SampleResult("s-1", "standard", "width", frames, cap)
    assert r.ok
    np.testing.assert_array_equal(r.arrays["capacitance"], [[0.0, 0.5], [4e-11, 5e-11]])
    np.testing.assert_array_equal(r.arrays["nu_hencky"], [[0.5], [0.3]])


def test_settings_layered_checked_and_resolved():
    table = {"bootstrap": 5, "fit_range": [0, 0.5]}
    got = AnalysisSettings.layered(table, {"bootstrap": 7, "seed": None})
    assert (got.bootstrap, got.fit_range, got.seed) == (7, (0.0, 0.5), paper.SEED)
    assert AnalysisSettings.resolve(table) == AnalysisSettings(bootstrap=5, fit_range=(0, 0.5))
    given = AnalysisSettings(cycle=1)
    assert AnalysisSettings.resolve(table, given) is given  # used as it is, the table ignored
    with pytest.raises(ValueError, match="width_roi_mm = -1.0: must be > 0"):
        AnalysisSettings(width_roi_mm=-1.0)
    with pytest.raises(ValueError, match="unknown setting 'boot'"):
        AnalysisSettings.layered({"boot": 1})
    auto = AnalysisSettings(fit_range="auto")
    assert auto.auto_fit_range and not AnalysisSettings().auto_fit_range
    with pytest.raises(ValueError, match="found per design"):
        _ = auto.fit_bounds
    assert AnalysisSettings().fit_bounds == paper.FIT_RANGE
