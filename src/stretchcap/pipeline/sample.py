"""One sample's lab files to its result: reading, one time base, corrected C, gauged ν.

:func:`process_sample` reads the three instruments' files, puts them on one time base
(:mod:`stretchcap.sync`), corrects the capacitance (series RC from the dissipation factor or
Rp, then the stationary tabs, :mod:`stretchcap.measurement`), gauges the width or thickness
on every frame (:mod:`stretchcap.imaging`) and turns it into ν(ε) in Hencky (Eq 3) and
Cauchy (Eq 2) form. Only the loading part of a record is used: start to peak strain for a
single pull; on a cyclic test one cycle's loading branch (:mod:`stretchcap.pipeline.cycles`),
with the clock offset anchored at the first dwell and the cycle metrics in ``cycles``.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from stretchcap import imaging, io, measurement, paper, sync
from stretchcap.errors import InputReadError, StretchcapError, StretchcapWarning
from stretchcap.geometry import SensorGeometry
from stretchcap.io.image_size import refuse_oversized
from stretchcap.pipeline.cycles import choose_cycle, cycle_record, cyclic_cycles, frame_window
from stretchcap.pipeline.results import AnalysisSettings, SampleFigures, SampleResult, SampleTrace
from stretchcap.poisson import cauchy, hencky, ratio_spread, ratio_uncertainty

if TYPE_CHECKING:
    from stretchcap.io.manifest import Design, Sample

__all__ = ["process_sample", "draw_figures", "design_geometry", "no_frames_note", "Readers"]


@dataclasses.dataclass(frozen=True)
class Readers:
    """The readers a sample's files are read with (:func:`process_sample`): those of
    :mod:`stretchcap.io` unless a caller passes its own, as ``check`` does to read a file
    that many samples name once."""

    tensile: Any = io.read_tensile
    lcr: Any = io.read_lcr
    frame_table: Any = io.frame_table


_MIN_LOADING_READINGS = 10  # LCR readings while loading below which a sample is refused
_MIN_REST_STRAIN_FRAMES = 0.01  # frames below max(rest strain, 1 %) give the reference size
_IMAGE_SUFFIXES = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp"}


def design_geometry(design: Design) -> SensorGeometry:
    """The sensor geometry of a manifest design (SI)."""
    return SensorGeometry(
        design.length,
        design.width,
        design.thickness,
        design.eps_r,
        design.tab_length,
        design.transition_length,
        design.electrode_thickness,
    )


def _loading(strain: np.ndarray) -> np.ndarray:
    """Mask of the loading part of a record: from the start to the peak strain."""
    finite = np.isfinite(strain)
    if not finite.any():
        return finite
    peak = int(np.nanargmax(np.where(finite, strain, -np.inf)))
    mask = finite.copy()
    mask[peak + 1 :] = False
    return mask


def process_sample(
    sample: Sample,
    design: Design,
    settings: AnalysisSettings,
    *,
    draw: SampleFigures | None = None,
    readers: Readers | None = None,
    read_errors: str = "exclude",
) -> SampleResult:
    """Analyze one sample; a bad sample comes back with ``error`` set, never raises (but
    for a file that cannot be read, with ``read_errors="raise"``).

    Parameters
    ----------
    sample : stretchcap.io.manifest.Sample
        The sample's manifest entry (its files, view, rest length, scale).
    design : stretchcap.io.manifest.Design
        Its design (geometry for the tab subtraction).
    settings : AnalysisSettings
    draw : callable, optional
        Draws the sample's figures from its trace into ``result.figures``
        (:data:`~stretchcap.pipeline.results.SampleFigures`: the report's
        :func:`~stretchcap.report.samples.draw_sample_figures`, passed in by the caller);
        None (``check``, an analysis without a report) draws nothing.
    readers : Readers, optional
        What reads the files [default: :mod:`stretchcap.io`'s readers].
    read_errors : {"exclude", "raise"}
        A file that cannot be read at all (:class:`~stretchcap.errors.InputReadError`, an
        ``OSError``): the sample comes back excluded, or the error is raised (for the
        runner, which tries the sample elsewhere and never caches it).

    Returns
    -------
    SampleResult
        SI records; ``error`` says why the sample is left out, if it is.
    """
    result = SampleResult(sample.id, sample.design, sample.view)
    trace = SampleTrace()
    if sample.status == "incomplete":  # an acquisition cut short: what was recorded is used
        result.notes.append("acquisition incomplete: analysed from what was recorded")
    try:
        _refuse_geometry(sample, design)
        _check_l0(sample, design, result)
        _process(sample, design, settings, result, trace, readers or Readers())
    except (InputReadError, OSError) as exc:
        if read_errors == "raise":
            raise
        result.error = str(exc)
    except StretchcapError as exc:
        result.error = str(exc)
    if draw is not None:
        draw_figures(result, trace, draw)
    return result


def draw_figures(result: SampleResult, trace: SampleTrace, draw: SampleFigures) -> None:
    """The sample's figures, drawn here in the worker by ``draw`` and cached with the result;
    a figure that cannot be drawn becomes a note. One that cannot be drawn from these inputs
    (StretchcapError, ValueError) is not tried again while they are unchanged
    (``result.drawn``); one whose files could not be read (OSError: perhaps passing) is
    tried again by the next run."""
    try:
        result.figures = draw(trace, result.id)
        result.drawn = True
    except (StretchcapError, ValueError) as exc:
        result.notes.append(f"the report's per-sample figures were not drawn ({exc})")
        result.drawn = True
    except OSError as exc:
        result.notes.append(f"the report's per-sample figures were not drawn ({exc})")


def _process(
    sample: Sample,
    design: Design,
    settings: AnalysisSettings,
    result: SampleResult,
    trace: SampleTrace,
    readers: Readers,
) -> None:
    with warnings.catch_warnings(record=True) as caught:  # a reader's warnings (assumed
        warnings.simplefilter("always")  # units, say) go into the sample's notes
        tensile, _ = readers.tensile(  # by its [formats.NAME] table, else recognised;
            sample.tensile, sample.tensile_format
        )
        lcr, lcr_meta = readers.lcr(  # the LCR log by its [formats.NAME] table if it has one
            sample.lcr, sample.lcr_format, interval_s=sample.lcr_interval_s
        )
    for w in caught:  # a reader's own warnings are notes; a library's (NumPy's
        if issubclass(w.category, StretchcapWarning):  # RuntimeWarning) go on as they are
            result.notes.append(str(w.message))
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    frame_times = None
    no_frames_note(sample, design, result)
    if sample.frames is not None and design.measure_poisson:  # times from a file or the names
        frame_times, _ = readers.frame_table(
            sample.frames, sample.frame_times, pattern=sample.frame_time_pattern
        )
        _check_frames_listed(sample, frame_times, result)
    synced = sync.align(
        tensile,
        lcr,
        frame_times,
        l0_m=sample.l0,
        clock_offset_s=sample.clock_offset_s,
        offset=_cyclic_offset(sample, tensile, lcr, result) or _marker_offset(sample, tensile, lcr),
    )
    result.offset_s, result.offset_std_s = synced.offset_s, synced.offset_std_s
    assert synced.lcr is not None  # sync.align returns the LCR record it was given
    trace.tensile_time_s = tensile["time_s"].to_numpy(float)
    trace.extension_m = tensile["extension_m"].to_numpy(float)
    trace.lcr_time_s = synced.lcr["time_s"].to_numpy(float)
    trace.capacitance_f = synced.lcr["capacitance_f"].to_numpy(float)
    trace.offset_s, trace.offset_std_s = synced.offset_s, synced.offset_std_s
    windows = _corrected_capacitance(sample, design, synced.lcr, lcr_meta, settings, result, trace)
    load = tensile["load_n"].to_numpy(float) if "load_n" in tensile else None
    _check_log_end(sample, tensile["extension_m"].to_numpy(float), result, load)
    if frame_times is not None and synced.frames is not None:
        result.frames = _frame_ratios(sample, synced.frames, settings, result, windows, trace)


def no_frames_note(sample: Sample, design: Design, result: SampleResult) -> None:
    """A failed plausibility check: a sample of a design that measures its Poisson's ratios
    (``measure_poisson = true``) without frames gives it no ratios (``check`` asks it of the
    sample before its frames are set aside)."""
    if sample.frames is None and design.measure_poisson:
        _suspect(
            result,
            f"sample {sample.id} has no frames, but its design {design.name} measures "
            "Poisson's ratios: set the sample's frames (and view), or measure_poisson = false",
        )


def _marker_offset(
    sample: Sample, tensile: pd.DataFrame, lcr: pd.DataFrame
) -> sync.OffsetEstimate | None:
    """With ``acquire``'s start marker (``clock_offset_guess_s`` ± ``clock_offset_window_s``)
    and no given offset: the cross-correlation's search and its least-squares refinement are
    held to that window (an offset on its edge excludes the sample: marker and logs disagree)."""
    guess = sample.clock_offset_guess_s
    if sample.clock_offset_s is not None or guess is None:
        return None
    window = sample.clock_offset_window_s or paper.START_MARKER_WINDOW
    shifted = lcr.assign(time_s=lcr["time_s"] - guess)
    found = sync.estimate_offset(tensile, shifted, max_offset_s=window)
    return dataclasses.replace(found, offset_s=found.offset_s + guess, method="start marker")


def _cyclic_offset(
    sample: Sample, tensile: pd.DataFrame, lcr: pd.DataFrame, result: SampleResult
) -> sync.OffsetEstimate | None:
    """On a cyclic test without a given offset, the offset anchored at the first dwell
    (cross-correlation has a peak every period); None otherwise (:func:`sync.align` decides)."""
    extension = tensile["extension_m"].to_numpy(float)
    if sample.clock_offset_s is not None or cyclic_cycles(extension) is None:
        return None
    from stretchcap.cycles import anchored_offset

    result.notes.append("a cyclic test: clock offset anchored at the onset of motion")
    t = tensile["time_s"].to_numpy(float)
    return anchored_offset(
        t, extension, lcr["time_s"].to_numpy(float), lcr["capacitance_f"].to_numpy(float)
    )


def _fit_readings(
    rec: pd.DataFrame, c_series: np.ndarray, settings: AnalysisSettings, result: SampleResult
) -> tuple[np.ndarray, list[tuple[float, float]] | None]:
    """The readings that feed the fits and, on a cyclic test, every cycle's loading window
    [s]: start to peak strain for a single pull; the chosen cycle's loading branch and the
    readings at rest before it for a cyclic test (whose cycle record goes to ``result``)."""
    strain = rec["strain"].to_numpy(float)
    cycles = cyclic_cycles(strain)
    if cycles is None:
        return _loading(strain), None
    time = rec["time_s"].to_numpy(float)
    result.cycles = cycle_record(strain, c_series, time, cycles)
    chosen = choose_cycle(result.cycles, cycles, settings, result)
    mask = np.zeros(strain.shape, dtype=bool)
    mask[chosen.rest] = mask[chosen.loading] = True
    windows = [(float(time[c.loading[0]]), float(time[c.loading[-1]])) for c in cycles]
    return mask, windows


def _corrected_capacitance(
    sample: Sample,
    design: Design,
    rec: pd.DataFrame,
    lcr_meta: dict[str, Any],
    settings: AnalysisSettings,
    result: SampleResult,
    trace: SampleTrace | None = None,
) -> list[tuple[float, float]] | None:
    """The loading readings' capacitance: series RC correction, then the stationary tabs.
    Returns the cycles' loading windows of a cyclic test (:func:`_fit_readings`); ``trace``
    gets the correction's size C_s/C_p of the loading readings."""
    strain = rec["strain"].to_numpy(float)
    c_series = _series_capacitance(rec, lcr_meta.get("function", "CPD"), settings, result)
    load, windows = _fit_readings(rec, c_series, settings, result)
    if load.sum() < _MIN_LOADING_READINGS:
        raise StretchcapError(
            f"sample {sample.id}: fewer than {_MIN_LOADING_READINGS} LCR readings while loading"
        )
    cp = rec["capacitance_f"].to_numpy(float)
    rest = load & (strain < settings.rest_strain) & np.isfinite(c_series)
    if not rest.any():
        raise StretchcapError(
            f"sample {sample.id}: no LCR reading at rest (strain < {settings.rest_strain:g})"
        )
    geo = design_geometry(design)
    c_rest = float(np.median(c_series[rest]))
    _check_c0(sample, c_rest, geo.c0 + geo.tab_capacitance, result)
    c_active = measurement.subtract_tabs(
        c_series, geo.tab_area, geo.active_area, c_total_at_rest=c_rest
    )
    keep = load & np.isfinite(c_active)
    if trace is not None:
        trace.rc_strain, trace.cs_over_cp = strain[keep], c_series[keep] / cp[keep]
    result.capacitance = pd.DataFrame(
        {
            "time_s": rec["time_s"].to_numpy(float)[keep],
            "strain": strain[keep],
            "c_raw_f": cp[keep],
            "c_active_f": np.asarray(c_active)[keep],
        }
    )
    result.max_strain = float(np.max(strain[keep]))
    if settings.auto_fit_range:
        _rc_onset(strain[keep], cp[keep], c_series[keep], settings, result)
    return windows


def _rc_onset(
    strain: np.ndarray,
    cp: np.ndarray,
    c_series: np.ndarray,
    settings: AnalysisSettings,
    result: SampleResult,
) -> None:
    """Where the electrode resistance starts to bend the reading (``fit_range = "auto"``)."""
    if np.array_equal(cp, c_series, equal_nan=True):
        result.notes.append(
            "fit range auto: no RC correction for this log, so no electrode-resistance onset "
            "can be seen; its whole range is taken as linear"
        )
        return
    try:
        found = measurement.rc_nonlinearity_onset(
            strain, cp, c_series, n_sigma=settings.nonlinearity_sigma
        )
    except StretchcapError as exc:
        raise StretchcapError(f"fit range auto: {exc}") from None
    result.rc_onset_strain = found.onset_strain


# ---------------------------------------------------------------------------------------------
# plausibility (the thresholds are ours, in stretchcap.paper; docs/exit-codes.md)


def _suspect(result: SampleResult, note: str) -> None:
    """Record a failed plausibility check: in the notes, and in ``suspect`` for ``strict``."""
    result.notes.append(note)
    result.suspect.append(note)


def _refuse_geometry(sample: Sample, design: Design) -> None:
    """Refuse a design whose tab is longer than its gauge (the tab correction would remove
    more than the gauge holds)."""
    if design.tab_length > design.length:
        raise StretchcapError(
            f"sample {sample.id}: refused: design {design.name}'s tab length "
            f"{design.tab_length * 1e3:g} mm is longer than its gauge {design.length * 1e3:g} mm"
        )


def _check_c0(sample: Sample, measured: float, predicted: float, result: SampleResult) -> None:
    """C0 at rest against the C0 the geometry predicts (tabs included)."""
    lo, hi = paper.C0_FACTOR_RANGE
    factor = measured / predicted if predicted > 0 else float("inf")
    if not lo <= factor <= hi:
        _suspect(
            result,
            f"C0 at rest {measured * 1e12:.4g} pF is {factor:.3g} × the "
            f"{predicted * 1e12:.4g} pF its design's geometry predicts (outside {lo:g}–{hi:g}): "
            "wrong design, geometry or units?",
        )


def _check_log_end(
    sample: Sample, extension: np.ndarray, result: SampleResult, load: np.ndarray | None = None
) -> None:
    """L0 against the extension at the largest strain; a tensile log cut short (not one
    whose ``load`` peaked before its end); an LCR log that ends before the test."""
    finite = extension[np.isfinite(extension)]
    if finite.size == 0:
        return
    test_max = float(np.max(finite)) / sample.l0
    if test_max > paper.MAX_PLAUSIBLE_STRAIN:
        raise StretchcapError(
            f"sample {sample.id}: refused: the largest extension {np.max(finite) * 1e3:.4g} mm "
            f"over L0 {sample.l0 * 1e3:.4g} mm is a strain of {test_max:.3g} (above "
            f"{paper.MAX_PLAUSIBLE_STRAIN:g}): L0 or the extension is in the wrong unit"
        )
    if _cut_short(finite) and not _load_peaked(load):
        _suspect(
            result,
            f"the tensile log ends while the extension still rises ({100 * test_max:.0f} % "
            "strain at its last row): the test was cut short, analysed over the part recorded",
        )
    if np.isfinite(result.max_strain) and result.max_strain < paper.LOG_END_FRACTION * test_max:
        _suspect(
            result,
            f"the LCR log ends at {100 * result.max_strain:.0f} % strain, before the test's "
            f"largest strain {100 * test_max:.0f} %",
        )


def _cut_short(extension: np.ndarray) -> bool:
    """Whether a tensile log ends while its extension still rises at the loading rate: its
    largest value in the last :data:`~stretchcap.paper.CUT_SHORT_TAIL_ROWS` rows and their
    median step above :data:`~stretchcap.paper.CUT_SHORT_RATE_FRACTION` of the loading's."""
    tail = paper.CUT_SHORT_TAIL_ROWS
    if extension.size < 4 * tail or int(np.argmax(extension)) < extension.size - tail:
        return False
    step = np.diff(extension)
    loading = step[step > 0]
    return bool(
        loading.size
        and np.median(step[-tail:]) > paper.CUT_SHORT_RATE_FRACTION * np.median(loading)
    )


def _load_peaked(load: np.ndarray | None) -> bool:
    """Whether a tensile log's load reached its largest value before its last
    :data:`~stretchcap.paper.CUT_SHORT_TAIL_ROWS` rows: the test ended by the material (past
    its peak load, necking or breaking while the crosshead still moves), not cut short."""
    if load is None:
        return False
    finite = load[np.isfinite(load)]
    return bool(finite.size) and int(np.argmax(finite)) < finite.size - paper.CUT_SHORT_TAIL_ROWS


def _check_l0(sample: Sample, design: Design, result: SampleResult) -> None:
    """L0 against the design's stretchable length (gauge and both transitions)."""
    lo, hi = paper.L0_FACTOR_RANGE
    length = design.length + 2 * design.transition_length
    factor = sample.l0 / length
    if not lo <= factor <= hi:
        _suspect(
            result,
            f"L0 {sample.l0 * 1e3:.4g} mm is {factor:.3g} × its design's stretchable length "
            f"{length * 1e3:.4g} mm (outside {lo:g}–{hi:g}): L0 in the wrong unit?",
        )


def _check_frames_listed(sample: Sample, frame_times: pd.DataFrame, result: SampleResult) -> None:
    """Frames in the folder that the frame-time file does not list, and the reverse; a
    listed frame whose header declares more than :data:`stretchcap.paper.MAX_IMAGE_PIXELS`
    refuses the sample (InputFileError naming it: ``check`` refuses it alike)."""
    assert sample.frames is not None
    folder = Path(sample.frames)
    if not folder.is_dir():
        return
    images = {p.name for p in folder.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES}
    listed = {str(n) for n in frame_times["frame"]}
    unlisted, missing = sorted(images - listed), sorted(listed - images)
    if unlisted:
        _suspect(
            result,
            f"{len(unlisted)} frame(s) absent from the frame-time file, not used "
            f"(first: {unlisted[0]})",
        )
    if missing:
        _suspect(
            result,
            f"{len(missing)} frame(s) of the frame-time file absent from the frames folder "
            f"(first: {missing[0]})",
        )
    for name in sorted(listed & images):
        refuse_oversized(folder / name)


def _series_capacitance(
    rec: pd.DataFrame, function: str, settings: AnalysisSettings, result: SampleResult
) -> np.ndarray:
    """The series-model capacitance of the LCR readings (the electrode-resistance artifact
    corrected): Cs = Cp (1 + D²) for Cp-D logs, the Rp equivalent for Cp-Rp logs at the
    excitation frequency, Cs as read for series-mode logs; a note where it cannot be done."""
    c = rec["capacitance_f"].to_numpy(float)
    function = function.upper()
    if not settings.rc_correction or function.startswith("CS"):
        return c
    if "dissipation" in rec:
        return np.asarray(measurement.series_capacitance(c, rec["dissipation"].to_numpy(float)))
    if "resistance_ohm" in rec and function == "CPRP":
        rp = rec["resistance_ohm"].to_numpy(float)
        return np.asarray(measurement.series_capacitance_from_rp(c, rp, settings.lcr_frequency_hz))
    result.notes.append(f"{function} log without D or Rp: Cp used without the RC correction")
    return c


def _roi_mm(sample: Sample, settings: AnalysisSettings) -> float:
    """The gauge's measuring window along the length for the sample's view [mm]."""
    return settings.width_roi_mm if sample.view == "width" else settings.thickness_roi_mm


def _gauge(
    sample: Sample,
    px_per_mm: float,
    frames: pd.DataFrame,
    strain: np.ndarray,
    settings: AnalysisSettings,
    at_levels: list[int],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[int, tuple[float, ...]]]:
    """The gauged width or thickness of every frame [mm, as the gauge gives it], the random
    part of its standard uncertainty [mm], its flags, and the values at the edge levels of
    the frames ``at_levels`` [mm]."""
    assert sample.frames is not None and sample.view is not None  # the manifest ensures both
    paths = [Path(sample.frames) / str(name) for name in frames["frame"]]
    roi = _roi_mm(sample, settings)
    gauged, levels = imaging.gauge_frames(
        paths,
        kind=sample.view,
        px_per_mm=px_per_mm,
        roi_mm=roi,
        workers=1,
        stretches=(1.0 + strain).tolist() if sample.view == "thickness" else None,
        roi_centre_mm=settings.width_roi_centre_mm if sample.view == "width" else 0.0,
        at_levels=at_levels,
    )
    value = gauged[f"{sample.view}_mm"].to_numpy(float)
    u = gauged[f"{sample.view}_u_mm"].to_numpy(float)
    flags = gauged["flags"].fillna("").astype(str).to_numpy()
    return value, u, flags, levels


def _level_frames(strain: np.ndarray, settings: AnalysisSettings) -> list[int]:
    """The frames measured at the edge levels (at most :data:`~stretchcap.paper.GAUGE_SYS_FRAMES`):
    the first and last at rest (the reference's: two, so that one flagged frame does not
    leave the systematic part unmeasured) and the others spread over the frames that give
    ν, the last of them included (the largest strain of a pull)."""
    rest = np.flatnonzero(np.abs(strain) < max(settings.rest_strain, _MIN_REST_STRAIN_FRAMES))
    loaded = np.flatnonzero(strain >= settings.min_nu_strain)
    chosen = sorted({int(rest[0]), int(rest[-1])}) if rest.size else []
    if loaded.size:
        spread = imaging.level_frames(loaded.size, paper.GAUGE_SYS_FRAMES - len(chosen))
        chosen += [int(loaded[i]) for i in spread]
    return sorted(set(chosen))


def _frame_mask(
    frames: pd.DataFrame,
    settings: AnalysisSettings,
    result: SampleResult,
    windows: list[tuple[float, float]] | None,
) -> np.ndarray:
    """The frames that give ν: start to peak strain for a single pull; on a cyclic test the
    frames of one loading branch (:func:`stretchcap.pipeline.cycles.frame_window`) and those
    at rest before it (the reference)."""
    strain = frames["strain"].to_numpy(float)
    if windows is None or result.cycles is None:
        return _loading(strain)
    t = frames["time_s"].to_numpy(float)
    lo, hi = frame_window(result.cycles, windows, t)
    at_rest = np.abs(strain) < max(settings.rest_strain, _MIN_REST_STRAIN_FRAMES)
    return np.isfinite(strain) & (t <= hi) & ((t >= lo) | at_rest)


def _frame_ratios(
    sample: Sample,
    frames: pd.DataFrame,
    settings: AnalysisSettings,
    result: SampleResult,
    windows: list[tuple[float, float]] | None = None,
    trace: SampleTrace | None = None,
) -> pd.DataFrame:
    """Per-frame ν of the loading frames, against the median dimension of the rest frames,
    with its standard uncertainty from the gauge's (:func:`_ratio_uncertainties`); ``trace``
    gets the frames, the scale and the measuring window the gauge used."""
    if sample.px_per_mm is None:
        raise StretchcapError(f"sample {sample.id}: no px_per_mm (sample or [camera])")
    strain = frames["strain"].to_numpy(float)
    load = _frame_mask(frames, settings, result, windows)
    frames = frames[load]
    strain = strain[load]
    if trace is not None:
        assert sample.frames is not None
        trace.frames = [(Path(sample.frames) / str(f), float(e))
                        for f, e in zip(frames["frame"], strain, strict=True)]  # fmt: skip
        trace.view, trace.px_per_mm = sample.view, sample.px_per_mm
        trace.roi_mm = _roi_mm(sample, settings)
        trace.roi_centre_mm = settings.width_roi_centre_mm if sample.view == "width" else 0.0
    value, u, flags, levels = _gauge(
        sample, sample.px_per_mm, frames, strain, settings, _level_frames(strain, settings)
    )
    serious = np.array([imaging.serious(f) for f in flags], dtype=bool)
    good = ~serious & np.isfinite(value) & np.isfinite(strain)
    if not good.any():
        raise StretchcapError(
            f"sample {sample.id}: the gauge found no {sample.view} in any frame "
            f"(first flag: {flags[0] or 'none'})"
        )
    if (~good).any():
        result.notes.append(f"{int((~good).sum())} of {good.size} frames flagged and left out")
    at_rest = good & (np.abs(strain) < max(settings.rest_strain, _MIN_REST_STRAIN_FRAMES))
    if not at_rest.any():
        raise StretchcapError(f"sample {sample.id}: no usable frame at rest for the reference")
    ref = float(np.median(value[at_rest]))
    lateral = value / ref - 1.0
    usable = good & (strain >= settings.min_nu_strain)
    nu_h = np.full(strain.shape, np.nan)
    nu_c = np.full(strain.shape, np.nan)
    nu_h[usable] = hencky(strain[usable], lateral[usable])
    nu_c[usable] = cauchy(strain[usable], lateral[usable])
    u_h, u_c = _ratio_uncertainties(strain, value, u, ref, at_rest, usable)
    sys_h, sys_c = _ratio_systematics(strain, value, levels, at_rest, usable)
    if note := _unknown_systematic_note(sys_h, usable, levels, good):
        result.notes.append(note)
    return pd.DataFrame(
        {
            "frame": frames["frame"].astype(str).to_numpy(),
            "strain": strain,
            "dimension_m": value * 1e-3,
            "nu_hencky": nu_h,
            "nu_cauchy": nu_c,
            # an unknown systematic part (NaN, with the note above): the random part alone
            "nu_hencky_u": np.hypot(u_h, np.nan_to_num(sys_h)),
            "nu_cauchy_u": np.hypot(u_c, np.nan_to_num(sys_c)),
            "flags": flags,
            "nu_hencky_u_sys": sys_h,
            "nu_cauchy_u_sys": sys_c,
        }
    )


def _unknown_systematic_note(
    sys_h: np.ndarray, usable: np.ndarray, levels: dict[int, tuple[float, ...]], good: np.ndarray
) -> str | None:
    """The note for frames that give ν but whose u_sys(ν) is unknown (NaN: no usable frame
    at rest and none loaded measured at the edge levels), whose u(ν) is then the random part
    alone; None when every such frame has it."""
    unknown = int((usable & ~np.isfinite(sys_h)).sum())
    if not unknown:
        return None
    measured = sorted(levels)
    flagged = sum(not good[i] for i in measured)
    why = (
        f"all {flagged} frames measured at the edge levels were flagged"
        if measured and flagged == len(measured)
        else "no usable frame at rest and none giving ν were measured at the edge levels"
    )
    return (
        f"the gauge's systematic part is unknown on {unknown} of {int(usable.sum())} frames "
        f"giving ν ({why}): their u(ν) is the random part alone, nu_hencky_u_sys NaN"
    )


def _ratio_uncertainties(
    strain: np.ndarray,
    value: np.ndarray,
    u: np.ndarray,
    ref: float,
    at_rest: np.ndarray,
    usable: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """u(ν) (Hencky, Cauchy) of each usable frame from the gauge's u of its value and of the
    reference, the median of the m rest frames: u(w₀) = √(π/2) · rms(u)/√m (the standard
    error of a median of normal values, √(π/2) times that of their mean; Kendall & Stuart,
    *The Advanced Theory of Statistics* vol. 1, §10.10); NaN elsewhere."""
    m = int(at_rest.sum())
    u_ref = float(np.sqrt(np.pi / 2 * np.nanmean(u[at_rest] ** 2) / m))
    out = []
    for definition in ("hencky", "cauchy"):
        nu_u = np.full(strain.shape, np.nan)
        nu_u[usable] = ratio_uncertainty(
            strain[usable], value[usable], u[usable], ref, u_ref, definition
        )
        out.append(nu_u)
    return out[0], out[1]


def _ratio_systematics(
    strain: np.ndarray,
    value: np.ndarray,
    levels: dict[int, tuple[float, ...]],
    at_rest: np.ndarray,
    usable: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The systematic part of u(ν) (Hencky, Cauchy) of each usable frame: half the range of
    ν over the gauge's own reading and the readings its edge levels give, each applied to
    the frame and to the reference alike (:func:`stretchcap.poisson.ratio_spread`). The
    readings are ``measure``'s (:func:`stretchcap.imaging.systematic_readings`, from the
    frames ``levels`` at rest or giving ν); each reading's reference is the median of its
    readings at rest, as the value's is. NaN where no rest frame and no loaded frame were
    measured at the levels, and on frames that give no ν."""
    sys_h, sys_c = np.full(strain.shape, np.nan), np.full(strain.shape, np.nan)
    knots = {i: v for i, v in levels.items() if at_rest[i] or usable[i]}
    if not any(at_rest[i] for i in knots) or not any(usable[i] for i in knots):
        return sys_h, sys_c
    readings = imaging.systematic_readings(value, knots)
    if readings.shape[1] < 2:
        return sys_h, sys_c
    lateral = readings[usable] / np.median(readings[at_rest], axis=0) - 1.0
    sys_h[usable] = ratio_spread(strain[usable], lateral, "hencky")
    sys_c[usable] = ratio_spread(strain[usable], lateral, "cauchy")
    return sys_h, sys_c
