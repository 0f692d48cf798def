r"""The virtual lab: a whole test campaign written as a real lab would leave it.

:func:`simulate_campaign` writes a campaign folder as ``docs/manifest.md`` specifies: an
``experiment.toml``, per sample an Instron Bluehill raw-data CSV (``tensile.csv``), a
host-timestamped Keysight E4980A Cp-D log (``lcr.csv``) and, for the designs whose
Poisson's ratios are measured, a folder of 8-bit PNG frames with their host times
(``frames/``, ``frame_times.csv``); and beside them ``truth/``: what really happened
(strains, dimensions, ratios, the active capacitance) at every frame and every LCR time,
and ``truth/campaign.json`` with every drawn parameter, including the clock offsets that
``experiment.toml`` leaves out so that :mod:`stretchcap.sync` must estimate them.

What is the paper's and what is ours
------------------------------------
The paper (``DESIGN.md``, "What the paper reports"):

- the designs: standard 100 × 10 mm, dielectric 0.60 mm; half-length 50 × 10 mm;
  half-width 100 × 5 mm; double thickness 100 × 10 mm, 1.10 mm; the prediction-only
  half-thickness (0.36 mm) and quarter-length-half-width (25 × 5 mm) designs; electrodes
  about 0.2 mm; n = 6 samples per measured design and 4 per prediction-only design;
- C0 of the standard sensor ≈ 50 pF (we choose ε_r so, from Eq 1 over the stretchable area);
- the test: stretch to ≈ 150 % at 5 mm/s (2.5 mm/s for the half-length design), LCR at
  400 Hz, a frame every ≈ 5 % strain, the length after precycling as L0;
- the transition areas strain ≈ 0.5 × the gauge strain (:data:`TRANSITION_STRAIN_FACTOR`);
- Hencky ν_w 0.30 → 0.39 and ν_t 0.62 → 0.56 over 0–150 %, linear (Figure 1d/e), and
  "double thickness: slightly higher ν_w, lower ν_t";
- secant modulus of the sensor over 10 % ≈ 0.3 MPa; EIG–silicone electrodes ν ≈ 0.25.

Ours (no source; chosen to make a plausible lab):

- tabs 15 mm and transitions 5 mm at each end (as in :mod:`stretchcap.geometry`);
- double thickness ν_w + 0.02, ν_t − 0.02; half-thickness ν_w − 0.015, ν_t + 0.015;
- scatter between samples (normal, standard deviations): width 1 %, thickness 3 %,
  L0 1 mm, precycling set uniform 1–3 % of the stretchable length, ν offsets 0.01, modulus
  5 %, electrode sheet resistance 10 %;
- load: incompressible neo-Hookean gauge, nominal stress :math:`P = \mu(\lambda - \lambda^{-2})`
  with μ from the paper's 0.3 MPa secant modulus, on the as-cut cross-section (dielectric
  plus both electrodes); load noise 3 mN, a zero offset of 10 mN; extension noise 1 µm;
- electrodes' series resistance :math:`R_s = R_\square (L_0 / w_0) e^{a \varepsilon_g}`
  with :math:`R_\square` = 220 Ω/sq and a = 3.5 (:data:`ELECTRODE`), dielectric loss
  tan δ = 0.002, meter noise 0.02 pF ⊕ 0.05 % on Cp and 5·10⁻⁵ ⊕ 0.5 % on D;
- clocks: the host's clock reads ``clock_offset_s`` (uniform 3–15 s) at tensile time 0 and
  runs fast or slow by up to ±20 ppm; LCR readings every 50 ms plus up to 4 ms of jitter;
  frames triggered by the host every 5 % of L0 with 5 ms jitter;
- electrode thickness follows a constant Hencky ν = 0.25 (the paper's EIG–silicone value);
- dielectric thickness varies along the sample by two sinusoids (2 % and 1 %), normalised
  so that the capacitance-equivalent thickness is the sample's thickness;
- images (:data:`VIEWS`): width view 320 × 560 px at 10 px/mm, thickness view 240 × 480 px
  at 60 px/mm (height capped at 0.9 × the gauge length), Gaussian optics σ = 1.2 px,
  speckle texture fixed to the material, illumination gradient ±8 % and vignette 5–15 %,
  pixel noise σ = 2 grey levels, tilt up to 1°, the sample off-centre by up to 1.5 mm
  (width view) or 0.3 mm (thickness view).

Layout
------
:mod:`~stretchcap.virtual_lab.physics` (the designs, the true state of a sample, its
instruments, and the lab's own choices above), :mod:`~stretchcap.virtual_lab.render` (the
camera), :mod:`~stretchcap.virtual_lab.writers` (the lab files, in the formats
:mod:`stretchcap.io` reads), :mod:`~stretchcap.virtual_lab.truth` (``truth/``) and
:mod:`~stretchcap.virtual_lab.campaign` (:func:`simulate_campaign`: plan, write, report
progress through a callback; ``designs_from=`` a manifest simulates its designs, read by
:func:`manifest_designs`). The virtual lab imports no command-line library.
"""

from __future__ import annotations

from stretchcap.virtual_lab.campaign import (
    ProgressCallback,
    RatioSource,
    SimulationProgress,
    manifest_designs,
    simulate_campaign,
)
from stretchcap.virtual_lab.cyclic import CyclicProfile
from stretchcap.virtual_lab.physics import (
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
    "manifest_designs",
    "SimulationProgress",
    "ProgressCallback",
    "RatioSource",
    "CyclicProfile",
]
