"""Issue 10, items 6, 7 and 9 on the reader side: limits, paths that stay inside, versions
and truncation. Every bad input must give one clear :class:`StretchcapError` (naming the
file or key), never a traceback, a hang or a silent wrong answer."""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stretchcap import paper
from stretchcap.errors import InputFileError, StretchcapError
from stretchcap.io import parse_bluehill, parse_e4980, read_manifest, read_model_file, read_results
from stretchcap.io._common import drop_truncated_row, quote
from stretchcap.io._json import _json_depth
from stretchcap.io.frames import parse_frame_times, read_gray, read_image
from stretchcap.io.model_file import SCHEMA_VERSION, from_file_dict
from stretchcap.io.results_file import RESULTS_SCHEMA_VERSION
from stretchcap.laminate import Stack
from stretchcap.pipeline import SCHEMA_VERSION as PIPELINE_SCHEMA_VERSION
from stretchcap.virtual_lab import simulate_campaign

# --- item 9: truncation and versions -----------------------------------------------------


def test_truncated_number_dropped():
    body = b"1.0000,2.00000000000\n21.316000000,1.00000000000\n21.316,1"
    out, n = drop_truncated_row(body)
    assert n == 1 and out.endswith(b"1.00000000000\n")


def test_complete_row_without_newline_kept():
    # the real zh-qiu Bluehill file ends so: short zeros mid-row, the last field full width
    body = b"2457.874,0.00366,19.5\n2457.916,0,19.5"
    assert drop_truncated_row(body) == (body, 0)


def test_bluehill_truncated_last_row_counted():
    text = "Time,Extension,Load\n(s),(mm),(N)\n" + "".join(
        f"{i * 0.02:.5f},{i * 0.01:.5f},{1 + i * 0.001:.5f}\n" for i in range(50)
    )
    with pytest.warns(UserWarning, match="cut short"):
        df, md = parse_bluehill(text + "1.00000,0.5")
    assert len(df) == 50 and md["masked"]["truncated"] == 1


def test_results_version_is_the_pipelines():
    assert RESULTS_SCHEMA_VERSION == PIPELINE_SCHEMA_VERSION


@pytest.mark.parametrize("version", [1, 2])
def test_results_older_versions_read(tmp_path, version):
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"schema_version": version, "designs": {}}))
    assert read_results(path)["schema_version"] == version


@pytest.mark.parametrize(
    ("version", "match"),
    [
        (RESULTS_SCHEMA_VERSION + 1, "newer stretchcap"),
        ("2", "integer"),
        (2.0, "integer"),
        (True, "integer"),
        (0, "1 to"),
    ],
)
def test_results_bad_versions(tmp_path, version, match):
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"schema_version": version}))
    with pytest.raises(InputFileError, match=match):
        read_results(path)


def _model(**over):
    base = {
        "schema_version": 1,
        "design": "d",
        "model": "isotropic",
        "c0_pf": 50.0,
        "parameters": {},
        "valid_strain_range": {"min": 0.0, "max": 1.0},
    }
    return {**base, **over}


@pytest.mark.parametrize("version", [SCHEMA_VERSION + 1, 99, "1", 1.5, None])  # beyond the newest
def test_model_file_unknown_version_refused(version):
    with pytest.raises(InputFileError, match="schema_version"):
        from_file_dict(_model(schema_version=version), "m.json")


def test_model_file_too_many_draws():
    draws = [{"c0_pf": 50.0}] * (paper.MAX_MODEL_DRAWS + 1)
    with pytest.raises(InputFileError, match="at most"):
        from_file_dict(_model(draws=draws), "m.json")


@pytest.mark.parametrize("reader", [read_model_file, read_results])
def test_deep_nesting_is_a_clear_error(tmp_path, reader):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputFileError, match="nested 100000 deep"):
        reader(path)


def _depth_by_scanning(text: str) -> int:
    """The nesting depth outside strings, character by character (the reference)."""
    depth = deepest = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            escaped, in_string = (False, True) if escaped else (ch == "\\", ch != '"')
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth -= 1
    return deepest


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet='[]{}"\\ab,:\n\u00e9', max_size=60))
def test_nesting_depth_skips_strings_as_a_scan_does(text):
    """The depth check (strings cut out by a regular expression, brackets summed) gives the
    character scan's depth on any text of brackets, quotes and escapes: brackets inside a
    string, an escaped quote, an unterminated string."""
    assert _json_depth(text) == _depth_by_scanning(text)
    assert _json_depth(json.dumps({"a": [[text], {"b": text}]})) == 3


def test_quote_is_one_line_cut():
    q = quote("x" * 500 + "\nsecond line")
    assert "\n" not in q and len(q) <= paper.MAX_QUOTE + 4


# --- item 7: paths stay inside --------------------------------------------------------------


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return simulate_campaign(tmp_path_factory.mktemp("c") / "c", designs=["standard"], samples=1)


def _rewrite(folder, old, new):
    toml = folder / "experiment.toml"
    toml.write_text(toml.read_text().replace(old, new, 1))


@pytest.mark.parametrize("how", ["dotdot", "absolute", "symlink"])
def test_paths_outside_refused(campaign, tmp_path, how):
    import shutil

    folder = tmp_path / "c"
    shutil.copytree(campaign, folder)
    outside = tmp_path / "elsewhere.csv"
    shutil.copy(folder / "standard-1" / "lcr.csv", outside)
    if how == "dotdot":
        _rewrite(folder, '"standard-1/lcr.csv"', '"../elsewhere.csv"')
    elif how == "absolute":
        _rewrite(folder, '"standard-1/lcr.csv"', json.dumps(str(outside)))
    else:
        (folder / "standard-1" / "lcr.csv").unlink()
        os.symlink(outside, folder / "standard-1" / "lcr.csv")
    with pytest.raises(InputFileError, match="outside the campaign folder"):
        read_manifest(folder)
    campaign_, _ = read_manifest(folder, allow_outside=True)
    assert campaign_.samples[0].lcr == outside.resolve()


