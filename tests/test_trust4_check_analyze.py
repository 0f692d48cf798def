"""``check`` says what ``analyze`` will do (trust round two, item 6): over one corpus of
campaigns (``tests/_check_corpus.py``, a registry other families add to), both commands
give the same verdict for each sample, and the same exit code.

A verdict is the exit code without flags and the samples excluded; a campaign refused as a
whole (its manifest) is the verdict ``refused`` of both. The fast cases are those refused
while the manifest is read, and the campaign as simulated (its analysis is the session's
shared one); the cases where ``analyze`` runs are ``slow``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from _check_corpus import CORPUS, Case
from conftest import copy_of
from stretchcap.cli import main
from stretchcap.io import read_manifest

Verdict = tuple[int, object]  # (exit code, sorted excluded ids, or "refused")


def _check(root: Path, capsys) -> Verdict:
    code = main(["check", str(root), "--format", "json"])
    out, err = capsys.readouterr()
    if not out.strip():  # no report: the campaign itself refused, one line
        assert code == 2 and err.startswith("stretchcap: error: "), err
        return code, "refused"
    report = json.loads(out)
    assert report["exit_code"] == code
    return code, sorted(report["excluded"])


def _analyze(root: Path, out: Path, capsys) -> Verdict:
    code = main(["analyze", str(root), "--out", str(out), "--no-figures"])
    err = capsys.readouterr().err
    assert "internal error" not in err, err
    excluded = sorted(re.findall(r"^excluded (\S+): ", err, flags=re.M))
    results = out / "results.json"
    if results.exists():
        samples = json.loads(results.read_text(encoding="utf-8"))["samples"]
        assert sorted(k for k, v in samples.items() if v["excluded"]) == excluded
        return code, excluded
    last = err.strip().splitlines()[-1]
    assert code == 2 and last.startswith("stretchcap: error: "), err
    if "no usable sample in" not in last:  # nothing written, no sample named: the manifest
        return code, "refused"
    # every sample excluded: one line, "no usable sample in ROOT: ID: reason; ID: reason",
    # cut short when the reasons are long (a tensile file's refusal names every format tried)
    ids = [s.id for s in read_manifest(root, allow_outside=True)[0].samples]
    named = sorted(i for i in ids if f"{i}: sample {i}: " in last or f"{root}: {i}: " in last)
    assert named, last
    return code, sorted(ids)


def _shared(small_analysis: Path) -> Verdict:
    """analyze's verdict from the session's analysis of the unedited campaign (the library
    run of the command: exit 2 when a sample is excluded, notes alone are 0)."""
    samples = json.loads((small_analysis / "results.json").read_text(encoding="utf-8"))
    excluded = sorted(k for k, v in samples["samples"].items() if v["excluded"])
    return (2 if excluded else 0), excluded


def _same(case: Case, tmp_path: Path, capsys, small_campaign: Path, request) -> None:
    root = copy_of(small_campaign, tmp_path / "campaign")
    case.build(root)
    checked = _check(root, capsys)
    if case.shared_analysis:
        analyzed = _shared(request.getfixturevalue("small_analysis"))
    else:
        analyzed = _analyze(root, tmp_path / "out", capsys)
    assert checked == analyzed, f"{case.name}: check {checked}, analyze {analyzed}"


FAST = [c for c in CORPUS if c.fast]
SLOW = [c for c in CORPUS if not c.fast]


def test_the_corpus_has_both_kinds_of_case():
    assert len(FAST) >= 4 and len(SLOW) >= 4


@pytest.mark.parametrize("case", FAST, ids=[c.name for c in FAST])
def test_check_and_analyze_agree(case, tmp_path, capsys, small_campaign, request):
    _same(case, tmp_path, capsys, small_campaign, request)


def _param(case: Case):
    """A case, a strict xfail where it names why the commands still disagree."""
    if case.gap is None:
        return pytest.param(case, id=case.name)
    xfail = pytest.mark.xfail(raises=AssertionError, strict=True, reason=case.gap)
    return pytest.param(case, id=case.name, marks=xfail)


@pytest.mark.slow
@pytest.mark.parametrize("case", [_param(c) for c in SLOW])
def test_check_and_analyze_agree_where_analyze_runs(
    case, tmp_path, capsys, small_campaign, request
):
    _same(case, tmp_path, capsys, small_campaign, request)
