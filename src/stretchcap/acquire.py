"""Acquisition: run a test from stretchcap into the campaign folder that ``analyze`` reads.

:func:`acquire` reads an LCR meter, a camera and a tensile signal (any objects with the
interfaces of :mod:`stretchcap.instruments`, or the virtual rig, ``rig="virtual"``) on one
clock, and writes a sample into a campaign folder (created, or appended to) in the formats
of ``docs/lab-files.md``:

- ``<id>/lcr.csv``: the host-timestamped log ``time_s,cp_f,d,status`` (``cs_f`` for CSD,
  ``rp_ohm`` for CPRP), one row per reading, flushed as it is written; a flagged reading
  (overflow, non-zero status) is a row with empty values and its status, never a value;
- ``<id>/tensile.csv``: a Bluehill-style ``Time,Extension,Load`` CSV ((s), (mm), (N)) of
  the live tensile signal, on the same clock (so the manifest's ``clock_offset_s`` is 0);
  without a signal the Bluehill export is added afterwards under that name, and the start
  marker is written as ``clock_offset_guess_s`` ± ``clock_offset_window_s``;
- ``<id>/frames/frame_NNNN.png`` (8- or 16-bit grey, lossless) written by a writer thread so
  that capture never waits for the disk (a frame that finds the queue full is dropped and
  counted), and ``<id>/frame_times.csv`` listing each frame once it is on disk; frames at a
  fixed period or at every ``frame_strain_step`` of the live nominal strain;
- ``experiment.toml``: the campaign's designs and one ``[[samples]]`` per sample, with
  ``status = "incomplete"`` from the start, ``"complete"`` at a normal end, each update
  written atomically; an interruption (KeyboardInterrupt, a killed process, a full disk)
  leaves the sample incomplete with every row recorded so far.

:func:`live` reads strain from each LCR reading through a calibrated model, as it comes.

Progress reaches the caller through ``events`` (:class:`AcquisitionEvent`); this module
prints nothing.
"""

from __future__ import annotations

import errno
import math
import os
import queue
import threading
import time
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import cv2
import numpy as np

from stretchcap import paper
from stretchcap._output import write_text_atomic
from stretchcap.calibration import FLAG_OUT_OF_RANGE
from stretchcap.errors import StretchcapError
from stretchcap.instruments.base import Camera, Clock, LCRMeter, TensileSignal
from stretchcap.io._common import check_name
from stretchcap.virtual_lab.physics import DESIGNS, campaign_eps_r
from stretchcap.virtual_lab.rig import VirtualRig, sample_number
from stretchcap.virtual_lab.writers import design_table, toml_document

__all__ = [
    "acquire",
    "live",
    "AcquisitionEvent",
    "AcquisitionResult",
    "LiveReading",
    "LiveLine",
    "live_lines",
    "EventCallback",
    "LCR_COLUMNS",
]

#: LCR function → the host-csv columns of its two values.
LCR_COLUMNS = {"CPD": ("cp_f", "d"), "CSD": ("cs_f", "d"), "CPRP": ("cp_f", "rp_ohm")}


@dataclass(frozen=True)
class AcquisitionEvent:
    """The state of an acquisition after each LCR reading, as ``events`` receives it.

    Parameters
    ----------
    sample_id : str
    time_s : float
        Clock time of the reading [s].
    duration_s : float
        Planned length of the acquisition [s].
    readings, flagged : int
        LCR readings so far, and how many of them flagged.
    value_a : float
        The last reading's first value (Cp [F] for CPD); NaN when flagged.
    frames, dropped : int
        Frames written to disk so far, frames dropped because the writer fell behind.
    strain : float
        Nominal strain of the live tensile signal [-]; NaN without one.
    """

    sample_id: str
    time_s: float
    duration_s: float
    readings: int
    flagged: int
    value_a: float
    frames: int
    dropped: int
    strain: float


EventCallback = Callable[[AcquisitionEvent], None]


@dataclass(frozen=True)
class AcquisitionResult:
    """What :func:`acquire` recorded: the folder, the sample, counts, and its status."""

    campaign: Path
    sample_id: str
    status: str
    readings: int
    flagged: int
    frames: int
    dropped: int
    duration_s: float


