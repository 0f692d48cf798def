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

WIDTH_ROI_CENTRE = 0.0
"""Centre of the width gauge's measuring window along the sample, from the frame's centre
[m] (ours: 0, the frame's centre; the paper's camera looks at the gauge's centre)."""

NONLINEARITY_SIGMA = 3.0
"""n of the automatic fit range (``fit_range = "auto"``): the fit ends at the first strain
where the electrode-resistance nonlinearity leaves n σ of the low-strain scatter (ours: 3)."""

NONLINEARITY_LOW_STRAIN = 0.2
"""Strain up to which the readings give the linear baseline and the scatter σ of the
automatic fit range [-] (ours: 20 %, where no electrode of the paper's kind sags)."""

NONLINEARITY_MIN_POINTS = 5
"""Consecutive readings (by strain) beyond n σ that mark the onset of the nonlinearity, so
that one noisy reading does not (ours: 5, as :func:`stretchcap.measurement.detect_sag`)."""

PARETO_TIE_RTOL = 1e-9
"""Objective values of the design search that agree to this share of the objective's
largest magnitude count as equal in the Pareto front (ours: far above float rounding,
1e-16, and far below the grid's steps, 1e-3 and more)."""

PARETO_FLAT_SPAN = 0.01
"""A Pareto front spanning less than this share of every objective is noted as one design
in practice (ours: 1 %, below the model's own uncertainty)."""

DRIFT_P_VALUE = 0.05
"""A calibration's trials drift when the slope of their offsets has a p-value below this
(ours: the usual 5 % two-sided test); ``strain --model-file`` then notes it."""

# ---------------------------------------------------------------------------------------------
# sensor design (stretchcap.design, issue 17): our choices

DESIGN_LENGTH_STEP = 1e-3
"""Step of the gauge-length grid the design search walks [m] (ours: 1 mm, a cutter's step)."""

DESIGN_WIDTH_STEP = 0.25e-3
"""Step of the width grid the design search walks [m] (ours: 0.25 mm)."""

MAX_DESIGN_GEOMETRIES = 100_000
"""Most geometries (lengths × widths × thicknesses × electrode thicknesses on the grids above)
one design search walks (ours: the default ranges give about 15 000, searched in about 3 s of
CPU; 100 000 take about 25 s; ranges up to :data:`MAX_OPTION_LENGTH_MM` on both axes asked
for 10⁹ and hung)."""

DESIGN_STRAIN_POINTS = 31
"""Strain points from 0 to the working strain at which a candidate's C(ε) is predicted and
its linearity judged (ours: 31, every 5 % up to 150 %)."""

DESIGN_NEAREST = 5
"""Nearest candidates listed when no design meets the requirements (ours)."""

DESIGN_BAND_LEVEL = 0.95
"""Level of the bands a design carries from measured ratios' bootstrap draws (ours: the 95 %
of analyze's bootstrap bands)."""

DESIGN_MIN_BAND_DRAWS = 10
"""Fewest bootstrap draws of measured ratios that give a design a band (ours: as analyze,
which gives no band below 10 kept draws)."""

DESIGN_THICKNESS_RTOL = 1e-3
"""Relative tolerance within which a thickness counts as the one measured ratios were measured
at (ours: 1 µm in 1 mm, below any film applicator's step)."""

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

FIT_ILL_DETERMINED_RATIO = 1.0
"""A fitted parameter whose standard error exceeds this times its magnitude (``|σ/θ| > 1``) makes
the fit ``ill-determined`` (ours, the issue's threshold: the data do not fix even its sign)."""

FIT_ONE_MODE_MAX_PARAMETERS = 2
"""``fit-material`` warns when one loading mode is fitted by a model of more parameters than
this (ours: one mode identifies about two; the other modes are then extrapolated)."""

# ---------------------------------------------------------------------------------------------
# cyclic tests (stretchcap.cycles): our choices

CYCLE_C0_SLOPE_SPAN = 1 / 3
"""C0 is referred to the rest length by the local slope: the least-squares slope of the
loading branch's readings in the lowest third of its strain range (ours)."""

