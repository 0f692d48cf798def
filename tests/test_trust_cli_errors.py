"""Issue 10, item 6 (the CLI part): every failure is one line, every limit a clear error.

Each input ends in exactly one stderr line ``stretchcap: error: …`` and exit 2 (no
traceback, no hang, no output on stdout); an unexpected exception ends in one line
``stretchcap: internal error: …`` naming a log file that holds the traceback, exit 1.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from stretchcap.cli import main

ROOT = Path(__file__).resolve().parents[1]
STACK = ROOT / "examples" / "stack-standard.toml"
HUGE_WORKERS = "100000"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    e = np.linspace(0, 1.5, 40)
    rows = "".join(f"{a},{50 * (1 + a) ** 0.8}\n" for a in e)
    (d / "cal.csv").write_text("strain,capacitance_pf\n" + rows)
    assert main(["calibrate", str(d / "cal.csv"), "--out", str(d / "model.json"),
                 "--bootstrap", "5"]) == 0  # fmt: skip
    (d / "latin1.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    (d / "bad.toml").write_text("name = [unclosed\n")
    (d / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (d / "bad.json").write_text('{"schema_version": 1, ')
    (d / "binary.json").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe")
    (d / "empty.json").write_text("")
    (d / "folder.toml").mkdir()
    (d / "experiment.toml").write_bytes(b"\xff\xfe\x00n\x00a\x00m\x00e")
    return d


def _cases(d: Path) -> dict[str, list[str]]:
    model = str(d / "model.json")
    return {
        # limits (stretchcap.paper)
        "predict --strain 1e9 points": [
            "predict",
            "--model",
            "isotropic",
            "--c0-pf",
            "50",
            "--strain",
            "0:1e9:1",
        ],
        "predict --strain tiny step": [
            "predict",
            "--model",
            "isotropic",
            "--c0-pf",
            "50",
            "--strain",
            "0:1:1e-12",
        ],
        "predict --strain nan": [
            "predict",
            "--model",
            "isotropic",
            "--c0-pf",
            "50",
            "--strain",
            "0:nan:0.1",
        ],
        "predict --strain inf": [
            "predict",
            "--model",
            "isotropic",
            "--c0-pf",
            "50",
            "--strain",
            "0:inf:0.1",
        ],
        "laminate --strain 1e9 points": ["laminate", str(STACK), "--strain", "0:1:1e-9"],
        "export --points 2e6": ["export", model, "--format", "csv", "--points", "2000000"],
        "export --points huge": ["export", model, "--format", "c", "--points", "9" * 30],
        "calibrate --bootstrap 1e6": ["calibrate", str(d / "cal.csv"), "--bootstrap", "1000000"],
        "calibrate --seed -1": ["calibrate", str(d / "cal.csv"), "--seed", "-1"],
        "simulate --samples 1001": ["simulate", str(d / "sim1"), "--samples", "1001"],
        "simulate --samples 0": ["simulate", str(d / "sim2"), "--samples", "0"],
        "simulate --seed -5": ["simulate", str(d / "sim3"), "--seed", "-5"],
        "simulate --frame-scale 0": ["simulate", str(d / "sim4"), "--frame-scale", "0"],
        "simulate --frame-scale 1000": ["simulate", str(d / "sim5"), "--frame-scale", "1000"],
        "simulate --frame-scale nan": ["simulate", str(d / "sim6"), "--frame-scale", "nan"],
        "simulate --workers huge": ["simulate", str(d / "sim7"), "--workers", HUGE_WORKERS],
        "analyze --workers huge": ["analyze", str(d), "--workers", HUGE_WORKERS],
        "analyze --workers 0": ["analyze", str(d), "--workers", "0"],
        "demo --workers huge": ["demo", "--out", str(d / "demo"), "--workers", HUGE_WORKERS],
        "demo --seed -1": ["demo", "--out", str(d / "demo"), "--seed", "-1"],
        "measure --workers huge": [
            "measure",
            "width",
            str(d),
            "--px-per-mm",
            "5",
            "--workers",
            HUGE_WORKERS,
        ],  # fmt: skip
        # undecodable and malformed files
        "analyze non-UTF-8 manifest": ["analyze", str(d)],
        "analyze a missing folder": ["analyze", str(d / "nowhere")],
        "laminate non-UTF-8 stack": ["laminate", str(d / "latin1.toml")],
        "laminate bad TOML": ["laminate", str(d / "bad.toml")],
        "laminate a folder": ["laminate", str(d / "folder.toml")],
        "export model nested 100000 deep": ["export", str(d / "deep.json")],
        "export truncated JSON": ["export", str(d / "bad.json")],
        "export binary JSON": ["export", str(d / "binary.json")],
        "export empty JSON": ["export", str(d / "empty.json")],
        "export missing": ["export", str(d / "missing.json")],
    }


CASE_NAMES = list(_cases(Path("/x")))

EXPECTED = {
    "predict --strain 1e9 points": "at most 1,000,000",
    "predict --strain tiny step": "at most 1,000,000",
    "predict --strain nan": "STEP > 0",
    "predict --strain inf": "STEP > 0",
    "laminate --strain 1e9 points": "at most 1,000,000",
    "export --points 2e6": "x<=1000000",
    "export --points huge": "x<=1000000",
    "calibrate --bootstrap 1e6": "0<=x<=100000",
    "calibrate --seed -1": "x>=0",
    "simulate --samples 1001": "1<=x<=1000",
    "simulate --samples 0": "1<=x<=1000",
    "simulate --seed -5": "x>=0",
    "simulate --frame-scale 0": "0.05<=x<=4.0",
    "simulate --frame-scale 1000": "0.05<=x<=4.0",
    "simulate --frame-scale nan": "--frame-scale': nan is not a finite number",
    "simulate --workers huge": "--workers 100000",
    "analyze --workers huge": "--workers 100000",
    "analyze --workers 0": "--workers 0",
    "demo --workers huge": "--workers 100000",
    "demo --seed -1": "x>=0",
    "measure --workers huge": "--workers 100000",
    "analyze non-UTF-8 manifest": "experiment.toml",
    "analyze a missing folder": "nowhere",
    "laminate non-UTF-8 stack": "not UTF-8",
    "laminate bad TOML": "not valid TOML",
    "laminate a folder": "is a directory",
    "export model nested 100000 deep": "nested 100000 deep",
    "export truncated JSON": "not JSON",
    "export binary JSON": "not UTF-8",
    "export empty JSON": "not JSON",
    "export missing": "does not exist",
}
"""A fragment of each case's error line: the case fails for the reason it is meant to."""