class _Log:
    """A CSV written row by row and flushed after each; disk errors name the file."""

    def __init__(self, path: Path, head: str, newline: str = "\n") -> None:
        self.path, self.newline = path, newline
        self._fh: TextIO | None = None
        self._fh = self._guard(lambda: open(path, "x", encoding="ascii", newline=""))
        self.write(head)

    def _guard(self, op: Callable[[], Any]) -> Any:
        try:
            return op()
        except OSError as exc:
            raise StretchcapError(f"{self.path}: {exc.strerror or exc}; recording stopped") from exc

    def write(self, line: str) -> None:
        fh = self._fh
        assert fh is not None
        self._guard(lambda: (fh.write(line + self.newline), fh.flush()))

    def close(self) -> None:
        if self._fh is not None:
            fh, self._fh = self._fh, None
            self._guard(fh.close)


def _write_png(path: Path, image: np.ndarray) -> None:
    """A frame as a lossless PNG (8 or 16 bit kept); OSError when it is not written."""
    if not cv2.imwrite(str(path), image):
        raise OSError(errno.EIO, "could not write the frame", str(path))


class _FrameWriter(threading.Thread):
    """Writes queued frames and their ``frame_times.csv`` rows; keeps the first error."""

    def __init__(self, folder: Path, times: _Log, write: Callable[[Path, np.ndarray], None]):
        super().__init__(name="stretchcap-frame-writer", daemon=True)
        self.folder, self.times, self._write = folder, times, write
        self.queue: queue.Queue[tuple[int, float, np.ndarray] | None] = queue.Queue(
            paper.FRAME_QUEUE
        )
        self.written = 0
        self.error: BaseException | None = None

    def run(self) -> None:
        while (item := self.queue.get()) is not None:
            if self.error is not None:
                continue
            index, t, image = item
            name = f"frame_{index:04d}.png"
            try:
                try:
                    self._write(self.folder / name, image)
                except OSError as exc:
                    raise StretchcapError(
                        f"{self.folder / name}: {exc.strerror or exc}; recording stopped"
                    ) from exc
                self.times.write(f"{name},{t:.4f}")
                self.written += 1
            except BaseException as exc:  # kept for the capture loop to raise
                self.error = exc

    def stop(self) -> None:
        self.queue.put(None)
        self.join()


def _load_manifest(path: Path) -> dict[str, Any]:
    """The campaign's manifest as a TOML document, or a new one."""
    if not path.exists():
        name = f"stretchcap acquisition ({path.parent.name})"
        return {"schema_version": 1, "name": name, "designs": {}, "samples": []}
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise StretchcapError(f"{path}: not a readable manifest ({exc})") from None
    doc.setdefault("designs", {})
    doc.setdefault("samples", [])
    return doc


def _manifest_text(doc: dict[str, Any]) -> str:
    """``experiment.toml`` from a document of scalars, designs, camera and samples."""
    header = {k: v for k, v in doc.items() if k not in ("camera", "designs", "samples")}
    tables: list[tuple[str, dict[str, Any]]] = []
    if "camera" in doc:
        tables.append(("[camera]", doc["camera"]))
    tables += [(f"[designs.{name}]", table) for name, table in doc["designs"].items()]
    tables += [("[[samples]]", entry) for entry in doc["samples"]]
    return toml_document(tables, header)


@dataclass
class _Plan:
    """An acquisition's instruments, clock and settings, checked."""

    lcr: LCRMeter
    camera: Camera | None
    tensile: TensileSignal | None
    clock: Clock
    duration: float  # the clock time at which it ends [s]
    l0_mm: float
    view: str | None
    px_per_mm: float | None
    frame_interval: float | None
    frame_step: float | None