CYCLE_C0_SLOPE_POINTS = 3
"""... and of at least this many of its lowest readings (ours: three, so that a bench table of
four lengths per branch, StretchSense's 10/12/14/16 mm, still fits a line, not a chord)."""

CYCLE_MIN_AMPLITUDE = 0.2
"""A reversal counts as a turning point when it exceeds this fraction of the record's range
(ours: 20 %; smaller wiggles, a pre-load and noise are not cycles)."""

CYCLE_NOISE_TOLERANCE = 5.0
"""Points within this many noise standard deviations of a turning point's level belong to
the dwell, not to a branch (ours: 5 σ)."""

CYCLE_REVERSAL = 0.02
"""A branch whose strain reverses by more than this fraction of the cycle's amplitude (and
10 noise σ) is not monotonic and is refused (ours: 2 %)."""

CYCLE_MIN_BRANCH_POINTS = 3
"""Fewest readings in a branch for its fits (ours: 3, a line and one degree of freedom)."""

CYCLE_GRID_POINTS = 101
"""Points of the common strain grid on which the branches are compared (ours)."""

CYCLE_SETTLE_HYSTERESIS = 0.005
"""A cycle has settled when its hysteresis is within this of the final cycles' [FS fraction]
(ours: 0.5 % FS)."""

CYCLE_SETTLE_GAUGE_FACTOR = 0.02
"""... and its loading gauge factor within this fraction of theirs (ours: 2 %)."""

CYCLE_RATE_STEP = 0.2
"""Loading rates that differ by more than this fraction are distinct speeds (ours: 20 %)."""

CYCLE_ONSET_WINDOW = 0.1
"""The motion onset is fitted on the first rise up to this fraction of the first peak (ours)."""

# ---------------------------------------------------------------------------------------------
# the virtual lab's cyclic profile (stretchcap.virtual_lab.cyclic): our choices

CYCLIC_CYCLES = 5
"""Load–unload cycles of the virtual lab's cyclic profile at each speed (ours)."""

CYCLIC_DWELL = 2.0
"""Hold at each turning point of the cyclic profile [s] (ours)."""

MAX_CYCLIC_RECORD_S = 4 * 3600.0
"""Longest record a cyclic profile may program (holds, ramps and dwells) [s] (ours: 4 h,
hours of bench cycling; the lag is integrated on a 5 ms grid, about 3 M points for 4 h, so
``--cycles 1000 --dwell-s 3600``, 1000 h, is refused before anything is written)."""

CYCLIC_TAU = 5.0
"""Time constant of the standard linear solid through which the lateral Hencky strains relax
toward −ν(ε) ln(1 + ε) [s] (ours; silicone elastomers relax over seconds)."""

CYCLIC_DELAYED_SHARE = 0.3
"""Share of the lateral Hencky strain that follows with delay τ (the rest is instantaneous)
(ours: 30 %, about 1 % FS of capacitance hysteresis at 5 mm/s)."""

MULLINS_MODULUS = 0.15
"""Mullins-type softening: the shear modulus falls by this fraction × (largest strain so far /
the profile's largest) (ours: 15 %, like the Bluehill cyclic test's first cycles)."""

MULLINS_RESISTANCE = 0.3
"""... and the electrodes' sheet resistance rises by this fraction × the same ratio (ours)."""

# ---------------------------------------------------------------------------------------------
# plausibility checks of a sample (ours; docs/exit-codes.md): a failed check is a note in the
# sample's notes (``--strict`` excludes the sample for it) unless it says "refused"

C0_FACTOR_RANGE: tuple[float, float] = (0.5, 2.0)
"""Measured C0 at rest over the C0 the design's geometry predicts (Eq 1, tabs included):
outside this range the sample is suspect (ours: a factor 2 covers ε_r, thickness and fringe
uncertainty, and catches a geometry in the wrong unit or the wrong design)."""

L0_FACTOR_RANGE: tuple[float, float] = (0.5, 2.0)
"""The sample's L0 over its design's stretchable length (gauge and transitions): outside
this range the sample is suspect (ours: catches L0 in metres or cm instead of mm)."""

