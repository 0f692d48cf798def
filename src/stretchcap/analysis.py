"""Deprecated: moved to :mod:`stretchcap.pipeline`; kept for one release.

``analyze`` and ``truth_check`` live in :mod:`stretchcap.pipeline.campaign`,
``process_sample`` in :mod:`stretchcap.pipeline.sample`, ``summarize_design`` in
:mod:`stretchcap.pipeline.design`, the records and settings in
:mod:`stretchcap.pipeline.results`, ``iter_design_table`` in :mod:`stretchcap.pipeline.table`
and ``rule_of_mixtures`` in :mod:`stretchcap.poisson`.
"""

from stretchcap.pipeline.campaign import analyze, truth_check
from stretchcap.pipeline.design import summarize_design
from stretchcap.pipeline.results import (
    SCHEMA_VERSION,
    AnalysisSettings,
    CampaignResult,
    DesignSummary,
    SampleResult,
)
from stretchcap.pipeline.sample import process_sample
from stretchcap.pipeline.table import iter_design_table
from stretchcap.poisson import rule_of_mixtures

__all__ = [
    "SCHEMA_VERSION",
    "AnalysisSettings",
    "SampleResult",
    "CampaignResult",
    "DesignSummary",
    "process_sample",
    "summarize_design",
    "analyze",
    "iter_design_table",
    "truth_check",
    "rule_of_mixtures",
]
