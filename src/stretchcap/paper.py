"""Every number stretchcap takes from the paper, and every default that is our own choice.

The paper is *Nonlinear Poisson's Ratio for Modeling Hyperelastic Capacitive Sensors*
(DESIGN.md, ``paper/nonlinear-poisson-capacitive-sensors.md``). Each constant says where it
comes from: **paper** (with the place in the text) or **ours** (a choice the paper does not
make, or makes only in its Supporting Information, which we do not have).

SI units throughout (m, F, Pa, s, Hz); strains are engineering strains as fractions
(1.5 = 150 %). This module imports nothing from stretchcap, so every layer may import it.
The virtual lab's own choices (its noise, its ratio shifts between designs, its cameras)
stay in :mod:`stretchcap.virtual_lab`: they describe the simulated lab, not the paper.
"""

from __future__ import annotations

# ---------------------------------------------------------------------------------------------
# Poisson's ratios (paper, Results: "ν_w increased from approximately 0.30 at 0 % strain to
# 0.39 at 150 % strain, and ν_t decreased from approximately 0.62 to 0.56")

NU_W_POINTS: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.30), (1.5, 0.39))
"""(strain, Hencky ν_w) of the standard sensor's dielectric at 0 and 150 % (paper, Fig 1d)."""

NU_T_POINTS: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.62), (1.5, 0.56))
"""(strain, Hencky ν_t) of the standard sensor's dielectric at 0 and 150 % (paper, Fig 1d)."""

INCOMPRESSIBLE_SUM = 0.94
"""ν_w + ν_t of the sensor dielectric (paper: "ν_w + ν_t ≈ 0.94")."""

ELECTRODE_NU = 0.25
"""Hencky ν of the EIG–silicone electrode material tested alone (paper, Fig 1d: ≈ 0.25)."""

SILICONE_NU = 0.47
"""Hencky ν of the dielectric silicone tested alone (paper, Fig 1d: ≈ 0.47)."""

CONSTANT_NU_STRAIN = 0.05
"""Strain whose measured ν the constant-ν models use (paper, Figure 2a text: 5 %)."""

# ---------------------------------------------------------------------------------------------
# stiffness (paper: secant moduli over 10 % strain)

ELECTRODE_SECANT_MODULUS = 0.8e6
"""Secant modulus of the EIG–silicone over 10 % strain [Pa] (paper: ≈ 0.8 MPa)."""

SILICONE_SECANT_MODULUS = 0.2e6
"""Secant modulus of the dielectric silicone over 10 % strain [Pa] (paper: ≈ 0.2 MPa)."""

SENSOR_SECANT_MODULUS = 0.3e6
"""Secant modulus of the whole sensor over 10 % strain [Pa] (paper: ≈ 0.3 MPa)."""

# ---------------------------------------------------------------------------------------------
# the sensors and the test (paper, Experimental Section; DESIGN.md's table)

STANDARD_LENGTH = 0.100
"""Active length of the standard sensor [m] (paper: 100 mm)."""

STANDARD_WIDTH = 0.010
"""Active width of the standard sensor [m] (paper: 10 mm)."""

STANDARD_THICKNESS = 0.60e-3
"""Dielectric thickness of the standard sensor [m] (paper: ≈ 0.6 mm)."""

DOUBLE_THICKNESS = 1.10e-3
"""Dielectric thickness of the double-thickness sensor [m] (paper: ≈ 1.1 mm)."""

HALF_THICKNESS = 0.36e-3
"""Dielectric thickness of the prediction-only half-thickness sensor [m] (paper: ≈ 0.36 mm)."""

STANDARD_C0 = 50e-12
"""Active capacitance of the standard sensor at rest [F] (paper: C0 ≈ 50 pF)."""

ELECTRODE_THICKNESS = 0.2e-3
"""Thickness of each electrode layer [m] (paper: electrodes ≈ 0.2 mm)."""

MAX_STRAIN = 1.5
"""Strain at the end of the pull (paper: stretched to ≈ 150 %)."""

SPEED = 5e-3
"""Crosshead speed [m/s] (paper: 5 mm/s; the half-length sensor 2.5 mm/s)."""

HALF_LENGTH_SPEED = 2.5e-3
"""Crosshead speed of the half-length sensor [m/s] (paper: 2.5 mm/s)."""

LCR_FREQUENCY = 400.0
"""Excitation frequency of the LCR meter [Hz] (paper: 400 Hz)."""

FRAME_STEP = 0.05
"""Nominal strain between frames (paper: a frame "at approximately every 5 % strain")."""

WIDTH_ROI = 0.040
"""Length of the region the width is averaged over [m] (paper: 40–45 mm; we take 40 mm)."""