def _plan(sample: str, design: str, view: str | None, options: dict[str, Any]) -> _Plan:
    """Resolve the rig and check the instruments and settings."""
    rig = options["rig"]
    if rig == "virtual":
        rig = VirtualRig(design, sample_number(sample), view, options["seed"], options["speed_up"])
    elif rig is not None and not isinstance(rig, VirtualRig):
        raise StretchcapError(f"rig = {rig!r}: only 'virtual' (or a VirtualRig)")
    lcr, camera, tensile = options["lcr"], options["camera"], options["tensile"]
    duration, l0_mm, px = options["duration_s"], options["l0_mm"], options["px_per_mm"]
    clock = options["clock"]
    if rig is not None:
        lcr, tensile = lcr or rig.lcr, tensile or rig.tensile
        camera = camera or rig.camera
        clock, view = rig.clock, view or rig.sample.view
        duration, l0_mm = duration or rig.duration_s, l0_mm or rig.l0_mm
        px = px or rig.px_per_mm
    if lcr is None:
        raise StretchcapError("no LCR meter: give lcr= (--lcr RESOURCE) or rig='virtual'")
    if duration is None or not duration > 0:
        raise StretchcapError(f"duration_s = {duration!r}: give the acquisition's length [s] > 0")
    if l0_mm is None or not l0_mm > 0:
        raise StretchcapError(f"l0_mm = {l0_mm!r}: give L0 after precycling [mm] > 0")
    if camera is not None and view not in ("width", "thickness"):
        raise StretchcapError(f"view = {view!r}: frames need --view width or thickness")
    step, interval = options["frame_strain_step"], options["frame_interval_s"]
    if interval is None and (step is None or tensile is None):
        step = paper.FRAME_STEP if tensile is not None else None
        interval = None if step is not None else paper.FRAME_INTERVAL
    if clock is None:
        clock = getattr(lcr, "clock", None) or Clock()
    end = float(duration) + (0.0 if options["duration_s"] is None else clock.now())
    return _Plan(lcr, camera, tensile, clock, end, float(l0_mm), view, px,
                 interval, step)  # fmt: skip


def _entry(sample: str, design: str, plan: _Plan, marker: float | None) -> dict[str, Any]:
    """The sample's ``[[samples]]`` table (status added by the caller)."""
    entry: dict[str, Any] = {
        "id": sample,
        "design": design,
        "l0_mm": plan.l0_mm,
        "tensile": f"{sample}/tensile.csv",
        "lcr": f"{sample}/lcr.csv",
    }
    if plan.camera is not None:
        entry.update(view=plan.view, frames=f"{sample}/frames")
        entry["frame_times"] = f"{sample}/frame_times.csv"
        if plan.px_per_mm is not None:
            entry["px_per_mm"] = plan.px_per_mm
    if plan.tensile is not None:
        entry["clock_offset_s"] = 0.0  # the live signal is on the acquisition's clock
    elif marker is not None:
        entry["clock_offset_guess_s"] = round(marker, 4)
        entry["clock_offset_window_s"] = paper.START_MARKER_WINDOW
    return entry


class _Manifest:
    """The campaign's manifest with this sample's entry, rewritten atomically."""

    def __init__(self, root: Path, sample: str, design: str, write_status: bool) -> None:
        self.path = root / "experiment.toml"
        self.doc = _load_manifest(self.path)
        if any(s.get("id") == sample for s in self.doc["samples"]):
            raise StretchcapError(f"{self.path}: sample {sample!r} is already in the manifest")
        if design not in self.doc["designs"]:
            if design not in DESIGNS:
                raise StretchcapError(
                    f"design {design!r} is neither in {self.path} nor one of {', '.join(DESIGNS)}"
                )
            self.doc["designs"][design] = design_table(DESIGNS[design], campaign_eps_r())
        self.write_status = write_status
        self.doc["samples"].append({})

    def check(self, entry: dict[str, Any]) -> None:
        """Refuse (before anything is written) an entry the manifest reader would refuse:
        the campaign's earlier samples stay readable."""
        from stretchcap.io.manifest import parse_manifest

        doc = {**self.doc, "samples": [*self.doc["samples"][:-1], entry]}
        parse_manifest(_manifest_text(doc), self.path.parent, check_files=False, allow_outside=True)

    def write(self, entry: dict[str, Any], status: str) -> None:
        if self.write_status:
            entry = {**entry, "status": status}
        self.doc["samples"][-1] = entry
        try:
            write_text_atomic(self.path, _manifest_text(self.doc))
        except OSError as exc:
            raise StretchcapError(f"{self.path}: {exc.strerror or exc}") from exc