@pytest.mark.parametrize("frame", ["../x.png", "/etc/passwd", "a/b.png", "..", "C:x.png"])
def test_frame_names_are_file_names(frame):
    with pytest.raises(InputFileError, match="file name in the frames folder"):
        parse_frame_times(f"frame,time_s\nf0.png,0.0\n{frame},1.0\n")


@pytest.mark.parametrize("value", ["a/b", "..", " x", "x\n[designs.evil]", "x\u0000"])
def test_manifest_sample_id_checked(campaign, tmp_path, value):
    import shutil

    folder = tmp_path / "c"
    shutil.copytree(campaign, folder, ignore=shutil.ignore_patterns("*.png"))
    _rewrite(folder, 'id = "standard-1"', f"id = {json.dumps(value)}")
    with pytest.raises(InputFileError, match="samples\\[0\\].id"):
        read_manifest(folder)


# --- item 6: reader-side limits -------------------------------------------------------------


from _check_corpus import png_header as _png_header  # noqa: E402  (the bomb's header, one home)


@pytest.mark.parametrize("size", [(30_000, 30_000), (16_001, 16_000), (200_000, 1_300)])  # > 256 MP
def test_decompression_bomb_never_decoded(tmp_path, size):
    path = tmp_path / "bomb.png"
    path.write_bytes(_png_header(*size))
    with pytest.raises(InputFileError, match="not decoded"):
        read_image(path)
    assert read_gray(path) is None  # in a sequence: the frame is flagged unreadable


def test_small_png_still_read(tmp_path):
    import cv2

    path = tmp_path / "ok.png"
    cv2.imwrite(str(path), np.full((8, 9), 7, np.uint8))
    assert read_image(path).shape == (8, 9)


def test_stack_toml_not_utf8(tmp_path):
    path = tmp_path / "STACK.toml"
    path.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(InputFileError, match="not UTF-8"):
        Stack.from_toml(path)


def test_every_injection_into_a_host_log_is_masked_or_refused():
    """Family count for the report: one value of each column rewritten to each bad value."""
    rows = [f"{0.05 * i:.3f},{(60 + 0.1 * i) * 1e-12:.6e},0.002{i % 10}" for i in range(200)]
    bad_values = ["9.9E37", "-9.9E37", "NaN", "inf", "-1", "0", "1e-3", "6.6e-9", ""]
    clear = masked = 0
    for col in range(3):
        for bad in bad_values:
            lines = list(rows)
            cells = lines[100].split(",")
            cells[col] = bad
            lines[100] = ",".join(cells)
            text = "time_s,cp_f,d\n" + "\n".join(lines) + "\n"
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # the notes, counted below
                    df, md = parse_e4980(text)
            except StretchcapError:
                clear += 1
                continue
            c = df["capacitance_f"].to_numpy()
            assert np.all((c[np.isfinite(c)] > 50e-12) & (c[np.isfinite(c)] < 90e-12)), (col, bad)
            masked += 1
    assert clear + masked == 27


def test_analyze_refuses_a_manifest_path_outside_unless_allowed(tmp_path):
    """A sample file reached through ``..`` is refused, naming it; --allow-outside accepts it."""
    from stretchcap.cli import main
    from stretchcap.virtual_lab import simulate_campaign

    campaign = simulate_campaign(
        tmp_path / "c", designs=["standard"], samples=1, seed=3, frame_scale=0.5, workers=1
    )
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    manifest = campaign / "experiment.toml"
    text = manifest.read_text(encoding="utf-8")
    first = campaign / "standard-1" / "lcr.csv"
    (outside / first.name).write_bytes(first.read_bytes())
    rel = f"standard-1/{first.name}"
    assert rel in text
    manifest.write_text(text.replace(rel, f"../elsewhere/{first.name}"), encoding="utf-8")
    assert main(["analyze", str(campaign), "--out", str(tmp_path / "r")]) == 2
    assert not (tmp_path / "r").exists()
    code = main(
        ["analyze", str(campaign), "--out", str(tmp_path / "r"), "--allow-outside", "--no-figures"]
    )
    assert code == 0


def test_atomic_writes_follow_the_umask(tmp_path):
    """Files written atomically get the mode a plain write would (not mkstemp's 0600)."""
    from stretchcap._output import write_text_atomic

    old = os.umask(0o022)
    try:
        write_text_atomic(tmp_path / "model.json", "{}")
    finally:
        os.umask(old)
    assert (tmp_path / "model.json").stat().st_mode & 0o777 == 0o644


def test_an_interrupted_atomic_write_leaves_the_old_file(tmp_path, monkeypatch):
    """A write that fails midway (a full disk) leaves the previous file whole and no
    temporary file behind (the datasheet's HTML and PDF are written this way)."""
    from stretchcap import _output

    page = tmp_path / "datasheet-standard.pdf"
    _output.write_bytes_atomic(page, b"old page")

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_output.os, "replace", full_disk)
    with pytest.raises(OSError, match="No space"):
        _output.write_bytes_atomic(page, b"new page, half")
    assert page.read_bytes() == b"old page"
    assert [p.name for p in tmp_path.iterdir()] == [page.name]
