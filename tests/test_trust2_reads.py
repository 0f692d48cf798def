"""Trust, round two, item 3: every read is bounded.

A header over :data:`stretchcap.paper.MAX_COLUMNS` columns is refused before a row is
parsed; a FIFO or ``/dev/zero`` given as a file is refused without being read (opened with
``O_NONBLOCK``, regular files only); a file over :data:`stretchcap.paper.MAX_READ_BYTES` is
refused before it is read; ``init`` skips a FIFO in the folder with a note;
``fit-material --starts`` is bounded. Each command runs in a thread with a time limit, so
that a regression fails the test instead of hanging the suite.
"""

from __future__ import annotations

import os
import shutil
import threading
import time

import pytest

from stretchcap import paper
from stretchcap._files import open_regular
from stretchcap.cli import main
from stretchcap.errors import InputFileError


def _run(args: list[str], timeout: float = 20.0) -> int:
    box: list[int] = []
    t = threading.Thread(target=lambda: box.append(main(args)), daemon=True)
    t.start()
    t.join(timeout)
    assert box, f"{args[0]} did not return within {timeout} s"
    return box[0]


@pytest.fixture
def wide(tmp_path):
    path = tmp_path / "wide.csv"
    n = 100_000
    path.write_text(",".join(f"c{i}" for i in range(n)) + "\n" + ",".join("1" * n) + "\n")
    return path


@pytest.mark.serial  # a time bound (unbounded before: over 120 s), so alone on the machine
@pytest.mark.parametrize(
    "command",
    [["calibrate"], ["fit-material", "--model", "neo-hookean"], ["cycles"]],
)
def test_a_header_of_100000_columns_is_refused_at_once(wide, capsys, command):
    start = time.process_time()  # CPU time: a loaded machine does not slow it
    assert _run([command[0], str(wide), *command[1:]]) == 2
    assert time.process_time() - start < 5
    err = capsys.readouterr().err
    assert err.startswith("stretchcap: error: ") and "100000" in err and err.count("\n") == 1


def test_the_column_limit_is_named(wide, capsys):
    assert _run(["calibrate", str(wide)]) == 2
    assert f"100000 columns (limit {paper.MAX_COLUMNS})" in capsys.readouterr().err


COMMANDS = [["calibrate"], ["fit-material", "--model", "neo-hookean"], ["cycles"], ["laminate"],
            ["check"]]  # fmt: skip


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs")
@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
def test_a_fifo_or_a_device_is_refused_without_being_read(tmp_path, capsys, command, kind):
    if kind == "fifo":
        path = tmp_path / "data.csv"
        os.mkfifo(path)
    else:
        if not os.path.exists("/dev/zero"):
            pytest.skip("no /dev/zero")
        path = "/dev/zero"
    if command == ["check"]:  # a campaign folder whose manifest is a FIFO
        if kind != "fifo":
            pytest.skip("check takes a folder")
        path.rename(tmp_path / "experiment.toml")
        path = tmp_path
    assert _run([command[0], str(path), *command[1:]]) == 2
    err = capsys.readouterr().err
    assert err.startswith("stretchcap: error: ") and "not a regular file" in err, err


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path, capsys, monkeypatch):
    path = tmp_path / "data.csv"
    path.write_text("strain,capacitance_pf\n" + "0.1,50\n" * 100)
    monkeypatch.setattr(paper, "MAX_READ_BYTES", 100)
    assert _run(["calibrate", str(path)]) == 2
    assert "(limit 100): too large to read" in capsys.readouterr().err


def test_a_read_stops_at_the_limit_whatever_size_the_file_stated(tmp_path):
    # the size is checked on open; a file that grows afterwards (or a /proc file, which
    # states 0 bytes) is still read no further than limit + 1 bytes
    path = tmp_path / "grows.csv"
    path.write_bytes(b"x" * 100)
    with open_regular(path, limit=100) as fh:
        with path.open("ab") as more:
            more.write(b"y" * 10_000)
        with pytest.raises(InputFileError, match=r"more than 100 bytes \(limit 100\)"):
            fh.read()
        assert fh.tell() == 101
    with open_regular(path, limit=20_000) as fh:
        assert fh.read(5) == b"xxxxx" and len(fh.read()) == 10_095


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="no /proc")
def test_a_proc_file_stating_zero_bytes_is_capped(capsys, monkeypatch):
    monkeypatch.setattr(paper, "MAX_READ_BYTES", 50)
    assert _run(["calibrate", "/proc/self/status"]) == 2
    assert "more than 50 bytes (limit 50): too large to read" in capsys.readouterr().err


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs")
def test_init_skips_a_fifo_with_a_note(tmp_path, capsys, small_campaign):
    lab = tmp_path / "lab"
    shutil.copytree(small_campaign, lab)
    (lab / "experiment.toml").unlink()
    shutil.rmtree(lab / "truth")
    os.mkfifo(lab / "standard-1" / "pipe.csv")
    assert _run(["init", str(lab)]) == 0
    err = capsys.readouterr().err
    assert "note: skipped standard-1/pipe.csv: not a regular file or folder" in err
    assert "skipped: standard-1/pipe.csv" in (lab / "experiment.toml").read_text()