class _Recorder:
    """The open files of one sample and the capture loop that fills them."""

    def __init__(self, folder: Path, plan: _Plan, writer: Callable[[Path, np.ndarray], None]):
        self.plan = plan
        function = getattr(plan.lcr, "function", "CPD")
        a, b = LCR_COLUMNS.get(function, LCR_COLUMNS["CPD"])
        self.lcr = _Log(folder / "lcr.csv", f"time_s,{a},{b},status")
        self.tensile = None
        if plan.tensile is not None:
            head = "Time,Extension,Load\r\n(s),(mm),(N)"
            self.tensile = _Log(folder / "tensile.csv", head, newline="\r\n")
        self.frames: _FrameWriter | None = None
        if plan.camera is not None:
            (folder / "frames").mkdir()
            times = _Log(folder / "frame_times.csv", "frame,time_s")
            self.frames = _FrameWriter(folder / "frames", times, writer)
            self.frames.start()
        self.readings = self.flagged = self.grabbed = self.dropped = 0
        self.strain = math.nan
        self._next_frame = 0.0  # the next frame's strain (or time) [-] ([s])

    def step(self) -> float:
        """One LCR reading, one tensile sample, and a frame when one is due; the Cp [F]."""
        r = self.plan.lcr.read()
        self.readings += 1
        if r.valid:
            self.lcr.write(f"{r.time_s:.4f},{r.a:.6e},{r.b:.6e},{r.status}")
        else:
            self.flagged += 1
            self.lcr.write(f"{r.time_s:.4f},,,{r.status}")
        if self.plan.tensile is not None and self.tensile is not None:
            s = self.plan.tensile.read()
            self.tensile.write(f"{s.time_s:.4f},{s.extension_m * 1e3:.5f},{s.load_n:.5f}")
            self.strain = s.extension_m * 1e3 / self.plan.l0_mm
        self._frame_if_due(r.time_s)
        if self.frames is not None and self.frames.error is not None:
            raise self.frames.error
        return r.a

    def _frame_if_due(self, t: float) -> None:
        plan, frames = self.plan, self.frames
        if plan.camera is None or frames is None:
            return
        if plan.frame_step is not None:
            due, now, every = self.strain >= self._next_frame, self.strain, plan.frame_step
        else:
            due, now, every = t >= self._next_frame, t, plan.frame_interval or 1.0
        if not due:
            return
        self._next_frame = (math.floor(now / every + 1e-9) + 1) * every
        frame = plan.camera.grab()
        try:
            frames.queue.put_nowait((self.grabbed, frame.time_s, frame.image))
        except queue.Full:
            self.dropped += 1
        self.grabbed += 1

    def close(self) -> None:
        """Write what is queued, then close every file (the first error wins)."""
        errors: list[BaseException] = []
        if self.frames is not None:
            self.frames.stop()
            if self.frames.error is not None:
                errors.append(self.frames.error)
            try:
                self.frames.times.close()
            except StretchcapError as exc:
                errors.append(exc)
        for log in (self.lcr, self.tensile):
            try:
                if log is not None:
                    log.close()
            except StretchcapError as exc:
                errors.append(exc)
        if errors:
            raise errors[0]

    @property
    def written(self) -> int:
        return 0 if self.frames is None else self.frames.written


def acquire(
    campaign: str | os.PathLike,
    sample: str,
    design: str,
    view: str | None = None,
    *,
    lcr: LCRMeter | None = None,
    camera: Camera | None = None,
    tensile: TensileSignal | None = None,
    rig: str | VirtualRig | None = None,
    speed_up: float = 1.0,
    seed: int = 0,
    clock: Clock | None = None,
    duration_s: float | None = None,
    l0_mm: float | None = None,
    px_per_mm: float | None = None,
    frame_interval_s: float | None = None,
    frame_strain_step: float | None = None,
    start_marker: Callable[[], bool] | None = None,
    events: EventCallback | None = None,
    frame_writer: Callable[[Path, np.ndarray], None] | None = None,
    write_status: bool = True,
) -> AcquisitionResult:
    """Acquire one sample into a campaign folder (module docstring: files and formats).

    Parameters
    ----------
    campaign : path-like
        The campaign folder; created when missing, appended to when it has a manifest.
    sample, design : str
        The new sample's id (refused when already in the manifest); the manifest's design
        or one of the virtual lab's (added to the manifest).
    view : {"width", "thickness"}, optional
        What the camera images; needed with a camera (the virtual rig chooses its own).
    lcr, camera, tensile : optional
        Instruments (:mod:`stretchcap.instruments`); ``lcr`` is required unless ``rig``
        gives one. Without ``tensile`` the Bluehill export is added afterwards.
    rig, speed_up, seed : optional
        ``"virtual"`` (or a :class:`~stretchcap.virtual_lab.rig.VirtualRig`) for the
        virtual rig's instruments, clock, L0 and test length; its clock speed [-] and seed.
    clock : Clock, optional
        The instruments' shared clock (the LCR driver's ``clock`` by default).
    duration_s, l0_mm, px_per_mm : float, optional
        Length from now [s] (by default until the rig's test ends), L0 after precycling
        [mm], camera scale [px/mm] (the rig's by default).
    frame_interval_s, frame_strain_step : float, optional
        A frame every period [s], or every step of the live nominal strain [-]; default
        :data:`stretchcap.paper.FRAME_STEP` with a tensile signal, else
        :data:`stretchcap.paper.FRAME_INTERVAL`.
    start_marker : callable, optional
        Polled after each reading without a tensile signal; its first True marks the start
        of the test (``clock_offset_guess_s``); the acquisition's start by default.
    events : callable, optional
        Called with an :class:`AcquisitionEvent` after every LCR reading.
    frame_writer : callable, optional
        ``frame_writer(path, image)`` writes one frame (a PNG through OpenCV by default).
    write_status : bool
        Write the sample's ``status``; False leaves it out (for readers that refuse it).

    Returns
    -------
    AcquisitionResult
        ``status`` ``"incomplete"`` when a KeyboardInterrupt stopped the acquisition.

    Raises
    ------
    StretchcapError
        Bad settings, a failing device (named), a full disk (the file named); what was
        recorded is kept and the sample stays ``incomplete``.
    """
    check_name(sample, "sample")  # a name becomes a folder and a manifest entry: refused
    check_name(design, "design")  # before anything is created
    options = dict(lcr=lcr, camera=camera, tensile=tensile, rig=rig, speed_up=speed_up,
                   seed=seed, clock=clock, duration_s=duration_s, l0_mm=l0_mm,
                   px_per_mm=px_per_mm, frame_interval_s=frame_interval_s,
                   frame_strain_step=frame_strain_step)  # fmt: skip
    plan = _plan(sample, design, view, options)
    writer = frame_writer or _write_png
    return _record(Path(campaign), sample, design, plan, start_marker, events, writer, write_status)