FIT_RANGE: tuple[float, float] = (0.0, 1.0)
"""Strain range of the linear fit of the measured capacitance (paper: 0–100 %)."""

TRANSITION_FACTOR = 0.5
"""Strain of the transition area as a share of the gauge strain (paper, Figure 3 text: 0.5)."""

TRANSITION_THRESHOLD = 0.10
"""Share of the stretchable length above which the transition correction is applied
(paper: the transition area is "more than 10 %" only in the small design)."""

# ---------------------------------------------------------------------------------------------
# the paper's headline comparisons (checks, not defaults)

ISOTROPIC_C_ERROR_AT_MAX = -0.15
"""The isotropic model's capacitance error at 150 % (paper, Figure 2a: "almost 15 %" low)."""

ISOTROPIC_STRAIN_ERROR_AT_MAX = 0.30
"""The isotropic model's strain error at 150 % (paper: overestimates strain by about 30 %)."""

# ---------------------------------------------------------------------------------------------
# our choices where the paper (or its unavailable Supporting Information) is silent

TAB_LENGTH = 0.015
"""Length of the stationary tab at each end [m] (ours: 15 mm)."""

TRANSITION_LENGTH = 0.005
"""Length of the transition between tab and gauge at each end [m] (ours: 5 mm)."""

MIN_NU_STRAIN = 0.025
"""Frames below this strain give no ν (ours: 2.5 %; ν is 0/0 at rest and noise dominates)."""

GRID_STEP = 0.05
"""Step of the common strain grid of the sample means (ours: 5 %, the paper's frame step)."""

THICKNESS_ROI = 2e-3
"""Length of the tracked region in side views [m] (ours: 2 mm)."""

REST_STRAIN = 0.002
"""Readings below this strain count as "at rest" (ours: 0.2 %)."""

BOOTSTRAP_DRAWS = 200
"""Bootstrap resamples for the 95 % bands (ours)."""

SEED = 0
"""Default seed of every random draw the analysis makes (ours)."""

# ---------------------------------------------------------------------------------------------
# sensor design (stretchcap.design, issue 17): our choices

DESIGN_LENGTH_STEP = 1e-3
"""Step of the gauge-length grid the design search walks [m] (ours: 1 mm, a cutter's step)."""

DESIGN_WIDTH_STEP = 0.25e-3
"""Step of the width grid the design search walks [m] (ours: 0.25 mm)."""

DESIGN_STRAIN_POINTS = 31
"""Strain points from 0 to the working strain at which a candidate's C(ε) is predicted and
its linearity judged (ours: 31, every 5 % up to 150 %)."""

DESIGN_NEAREST = 5
"""Nearest candidates listed when no design meets the requirements (ours)."""

# ---------------------------------------------------------------------------------------------
# validity (issue 12): fits, gauge uncertainty (ours)

FIT_STARTS = 24
"""Starts of a multi-start fit of a model with more than two parameters (ours: 24; the
first is the registry's guess, the others random, reproducible from the seed)."""

FIT_STRESS_FLOOR = 0.05
"""Floor of the relative stress residual, a fraction of the mode's largest stress (ours: 5 %)."""

FIT_START_ALPHA = 10.0
"""Random Ogden/hyperfoam starts draw α_p from [−10, 10] (ours)."""

FIT_START_MODULUS = 5.0
"""Random starts draw moduli from ±5 × the small-strain estimate of μ0 (ours)."""

FIT_AT_BOUND_RTOL = 1e-6
"""A fitted parameter within this fraction of its range from a bound is "at a bound" (ours)."""

# ---------------------------------------------------------------------------------------------
# acquisition (issue 15): instruments, acquire, live (ours)

LCR_FREQUENCY = 400.0
"""Test frequency of the LCR meter [Hz] (paper: the E4980A at 400 Hz)."""

LCR_MEASUREMENT_TIME = {("SHORT", 400.0): 0.0225, ("SHORT", 1000.0): 0.0130}
"""Time per reading of the virtual E4980A with SHORT integration, averaging 1, by test
frequency [s] (ours: assumed from the meter's data-sheet table of measurement times, which
could not be checked here; at 400 Hz the integration spans whole periods of the signal).
The virtual rig's meter sleeps this long per reading; a real meter sets its own pace."""

FRAME_QUEUE = 64
"""Frames the writer thread may hold before capture drops one (ours: 64, ≈ 320 MB of
8-bit 2448 × 2048 frames)."""

FRAME_INTERVAL = 1.0
"""Frame period when no live tensile signal gives the strain [s] (ours)."""

START_MARKER_WINDOW = 2.0
"""Half-width of the window ± around the start marker's ``clock_offset_guess_s`` [s]
(ours: a key press lags the crosshead's start by under 2 s)."""
