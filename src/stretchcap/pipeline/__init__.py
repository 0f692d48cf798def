"""The workflow: a campaign's samples processed, summarised per design and written out.

``sample`` (one sample's files to its result), ``design`` (a design's summary),
``campaign`` (the whole run: :func:`analyze`), ``runner`` (execution, cache, hashing),
``outputs`` (the atomic folder writer, shared with the virtual lab, and the output folder)
and ``results`` (the records and typed decisions every step and the report share). The
pipeline returns data: its text tables are :mod:`stretchcap.report.table`'s.
"""

from stretchcap.pipeline.campaign import analyze, truth_check
from stretchcap.pipeline.design import Reference, summarize_design
from stretchcap.pipeline.results import (
    SCHEMA_VERSION,
    AnalysisSettings,
    CampaignResult,
    DesignRole,
    DesignSummary,
    RatioSource,
    SampleResult,
    SourceKind,
)
from stretchcap.pipeline.runner import SampleProgress
from stretchcap.pipeline.sample import process_sample

__all__ = [
    "SCHEMA_VERSION",
    "AnalysisSettings",
    "CampaignResult",
    "DesignRole",
    "DesignSummary",
    "RatioSource",
    "Reference",
    "SampleProgress",
    "SampleResult",
    "SourceKind",
    "analyze",
    "process_sample",
    "summarize_design",
    "truth_check",
]