@pytest.mark.parametrize("starts", ["0", "1001", "100000000"])
def test_fit_material_starts_is_bounded(tmp_path, capsys, starts):
    path = tmp_path / "data.csv"
    path.write_text("strain,stress_mpa\n0.1,0.03\n0.5,0.12\n1.0,0.2\n")
    assert _run(["fit-material", str(path), "--model", "neo-hookean", "--starts", starts]) == 2
    assert "1<=x<=1000" in capsys.readouterr().err


# --- strain --no-band: the band costs one inversion per draw and reading (300 000 readings
# took minutes); without it any number is read, with it at most MAX_BAND_READINGS


@pytest.fixture
def model_and_readings(tmp_path):
    from _calibrated import exponent

    model = tmp_path / "model.json"
    exponent().to_json(model)
    readings = tmp_path / "readings.csv"
    readings.write_text("capacitance_pf\n" + "".join(f"{c}\n" for c in (50.5, 55.0, 61.0, 70.0)))
    return model, readings


def _json(capsys, args):
    import json

    assert main(args) == 0, capsys.readouterr().err
    return json.loads(capsys.readouterr().out)


def test_no_band_reads_the_same_strain_and_interval_without_the_band(capsys, model_and_readings):
    model, readings = model_and_readings
    args = ["strain", "--model-file", str(model), str(readings), "--format", "json"]
    full, bare = _json(capsys, args), _json(capsys, [*args, "--no-band"])
    for key in ("capacitance_pf", "strain", "prediction_lower", "prediction_upper", "flags"):
        assert bare[key] == full[key], key
    assert "strain_lower" in full and "strain_lower" not in bare and "strain_upper" not in bare
    assert any("--no-band" in n for n in bare["notes"])


def test_the_band_is_refused_over_its_reading_limit_naming_no_band(
    capsys, monkeypatch, model_and_readings
):
    model, readings = model_and_readings
    monkeypatch.setattr(paper, "MAX_BAND_READINGS", 3)
    assert _run(["strain", "--model-file", str(model), str(readings)]) == 2
    err = capsys.readouterr().err
    assert "4 readings" in err and "at most 3" in err and "--no-band" in err
    assert _run(["strain", "--model-file", str(model), str(readings), "--no-band",
                 "--format", "csv"]) == 0  # fmt: skip
    assert len(capsys.readouterr().out.splitlines()) == 5


def test_a_table_over_its_row_limit_is_refused_naming_csv_and_json(
    capsys, monkeypatch, model_and_readings
):
    model, readings = model_and_readings
    monkeypatch.setattr(paper, "MAX_TABLE_ROWS", 3)
    assert _run(["strain", "--model-file", str(model), str(readings), "--no-band"]) == 2
    err = capsys.readouterr().err
    assert "4 rows: a table shows at most 3" in err and "--format csv" in err


def test_no_band_needs_a_model_file(capsys):
    assert _run(["strain", "--model", "isotropic", "--c0-pf", "50", "--capacitance-pf", "60",
                 "--no-band"]) == 2  # fmt: skip
    assert "--no-band needs --model-file" in capsys.readouterr().err


def test_check_reads_a_file_that_many_samples_name_once(tmp_path, monkeypatch, small_campaign):
    # 1000 samples naming the same logs were read 2000 times each; now once per check
    import stretchcap.io as sio
    from stretchcap.pipeline.check import check_campaign

    text = (small_campaign / "experiment.toml").read_text(encoding="utf-8")
    head, first = text.split("[[samples]]")[:2]
    for key in ("tensile", "lcr", "frames", "frame_times"):  # absolute paths: allow_outside
        first = first.replace(f'{key} = "standard-1/', f'{key} = "{small_campaign}/standard-1/')
    n = 8
    body = "".join("[[samples]]" + first.replace('"standard-1"', f'"s{i}"', 1) for i in range(n))
    (tmp_path / "experiment.toml").write_text(head + body, encoding="utf-8")
    calls: dict[str, int] = {}
    for name in ("read_tensile", "read_lcr", "frame_table"):
        real = getattr(sio, name)

        def counted(*args, _real=real, _name=name, **kw):
            calls[_name] = calls.get(_name, 0) + 1
            return _real(*args, **kw)

        monkeypatch.setattr(sio, name, counted)
    check = check_campaign(tmp_path, allow_outside=True)
    assert calls == {"read_tensile": 1, "read_lcr": 1, "frame_table": 1}
    assert len(check.samples) == n and check.exit_code() == 0
    notes = [c.notes for c in check.samples.values()]
    assert all("tensile.csv is also named by sample" in " ".join(x) for x in notes)
    assert all(len(x) == len(notes[0]) for x in notes)
    assert any("and 4 more" in note for note in notes[0])  # 7 others: 3 named, 4 counted