MAX_PLAUSIBLE_STRAIN = 10.0
"""A largest strain above this (1000 %) is refused: extension over L0 cannot be that large for
these sensors, so L0 or the extension is in the wrong unit (ours)."""

CUT_SHORT_TAIL_ROWS = 5
"""Last rows of a tensile log whose extension steps tell a test cut short (ours)."""

CUT_SHORT_RATE_FRACTION = 0.5
"""A tensile log is cut short (a note) when its largest extension is in its last
:data:`CUT_SHORT_TAIL_ROWS` rows and their median step is above this share of the loading's
median step (ours: the extension still rises at the loading rate; a hold at the peak steps by
noise about 0, an unloading ends below its peak)."""

LOG_END_FRACTION = 0.95
"""An LCR log whose largest strain is below this share of the tensile test's largest strain
ended before the test did: the sample is suspect (ours)."""

# ---------------------------------------------------------------------------------------------
# limits of the command line (ours): larger requests are refused with a clear error instead
# of a hang or a memory blow-up

MAX_GRID_POINTS = 1_000_000
"""Most points of a strain grid (``--strain``, ``laminate --strain``, ``export --points``)."""

MIN_GRID_STEP = MAX_PLAUSIBLE_STRAIN / MAX_GRID_POINTS
"""Smallest ``grid_step`` of the ``[analysis]`` table [-] (1e-5): the sample means' grid up to
the largest strain a sample may have then holds at most :data:`MAX_GRID_POINTS` points
(``grid_step = 1e-9`` asked for 10⁹ and ran out of memory)."""

MAX_BAND_READINGS = 100_000
"""Most readings ``strain --model-file`` computes the curve's confidence band for (ours: the
band costs one inversion per draw and reading, ≈ 0.3 ms a reading with 200 draws on this
project's machine, so 10⁵ readings take about half a minute; ``--no-band`` reads any number,
300 000 in a few seconds)."""

MAX_TABLE_ROWS = 1000
"""Most rows a command prints as a table (``--format table``, the default; ours: the
terminal table costs ≈ 3 ms a row, 30 000 rows took 86 s; CSV and JSON print any number)."""

MAX_RECALIBRATE_EVERY = 10_000
"""Largest ``calibrate --recalibrate-every`` and ``--validate-trials`` [trials] (ours: a
bound on the drift's mixture, far beyond any bench series)."""

MAX_BOOTSTRAP_DRAWS = 100_000
"""Most bootstrap resamples of an analysis."""

MAX_COLUMNS = 1000
"""Most columns of a table a reader takes (LCR and tensile logs, readings, calibration,
material and cycle data): a wider header is refused before the rows are parsed."""

MAX_READ_BYTES = 512_000_000
"""Largest lab file a reader reads (an LCR or tensile log, readings, a manifest, a model
file): a larger one, and anything that is not a regular file (a FIFO, ``/dev/zero``), is
refused before it is read."""

MAX_CACHE_RECORD_BYTES = 1_000_000
"""Largest cache record (``OUT/cache/<key>.json``) read: a larger one is recomputed."""

MAX_CACHE_DATA_BYTES = 512_000_000
"""Largest cache data file (``OUT/cache/<key>.npz``), and the most its arrays may hold
uncompressed (the zip's declared sizes, checked before it is read)."""

MAX_WORKERS_PER_CORE = 4
"""``--workers`` at most this many times the machine's cores."""

MAX_SIMULATED_SAMPLES = 1000
"""Most samples per design of ``simulate --samples``."""

FRAME_SCALE_RANGE: tuple[float, float] = (0.05, 4.0)
"""Range of the virtual lab's ``--frame-scale`` (below, frames are a few pixels wide; above,
one frame is hundreds of megapixels)."""

# ---------------------------------------------------------------------------------------------
# trust: the limits single readings, names and input files are checked against (issue 10)

MAX_GAUGE_FACTOR = 5.0
"""Largest gauge factor (ΔC/C)/ε a reading may imply [-] (ours: the paper's sensors give
1.37, an ideal parallel-plate sensor of an incompressible film gives 1; 5 leaves room for
any capacitive strain sensor we know)."""

