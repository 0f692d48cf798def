"""What the report's figures draw, typed: :class:`FigureData` and its :class:`DesignData`.

The figures take these records, not ``results.json``'s mapping: :meth:`FigureData.from_result`
makes them from the analysis' :class:`~stretchcap.pipeline.results.CampaignResult` (what
:func:`stretchcap.report.analyze` does), :meth:`FigureData.read` from an output folder and
:meth:`FigureData.from_files` from its loaded files. The tables keep the files' units (pF,
mm: the figures' axes), converted once by the pipeline's
:func:`~stretchcap.pipeline.outputs.file_tables`.

A figure's task gets only what it draws (:meth:`FigureData.subset`): the designs it shows
and the tables it reads, not the campaign's full tables (issue 27 item 4).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from stretchcap.errors import StretchcapError
from stretchcap.io.results_file import read_results
from stretchcap.pipeline.outputs import file_tables

if TYPE_CHECKING:
    from stretchcap.pipeline.results import CampaignResult
    from stretchcap.poisson import PoissonCurve

__all__ = ["TABLES", "DesignData", "FigureData"]

TABLES = ("poisson", "poisson_mean", "capacitance", "models")
"""The tidy tables a figure may read (file units), the order the files are named in."""

_DIRECTIONS = ("w", "t")
Table = pd.DataFrame | None


def _fit(entry: Mapping[str, Any], direction: str) -> PoissonCurve | None:
    """A design entry's linear Hencky fit of ν_<direction> as a PoissonCurve, or None."""
    from stretchcap.poisson import PoissonCurve

    fit = ((entry.get("poisson") or {}).get(f"nu_{direction}") or {}).get("hencky")
    if not fit or not fit.get("coefficients"):
        return None
    try:
        return PoissonCurve.from_dict(fit)
    except StretchcapError:
        return None


@dataclass(frozen=True)
class DesignData:
    """What the figures draw of one design, besides its table rows.

    Attributes
    ----------
    name : str
    n_samples : int or None
        Its usable samples (None: not recorded).
    measure_poisson : bool
        Its ratios were measured (False: a prediction-only design).
    c0_pf : float or None
        Its active capacitance at rest from the measured fit [pF].
    nu_fits : mapping
        Direction (``"w"``, ``"t"``) → its linear Hencky fit (:class:`~stretchcap.poisson.
        PoissonCurve`); a direction without one is absent.
    nu_samples : mapping
        Direction → the number of samples behind its ratio; absent where not recorded.
    truth_curve : mapping or None
        The physical lab's solve of the design (``results.json``'s ``truth_curve``).
    """

    name: str
    n_samples: int | None = None
    measure_poisson: bool = True
    c0_pf: float | None = None
    nu_fits: Mapping[str, PoissonCurve] = field(default_factory=dict)
    nu_samples: Mapping[str, int] = field(default_factory=dict)
    truth_curve: Mapping[str, Any] | None = None

    @classmethod
    def from_entry(cls, name: str, entry: Mapping[str, Any]) -> DesignData:
        """From the design's entry of ``results.json`` (its keys and units)."""
        poisson = entry.get("poisson") or {}
        counts = {d: (poisson.get(f"nu_{d}") or {}).get("n_samples") for d in _DIRECTIONS}
        fits = {d: _fit(entry, d) for d in _DIRECTIONS}
        truth = entry.get("truth_curve")
        return cls(
            name,
            entry.get("n_samples"),
            bool(entry.get("measure_poisson", True)),
            entry.get("c0_pf"),
            {d: f for d, f in fits.items() if f is not None},
            {d: n for d, n in counts.items() if n is not None},
            truth if isinstance(truth, Mapping) else None,
        )

    def key(self) -> dict[str, Any]:
        """Its fields as plain values (a figure's cache key)."""
        return {
            "name": self.name,
            "n_samples": self.n_samples,
            "measure_poisson": self.measure_poisson,
            "c0_pf": self.c0_pf,
            "nu_fits": {d: f.to_dict() for d, f in self.nu_fits.items()},
            "nu_samples": dict(self.nu_samples),
            "truth_curve": self.truth_curve,
        }


