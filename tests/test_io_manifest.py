"""Tests of the campaign manifest loader against the schema in docs/manifest.md."""

from __future__ import annotations

from pathlib import Path

import pytest
from numpy.testing import assert_allclose

from stretchcap.errors import InputFileError
from stretchcap.io import parse_manifest, read_manifest
from stretchcap.io.manifest import Campaign, Design, Sample

# the example of docs/manifest.md, with a second, frame-less sample
MANIFEST = """\
schema_version = 1
name = "paper campaign (virtual)"

[camera]
px_per_mm = 12.0

[designs.standard]
length_mm = 100.0
width_mm = 10.0
thickness_mm = 0.60
electrode_thickness_mm = 0.20
eps_r = 3.39
tab_length_mm = 15.0
transition_length_mm = 5.0
measure_poisson = true

[[samples]]
id = "standard-1"
design = "standard"
view = "width"
l0_mm = 110.0
tensile = "standard-1/tensile.csv"
lcr = "standard-1/lcr.csv"
frames = "standard-1/frames"
frame_times = "standard-1/frame_times.csv"
px_per_mm = 11.5
clock_offset_s = 12.5

[[samples]]
id = "standard-2"
design = "standard"
view = "thickness"
l0_mm = 111.0
tensile = "standard-2/tensile.csv"
lcr = "standard-2/lcr.csv"
"""


def _campaign(root: Path, text: str = MANIFEST, make_files: bool = True) -> Path:
    if make_files:
        for sample in ("standard-1", "standard-2"):
            (root / sample).mkdir(exist_ok=True)
            for name in ("tensile.csv", "lcr.csv", "frame_times.csv"):
                (root / sample / name).write_text("x\n")
        (root / "standard-1" / "frames").mkdir(exist_ok=True)
    (root / "experiment.toml").write_text(text)
    return root / "experiment.toml"


def test_docs_example(tmp_path):
    campaign, md = read_manifest(_campaign(tmp_path))
    assert isinstance(campaign, Campaign) and md["schema_version"] == 1
    assert campaign.root == tmp_path.resolve() and campaign.camera_px_per_mm == 12.0
    d = campaign.designs["standard"]
    assert isinstance(d, Design)
    assert_allclose(
        [d.length, d.width, d.thickness, d.electrode_thickness, d.tab_length, d.transition_length],
        [0.1, 0.01, 0.6e-3, 0.2e-3, 0.015, 0.005],
    )
    s1, s2 = campaign.samples
    assert isinstance(s1, Sample) and s1.view == "width" and s1.clock_offset_s == 12.5
    assert_allclose(s1.l0, 0.110)
    assert s1.px_per_mm == 11.5 and s2.px_per_mm == 12.0  # sample override, else camera
    assert s1.tensile == (tmp_path / "standard-1" / "tensile.csv").resolve()
    assert s2.frames is None and s2.clock_offset_s is None
    assert campaign.samples_of("standard") == [s1, s2]
    same, _ = read_manifest(tmp_path)  # the folder works too
    assert same == campaign


def test_defaults_for_optional_design_fields(tmp_path):
    text = MANIFEST.replace("electrode_thickness_mm = 0.20\n", "").replace(
        "measure_poisson = true\n", ""
    )
    campaign, _ = read_manifest(_campaign(tmp_path, text))
    assert_allclose(campaign.designs["standard"].electrode_thickness, 0.2e-3)
    assert campaign.designs["standard"].measure_poisson is True


def test_every_missing_file_named_at_once(tmp_path):
    path = _campaign(tmp_path, make_files=False)
    with pytest.raises(InputFileError) as exc:
        read_manifest(path)
    msg = str(exc.value)
    assert "6 missing file(s)" in msg
    for part in (
        "standard-1.tensile: standard-1/tensile.csv",
        "standard-1.frames: standard-1/frames",
        "standard-2.lcr: standard-2/lcr.csv",
    ):
        assert part in msg
    campaign, _ = parse_manifest(MANIFEST, root=tmp_path, check_files=False)
    assert len(campaign.samples) == 2


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (
            'view = "width"',
            'view = "side"',
            r"samples\[0\]\.view = 'side': expected 'width' or 'thickness'",
        ),
        (
            'design = "standard"\nview = "thickness"',
            'design = "nope"\nview = "thickness"',
            r"samples\[1\]\.design = 'nope': no such design",
        ),
        ("l0_mm = 111.0", "l0_mm = -1.0", r"samples\[1\]\.l0_mm = -1.0: must be > 0"),
        ("width_mm = 10.0", "width_mm = 0", r"designs\.standard\.width_mm = 0.0: must be > 0"),
        ("eps_r = 3.39", 'eps_r = "high"', r"designs\.standard\.eps_r = 'high': expected float"),
        ("l0_mm = 110.0", "l0_mm = 110.0\nl0_mn = 3", r"unknown key\(s\) samples\[0\]\.l0_mn"),
        ("px_per_mm = 12.0", "px_per_mm = 12.0\nfocus = 1", r"unknown key\(s\) camera\.focus"),
        ("eps_r = 3.39\n", "", r"missing field\(s\) designs\.standard\.eps_r"),
        ('lcr = "standard-2/lcr.csv"\n', "", r"missing field\(s\) samples\[1\]\.lcr"),
        ("schema_version = 1", "schema_version = 2", "schema_version 2 not supported"),
        ('id = "standard-2"', 'id = "standard-1"', r"duplicate id\(s\) standard-1"),
        ('frames = "standard-1/frames"\n', "", r"samples\[0\]\.frame_times: given without frames"),
        ("measure_poisson = true", "measure_poisson = 1", r"measure_poisson = 1: expected bool"),
    ],
)
def test_validation(tmp_path, old, new, match):
    assert old in MANIFEST
    with pytest.raises(InputFileError, match=match):
        read_manifest(_campaign(tmp_path, MANIFEST.replace(old, new, 1)))