READER_MAX_STRAIN_RATE = 1.0
"""Strain rate a reader assumes when it does not know the test's [1/s] (ours: 100 %/s, ten
times the fastest tensile test of a soft sensor we know of; with the gauge factor and margin
below a reading may leave its neighbours by 1.5 C per 0.1 s)."""

STEP_MARGIN = 3.0
"""Margin on the largest change a test can cause between readings [-] (ours)."""

SPIKE_WINDOW = 5
"""Readings in the running median a reading is compared with (ours: two either side, so
two readings in a row can be caught)."""

MAX_CROSSHEAD_SPEED = 0.05
"""Largest crosshead speed a Bluehill extension step may imply [m/s] (ours: 3000 mm/min,
above the top speed of electromechanical frames such as the Instron 5900 series)."""

MAX_EXTENSION = 2.0
"""Largest absolute extension a tensile frame can report [m] (ours: longer than any frame's
travel); a sample beyond it is outside the test's range and masked."""

SYNC_OUTLIER_SIGMAS = 10.0
"""A reading further than this many robust standard deviations (1.4826 × MAD) from the
running median is left out of the clock-offset fit (ours)."""

SYNC_OUTLIER_FLOOR = 1e-3
"""... and further than this fraction of the signal's range (ours: smaller deviations do
not move the offset by a millisecond)."""

MAX_IMAGE_PIXELS = 256_000_000
"""Largest image a frame may be [pixels] (ours: 256 MP, a 16-bit frame of
:data:`MAX_READ_BYTES`; a camera of the bench gives 5–50 MP). The header is read before any
decoder sees the file: ``check`` and ``analyze`` refuse a sample whose frame-time file lists
a larger one (a decompression bomb), naming the file and this limit."""

MAX_STACK_PAGES = 100_000
"""Most pages a multi-page TIFF stack of frames may have (ours: a frame every 0.01 s for a
quarter of an hour; each page is also held to :data:`MAX_IMAGE_PIXELS`)."""

FRAME_TIME_PATTERN = r"(?P<t>\d+(\.\d+)?)s"
"""How a frame's time [s] is read from its file name when a sample has frames and no
frame-time file (ours): the last match in the name's stem, group ``t`` (``frame_12.5s.png``
→ 12.5 s)."""

MAX_MODEL_DRAWS = 10_000
"""Largest number of bootstrap draws a model file may carry (ours)."""

MAX_JSON_DEPTH = 64
"""Deepest nesting of arrays and objects a model or results file may have (ours: the
deepest written is 4)."""

MAX_QUOTE = 120
"""Characters of a file's line an error message quotes at most (ours)."""

READER_MAP_BYTES = 1 << 20
"""Files from this size on [bytes] are mapped read-only by the readers that parse in place,
not read into memory (ours: on this project's machine, reading a 28 MB log of 1e6 rows into
memory costs about a quarter of its parse, mapping it a twentieth)."""

# ---------------------------------------------------------------------------------------------
# gauge uncertainty (issue 12 item 3, ours)

GAUGE_SMEAR_SCATTER_RATIO = 2.0
"""A frame whose rows' width scatter exceeds this multiple of the sequence's median scatter is
flagged "edge-smeared" (ours: on the Imada frames 1–142 the largest is 1.54 × the median,
frame 143, cracked with a smeared edge, 2.42 ×)."""

GAUGE_SMEAR_MIN_FRAMES = 5
"""Measured frames a sequence needs before a frame is judged against its median (ours)."""

# ---------------------------------------------------------------------------------------------
# thickness tracker (issue 26, ours)

TRACKER_TEXTURE_SIGMA_PX = 4.0
"""σ [px] of the local mean along the length that the thickness tracker removes from a frame
before matching (ours: above a speckle's grain of a few pixels, below the light's and the
thickness's slow variation; ``imaging.tracker._texture_only``)."""


# ---------------------------------------------------------------------------------------------
# gauge speed (ours)