@dataclass(frozen=True)
class FigureData:
    """What the report's figures draw for a campaign.

    Attributes
    ----------
    campaign : str
        The campaign's name (the figures' titles).
    designs : mapping
        Design name → :class:`DesignData`, in the analysis' order.
    poisson, poisson_mean, capacitance, models : pandas.DataFrame or None
        The tidy tables in the files' units (``docs/report.md``); None where not given (or
        not sent: :meth:`subset`).
    """

    campaign: str = "(unnamed)"
    designs: Mapping[str, DesignData] = field(default_factory=dict)
    poisson: pd.DataFrame | None = None
    poisson_mean: pd.DataFrame | None = None
    capacitance: pd.DataFrame | None = None
    models: pd.DataFrame | None = None

    @classmethod
    def from_result(
        cls, result: CampaignResult, tables: Mapping[str, pd.DataFrame] | None = None
    ) -> FigureData:
        """From the analysis' typed result; ``tables``: its :func:`file_tables` when the
        caller has them already."""
        tables = file_tables(result) if tables is None else tables
        designs = {n: DesignData.from_entry(n, s.results) for n, s in result.summaries.items()}
        return cls(str(result.results.get("campaign") or "(unnamed)"), designs,
                   *(tables.get(t) for t in TABLES))  # fmt: skip

    @classmethod
    def from_files(
        cls,
        results: Mapping[str, Any],
        poisson: pd.DataFrame | None = None,
        poisson_mean: pd.DataFrame | None = None,
        capacitance: pd.DataFrame | None = None,
        models: pd.DataFrame | None = None,
    ) -> FigureData:
        """From an output folder's files as loaded: ``results.json`` and the tidy CSVs."""
        designs = {str(n): DesignData.from_entry(str(n), d)
                   for n, d in (results.get("designs") or {}).items()}  # fmt: skip
        campaign = str(results.get("campaign") or "(unnamed)")
        return cls(campaign, designs, poisson, poisson_mean, capacitance, models)

    @classmethod
    def read(cls, folder: str | os.PathLike) -> FigureData:
        """From an output folder of ``stretchcap analyze`` (``results.json``, read with its
        checks by :func:`~stretchcap.io.results_file.read_results`, and the CSVs; a missing
        CSV is None)."""
        root = Path(folder)
        results = read_results(root / "results.json")
        tables = {t: pd.read_csv(root / f"{t}.csv") if (root / f"{t}.csv").is_file() else None
                  for t in TABLES}  # fmt: skip
        return cls.from_files(results, **tables)

    def subset(self, designs: Iterable[str] | None, tables: Iterable[str]) -> FigureData:
        """Only what a figure draws: ``designs`` (None: all) and their rows of ``tables``
        (the others None), each row in its table's order."""
        keep = None if designs is None else list(designs)
        wanted = set(tables)
        cut: dict[str, pd.DataFrame | None] = {}
        for name in TABLES:
            table = getattr(self, name)
            if name not in wanted or table is None:
                cut[name] = None
            elif keep is None or "design" not in table.columns:
                cut[name] = table
            else:
                cut[name] = table[table["design"].isin(keep).to_numpy()]
        shown = self.designs if keep is None else {n: d for n, d in self.designs.items()
                                                   if n in keep}  # fmt: skip
        return FigureData(self.campaign, shown, *(cut[t] for t in TABLES))

    def key(self) -> dict[str, Any]:
        """The campaign and its designs as plain values (a figure's cache key, with its
        tables)."""
        return {"campaign": self.campaign, "designs": [d.key() for d in self.designs.values()]}

    def tables(self) -> tuple[Table, Table, Table, Table]:
        """The four tables, in :data:`TABLES`' order."""
        return self.poisson, self.poisson_mean, self.capacitance, self.models