def test_unknown_key_line_named(tmp_path):
    text = MANIFEST.replace("eps_r = 3.39", "eps_r = 3.39\nepsr = 3.0")
    with pytest.raises(InputFileError) as exc:
        read_manifest(_campaign(tmp_path, text))
    assert exc.value.line == 13


def test_toml_syntax_error_has_line(tmp_path):
    with pytest.raises(InputFileError, match="TOML syntax") as exc:
        read_manifest(_campaign(tmp_path, MANIFEST.replace("name = ", "name == ")))
    assert exc.value.line == 2


@pytest.mark.parametrize(("key", "line"), [("l0_mm = 111.0", 33), ("schema_version = 1", 1)])
def test_an_integer_of_5000_digits_names_its_key_and_line(tmp_path, key, line):
    name = key.split(" =")[0]
    text = MANIFEST.replace(key, f"{name} = {'9' * 5000}", 1)
    with pytest.raises(InputFileError, match=f"{name} = an integer of more than") as exc:
        read_manifest(_campaign(tmp_path, text))
    assert exc.value.line == line and "sys.set_int_max_str_digits" not in str(exc.value)


def test_a_fifo_as_a_sample_file_is_not_a_regular_file_not_missing(tmp_path):
    import os

    path = _campaign(tmp_path)
    lcr = tmp_path / "standard-2" / "lcr.csv"
    lcr.unlink()
    os.mkfifo(lcr)
    with pytest.raises(InputFileError, match=r"standard-2\.lcr: standard-2/lcr\.csv is not a "
                       r"regular file \(a FIFO\)") as exc:  # fmt: skip
        read_manifest(path)
    assert "missing" not in str(exc.value)


def test_missing_manifest(tmp_path):
    with pytest.raises(InputFileError, match="experiment.toml: cannot read"):
        read_manifest(tmp_path)


def test_view_is_needed_only_with_frames(tmp_path):
    # a prediction-only sample (capacitance alone) has no view; one with frames must say it
    base = """
schema_version = 1
name = "prediction only"

[designs.d]
length_mm = 100.0
width_mm = 10.0
thickness_mm = 0.6
eps_r = 3.0

[[samples]]
id = "s1"
design = "d"
l0_mm = 110.0
tensile = "t.csv"
lcr = "l.csv"
"""
    campaign, _ = parse_manifest(base, root=tmp_path, check_files=False)
    assert campaign.samples[0].view is None
    with pytest.raises(InputFileError, match="view: needed with frames"):
        parse_manifest(
            base + 'frames = "f"\nframe_times = "f.csv"\n', root=tmp_path, check_files=False
        )


# ---------------------------------------------------------------------------------------------
# [analysis]: the settings a lab can set (stretchcap.io.analysis_table)

ANALYSIS = """
[analysis]
fit_range = "auto"
nonlinearity_sigma = 4
width_roi_mm = 30.0
width_roi_centre_mm = -5
bootstrap = 50
cycle = 1
"""


def test_analysis_table_read_as_plain_values(tmp_path):
    campaign, _ = read_manifest(_campaign(tmp_path, MANIFEST + ANALYSIS))
    assert campaign.analysis == {
        "fit_range": "auto",
        "nonlinearity_sigma": 4.0,
        "width_roi_mm": 30.0,
        "width_roi_centre_mm": -5.0,
        "bootstrap": 50,
        "cycle": 1,
    }
    campaign, _ = read_manifest(_campaign(tmp_path, MANIFEST))
    assert campaign.analysis == {}  # no table: nothing set, the defaults apply later
    text = MANIFEST + "\n[analysis]\nfit_range = [0.0, 0.8]\n"
    assert read_manifest(_campaign(tmp_path, text))[0].analysis == {"fit_range": (0.0, 0.8)}


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("bootstrap = 50", "boostrap = 50", r"unknown key\(s\) analysis\.boostrap \(allowed: "
         r"fit_range, nonlinearity_sigma, constant_nu_strain, "),
        ('fit_range = "auto"', "fit_range = [0.5, 0.2]",
         r"analysis\.fit_range = \[0\.5, 0\.2\]: need 0 <= low < high"),
        ('fit_range = "auto"', 'fit_range = "0:1"', r'analysis\.fit_range = "0:1": expected'),
        ("bootstrap = 50", "bootstrap = -3", r"analysis\.bootstrap = -3: must be between 0"),
        ("width_roi_mm = 30.0", 'width_roi_mm = "30"',
         r'analysis\.width_roi_mm = "30": expected a number'),
        ("cycle = 1", 'cycle = "last"', r'analysis\.cycle = "last": expected "settled" or'),
    ],
)  # fmt: skip
def test_analysis_table_errors_name_file_line_key_and_value(tmp_path, old, new, match):
    text = MANIFEST + ANALYSIS.replace(old, new)
    with pytest.raises(InputFileError, match=match) as exc:
        read_manifest(_campaign(tmp_path, text))
    assert exc.value.path.endswith("experiment.toml")
    assert exc.value.line == text.splitlines().index(new) + 1