GAUGE_EDGE_LEVELS = (0.3, 0.4, 0.5, 0.6, 0.7)
"""Levels of an edge's step, from the background (0) to the strip (1), at which the gauge
also measures a frame for its systematic uncertainty: half the range of the values
(``imaging.gauge.systematic_u``; ours: 30–70 %, the span over which the Imada frames' width
change moves by ±1 point, docs/imaging.md)."""

GAUGE_SYS_FRAMES = 5
"""Frames of a sample and view on which the edge levels are measured (ours: at most 5, spread
over the sequence, first and last included; the other frames' spread is interpolated between
them, so the systematic part costs at most 5 × a tenth of a frame's gauge per sequence)."""

# ---------------------------------------------------------------------------------------------

# ---------------------------------------------------------------------------------------------
# Real labs' LCR logs (issue 11, readers)

OVERFLOW_RTOL = 1e-3
"""A value within this fraction below the instruments' overflow code 9.9E37 in size, up to
this fraction above SCPI's 9.91E37 not-a-number, is the code and no measurement
(:func:`stretchcap.io._common.is_overflow`; a larger value is no code but garbage, refused or
masked as impossible: :data:`stretchcap.io._common.OVERFLOW_TOP`; ours: covers SCPI's
±9.9E37 infinities and its 9.91E37 not-a-number, and a code written to fewer digits; no
quantity stretchcap reads comes near it, in any unit)."""

LCR_UNITLESS_FARAD_BELOW = 1e-6
"""A capacitance column without a unit whose median magnitude is below this is read in F
(ours: a 1 µF strain sensor does not exist; the paper's sensors are about 5e-11 F)."""

LCR_UNITLESS_PICOFARAD_ABOVE = 0.1
"""... and above this, in pF (ours: 0.1 pF is below any sensor's capacitance; between the
two bounds the unit cannot be told and the reader asks for it)."""

# ---------------------------------------------------------------------------------------------
# acquisition (issue 15): instruments, acquire, live (ours)

# LCR_FREQUENCY (above, the paper's 400 Hz) is also acquire's default test frequency.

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

# ---------------------------------------------------------------------------------------------
# laminate identification from ν_w and ν_t (issue 12 item 4, ours)

IDENTIFY_START_DECADES = 1.0
"""Random starts of :func:`stretchcap.laminate.identify_electrode` draw a modulus
log-uniformly within this many decades of the stack's own value (ours)."""

IDENTIFY_START_SPAN = 20.0
"""... and a dimensionless parameter uniformly within its declared bounds clipped to ± this
(ours: the declared α bounds are ±30; an α beyond ±20 is not a rubber)."""

IDENTIFY_STARTS = 4
"""Starts used to identify the paper's standard stack in ``docs/mechanics.md`` and its tests
(ours: 4 starts with seed 1 reach the lowest cost found with 16)."""

# ---------------------------------------------------------------------------------------------
# Cyclic tests in the analysis (issue 14, pipeline part; ours)

CYCLE_ANALYSIS_MIN_CYCLES = 2
"""Complete load–unload cycles from which ``analyze`` treats a test as cyclic (ours: one
pull-and-return is a single pull, analysed as before; from two cycles on the clock offset is
anchored at the first dwell, one cycle's loading branch feeds the fits, and the cycle
metrics go into ``results.json``)."""

CYCLE_FIT_DEFAULT = "settled"
"""Which cycle feeds ``analyze``'s ν and C fits on a cyclic test (ours, issue 14: the first
cycle after the metrics settle; the last cycle when they never do)."""

# ---------------------------------------------------------------------------------------------
# The design loop: a designed sensor in the virtual lab (issue 17)

LOOP_RATIO_STRAIN_REACH = 2.0
"""Largest strain of the laminate solve that gives a designed sensor's true ratios in the
virtual lab, as a multiple of its largest nominal strain (ours: the gauge strain exceeds
the nominal one, by L0 / (L_g + L_tr) ≈ 1.2 for the shortest gauge the design grid allows)."""

LOOP_RATIO_POINTS = 61
"""Points of that solve, linearly interpolated between (ours: every 5 % strain, as the
prediction's own curve)."""

# ---------------------------------------------------------------------------------------------
# The report a reviewer can audit (issue 11 item 5; ours)