def _record(
    root: Path,
    sample: str,
    design: str,
    plan: _Plan,
    start_marker: Callable[[], bool] | None,
    events: EventCallback | None,
    writer: Callable[[Path, np.ndarray], None],
    write_status: bool,
) -> AcquisitionResult:
    """Create the sample's files and manifest entry, run the capture loop, mark the status."""
    manifest = _Manifest(root, sample, design, write_status)  # refusals before any write
    folder = root / sample
    if folder.exists() or folder.is_symlink():
        raise StretchcapError(f"{folder}: exists; refusing to write a sample into it")
    marker = None if plan.tensile is not None or start_marker is not None else 0.0
    entry = _entry(sample, design, plan, marker)
    manifest.check(entry)  # a manifest stretchcap would refuse is never written
    root.mkdir(parents=True, exist_ok=True)
    try:
        folder.mkdir()
    except FileExistsError:
        raise StretchcapError(f"{folder}: exists; refusing to write a sample into it") from None
    manifest.write(entry, "incomplete")
    recorder = _Recorder(folder, plan, writer)
    status = "incomplete"
    try:
        marker = _run(recorder, plan, sample, start_marker, marker, events)
        status = "complete"
    except KeyboardInterrupt:
        pass
    finally:
        recorder.close()
        manifest.write(_final_entry(entry, plan, sample, design, marker), status)
    return AcquisitionResult(root, sample, status, recorder.readings, recorder.flagged,
                             recorder.written, recorder.dropped, plan.clock.now())  # fmt: skip


def _final_entry(
    entry: dict[str, Any], plan: _Plan, sample: str, design: str, marker: float | None
) -> dict[str, Any]:
    """The entry with the start marker as recorded (unchanged with a tensile signal)."""
    return entry if plan.tensile is not None else _entry(sample, design, plan, marker)


def _run(
    recorder: _Recorder,
    plan: _Plan,
    sample: str,
    start_marker: Callable[[], bool] | None,
    marker: float | None,
    events: EventCallback | None,
) -> float | None:
    """The capture loop until the clock reaches the plan's duration; the start marker."""
    while (t := plan.clock.now()) < plan.duration:
        value = recorder.step()
        if marker is None and start_marker is not None and start_marker():
            marker = plan.clock.now()
        if events is not None:
            events(AcquisitionEvent(sample, t, plan.duration, recorder.readings,
                                    recorder.flagged, value, recorder.written,
                                    recorder.dropped, recorder.strain))  # fmt: skip
    return marker


