"""What the pipeline writes: folders written atomically, and a campaign's output folder.

:func:`atomic_folder` is the one atomic folder writer: the analysis and the virtual lab both
build their output in a temporary sibling folder and move it into place only when
everything is written; an existing folder is replaced only when asked, and stays in place
until its replacement is complete.

:func:`write_outputs` writes an analysis into the staging folder of its output folder:
``results.json``, the tidy CSVs and one calibrated model per design; the per-sample cache
is already there, written by the workers (:func:`stretchcap.pipeline.runner.process_and_store`).
The figures and ``report.html`` are the caller's: a :class:`FigureWriter` passed in
(:class:`stretchcap.report.writer.ReportWriter`, which :func:`stretchcap.report.analyze`
passes) draws them into the same folder, so the pipeline imports no presentation. The
pipeline's records are SI; the files keep the field's units (pF, mm) in their column names,
converted here (:func:`file_tables`).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import Executor
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import pandas as pd

from stretchcap._output import jsonable, safe_file_name
from stretchcap._processes import signals_deferred
from stretchcap.errors import StretchcapError
from stretchcap.pipeline.results import (
    EMPIRICAL,
    STANDARD_NU,
    CampaignResult,
    SampleResult,
    SampleTrace,
    band_flags,
)
from stretchcap.pipeline.sample import design_geometry

if TYPE_CHECKING:
    from stretchcap.io.manifest import Campaign

__all__ = [
    "FigureWriter",
    "SampleDrawing",
    "atomic_folder",
    "recover_leftovers",
    "file_tables",
    "write_outputs",
]


@contextmanager
def atomic_folder(out: str | os.PathLike, *, replace: bool = False) -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; on success it becomes ``out``.

    Parameters
    ----------
    out : path
        The folder to create. An empty folder is taken over.
    replace : bool
        Replace an existing non-empty ``out`` (the old folder is removed only once the new
        one is in place). Without it an existing non-empty ``out`` is an error, raised
        after the work is done, so nothing in ``out`` is touched.

    Raises
    ------
    StretchcapError
        ``out`` exists, is not empty and ``replace`` is False.
    """
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.{os.getpid()}.", dir=out.parent))
    try:
        yield tmp
        tmp.chmod(0o755)
        with signals_deferred():  # the swap is never cut between its two renames
            _swap(tmp, out, replace)
    except BaseException:
        _remove(tmp)
        raise


def _remove(folder: Path, tries: int = 5) -> None:
    """Remove ``folder`` and all in it, again if a file appeared meanwhile (a worker of the
    failed run still writing there)."""
    for _ in range(tries):
        shutil.rmtree(folder, ignore_errors=True)
        if not folder.exists():
            return
        time.sleep(0.1)


def _swap(tmp: Path, out: Path, replace: bool) -> None:
    if out.is_dir() and not any(out.iterdir()):
        os.replace(tmp, out)
    elif out.exists():
        if not replace:
            raise StretchcapError(f"{out}: exists; pass replace=True (--force) to replace it")
        old = out.with_name(f".{out.name}.old")
        if old.exists():
            shutil.rmtree(old)
        out.rename(old)
        tmp.rename(out)
        shutil.rmtree(old)
    else:
        tmp.rename(out)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def recover_leftovers(out: str | os.PathLike) -> list[str]:
    """Clean up what a crashed or killed run left beside ``out``; return a note per item.

    ``.NAME.old`` (a replaced folder whose replacement did not land) is moved back to
    ``out`` when ``out`` is missing, else removed; ``.NAME.<pid>.xxxx`` temporary folders
    of runs no longer alive are removed (a live run's are left alone).
    """
    out = Path(out).resolve()
    notes: list[str] = []
    if not out.parent.is_dir():
        return notes
    old = out.with_name(f".{out.name}.old")
    if old.is_dir():
        if out.exists():
            shutil.rmtree(old, ignore_errors=True)
            notes.append(f"removed {old.name}, left by an interrupted run")
        else:
            old.rename(out)
            notes.append(f"recovered {out.name} from {old.name}, left by an interrupted run")
    for tmp in out.parent.glob(f".{out.name}.*"):
        pid = tmp.name[len(out.name) + 2 :].split(".", 1)[0]
        if tmp == old or not tmp.is_dir() or (pid.isdigit() and _pid_alive(int(pid))):
            continue
        shutil.rmtree(tmp, ignore_errors=True)
        notes.append(f"removed {tmp.name}, the temporary folder of an interrupted run")
    return notes


# ---------------------------------------------------------------------------------------------
# a campaign's output folder

_FILE_UNITS = {  # SI column of the records → (column of the files, factor)
    "dimension_m": ("dimension_mm", 1e3),
    "c_raw_f": ("c_raw_pf", 1e12),
    "c_active_f": ("c_active_pf", 1e12),
    "capacitance_f": ("capacitance_pf", 1e12),
    "lower_f": ("lower_pf", 1e12),
    "upper_f": ("upper_pf", 1e12),
}


def _in_file_units(table: pd.DataFrame) -> pd.DataFrame:
    """A copy of a record table with its SI columns in the files' units (same order)."""
    out = table.copy()
    for column, (_, factor) in _FILE_UNITS.items():
        if column in out.columns:
            out[column] = out[column].to_numpy(float) * factor
    return out.rename(columns={c: n for c, (n, _) in _FILE_UNITS.items()})


def file_tables(result: CampaignResult) -> dict[str, pd.DataFrame]:
    """The tidy tables as the files hold them (pF, mm; ``docs/report.md``): ``poisson``,
    ``poisson_mean``, ``capacitance`` and ``models``, the order :mod:`stretchcap.report`
    takes them in."""
    return {
        "poisson": _in_file_units(result.poisson),
        "poisson_mean": result.poisson_mean,
        "capacitance": _in_file_units(result.capacitance),
        "models": _in_file_units(result.models),
    }