REPORT_PNG_DPI = 200
"""Resolution of every PNG figure of the report and the ``figures/`` folder [dpi] (ours,
issue 11: print quality; the SVGs keep their text as text)."""

REPORT_MIN_SAMPLES = 3
"""Samples below which a ratio or a mean point is marked as resting on too few (ours,
issue 11: with two samples a standard deviation is one difference)."""

REPORT_OUTLIER_SIGMA = 3.0
"""Robust standard deviations (1.4826 × the median absolute deviation of the residuals)
beyond which a design's mean point is marked as far from the design's linear fit (ours)."""

REPORT_RESIDUAL_GUIDE = 0.03
"""The ±3 % guide of Figure 2a's residual panel [-] (ours, issue 11: a 3 % difference of a
model from the measured fit must be visible)."""

GAUGE_U_SUMMARY_POINTS = 16
"""Strains, evenly over a design's fitted range, at which the gauge's uncertainty of its
mean ν is taken for ``results.json``'s ``gauge_u_median`` (ours)."""

READING_TABLE_POINTS = 4097
"""Capacitances over a model's calibrated range at which ``live``'s reading table holds the
band and prediction interval (:class:`stretchcap.calibration.ReadingTable`; ours: linear
interpolation between them stays within 1e-5 strain of the model's own bounds)."""

# ---------------------------------------------------------------------------------------------
# The solved sensor (stretchcap.fem, `stretchcap solve`; ours unless marked)

FEM_BULK_RATIO = 5000.0
"""Bulk over initial shear modulus of an incompressible material in FElupe's nearly
incompressible three-field body (ours, kept from the first FElupe validation: κ/μ = 5000
gives a small-strain ν = (3κ − 2μ)/(2(3κ + μ)) = 0.4999)."""

ELECTRODE_SHEET_RESISTANCE = 110.0
"""Sheet resistance of each electrode at rest [Ω/□] (ours, STACK.toml's
``sheet_resistance_ohm_sq``): the lumped virtual lab's series path of 220 Ω/□ (its
``ELECTRODE["sheet_resistance"]``, one resistor R_□ L/w for the current through both
electrodes) split equally between the two, so that the RC line's total resistance at rest
is the lumped lab's."""

ELECTRODE_RESISTANCE_EXPONENT = 3.5
"""Growth of the electrodes' resistance with strain, R(ε) = R(0) exp(a ε) for a segment at
strain ε (ours: the lumped virtual lab's ``strain_exponent``, so that the RC line's
resistance is the lumped lab's and the two labs differ by the line alone). The sheet
resistance of the stretched electrode is R_□(ε) = R_□(0) exp(a ε) λ_w / (1 + ε)."""

DIELECTRIC_TAN_DELTA = 0.002
"""Loss tangent of the dielectric [-] (ours, STACK.toml's ``tan_delta``: the lumped virtual
lab's value)."""

DIELECTRIC_EPS_R = (
    STANDARD_C0
    * STANDARD_THICKNESS
    / (8.8541878188e-12 * (STANDARD_LENGTH + 2 * TRANSITION_LENGTH) * STANDARD_WIDTH)
)
"""Relative permittivity of the dielectric [-] (ours, STACK.toml's ``eps_r``: the lumped
virtual lab's, Eq 1 solved for C0 = 50 pF over the standard sensor's gauge and transitions,
≈ 3.08; ε0 written out as in :data:`stretchcap.geometry.EPSILON_0`)."""

FIELD_AIR_EXTENT = 6.0
"""Air around the section in the electrostatic solve, beyond each face, in widths of the
strip (ours: no flux through the outer box, so the truncation lowers C′; for the standard
section, 32 × 8 cells and 48 in the air, the fringe factor rises by 8.5e-5 from 6 to 12
widths and by 3.8e-5 more to 24: 6 widths are within ≈ 1.5e-4 of unbounded air)."""

SOLVE_MESH: dict[str, int] = {"n_width": 16, "n_layer": 4, "n_air": 12}
"""Finest of the three meshes `stretchcap solve` runs (each halves the cells of the one
before: a Richardson estimate of every quantity's discretisation error) (ours: cells across
the half width, through each half-dielectric and each other layer, and through the air on
each side)."""