def test_analysis_key_line_is_found_in_its_table(tmp_path):
    # a sample key of the same name earlier in the file does not take the line
    text = MANIFEST + "\n[analysis]\nseed = -1\n"
    with pytest.raises(InputFileError, match="analysis.seed = -1") as exc:
        read_manifest(_campaign(tmp_path, text.replace("clock_offset_s = 12.5", "seed = 1")))
    assert exc.value.line == len(text.splitlines())


# --- frame times from the frames' names (issue 25, item 2) ----------------------------------

NO_TIME_FILE = MANIFEST.replace('frame_times = "standard-1/frame_times.csv"\n', "")


def test_frames_without_a_time_file_take_the_default_pattern_or_the_cameras(tmp_path):
    campaign, _ = read_manifest(_campaign(tmp_path, NO_TIME_FILE))
    first = campaign.samples[0]
    assert first.frames is not None and first.frame_times is None
    assert first.frame_time_pattern is None  # the default, paper.FRAME_TIME_PATTERN
    text = NO_TIME_FILE.replace("[camera]\n", '[camera]\nframe_time_pattern = "t(?P<t>\\\\d+)"\n')
    campaign, _ = read_manifest(_campaign(tmp_path, text))
    assert campaign.samples[0].frame_time_pattern == r"t(?P<t>\d+)"  # inherited, as px_per_mm
    own = text.replace("clock_offset_s = 12.5", "clock_offset_s = 12.5\nframe_time_pattern = 'x'")
    with pytest.raises(
        InputFileError, match=r"samples\[0\]\.frame_time_pattern = 'x': needs"
    ) as exc:
        read_manifest(_campaign(tmp_path, own))
    assert exc.value.line == own.splitlines().index("frame_time_pattern = 'x'") + 1
    own = own.replace("frame_time_pattern = 'x'", "frame_time_pattern = '(?P<t>\\d+)ms'")
    assert read_manifest(_campaign(tmp_path, own))[0].samples[0].frame_time_pattern == (
        r"(?P<t>\d+)ms"  # the sample's own wins over [camera]'s
    )


@pytest.mark.parametrize(
    ("pattern", "where", "why"),
    [
        ("(?P<t>[0-9", "camera.frame_time_pattern", "not a regular expression"),
        ("(?P<time>\\\\d+)s", "camera.frame_time_pattern", "needs a group named t"),
    ],
)
def test_a_bad_frame_time_pattern_names_the_key_its_line_and_what_to_set(tmp_path, pattern,
                                                                         where, why):  # fmt: skip
    text = NO_TIME_FILE.replace("[camera]\n", f'[camera]\nframe_time_pattern = "{pattern}"\n')
    with pytest.raises(InputFileError, match=where) as exc:
        read_manifest(_campaign(tmp_path, text))
    assert why in str(exc.value) and "(?P<t>" in str(exc.value)  # the form to set
    assert exc.value.line == 5


def test_a_camera_table_may_hold_only_the_pattern(tmp_path):
    text = NO_TIME_FILE.replace("px_per_mm = 12.0\n", 'frame_time_pattern = "(?P<t>\\\\d+)s"\n', 1)
    campaign, _ = read_manifest(_campaign(tmp_path, text))
    assert campaign.camera_px_per_mm is None and campaign.samples[0].px_per_mm == 11.5


def test_a_prediction_file_outside_the_campaign_is_refused_unless_allowed(tmp_path):
    # the containment rule of the sample paths: '../../etc/passwd' is never opened
    outside = tmp_path / "elsewhere.json"
    outside.write_text("[]")
    root = tmp_path / "campaign"
    root.mkdir()
    text = MANIFEST.replace(
        "measure_poisson = true", 'measure_poisson = true\nprediction_file = "../elsewhere.json"'
    )
    with pytest.raises(InputFileError, match=r"designs\.standard\.prediction_file: .* outside"):
        parse_manifest(text, root=root, check_files=False)
    # allowed, it is read (and here refused for what it holds, not where it is)
    with pytest.raises(InputFileError, match="not a JSON object"):
        parse_manifest(text, root=root, check_files=False, allow_outside=True)