@pytest.mark.parametrize("case", CASE_NAMES)
def test_every_bad_input_is_one_clear_line(files, capsys, case):
    code = main(_cases(files)[case])
    out, err = capsys.readouterr()
    assert code == 2, (code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stretchcap: error: "), err
    assert "Traceback" not in err and "internal error" not in err
    assert EXPECTED[case] in lines[0], lines[0]
    assert out == "" or case.startswith("calibrate"), out


def test_limits_name_the_limit(files, capsys):
    main(["predict", "--model", "isotropic", "--c0-pf", "50", "--strain", "0:1e9:1"])
    assert "at most 1,000,000" in capsys.readouterr().err
    main(["analyze", str(files), "--workers", HUGE_WORKERS])
    assert re.search(r"must be between 1 and \d+ \(4 × \d+ cores\)", capsys.readouterr().err)


def _boom(*args, **kwargs):
    raise RuntimeError("a bug\nover two lines")


def test_an_unexpected_exception_is_one_line_with_a_log(tmp_path, capsys, monkeypatch):
    import stretchcap.report

    monkeypatch.setattr(stretchcap.report, "analyze", _boom)  # what the command calls
    out = tmp_path / "out"
    out.mkdir()
    assert main(["analyze", str(tmp_path), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    m = re.fullmatch(r"stretchcap: internal error: RuntimeError: a bug over two lines "
                     r"\(traceback in (.+)\)", err[0])  # fmt: skip
    assert m, err
    log = Path(m.group(1))
    assert log.parent == out.resolve() or log.parent == out
    assert "Traceback" in log.read_text() and "_boom" in log.read_text()


def test_without_an_output_folder_the_log_goes_to_the_user_cache(tmp_path, capsys, monkeypatch):
    import stretchcap.cli.models

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(stretchcap.cli.models, "model_from_options", _boom)
    assert main(["predict", "--model", "isotropic", "--c0-pf", "50"]) == 1
    err = capsys.readouterr().err
    log = Path(re.search(r"traceback in (.+)\)", err).group(1))
    assert log.is_relative_to(tmp_path / "cache") and "RuntimeError" in log.read_text()


@pytest.mark.parametrize("coefficients", ["0.3,,0.1", "0.3,", ",0.3"])
def test_an_empty_coefficient_is_refused_not_dropped(capsys, coefficients):
    # trust round two, item 5: "0.3,,0.1" was read as 0.3 + 0.1 ε
    code = main(["predict", "--model", "empirical", "--c0-pf", "50", "--nu-w", coefficients,
                 "--nu-t", "0.6"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "is empty" in err and err.count("\n") == 1, err


def test_a_negative_incompressible_sum_is_refused(capsys):
    code = main(["predict", "--model", "empirical-incompressible", "--c0-pf", "50",
                 "--nu-w", "0.3", "--incompressible-sum", "-1"])  # fmt: skip
    assert code == 2 and "--incompressible-sum" in capsys.readouterr().err