class FigureWriter(Protocol):
    """What draws an analysis' figures and writes its report into its output folder, passed
    to :func:`stretchcap.pipeline.analyze` by the caller (the report's
    :class:`~stretchcap.report.writer.ReportWriter`): the pipeline calls it and never
    imports it."""

    def draw_sample(self, trace: SampleTrace, sample: str) -> dict[str, bytes]:
        """A sample's figures from its trace, name → PNG bytes, drawn in the sample's worker
        and cached with its result (:data:`~stretchcap.pipeline.results.SampleFigures`; the
        writer travels to the worker, so it pickles)."""
        ...

    def wants_sample(self, result: SampleResult) -> bool:
        """Whether :meth:`draw_sample` is called for this sample, asked in its worker once
        its result is known (the report's ``--sample-figures``: every sample, none, or those
        :attr:`~stretchcap.pipeline.results.SampleResult.flagged`)."""
        ...

    def start(
        self,
        result: CampaignResult,
        tables: Mapping[str, pd.DataFrame],
        folder: Path,
        earlier: Path | None,
        pool: Executor | None,
    ) -> Callable[[], None]:
        """Submit the figures of ``result`` (the files' ``tables``, :func:`file_tables`) to
        be drawn into ``folder``, the staging folder, reusing those of ``earlier`` (the
        output folder replaced, or None) that are unchanged; returns what waits for them and
        writes the report, after which the run's notes in ``result.results`` are final."""
        ...


@dataclass(frozen=True)
class SampleDrawing:
    """A figure writer's per-sample figures as the samples' workers draw them (the runner's
    ``draw``): called as :meth:`FigureWriter.draw_sample`, for the samples its
    :meth:`wants` asks for (a writer without ``wants_sample`` asks for every one). It holds
    only the writer and ``campaign_notes``, so it pickles to any worker.

    ``campaign_notes`` (sample id → notes) are the flags the campaign adds to a sample once
    every sample has run, known from the manifest before any runs: today two samples naming
    one file (:func:`~stretchcap.pipeline.check.shared_files`). The writer is asked with them
    added, so that a sample they flag has its figures drawn as one its own analysis flagged
    (``--strict`` excludes only samples whose checks already flag them)."""

    writer: FigureWriter
    campaign_notes: Mapping[str, Sequence[str]] = field(default_factory=dict)

    def __call__(self, trace: SampleTrace, sample: str) -> dict[str, bytes]:
        return self.writer.draw_sample(trace, sample)

    def wants(self, result: SampleResult) -> bool:
        """Whether the writer asks for ``result``'s figures (the campaign's notes on it
        added: as the report will show the sample)."""
        wants = getattr(self.writer, "wants_sample", None)
        if wants is None:
            return True
        added = list(self.campaign_notes.get(result.id, ()))
        if added:
            result = replace(result, notes=[*result.notes, *added],
                             suspect=[*result.suspect, *added])  # fmt: skip
        return bool(wants(result))


def write_outputs(
    result: CampaignResult,
    tmp: Path,
    out: Path,
    campaign: Campaign,
    force: bool,
    pool: Executor | None = None,
    figures: FigureWriter | None = None,
) -> None:
    """Write everything of the analysis but its cache into ``tmp``, the staging folder of
    ``out`` (:func:`atomic_folder`): ``results.json``, the tables and the models, and with
    ``figures`` the figures and report it draws (those of ``out``'s earlier run, with
    ``force``, reused where what they show is unchanged)."""
    t = file_tables(result)
    # every figure submitted first: the tables and models are written while they are drawn
    finish = (
        None if figures is None else figures.start(result, t, tmp, out if force else None, pool)
    )
    for name, table in t.items():
        table.to_csv(tmp / f"{name}.csv", index=False)
    _write_models(result, campaign, tmp)
    if finish is not None:
        finish()  # the figures drawn, the report written, the run's notes final
    (tmp / "results.json").write_text(json.dumps(jsonable(result.results), indent=2))


def _resampled(design: dict) -> bool:
    """Whether a design's bootstrap resampled anything: a direction of two samples or more
    (with one per direction every draw is the same sample again)."""
    poisson = design.get("poisson") or {}
    return max(int((poisson.get(k) or {}).get("n_samples") or 0) for k in ("nu_w", "nu_t")) >= 2


def _write_models(result: CampaignResult, campaign: Campaign, folder: Path) -> None:
    """``model-<design>.json``: each design's empirical model with its bootstrap draws."""
    from stretchcap.calibration import CalibratedModel

    for name, s in result.summaries.items():
        params = s.model_params.get(EMPIRICAL) or s.model_params.get(STANDARD_NU)
        if params is None:
            continue
        p = {k: v for k, v in params.items() if k != "model"}
        geo = design_geometry(campaign.designs[name])
        inputs = [  # the logs behind the fit; results.json hashes every input, frames too
            path
            for sample in campaign.samples
            if sample.id in s.results["samples"]
            for path in (sample.tensile, sample.lcr)
        ]
        model = CalibratedModel.from_fit(
            name,
            params["model"],
            s.c0,
            p,
            (0.0, s.max_strain),
            geometry={
                "length": geo.length,
                "width": geo.width,
                "thickness": geo.thickness,
                "eps_r": geo.eps_r,
                "tab_length": geo.tab_length,
                "transition_length": geo.transition_length,
                "electrode_thickness": geo.electrode_thickness,
            },
            draws=(s.draws or None) if _resampled(s.results) else None,
            inputs=inputs,
            band_flags=band_flags(s.results),
        )
        model.to_json(folder / f"model-{safe_file_name(name)}.json")
