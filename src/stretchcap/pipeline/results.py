"""The pipeline's records and its typed decisions, imported by every step and by the report.

The records (:class:`SampleResult`, :class:`DesignSummary`, :class:`CampaignResult`) hold SI
values (strain as a fraction, m, F, s); the field's units (mm, pF) appear only where the
pipeline writes files (:mod:`stretchcap.pipeline.outputs`) and in the ``results`` mapping,
which *is* ``results.json`` and keeps its keys and units (``docs/results.md``).

The decisions that steer the pipeline are typed, never parsed back from display text: where
a design's ratios come from (:class:`RatioSource`), what part a design plays
(:class:`DesignRole`), and the names of the curves the pipeline draws and the report picks
(``MEASURED_FIT``, ``STANDARD_NU``, ...).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from stretchcap import paper
from stretchcap._output import fit_text
from stretchcap.errors import StretchcapError
from stretchcap.io.analysis_table import ANALYSIS_KEYS, analysis_value

__all__ = [
    "SCHEMA_VERSION",
    "RECORD_VERSION",
    "VIEW_DIRECTION",
    "STANDARD",
    "SourceKind",
    "RatioSource",
    "DesignRole",
    "MEASURED_FIT",
    "ISOTROPIC",
    "EMPIRICAL",
    "STANDARD_NU",
    "TRANSITION_CORRECTED",
    "THICKNESS_EXTRAPOLATED",
    "LAMINATE",
    "AnalysisSettings",
    "SampleTrace",
    "SampleFigures",
    "SampleResult",
    "DesignSummary",
    "CampaignResult",
    "band_flags",
]

SCHEMA_VERSION = 6
"""Version of the ``results.json`` schema (``docs/results.md``). 6: optional
``designs.NAME.truth_curve`` (the physical lab's C/C0 curves) and the cycle records'
``span_drift_pf``, which DESIGN.md's rule (new keys raise the version) asks for. 5: the gauge's u(ν) holds
its systematic part (the spread over edge levels) with the random one, and gives it alone in
``poisson.nu_w|nu_t.gauge_u_sys_median`` and ``samples.ID.nu_hencky_u_sys_median``. 4: optional
``designs.NAME.truth_error``, ``truth_poisson``, ``truth_strain`` and ``truth_c_over_c0``
for a campaign of the physical lab (``truth/physics.json``). 3: a ``samples`` table
(every sample's ``notes``, ``suspect`` checks and ``excluded`` reason) and
``manifest_samples`` (samples per design in the manifest); ``excluded_samples`` is kept for
one release. 2: ``poisson.source`` is a
machine value (:attr:`RatioSource.value`) with its display text in ``poisson.source_text``;
version 1 held the display text in ``source``."""

RECORD_VERSION = 4
"""Layout of :class:`SampleResult` (4: ``rc_onset_strain``; 3: the ``cycles`` record; 2: SI
columns); a cached record of another layout is recomputed."""

VIEW_DIRECTION = {"width": "w", "thickness": "t"}
"""Camera view → the direction of the ratio it measures (ν_w, ν_t)."""

STANDARD = "standard"
"""Name of the paper's standard sensor design: the reference of the prediction-only designs
when its ratios were measured, and the design the report's single-design figures show."""

# ---------------------------------------------------------------------------------------------
# curve names (the ``curve`` column of models.csv; the report picks curves by these)

MEASURED_FIT = "measured fit"
"""The linear fit of the measured capacitance with its 95 % band (the paper's Figure 2a)."""

ISOTROPIC = "isotropic"
"""The isotropic model (Eq 6); also a key of :func:`stretchcap.capacitance.paper_model_set`."""

EMPIRICAL = "empirical"
"""The empirical model (Eq 5 with the design's fitted ν(ε)); bootstrap band of measured designs."""

STANDARD_NU = "empirical (standard ν)"
"""A prediction-only design's empirical model with the reference design's ν(ε)."""

TRANSITION_CORRECTED = "empirical (transition-corrected)"
""":data:`STANDARD_NU` with the transition-area correction (the paper's Figure 3a)."""

THICKNESS_EXTRAPOLATED = "empirical (thickness-extrapolated ν)"
"""The empirical model with ν by the rule of mixtures at the design's thickness (Figure 3b)."""

LAMINATE = "laminate"
"""The layer-stack model identified on the reference design (:mod:`stretchcap.laminate`)."""


# ---------------------------------------------------------------------------------------------
# decisions


class SourceKind(StrEnum):
    """Where a design's Poisson's ratios come from."""

    MEASURED = "measured"
    """Both directions fitted to the design's own frames."""
    COMPLEMENT = "complement"
    """One direction fitted to the design's frames, the other K − ν (no view of it)."""
    FROM = "from"
    """Taken from another design (the reference); the design measured none."""


_DERIVED_TEXT = {
    "nu_w": ("ν_w", "ν_t", "width"),
    "nu_t": ("ν_t", "ν_w", "thickness"),
}


@dataclass(frozen=True)
class RatioSource:
    """The source of a design's ratios: a machine :attr:`value` and its display :attr:`text`.

    Parameters
    ----------
    kind : SourceKind
    design : str, optional
        The design the ratios were taken from (``kind`` FROM).
    derived : {"nu_w", "nu_t"}, optional
        The direction that came from the sum (``kind`` COMPLEMENT).
    incompressible_sum : float, optional
        K of that sum ν_w + ν_t [-] (``kind`` COMPLEMENT).
    """

    kind: SourceKind
    design: str | None = None
    derived: str | None = None
    incompressible_sum: float | None = None

    @classmethod
    def measured(cls) -> RatioSource:
        """Both directions measured."""
        return cls(SourceKind.MEASURED)

    @classmethod
    def complement(cls, derived: str, incompressible_sum: float) -> RatioSource:
        """``derived`` (``"nu_w"`` or ``"nu_t"``) = K − the measured one."""
        if derived not in _DERIVED_TEXT:
            raise ValueError(f"derived {derived!r}: expected 'nu_w' or 'nu_t'")
        return cls(SourceKind.COMPLEMENT, derived=derived, incompressible_sum=incompressible_sum)

    @classmethod
    def from_design(cls, design: str) -> RatioSource:
        """Taken from ``design``."""
        return cls(SourceKind.FROM, design=design)

    @property
    def is_measured(self) -> bool:
        """The design's own frames gave its ratios (at least one direction)."""
        return self.kind in (SourceKind.MEASURED, SourceKind.COMPLEMENT)

    @property
    def value(self) -> str:
        """The stable machine value of ``results.json``: ``"measured"``, ``"complement"`` or
        ``"from:<design>"``."""
        if self.kind is SourceKind.FROM:
            return f"{SourceKind.FROM}:{self.design}"
        return str(self.kind)

    @property
    def text(self) -> str:
        """Display text, as the CLI and the report print it."""
        if self.kind is SourceKind.FROM:
            return f"from {self.design}"
        if self.kind is SourceKind.COMPLEMENT:
            derived, measured, view = _DERIVED_TEXT[str(self.derived)]
            k = self.incompressible_sum
            return f"measured ({derived} = {k:g} − {measured}: no {view} view)"
        return "measured"


class DesignRole(StrEnum):
    """The part a design plays in a campaign."""

    MEASURED = "measured"
    """Its ratios come from its own frames."""
    PREDICTED = "predicted"
    """Prediction-only: no ratio measurement, its ratios come from the reference design."""
    REFERENCE = "reference"
    """The measured design the prediction-only designs take their ratios from."""


# ---------------------------------------------------------------------------------------------
# settings


@dataclass(frozen=True)
class AnalysisSettings:
    """Settings of the analysis. The paper's choices are marked; the rest are ours.

    The defaults come from :mod:`stretchcap.paper`; a campaign's ``[analysis]`` table and
    the command line's options set them (:meth:`layered`, ``docs/manifest.md``). Every value
    is checked as the manifest's are (:func:`stretchcap.io.analysis_table.analysis_value`).
    The region lengths are in mm, as in ``results.json``'s ``settings`` and the cache key;
    :attr:`width_roi` and :attr:`thickness_roi` give them in m.

    Attributes
    ----------
    fit_range : (float, float) or "auto"
        Strain range of the linear fit of the measured C [-] (the paper: 0–100 %); "auto"
        fits from 0 to where the electrode-resistance nonlinearity starts
        (:func:`stretchcap.measurement.rc_nonlinearity_onset`, per sample; a design takes
        the lowest onset of its samples, its whole range where none has one).
    nonlinearity_sigma : float
        n of the automatic fit range: the nonlinearity starts where it leaves n σ of the
        low-strain scatter (ours: 3).
    constant_nu_strain : float
        Strain whose ν the constant-ν models use [-] (the paper: 5 %).
    min_nu_strain : float
        Frames below this strain give no ν [-] (ours: 2.5 %; ν is 0/0 at rest and the
        gauge's noise dominates below it).
    grid_step : float
        Step of the common strain grid of the sample means [-] (ours: 5 %, the paper's frame
        step).
    width_roi_mm : float
        Length of the region the width is averaged over [mm] (the paper: 40–45 mm).
    width_roi_centre_mm : float
        Centre of that region along the sample, from the frame's centre [mm]; positive
        towards the frame's bottom (length vertical) or right (horizontal) (ours: 0).
    thickness_roi_mm : float
        Length of the tracked region in side views [mm] (ours: 2 mm, a quarter of the
        virtual lab's 8 mm view, so that the material stays in view from frame to frame).
    transition_threshold : float
        Share of the stretchable length above which the transition correction is applied
        [-] (the paper: "more than 10 %").
    transition_factor : float
        Transition strain over gauge strain [-] (the paper: 0.5).
    incompressible_sum : float or None
        K of ``empirical-incompressible`` [-]; None takes the design's measured mean
        ν_w + ν_t, or the paper's 0.94 where it has only one direction.
    rest_strain : float
        Readings below this strain count as "at rest" for C_total(0) and the reference
        dimension [-] (ours: 0.2 %).
    bootstrap : int
        Bootstrap resamples over samples for the 95 % bands (ours: 200).
    seed : int
        Seed of the bootstrap.
    rc_correction : bool
        Correct Cp with the series RC model, C_s = C_p (1 + D²) where D is logged or its Rp
        equivalent where Rp is.
    lcr_frequency_hz : float
        Excitation frequency of Cp-Rp logs, for the Rp form of the correction [Hz] (the
        paper: 400 Hz).
    cycle : "settled" or int
        On a cyclic test (``docs/cycles.md``), the cycle whose loading branch feeds the ν and
        C fits: ``"settled"`` (the first cycle after the metrics settle; ours) or a cycle
        number (0-based). Single-pull tests ignore it.
    """

    fit_range: tuple[float, float] | str = paper.FIT_RANGE
    nonlinearity_sigma: float = paper.NONLINEARITY_SIGMA
    constant_nu_strain: float = paper.CONSTANT_NU_STRAIN
    min_nu_strain: float = paper.MIN_NU_STRAIN
    grid_step: float = paper.GRID_STEP
    width_roi_mm: float = paper.WIDTH_ROI * 1e3
    width_roi_centre_mm: float = paper.WIDTH_ROI_CENTRE * 1e3
    thickness_roi_mm: float = paper.THICKNESS_ROI * 1e3
    transition_threshold: float = paper.TRANSITION_THRESHOLD
    transition_factor: float = paper.TRANSITION_FACTOR
    incompressible_sum: float | None = None
    rest_strain: float = paper.REST_STRAIN
    bootstrap: int = paper.BOOTSTRAP_DRAWS
    seed: int = paper.SEED
    rc_correction: bool = True
    lcr_frequency_hz: float = paper.LCR_FREQUENCY
    cycle: int | str = paper.CYCLE_FIT_DEFAULT

    def __post_init__(self) -> None:
        for key in ANALYSIS_KEYS:  # checked as the manifest's values, normalised in place
            object.__setattr__(self, key, analysis_value(key, getattr(self, key)))

    @classmethod
    def layered(cls, *layers: Mapping[str, Any] | None) -> AnalysisSettings:
        """The defaults with each layer's values on top, in order (the manifest's
        ``[analysis]`` table, then the command line's options); None values are not set.

        Raises
        ------
        StretchcapError
            An unknown key (with the known ones) or a bad value (``key = value: why``).
        """
        values: dict[str, Any] = {}
        for layer in layers:
            for key, value in (layer or {}).items():
                if value is not None:
                    values[key] = analysis_value(key, value)
        return cls(**values)

    @classmethod
    def resolve(
        cls, table: Mapping[str, Any], given: AnalysisSettings | Mapping[str, Any] | None = None
    ) -> AnalysisSettings:
        """The settings that apply to a campaign whose ``[analysis]`` table is ``table``:
        ``given`` as it is when it is an :class:`AnalysisSettings`; else the defaults, the
        table on top, and ``given`` (a mapping: the command line's options) on top of that."""
        if isinstance(given, AnalysisSettings):
            return given
        return cls.layered(table, given)

    @property
    def auto_fit_range(self) -> bool:
        """The fit range is detected per design (``fit_range = "auto"``)."""
        return self.fit_range == "auto"

    @property
    def fit_bounds(self) -> tuple[float, float]:
        """:attr:`fit_range` as (low, high); with ``"auto"`` the range is found per design
        (:func:`stretchcap.pipeline.design.design_fit_range`), which this refuses."""
        if isinstance(self.fit_range, str):
            raise StretchcapError('fit_range "auto": found per design, not a setting\'s bounds')
        return self.fit_range

    @property
    def width_roi(self) -> float:
        """:attr:`width_roi_mm` [m]."""
        return self.width_roi_mm * 1e-3

    @property
    def thickness_roi(self) -> float:
        """:attr:`thickness_roi_mm` [m]."""
        return self.thickness_roi_mm * 1e-3

    def to_dict(self) -> dict[str, Any]:
        """The settings as plain values (``results.json``'s ``settings``, the cache key)."""
        return asdict(self)


# ---------------------------------------------------------------------------------------------
# records


@dataclass
class SampleTrace:
    """What a sample's per-sample figures need from its analysis (SI; filled as it goes).

    Data only: the pipeline fills it while it analyses the sample, and the figure hook that
    the caller passes (:class:`stretchcap.pipeline.outputs.FigureWriter`, the report's
    :func:`stretchcap.report.samples.draw_sample_figures`) draws from it in the worker.

    Attributes
    ----------
    tensile_time_s, extension_m : ndarray or None
        The tensile record [s], [m].
    lcr_time_s, capacitance_f : ndarray or None
        The LCR readings on the tensile clock [s] and Cp as logged [F].
    offset_s, offset_std_s : float
        The clock offset and its uncertainty [s].
    rc_strain, cs_over_cp : ndarray or None
        Strain [-] and C_s/C_p [-] of the loading readings.
    frames : list of (path, strain)
        The loading frames in order, with their strain [-].
    view : str or None
    px_per_mm, roi_mm : float
        The gauge's scale [px/mm] and measuring window [mm].
    roi_centre_mm : float
        The width window's centre from the frame's centre [mm] (``width_roi_centre_mm``).
    """

    tensile_time_s: np.ndarray | None = None
    extension_m: np.ndarray | None = None
    lcr_time_s: np.ndarray | None = None
    capacitance_f: np.ndarray | None = None
    offset_s: float = float("nan")
    offset_std_s: float = float("nan")
    rc_strain: np.ndarray | None = None
    cs_over_cp: np.ndarray | None = None
    frames: list[tuple[Path, float]] = field(default_factory=list)
    view: str | None = None
    px_per_mm: float = float("nan")
    roi_mm: float = float("nan")
    roi_centre_mm: float = 0.0


SampleFigures = Callable[[SampleTrace, str], dict[str, bytes]]
"""What draws a sample's figures in its worker: ``draw(trace, sample_id)`` → name → PNG bytes
(:func:`stretchcap.report.samples.draw_sample_figures`); it raises StretchcapError, OSError or
ValueError for a figure it cannot draw. It travels to the worker, so it must pickle (a
module-level function or a method of a module-level class)."""


@dataclass
class SampleResult:
    """What one sample gives: per-frame ratios and the corrected capacitance, or why not.

    Attributes
    ----------
    id, design : str
        The sample and its design.
    view : str or None
        Its camera view (``"width"`` or ``"thickness"``; None without frames).
    frames : pandas.DataFrame or None
        One row per frame while loading: ``frame``, ``strain`` [-], ``dimension_m`` (the
        gauged width or thickness [m]), ``nu_hencky``, ``nu_cauchy`` [-] (NaN where the
        frame gives none), ``flags``, ``nu_hencky_u``, ``nu_cauchy_u`` [-] (the gauge's
        standard uncertainty of that ν: its random and systematic parts in quadrature) and
        ``nu_hencky_u_sys``, ``nu_cauchy_u_sys`` [-] (the systematic part alone: the spread
        over edge levels).
    capacitance : pandas.DataFrame or None
        One row per LCR reading while loading: ``time_s`` [s], ``strain`` [-], ``c_raw_f``
        (Cp as logged [F]) and ``c_active_f`` (series-RC and tab corrected [F]).
    offset_s, offset_std_s : float
        Clock offset of the LCR log against the tensile log and its uncertainty [s].
    max_strain : float
        Largest strain of the corrected capacitance record [-].
    rc_onset_strain : float
        With ``fit_range = "auto"``: where the electrode-resistance nonlinearity starts
        (:func:`stretchcap.measurement.rc_nonlinearity_onset`) [-]; NaN where it never
        leaves n σ, or without the automatic fit range.
    notes : list of str
        What the reading and gauging noted (assumed units, frames left out, ...).
    suspect : list of str
        Plausibility checks the sample failed (C0 far from the geometry's, a log that ends
        early, ...; ``docs/exit-codes.md``): also in ``notes``; ``strict`` excludes the
        sample for them.
    cycles : dict or None
        A cyclic test's cycle record (SI, JSON values; :func:`stretchcap.pipeline.cycles.
        cycle_record`, with ``fit_cycle`` and ``frames_cycle``); None for a single pull.
    error : str or None
        Why the sample is left out; None when it is usable.
    figures : mapping
        The report's per-sample figures drawn in the worker, name → PNG bytes
        (:mod:`stretchcap.report.samples`; cached beside the record). A result that comes
        back from its worker holds them as the files the worker wrote
        (:class:`~stretchcap.pipeline.figure_cache.FigureFiles`: read on access).
    drawn : bool
        The figures were drawn, or could not be drawn from these inputs (a note says why):
        a cache entry so marked is served as it is. False: not asked for, or a file the
        drawing read could not be read (the file system's fault, perhaps passing), so that
        the next run draws them again.
    figures_skipped : bool
        The figure writer did not ask for this sample's figures (the report's
        ``--sample-figures``: a sample with no flag, :attr:`flagged`, under ``flagged``, or
        every sample under ``none``), so none were drawn. Decided in the sample's worker for
        each run, not cached: a later run that asks for them draws them.
    record_version : int
        :data:`RECORD_VERSION` of the code that made it (the cache checks it).
    """

    id: str
    design: str
    view: str | None
    frames: pd.DataFrame | None = None
    capacitance: pd.DataFrame | None = None
    offset_s: float = float("nan")
    offset_std_s: float = float("nan")
    max_strain: float = float("nan")
    rc_onset_strain: float = float("nan")
    notes: list[str] = field(default_factory=list)
    suspect: list[str] = field(default_factory=list)
    cycles: dict[str, Any] | None = None
    error: str | None = None
    figures: Mapping[str, bytes] = field(default_factory=dict, repr=False)
    drawn: bool = False
    figures_skipped: bool = False
    record_version: int = RECORD_VERSION

    @property
    def ok(self) -> bool:
        """The sample is usable (no ``error``)."""
        return self.error is None

    @property
    def flagged(self) -> bool:
        """Its analysis raised something a reviewer checks: the sample is excluded
        (``error``), failed a plausibility check (``suspect``) or has a note (frames the
        gauge flagged and left out, an assumed unit, a log without D or Rp, an acquisition
        cut short, ...). The report draws the per-sample figures of these samples by
        default (``analyze --sample-figures flagged``)."""
        return self.error is not None or bool(self.suspect) or bool(self.notes)

    @cached_property
    def arrays(self) -> dict[str, np.ndarray]:
        """The columns the design statistics use, as (strain, value) rows (finite ν only):
        ``nu_hencky``, ``nu_cauchy`` [-] and ``capacitance`` [F], computed once."""
        out: dict[str, np.ndarray] = {}
        if self.frames is not None:
            strain = self.frames["strain"].to_numpy(float)
            for column in ("nu_hencky", "nu_cauchy"):
                nu = self.frames[column].to_numpy(float)
                ok = np.isfinite(nu)
                out[column] = np.stack([strain[ok], nu[ok]])
        if self.capacitance is not None:
            out["capacitance"] = np.stack(
                [
                    self.capacitance["strain"].to_numpy(float),
                    self.capacitance["c_active_f"].to_numpy(float),
                ]
            )
        return out


@dataclass
class DesignSummary:
    """Everything the outputs need for one design.

    Attributes
    ----------
    name : str
    results : dict
        The design's entry of ``results.json`` (its keys and units: pF, fractions).
    poisson_mean : pandas.DataFrame
        Mean ± std of ν over the samples on the common grid: ``design``, ``direction``,
        ``definition``, ``strain``, ``mean``, ``std``, ``n``.
    curves : pandas.DataFrame
        Every curve on the design's strain grid: ``design``, ``curve``, ``strain`` [-],
        ``capacitance_f``, ``lower_f``, ``upper_f`` [F] (NaN where there is no band).
    model_params : dict
        Curve name → the capacitance model and its parameters (``{"model": ..., ...}``).
    c0 : float
        Active capacitance at rest from the measured fit [F].
    max_strain : float
        Median over the samples of their largest strain [-].
    draws : list of dict
        The bootstrap draws of the banded model's parameters (``c0`` [F], ``nu_w``,
        ``nu_t``); empty without a band.
    source : RatioSource or None
        Where the design's ratios come from.
    role : DesignRole
        The part the design plays (set to REFERENCE on the design the predictions use).
    """

    name: str
    results: dict[str, Any]
    poisson_mean: pd.DataFrame
    curves: pd.DataFrame
    model_params: dict[str, dict[str, Any]]
    c0: float
    max_strain: float
    draws: list[dict[str, Any]]
    source: RatioSource | None = None
    role: DesignRole = DesignRole.MEASURED


def band_flags(design: Mapping[str, Any]) -> list[str]:
    """The flags of a design's bands from its ``results.json`` entry: ``band-from-one-sample``
    (:data:`stretchcap.calibration.FLAG_BAND_ONE_SAMPLE`) when ν_w or ν_t rests on one
    sample, so that its scatter is in no band (none is drawn when both do)."""
    from stretchcap.calibration.model import FLAG_BAND_ONE_SAMPLE

    poisson = design.get("poisson") or {}
    counts = [(poisson.get(k) or {}).get("n_samples") for k in ("nu_w", "nu_t")]
    return [FLAG_BAND_ONE_SAMPLE] if 1 in counts else []


@dataclass
class CampaignResult:
    """The analysis of a campaign.

    Attributes
    ----------
    results : dict
        ``results.json`` (its keys and units).
    poisson : pandas.DataFrame
        Every usable frame: ``design``, ``sample``, ``direction``, ``frame``, ``strain``,
        ``nu_hencky``, ``nu_cauchy``, ``dimension_m`` [m], ``flags``, ``nu_hencky_u``,
        ``nu_cauchy_u``, ``nu_hencky_u_sys``, ``nu_cauchy_u_sys``.
    poisson_mean : pandas.DataFrame
        The designs' mean ν tables (:attr:`DesignSummary.poisson_mean`).
    capacitance : pandas.DataFrame
        Every usable LCR reading: ``design``, ``sample``, ``time_s``, ``strain``,
        ``c_raw_f``, ``c_active_f`` [F].
    models : pandas.DataFrame
        The designs' curves (:attr:`DesignSummary.curves`, in F).
    summaries : dict
        Design name → :class:`DesignSummary`.
    samples : list of SampleResult
        Every sample of the manifest, in its order (the left-out ones with ``error``).
    out : pathlib.Path or None
        The output folder, once written.
    """

    results: dict[str, Any]
    poisson: pd.DataFrame
    poisson_mean: pd.DataFrame
    capacitance: pd.DataFrame
    models: pd.DataFrame
    summaries: dict[str, DesignSummary]
    samples: list[SampleResult]
    out: Path | None = None

    def design_rows(self) -> Iterator[dict[str, Any]]:
        """The per-design summary, one row per design, as data (what its tables show).

        Each row: ``design``, ``n`` (samples), ``n_manifest`` (samples the manifest names
        for the design), ``nu_w`` and ``nu_t`` (the Hencky fits, their dicts of
        ``results.json``, or None), ``source`` (display text of the ratios' source),
        ``source_value`` (its machine value, as in ``results.json``), ``gauge_factor`` [-],
        ``max_strain`` [-] and ``models`` (model → its two errors at the largest strain,
        fractions). The text tables (:func:`stretchcap.report.table.iter_design_table`)
        are made from these rows.
        """
        named = self.results.get("manifest_samples") or {}
        for name, d in self.results["designs"].items():
            p = d["poisson"]
            yield {
                "design": name,
                "n": d["n_samples"],
                "n_manifest": named.get(name, d["n_samples"]),
                "nu_w": p.get("nu_w", {}).get("hencky"),
                "nu_t": p.get("nu_t", {}).get("hencky"),
                "source": p.get("source_text", p.get("source", "")),
                "source_value": p.get("source", ""),
                "gauge_factor": d["gauge_factor"],
                "max_strain": d["max_strain"],
                "models": d["models"],
                "flags": band_flags(d),
                "warning": d.get("warning"),
                "n_by_direction": {k: (p.get(k) or {}).get("n_samples") for k in ("nu_w", "nu_t")},
            }

    def to_dataframe(self) -> pd.DataFrame:
        """The per-design summary, one row per design (the CLI's table, as numbers).

        Columns: ``n``, ``nu_w``, ``nu_t`` (the Hencky fits as text), ``source`` (the
        ratios' machine value), ``gauge_factor``, ``max_strain``, and for each model
        ``<model> C error`` and ``<model> strain error`` at the largest strain (fractions).
        """
        rows = []
        for r in self.design_rows():
            row = {"design": r["design"], "n": r["n"]}
            row |= {k: fit_text(r[k], with_stderr=False) for k in ("nu_w", "nu_t")}
            row |= {k: r[k] for k in ("gauge_factor", "max_strain")}
            row["source"] = r["source_value"]
            for model, e in r["models"].items():
                row[f"{model} C error"] = e.get("capacitance_error_at_max")
                row[f"{model} strain error"] = e.get("strain_error_at_max")
            rows.append(row)
        return pd.DataFrame(rows).set_index("design")

    def _repr_html_(self) -> str:
        from stretchcap._output import html_table

        excluded = [s.id for s in self.samples if not s.ok]
        lines = [f"{len(self.samples)} samples, {len(self.summaries)} designs"]
        if excluded:
            lines.append("excluded: " + ", ".join(excluded))
        if self.out is not None:
            lines.append(f"written to {self.out}")
        return html_table("stretchcap analysis", self.to_dataframe(), lines)
