"""The serial gauge (through pyserial's loop://), the DAQ scaling and the camera, without devices.

Expected values are exact conversions (1 lbf = 4.4482216152605 N, NIST; 1 in = 25.4 mm).
"""

import numpy as np
import pytest

from stretchcap.errors import StretchcapError
from stretchcap.instruments import Camera, Clock, LCRMeter, TensileSignal
from stretchcap.instruments.camera import OpenCVCamera
from stretchcap.instruments.daq import DAQTensile
from stretchcap.instruments.serial_gauge import SerialGauge, parse_gauge_line
from stretchcap.virtual_lab.rig import VirtualRig

serial = pytest.importorskip("serial")


def test_a_streaming_gauge_through_loop():
    port = serial.serial_for_url("loop://", timeout=0.5)
    port.write(b"+012.50N,3.40mm\r\n1.000 lbF 0.5 in\r\n")
    gauge = SerialGauge(port, Clock(), name="gauge loop://")
    a, b = gauge.read(), gauge.read()
    assert (a.load_n, a.extension_m) == pytest.approx((12.5, 3.4e-3), rel=1e-12)
    assert (b.load_n, b.extension_m) == pytest.approx((4.4482216152605, 0.0127), rel=1e-12)
    with pytest.raises(StretchcapError, match="gauge loop://: no reading"):
        gauge.read()
    gauge.close()


def test_a_polled_gauge_sends_its_request():
    port = serial.serial_for_url("loop://", timeout=0.5)
    gauge = SerialGauge(port, Clock(), request=b"7.5 N\r\n")  # loop:// echoes the request
    r = gauge.read()
    assert r.load_n == 7.5 and np.isnan(r.extension_m)


def test_gauge_lines_that_are_not_readings():
    with pytest.raises(StretchcapError, match="holds no reading"):
        parse_gauge_line("OVER")
    with pytest.raises(StretchcapError, match="load unit 'psi'"):
        parse_gauge_line("12 psi")


def test_daq_scales_volts_to_extension_and_load():
    daq = DAQTensile(lambda: (2.5, 1.2), Clock(), mm_per_volt=10.0, n_per_volt=5.0,
                     zero_volts=(0.5, 0.2))  # fmt: skip
    r = daq.read()
    assert (r.extension_m, r.load_n) == pytest.approx((0.020, 5.0), rel=1e-12)
    with pytest.raises(StretchcapError, match="must be > 0"):
        DAQTensile(lambda: (0, 0), Clock(), 0.0, 1.0)


class _NoFrames:
    def isOpened(self):
        return True

    def read(self):
        return False, None

    def release(self):
        pass


def test_a_camera_that_returns_no_frame_is_named():
    cam = OpenCVCamera(3, Clock(), capture=_NoFrames())
    with pytest.raises(StretchcapError, match="camera 3: returned no frame"):
        cam.grab()


def test_the_virtual_rig_implements_the_interfaces():
    rig = VirtualRig("standard", 2, speed_up=100)
    assert isinstance(rig.lcr, LCRMeter) and isinstance(rig.tensile, TensileSignal)
    assert isinstance(rig.camera, Camera) and rig.sample.view == "thickness"
    a, b = rig.lcr.read(), rig.lcr.read()
    assert b.time_s > a.time_s and 40e-12 < a.a < 100e-12


def test_the_speed_up_clock():
    c = Clock(speed_up=1000)
    t0 = c.now()
    c.sleep(1.0)  # 1 ms of real time
    assert c.now() - t0 >= 1.0
    with pytest.raises(ValueError, match="speed_up"):
        Clock(0)