SOLVE_MAX_STEP = 0.25
"""Largest strain increment of the section's load steps in `stretchcap solve` (ours)."""

FREE_EDGE_MAX_MESH: dict[str, int] = {"n_width": 128, "n_layer": 32}
"""Finest mesh `analyze --free-edge-mesh` accepts for the free-edge correction (ours: 16×
the cells of its default 32 × 8, :data:`stretchcap.fem.FREE_EDGE_MESH`, and twice the
finest of the convergence study in docs/physical-truth.md: a larger count is taken for a
typing error, not a request)."""

# ---------------------------------------------------------------------------------------------
# The design page's server (`stretchcap design --serve`; ours)

PAGE_MAX_SESSIONS = 12
"""Most sessions the design page's server holds at once (ours: a page load opens one, a tab
keeps it; a load beyond them is answered at once with 503 instead of queueing behind the
documents being built, ≈ 0.4 s each)."""

PAGE_UNUSED_SESSION_S = 10.0
"""Seconds a session whose page never connected its websocket is kept (ours: a browser
connects within a second or two; Bokeh's own default is 15 s)."""

PAGE_HOSTS = ("127.0.0.1", "localhost")
"""Host names the design page always answers (ours: it listens on 127.0.0.1 only; any other
Host header, as a DNS-rebinding page sends, is refused with 403 unless ``--allow-host``
names it)."""

# ---------------------------------------------------------------------------------------------
# Ranges of the command-line options (trust round two, item 3; ours: far beyond any sensor,
# bench or camera, yet finite, so that no option reaches an overflow or a hang)

MAX_OPTION_LENGTH_MM = 1e4
"""Largest length an option or a manifest's ``*_mm`` key takes [mm] (10 m)."""

MAX_OPTION_CAPACITANCE_PF = 1e9
"""Largest capacitance an option or a manifest's ``c0_pf`` takes [pF] (1 mF)."""

MAX_OPTION_FREQUENCY_HZ = 1e8
"""Largest test frequency an option takes [Hz] (an LCR meter's reaches a few MHz)."""

MAX_OPTION_EPS_R = 1e4
"""Largest relative permittivity an option or a manifest's ``eps_r`` takes [-] (ceramics
reach 10⁴)."""

MAX_PX_PER_MM = 1e5
"""Largest camera scale [px/mm] (10 nm per pixel, a microscope's; `measure`, `acquire`, and
the manifest's ``px_per_mm``, refused by the manifest's reader for `check` and `analyze`
alike)."""

MAX_FILE_MODULUS_MPA = 1e6
"""Largest modulus (``mu_mpa``, ``bulk_mpa``, ``c10_mpa``, …) a STACK.toml or material
file takes, in magnitude [MPa] (ours: 1 TPa, beyond any solid's; the laminate solve still
converges there, while ``bulk_mpa = 1e308`` failed as 'did not converge at strain 0')."""

MAX_RESULTS_VALUE = 1e15
"""Largest magnitude of a number (a float; counts and seeds are integers) in a
``results.json`` that `datasheet` and the other readers of results take (ours: nothing
analyze writes comes near it, in pF, strain, seconds or Hz; a file with every value 1e308
made a datasheet stating C0 = 1e308 pF)."""

MAX_FIT_MATERIAL_STRAIN = 30.0
"""A `fit-material` strain above this (3000 %) is refused as a strain in percent (ours: above
the sensors' :data:`MAX_PLAUSIBLE_STRAIN`, as a material test may pull a soft silicone to
break: the SRMD Ecoflex 00-30 set reaches a strain of 16)."""

ELASTOMER_NOTE_STRAIN = 20.0
"""A `fit-material` strain above this (2000 %) is noted as maybe written in percent (ours:
above the largest real data set we hold, the SRMD Ecoflex 00-30 pulled to a strain of 16,
so that no real set gets the note; a percent column of 0.5 to 25 would be fitted as up to
2500 % strain; below the refusal at :data:`MAX_FIT_MATERIAL_STRAIN`)."""