@dataclass(frozen=True)
class LiveReading:
    """One live strain reading (:func:`live`), in SI: ``capacitance_f`` [F] (None for a
    reading the meter flagged), strain as a fraction.

    ``strain_lower``/``strain_upper`` are the model's confidence band
    (:meth:`~stretchcap.calibration.CalibratedModel.strain`); ``prediction_lower`` and
    ``prediction_upper`` the 95 % prediction interval of the one reading (None for a model
    file without a residual scatter, or without the band). ``latency_s`` is the real time
    from the reading's arrival to this record; ``trial`` the trial it was read at (None: no
    drift applied).
    """

    time_s: float
    capacitance_f: float | None
    strain: float | None
    strain_lower: float | None
    strain_upper: float | None
    prediction_lower: float | None
    prediction_upper: float | None
    flags: str
    latency_s: float
    trial: float | None = None


@dataclass(frozen=True)
class LiveLine:
    """One line of ``stretchcap live`` (a CSV row, a JSON object, a UDP datagram): a
    :class:`LiveReading` with its capacitance in the field's unit, ``capacitance_pf`` [pF],
    the key that ``docs/acquisition.md`` and the controllers reading the lines rely on; the
    other fields as the reading has them, in the same order."""

    time_s: float
    capacitance_pf: float | None
    strain: float | None
    strain_lower: float | None
    strain_upper: float | None
    prediction_lower: float | None
    prediction_upper: float | None
    flags: str
    latency_s: float
    trial: float | None = None

    @classmethod
    def of(cls, r: LiveReading) -> LiveLine:
        """The line of reading ``r`` (its capacitance converted F → pF)."""
        c = None if r.capacitance_f is None else r.capacitance_f * 1e12
        return cls(r.time_s, c, r.strain, r.strain_lower, r.strain_upper, r.prediction_lower,
                   r.prediction_upper, r.flags, r.latency_s, r.trial)  # fmt: skip


def live(
    model: Any, lcr: LCRMeter, clock: Clock, duration_s: float | None = None,
    count: int | None = None, band: bool = True, trial: float | None = None,
) -> Iterator[LiveReading]:  # fmt: skip
    """Strain from each reading of ``lcr`` through a calibrated model, as it comes.

    Parameters
    ----------
    model : stretchcap.calibration.CalibratedModel
    lcr : LCRMeter
        A meter configured for CPD or CSD (its first value is the capacitance [F]).
    clock : Clock
        The meter's clock.
    duration_s : float, optional
        Stop after this long on the clock [s].
    count : int, optional
        Stop after this many readings; without either, run until interrupted.
    band : bool
        Give the confidence band and the prediction interval, from a
        :class:`~stretchcap.calibration.ReadingTable` built once at the start (the model's
        parameter draws are the costly part, see ``benchmarks/bench_acquire.py``); without
        it both are None.
    trial : float, optional
        The readings' trial on the calibration's count: each is read at the trials' drift to
        it (:meth:`~stretchcap.calibration.CalibratedModel.trial_drift`).
    """
    from stretchcap.calibration import ReadingTable

    table = ReadingTable(model, trial) if band else None  # the band at an interpolation's cost
    end = None if duration_s is None else clock.now() + duration_s
    n = 0
    while (count is None or n < count) and (end is None or clock.now() < end):
        r = lcr.read()
        arrived = time.perf_counter()
        n += 1
        if not r.valid:
            yield LiveReading(r.time_s, None, None, None, None, None, None,
                              f"meter:{r.flag}", time.perf_counter() - arrived, trial)  # fmt: skip
            continue
        p_lower = p_upper = None
        if table is not None:
            s = table.read(r.a)
            eps, lower, upper, flags = _num(s.strain), _num(s.lower), _num(s.upper), str(s.flags)
            p_lower, p_upper = _num(s.prediction_lower), _num(s.prediction_upper)
        else:
            eps, lower, upper = _num(model.exact_strain(r.a, trial=trial)), None, None
            flags = "" if eps is not None else FLAG_OUT_OF_RANGE
        yield LiveReading(r.time_s, r.a, eps, lower, upper, p_lower, p_upper, flags,
                          time.perf_counter() - arrived, trial)  # fmt: skip


def live_lines(
    model: Any, lcr: LCRMeter, clock: Clock, duration_s: float | None = None,
    count: int | None = None, band: bool = True, trial: float | None = None,
) -> Iterator[LiveLine]:  # fmt: skip
    """:func:`live`'s readings as the lines ``stretchcap live`` writes (:class:`LiveLine`,
    capacitance in pF); the same arguments."""
    for r in live(model, lcr, clock, duration_s, count, band, trial):
        yield LiveLine.of(r)


def _num(v: Any) -> float | None:
    """A finite float, or None (JSON null) for NaN or a missing value."""
    if v is None:
        return None
    f = float(v)
    return f if math.isfinite(f) else None
