"""``stretchcap acquire`` and ``stretchcap live`` on the virtual rig and a pyvisa-sim meter.

Bad input (a meter that answers something else, no instrument, a camera that does not open)
is one line ``stretchcap: error: …`` naming the device, exit 2.
"""

import json
import socket
import tomllib
from pathlib import Path

import pytest

from _calibrated import empirical
from stretchcap.cli import main

SIM = f"{Path(__file__).parent / 'data' / 'e4980a.yaml'}@sim"


def test_acquire_with_the_virtual_rig_writes_a_complete_sample(tmp_path, capsys):
    out = tmp_path / "lab"
    args = ["acquire", str(out), "--sample", "standard-1", "--design", "standard",
            "--rig", "virtual", "--speed-up", "200", "--duration-s", "4"]  # fmt: skip
    assert main(args) == 0
    assert "standard-1: complete" in capsys.readouterr().err
    entry = tomllib.loads((out / "experiment.toml").read_text())["samples"][0]
    assert entry["status"] == "complete" and entry["clock_offset_s"] == 0.0


@pytest.mark.parametrize(
    ("resource", "message"),
    [
        ("GPIB0::16::INSTR", "LCR meter GPIB0::16::INSTR: *IDN? answered 'KEITHLEY"),
        ("GPIB0::3::INSTR", "LCR meter GPIB0::3::INSTR: no instrument answers"),
    ],
)
def test_a_meter_that_is_not_there_or_not_a_meter(tmp_path, capsys, resource, message):
    args = ["acquire", str(tmp_path / "lab"), "--sample", "s-1", "--design", "standard",
            "--lcr", resource, "--visa-backend", SIM, "--duration-s", "1", "--l0-mm", "100"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("stretchcap: error: ") and message in err
    assert err.count("\n") == 1


def test_a_camera_that_does_not_open(tmp_path, capsys):
    args = ["acquire", str(tmp_path / "lab"), "--sample", "s-1", "--design", "standard",
            "--lcr", "USB0::0x2A8D::0x2F01::MY46618801::INSTR", "--visa-backend", SIM,
            "--camera", str(tmp_path / "no-such-camera.avi"), "--view", "width",
            "--duration-s", "1", "--l0-mm", "100"]  # fmt: skip
    assert main(args) == 2
    assert "camera " in capsys.readouterr().err


def test_acquire_with_the_simulated_meter_and_no_tensile_signal(tmp_path, capsys):
    out = tmp_path / "lab"
    args = ["acquire", str(out), "--sample", "s-1", "--design", "standard",
            "--lcr", "USB0::0x2A8D::0x2F01::MY46618801::INSTR", "--visa-backend", SIM,
            "--duration-s", "0.2", "--l0-mm", "100"]  # fmt: skip
    assert main(args) == 0
    rows = (out / "s-1" / "lcr.csv").read_text().splitlines()
    assert rows[0] == "time_s,cp_f,d,status" and rows[1].endswith(",5.012340e-11,1.234000e-02,0")
    entry = tomllib.loads((out / "experiment.toml").read_text())["samples"][0]
    assert entry["clock_offset_guess_s"] == 0.0  # the start marker: the acquisition's start


def test_live_json_lines_and_udp(tmp_path, capsys):
    model = empirical(tmp_path).to_json(tmp_path / "model.json")
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(5)
    port = rx.getsockname()[1]
    args = ["live", "--model-file", str(model), "--rig", "virtual", "--speed-up", "100",
            "--count", "5", "--format", "json", "--udp", f"localhost:{port}"]  # fmt: skip
    assert main(args) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert len(lines) == 5
    for rec in lines:
        assert {"strain", "prediction_lower", "prediction_upper", "flags"} <= set(rec)
        assert rec["prediction_lower"] is None and rec["latency_s"] >= 0
    datagrams = [json.loads(rx.recv(4096)) for _ in range(5)]
    assert datagrams == lines
    rx.close()


def test_live_csv_and_bad_udp_target(tmp_path, capsys):
    model = empirical(tmp_path).to_json(tmp_path / "model.json")
    assert main(["live", "--model-file", str(model), "--rig", "virtual", "--count", "2",
                 "--speed-up", "100"]) == 0  # fmt: skip
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("time_s,capacitance_pf,strain,") and len(out) == 3
    code = main(["live", "--model-file", str(model), "--rig", "virtual", "--count", "1",
                 "--udp", "example.com:9"])  # fmt: skip
    assert code == 2 and "localhost:PORT" in capsys.readouterr().err


@pytest.mark.parametrize("option", ["--px-per-mm", "--l0-mm"])
def test_acquire_refuses_a_vanishing_scale_and_keeps_the_campaign(tmp_path, capsys, option):
    out = tmp_path / "lab"
    base = ["acquire", str(out), "--design", "standard", "--rig", "virtual", "--speed-up",
            "1000", "--duration-s", "1"]  # fmt: skip
    assert main([*base, "--sample", "s1"]) == 0
    before = (out / "experiment.toml").read_text()
    capsys.readouterr()
    assert main([*base, "--sample", "s2", option, "1e-300"]) == 2
    assert option in capsys.readouterr().err
    assert (out / "experiment.toml").read_text() == before and not (out / "s2").exists()


def test_acquire_refuses_a_name_over_the_stated_length(tmp_path, capsys):
    args = ["acquire", str(tmp_path / "lab"), "--sample", "a" * 300, "--design", "standard",
            "--rig", "virtual", "--speed-up", "1000", "--duration-s", "1"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "300 characters (at most 100)" in err and "Errno" not in err
    assert not (tmp_path / "lab").exists()


def test_live_reports_the_prediction_interval_of_a_calibrated_model(tmp_path, capsys):
    """A model calibrated from readings carries their scatter: each live line has a 95 %
    prediction interval around its strain, wider than the curve's confidence band."""
    import numpy as np

    from stretchcap import capacitance
    from stretchcap.calibration import calibrate
    from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W

    rng = np.random.default_rng(5)
    strain = np.tile(np.linspace(0, 1.5, 31), 3)
    c = capacitance.predict(strain, "empirical", c0=50e-12, nu_w=PAPER_NU_W, nu_t=PAPER_NU_T)
    model = calibrate(strain, c * (1 + rng.normal(0, 2e-3, c.size)), n_boot=50, design="bench")
    path = model.to_json(tmp_path / "model.json")
    args = ["live", "--model-file", str(path), "--rig", "virtual", "--speed-up", "100",
            "--count", "4", "--format", "json"]  # fmt: skip
    assert main(args) == 0
    records = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    read = [r for r in records if r["strain"] is not None]
    assert len(records) == 4 and read  # the virtual rig's readings lie in the model's range
    for rec in read:
        assert rec["prediction_lower"] <= rec["strain"] <= rec["prediction_upper"]
        assert rec["prediction_upper"] - rec["prediction_lower"] >= (
            rec["strain_upper"] - rec["strain_lower"]
        )


def test_live_at_a_trial_reads_by_the_drift(tmp_path, capsys):
    """``live --trial N``: each line echoes N and is read at the trials' drift to N (the
    strain of CalibratedModel.exact_strain at N, flagged drift-extrapolated beyond the
    calibration's trials); --no-band keeps the shift."""
    import numpy as np

    from stretchcap import capacitance
    from stretchcap.calibration import calibrate
    from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W

    rng = np.random.default_rng(6)
    strain, trials = np.tile(np.linspace(0, 1.5, 16), 6), np.repeat(np.arange(1, 7), 16)
    c = capacitance.predict(strain, "empirical", c0=50e-12, nu_w=PAPER_NU_W, nu_t=PAPER_NU_T)
    c = c * np.exp(-0.002 * trials + rng.normal(0, 2e-3, c.size))
    model = calibrate(strain, c, groups=trials, n_boot=20, design="bench")
    path = model.to_json(tmp_path / "model.json")
    for band in ("--band", "--no-band"):
        args = ["live", "--model-file", str(path), "--rig", "virtual", "--speed-up", "100",
                "--count", "3", "--format", "json", "--trial", "9", band]  # fmt: skip
        assert main(args) == 0
        records = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
        read = [r for r in records if r["strain"] is not None]
        assert read and all(r["trial"] == 9 for r in records)
        for rec in read:
            at = model.exact_strain(rec["capacitance_pf"] * 1e-12, trial=9)
            assert rec["strain"] == pytest.approx(float(at), rel=1e-9)
            plain = float(model.exact_strain(rec["capacitance_pf"] * 1e-12))
            assert abs(rec["strain"] - plain) > 1e-3  # the drift to trial 9 moves it
            if band == "--band":
                assert rec["flags"].endswith("drift-extrapolated")


def test_live_flags_a_band_from_one_sample_and_shows_none(tmp_path, capsys):
    # issue "honest uncertainty", item 3: one sample per direction is never a 95 % band
    import dataclasses

    model = dataclasses.replace(
        empirical(tmp_path), draws=None, band_flags=("band-from-one-sample",)
    )
    path = model.to_json(tmp_path / "model.json")
    args = ["live", "--model-file", str(path), "--rig", "virtual", "--speed-up", "100",
            "--count", "3", "--format", "json"]  # fmt: skip
    assert main(args) == 0
    lines = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert len(lines) == 3
    for rec in lines:
        assert "band-from-one-sample" in rec["flags"].split(";")
        assert rec["strain_lower"] is None and rec["strain_upper"] is None


@pytest.mark.parametrize(
    "port, words",
    [("99999", "port 99999: expected 1 to 65535"), ("0", "port 0: expected 1 to 65535"),
     ("9" * 5000, "port of 5000 digits: expected 1 to 65535")],
)  # fmt: skip
def test_live_refuses_a_udp_port_out_of_range(tmp_path, capsys, port, words):
    model = empirical(tmp_path).to_json(tmp_path / "model.json")
    code = main(["live", "--model-file", str(model), "--rig", "virtual", "--count", "1",
                 "--speed-up", "1000", "--udp", f"localhost:{port}"])  # fmt: skip
    assert code == 2 and capsys.readouterr().err == f"stretchcap: error: --udp: {words}\n"


@pytest.mark.parametrize("command", ["acquire", "live"])
def test_a_meter_and_the_virtual_rig_both_are_refused(tmp_path, capsys, command):
    lead = ["live", "--model-file", str(tmp_path / "m.json")] if command == "live" else [
        "acquire", str(tmp_path / "C"), "--sample", "s-1", "--design", "standard"]  # fmt: skip
    if command == "live":
        (tmp_path / "m.json").write_text("{}")
    args = [*lead, "--rig", "virtual", "--lcr", "TCPIP::1.2.3.4::INSTR", "--count", "3"]
    code = main(args if command == "live" else args[:-2])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("stretchcap: error:") and "give one of --lcr, --rig" in err[0], err
    assert not (tmp_path / "C").exists()
