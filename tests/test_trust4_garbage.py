"""Garbage is refused or noted, never used (trust round two, item 5): each case ran with
exit 0 and no note before; now it is one clear error line (exit 2) naming what is wrong, or
a note that says it."""

from __future__ import annotations

import numpy as np
import pytest

from stretchcap.cli import main


def _refused(capsys, args, *words):
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stretchcap: error: "), err
    assert all(w in err for w in words), err


def _cycles_csv(path, strain_factor=1.0, c_sign=1.0):
    t = np.arange(0, 30, 0.1)
    strain = 0.5 * (1 - np.cos(2 * np.pi * t / 10))
    c = c_sign * 50 * (1 + 1.3 * strain)
    rows = "".join(
        f"{a:.2f},{strain_factor * b:.5f},{d:.5f}\n" for a, b, d in zip(t, strain, c, strict=True)
    )
    path.write_text("time_s,strain,capacitance_pf\n" + rows)
    return path


def test_cycles_reads_the_plain_file(tmp_path, capsys):
    assert main(["cycles", str(_cycles_csv(tmp_path / "c.csv")), "--format", "json"]) == 0


def test_cycles_with_the_strain_in_percent_is_refused(tmp_path, capsys):
    path = _cycles_csv(tmp_path / "c.csv", strain_factor=100.0)
    _refused(capsys, ["cycles", path], "c.csv, line", "not percent")


def test_cycles_with_a_negative_capacitance_is_refused(tmp_path, capsys):
    path = _cycles_csv(tmp_path / "c.csv", c_sign=-1.0)
    _refused(capsys, ["cycles", path], "c.csv, line 2", "capacitance -50 pF: must be > 0")


def test_a_fit_to_stress_of_the_wrong_sign_is_refused(tmp_path, capsys):
    path = tmp_path / "m.csv"
    strain = np.linspace(0.05, 1.0, 12)
    path.write_text("strain,stress_mpa\n" + "".join(f"{e},{-0.1 * e}\n" for e in strain))
    _refused(capsys, ["fit-material", path, "--model", "neo-hookean"], "sign opposite")


def test_a_layer_of_1e300_mm_is_refused(tmp_path, capsys):
    path = tmp_path / "STACK.toml"
    path.write_text('[[layer]]\nname = "d"\nthickness_mm = 1e300\nmaterial = "neo-hookean"\n'
                    "mu_mpa = 0.0667\ndielectric = true\n")  # fmt: skip
    _refused(capsys, ["laminate", path], "thickness_mm", "at most 10000 mm")


@pytest.mark.parametrize("strain_factor", [1.0, -1.0])
def test_compression_data_is_not_refused_for_its_sign(tmp_path, capsys, strain_factor):
    # the same sign of stress and strain, in tension or compression, is a test
    path = tmp_path / "m.csv"
    strain = np.sort(strain_factor * np.linspace(0.05, 0.3, 12))
    path.write_text("strain,stress_mpa\n" + "".join(f"{e},{0.1 * e}\n" for e in strain))
    assert main(["fit-material", str(path), "--model", "neo-hookean", "--format", "json"]) == 0


def test_acquire_says_when_analyze_would_exclude_what_it_recorded(tmp_path, capsys):
    # --speed-up 200 recorded 4 readings: "complete", and analyze refused the sample. How
    # many a speed-up lets through depends on the machine, so the test records too little
    # by a short acquisition instead (0.3 virtual s: about a dozen readings at any load)
    out = tmp_path / "lab"
    args = ["acquire", str(out), "--sample", "s1", "--design", "standard", "--rig", "virtual",
            "--duration-s", "0.3"]  # fmt: skip
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "s1: complete" in err
    assert "note: s1: recorded to the end, but analyze would exclude it: " in err
    # the reason is analyze's own (too few readings while loading, none at rest, no cycle
    # with computable metrics: which, depends on what the machine's speed let through)
    assert "(a smaller --speed-up records more)" in err
    assert main(["check", str(out)]) == 2  # check (and analyze) agree


