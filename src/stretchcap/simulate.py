"""Deprecated: moved to :mod:`stretchcap.virtual_lab`; kept for one release.

Import from :mod:`stretchcap.virtual_lab` instead; every name of the old ``__all__`` is
re-exported here unchanged.
"""

from __future__ import annotations

from stretchcap.virtual_lab import (
    DESIGNS,
    ELECTRODE,
    TRANSITION_STRAIN_FACTOR,
    VIEWS,
    Design,
    active_capacitance,
    campaign_eps_r,
    cp_d_reading,
    gauge_strain,
    paper_ratios,
    simulate_campaign,
)

__all__ = [
    "Design",
    "DESIGNS",
    "TRANSITION_STRAIN_FACTOR",
    "ELECTRODE",
    "VIEWS",
    "paper_ratios",
    "campaign_eps_r",
    "gauge_strain",
    "active_capacitance",
    "cp_d_reading",
    "simulate_campaign",
]
