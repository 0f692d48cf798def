"""Issue 10, item 4: the exit-code matrix of ``analyze`` (docs/exit-codes.md), every cell.

The library's ``analyze()`` returns in every cell (excluded samples and notes in its
result); the command line decides the exit code.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from _trust import replace_in_manifest, variant
from stretchcap.cli import main
from stretchcap.cli.lab import exit_code
from stretchcap.io.results_file import RESULTS_SCHEMA_VERSION
from stretchcap.pipeline import analyze


def _extra_frame(root: Path) -> None:
    frames = root / "standard-1" / "frames"
    shutil.copy(frames / "frame_0000.png", frames / "extra.png")


VARIANTS = {
    "clean": None,
    "note": _extra_frame,  # standard-1 suspect: a frame the frame-time file does not list
    "excluded": replace_in_manifest("l0_mm = 112.9", "l0_mm = 0.1129"),  # standard-2 refused
}

# (variant, --strict, --allow-partial) → (exit code, samples excluded)
MATRIX = {
    ("clean", False, False): (0, set()),
    ("clean", True, False): (0, set()),
    ("clean", False, True): (0, set()),
    ("clean", True, True): (0, set()),
    ("note", False, False): (0, set()),
    ("note", True, False): (2, {"standard-1"}),
    ("note", False, True): (0, set()),
    ("note", True, True): (0, {"standard-1"}),
    ("excluded", False, False): (2, {"standard-2"}),
    ("excluded", True, False): (2, {"standard-2"}),
    ("excluded", False, True): (0, {"standard-2"}),
    ("excluded", True, True): (0, {"standard-2"}),
}


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory, small_campaign):
    root = tmp_path_factory.mktemp("exit")
    return {name: variant(small_campaign, root / name, edit) for name, edit in VARIANTS.items()}


@pytest.fixture(scope="module")
def results(campaigns):
    """One analysis per (variant, strict), in memory: the library always returns."""
    return {(v, strict): analyze(campaigns[v], strict=strict)
            for v in VARIANTS for strict in (False, True)}  # fmt: skip


@pytest.mark.parametrize("cell", list(MATRIX), ids=lambda c: f"{c[0]}-strict{c[1]}-partial{c[2]}")
def test_every_cell_of_the_matrix(results, capsys, cell):
    name, strict, partial = cell
    code, excluded = MATRIX[cell]
    result = results[(name, strict)]
    samples = result.results["samples"]
    assert {s for s, e in samples.items() if e["excluded"] is not None} == excluded
    assert exit_code(result, allow_partial=partial) == code
    err = capsys.readouterr().err
    if code == 2:
        assert err.startswith("stretchcap: error: 1 sample(s) excluded")
        assert len(err.strip().splitlines()) == 1


def test_cli_excluded_exits_2_lists_reasons_first_and_still_writes_results(
    campaigns, tmp_path, capsys
):
    out = tmp_path / "out"
    assert main(["analyze", str(campaigns["excluded"]), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("excluded standard-2: sample standard-2: refused")
    assert err[-1].startswith("stretchcap: error: 1 sample(s) excluded (standard-2")
    doc = json.loads((out / "results.json").read_text())
    assert doc["schema_version"] == RESULTS_SCHEMA_VERSION
    assert doc["samples"]["standard-2"]["excluded"].startswith("sample standard-2: refused")
    html = (out / "report.html").read_text()
    assert html.index("Excluded samples") < html.index("Summary per design")
    assert "1 of 2 (see excluded samples)" in html
    assert not list(tmp_path.glob(".out.*")), "a temporary folder was left"


def test_cli_allow_partial_exits_0_with_excluded_listed_first(campaigns, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["analyze", str(campaigns["excluded"]), "--out", str(out), "--allow-partial"]
    code = main([*argv, "--no-figures"])
    captured = capsys.readouterr()
    assert code == 0
    assert captured.err.splitlines()[0].startswith("excluded standard-2:")
    assert "1 of 2" in captured.out


def test_cli_note_is_shown_and_exits_0(campaigns, tmp_path, capsys):
    code = main(["analyze", str(campaigns["note"]), "--out", str(tmp_path / "o"), "--format",
                 "json", "--no-figures"])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0
    assert "suspect standard-1: 1 frame(s) absent from the frame-time file" in captured.err
    assert json.loads(captured.out)["samples"]["standard-1"]["suspect"]


@pytest.mark.slow
def test_strict_and_campaign_notes_are_not_cached(campaigns, tmp_path):
    """--strict's exclusion and the two-samples-one-file note depend on the flags and the
    other samples: a later run that reuses the cache does not inherit them."""
    out = tmp_path / "out"
    strict = analyze(campaigns["note"], out, strict=True)
    assert strict.results["samples"]["standard-1"]["excluded"].startswith("strict: ")
    again = analyze(campaigns["note"], out, force=True)
    assert again.results["samples"]["standard-1"]["excluded"] is None
    assert again.results["samples"]["standard-1"]["suspect"]

    dup = replace_in_manifest('tensile = "standard-2/', 'tensile = "standard-1/')
    root = variant(campaigns["clean"], tmp_path / "dup", dup)
    out2 = tmp_path / "out2"
    first = analyze(root, out2)
    assert any("also named by" in n for n in first.results["samples"]["standard-1"]["notes"])
    replace_in_manifest('tensile = "standard-1/tensile.csv"\nlcr = "standard-2/',
                        'tensile = "standard-2/tensile.csv"\nlcr = "standard-2/')(root)  # fmt: skip
    fixed = analyze(root, out2, force=True)  # standard-1's inputs are unchanged: from cache
    assert fixed.results["samples"]["standard-1"]["notes"] == []