def test_a_tensile_log_cut_while_the_extension_rises_is_noted(tmp_path, small_campaign):
    # before: analysed over the partial test with no note (its rows are whole lines, so
    # not even the "last row cut short" note)
    from conftest import copy_of
    from stretchcap.pipeline.check import check_sample

    root = copy_of(small_campaign, tmp_path / "c")
    path = root / "standard-1" / "tensile.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[: int(0.6 * len(lines))]))
    cut, whole = check_sample(root, "standard-1"), check_sample(root, "standard-2")
    assert any("the test was cut short" in n for n in cut.suspect), cut.suspect
    assert not any("cut short" in n for n in whole.notes + whole.suspect)


@pytest.mark.parametrize("verbose", [False, True])
def test_library_noise_is_never_a_note_and_shown_under_verbose(capsys, monkeypatch, verbose):
    # a NumPy RuntimeWarning inside a command: not "stretchcap: note: invalid value ..."
    import warnings

    from scipy.optimize import OptimizeWarning

    from stretchcap import capacitance
    from stretchcap.errors import StretchcapWarning

    real = capacitance.strain_from_capacitance

    def noisy(*args, **kwargs):
        np.log(np.array([-1.0]))  # RuntimeWarning: invalid value encountered in log
        warnings.warn("a note of ours", StretchcapWarning, stacklevel=1)
        warnings.warn("SciPy's own", OptimizeWarning, stacklevel=1)  # a UserWarning too
        return real(*args, **kwargs)

    monkeypatch.setattr(capacitance, "strain_from_capacitance", noisy)
    args = ["strain", "--model", "isotropic", "--c0-pf", "50", "--capacitance-pf", "60"]
    assert main(["--verbose", *args] if verbose else args) == 0
    err = capsys.readouterr().err
    assert "stretchcap: note: a note of ours" in err
    assert "note: invalid value" not in err and "note: SciPy's own" not in err
    assert ("python warning: OptimizeWarning: SciPy's own" in err) is verbose
    assert ("python warning: RuntimeWarning: invalid value encountered in log" in err) is verbose


def test_a_cut_png_is_unreadable_without_a_libpng_line(tmp_path, capfd, small_campaign):
    # libpng printed "libpng error: ..." on stderr, between our own lines
    whole = (small_campaign / "standard-1" / "frames" / "frame_0001.png").read_bytes()
    cut = tmp_path / "cut.png"
    cut.write_bytes(whole[: len(whole) * 3 // 4])
    code = main(["measure", "width", str(cut), "--px-per-mm", "5"])
    out, err = capfd.readouterr()
    # its only frame unreadable: exit 2, our one line naming it and why (issue 24, item 6)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert f"stretchcap: error: {cut}: none of its 1 frame(s) could be read" in err
    assert "a damaged PNG" in err and "libpng" not in err, err


@pytest.mark.parametrize(
    "name", ["en-as627.csv", "en-pymechtest-tens-yield-1.csv", "pl-rychlowski.csv"]
)
def test_a_real_test_that_ends_past_its_peak_load_is_not_called_cut_short(name):
    # the review: a test run past its peak load (necking, breaking) ends while the crosshead
    # still moves; the note is for a log stopped while the load still rises
    from _shared import shared_data
    from stretchcap.io import read_tensile
    from stretchcap.pipeline.sample import _cut_short, _load_peaked

    df, _ = read_tensile(shared_data("bluehill", name))
    extension = df["extension_m"].to_numpy(float)
    load = df["load_n"].to_numpy(float)
    assert _load_peaked(load)
    assert not (_cut_short(extension[np.isfinite(extension)]) and not _load_peaked(load))
    rising = np.linspace(0.0, 1.0, 50)  # an elastomer stopped while stretching
    assert _cut_short(rising) and not _load_peaked(2.0 * rising)