ELASTOMER_MAX_STRESS_MPA = 100.0
"""A `fit-material` stress above this [MPa] is noted as implausible for an elastomer (ours:
silicones break at a few MPa, the toughest rubbers near 50; a stress column in Pa read as
MPa reaches 10⁶)."""


MIN_ACQUIRE_SCALE = 1e-3
"""Smallest ``acquire --l0-mm`` [mm] and ``--px-per-mm`` [px/mm] (ours): the manifest holds
values to 10 decimals, so this keeps 7 significant digits (1e-300 was written as 0.0, which
the manifest's reader then refused for the whole campaign)."""

MAX_NAME_LENGTH = 100
"""Longest design or sample name (ours: a name becomes a folder and file names beside it; 300
characters failed with the OS's 'File name too long')."""

MAX_SPEED_UP = 1000.0
"""Fastest virtual clock of `acquire --speed-up` and `live --speed-up` (ours)."""

MAX_OPTION_DURATION_S = 7 * 86400.0
"""Longest duration an option takes [s] (a week)."""

# ---------------------------------------------------------------------------------------------
# plausibility of a model's values and of calibration data (trust round two, issue 24; ours)

MAX_PLAUSIBLE_RATIO = 1.0
"""Largest magnitude ``|ν|`` a Poisson's ratio in width or thickness (``--nu-w``,
``--nu-t``, a model file's ``nu_w``/``nu_t``) has without a note [-] (ours: an isotropic
solid has −1 < ν ≤ 0.5; the paper's dielectric ν_w ≈ 0.31, ν_t ≈ 0.63 with ν_w + ν_t ≈
0.94; beyond 1 the ratio is an auxetic or structured material's, or a curve extrapolated
past its data)."""

MAX_POSSIBLE_RATIO = 10.0
"""Largest magnitude ``|ν|`` of a Poisson's ratio, refused beyond [-] (ours: at ν = 10 a
width or thickness shrinks 2¹⁰-fold when the length doubles; a larger value is a typing or
unit error, and 1e308 gives C = 0 at every strain)."""

MAX_CURVE_COEFFICIENTS = 11
"""Most polynomial coefficients of a ν(ε) or n(ε) curve (degree 10, ``calibrate --degree``'s
highest; ours): 5000 coefficients are no measured curve."""

MIN_PLAUSIBLE_CAPACITANCE_PF = 1e-3
"""Smallest capacitance a ``capacitance_pf`` column (calibration data, readings) or a model's
``c0_pf`` holds [pF] (1 fF; ours: a stretchable sensor has pF to nF, an LCR meter's
resolution is far below a femtofarad): below it the values are farads in a pF column."""

PERCENT_STRAIN_HINT = 2.0
"""A calibration whose largest strain exceeds this (200 %) but not
:data:`MAX_PLAUSIBLE_STRAIN` gets a note that its strain column may be in percent (ours:
the paper's sensors reach 150 %; strain is a fraction)."""

MAX_PLAUSIBLE_STRESS_MPA = 1000.0
"""Largest nominal stress a uniaxial test (``fit-material``'s ``stress_mpa``) may hold [MPa]
(ours: 1 GPa; an elastomer reaches tens of MPa before it breaks, so a larger value is a
column in Pa or kPa)."""

PREFLIGHT_ANSWER_S = 15.0
"""Least time a cluster's workers get to answer the pre-flight (their stretchcap code's
fingerprint and the file checks, one call on every worker at once) [s] (ours: a worker that
has stretchcap imported answers in well under a second; one importing it for the first
time, from a shared file system on a loaded node, took up to about 15 s). The pre-flight
waits at least as long as ``--wait-workers`` (a worker that has just joined is still
importing), plus :data:`PREFLIGHT_ANSWER_PER_WORKER_S` per worker."""

PREFLIGHT_ANSWER_PER_WORKER_S = 0.5
"""The pre-flight's answer time added per worker [s] (ours: the workers import stretchcap
from one shared file system at once, and the scheduler gathers their answers one by one;
128 workers then get 79 s)."""
