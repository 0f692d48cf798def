"""Figures that recreate the paper's Figures 1c-3b for a campaign, and a self-contained report.

The package, one concern a module:

- :mod:`~stretchcap.report.data`: what the figures draw, typed (:class:`FigureData`, from
  the analysis' result or an output folder), and the part of it each figure's task gets;
- :mod:`~stretchcap.report.figures`: the paper's figures (``figure_1c`` … ``figure_3b``),
  each taking ``ax=`` and returning its :class:`matplotlib.figure.Figure`; Figure 2a with a
  residual panel; captions that carry the number of samples;
- :mod:`~stretchcap.report.marks`: which mean points are marked (fewer than three samples,
  or more than 3 robust σ from the design's fit) and which designs carry warning badges;
- :mod:`~stretchcap.report.samples`: the per-sample figures a reviewer audits (clock sync,
  frames with the gauge's edges, the RC correction, ν against the design mean);
- :mod:`~stretchcap.report.files`: the figure files (PNG at 200 dpi, SVG with text as text),
  drawn only when what they show changed;
- :mod:`~stretchcap.report.page`: ``report.html``;
- :mod:`~stretchcap.report.cycles`: the section on cyclic tests;
- :mod:`~stretchcap.report.prediction`: the section on designs that carry a prediction
  (predicted against measured C(ε));
- :mod:`~stretchcap.report.design_figure`: the design figure (:func:`plot_tradeoff`,
  sensitivity against linearity); :mod:`~stretchcap.report.design_page` and
  :mod:`~stretchcap.report.design_serving`: the interactive design page (Bokeh, the
  ``design`` extra; imported by name, not here);
- :mod:`~stretchcap.report.table`: the per-design summary as rows of text, as the command
  line prints it (from the pipeline's rows of data, ``CampaignResult.design_rows``);
- :mod:`~stretchcap.report.truth`: the physical lab's figure (the models and ν against the
  solved sensor), for campaigns that hold ``truth/physics.json``;
- :mod:`~stretchcap.report.writer`: the report as the pipeline's figure writer
  (:class:`ReportWriter`) and :func:`analyze`, the pipeline's analysis with its report.

Reference: Rijkers et al., "Nonlinear Poisson's ratio for modeling hyperelastic capacitive
sensors" (the paper in ``shared/paper``), Figures 1-3.
"""

from stretchcap.pipeline.results import STANDARD
from stretchcap.report._plot import EMPIRICAL_MODELS, FIGURE_2A_MODELS, PNG_DPI
from stretchcap.report.cycles import cycles_section
from stretchcap.report.data import DesignData, FigureData
from stretchcap.report.design_figure import plot_tradeoff
from stretchcap.report.figures import (
    CAPTIONS,
    FIGURES,
    REPORT_FIGURES,
    ReportFigure,
    figure_1c,
    figure_1d,
    figure_1e,
    figure_2a,
    figure_2b,
    figure_2cde,
    figure_3a,
    figure_3b,
    figures_for,
    make_figures,
    register_figure,
    sample_counts,
)
from stretchcap.report.files import (
    SAMPLES_DIR,
    start_figures,
    start_sample_figures,
    write_figures,
    write_sample_figures,
)
from stretchcap.report.page import write_report
from stretchcap.report.prediction import prediction_section
from stretchcap.report.samples import (
    figure_frames,
    figure_rc,
    figure_sample_nu,
    figure_sync,
)
from stretchcap.report.table import iter_design_table
from stretchcap.report.truth import figure_truth  # registers the physical lab's figure
from stretchcap.report.writer import ReportWriter, analyze

__all__ = [
    "analyze",
    "ReportWriter",
    "DesignData",
    "FigureData",
    "cycles_section",
    "figure_1c",
    "figure_1d",
    "figure_1e",
    "figure_2a",
    "figure_2b",
    "figure_2cde",
    "figure_3a",
    "figure_3b",
    "figure_frames",
    "figure_rc",
    "figure_sample_nu",
    "figure_sync",
    "plot_tradeoff",
    "prediction_section",
    "iter_design_table",
    "FIGURES",
    "CAPTIONS",
    "REPORT_FIGURES",
    "ReportFigure",
    "register_figure",
    "figures_for",
    "figure_truth",
    "EMPIRICAL_MODELS",
    "FIGURE_2A_MODELS",
    "PNG_DPI",
    "SAMPLES_DIR",
    "make_figures",
    "sample_counts",
    "start_figures",
    "start_sample_figures",
    "write_figures",
    "write_report",
    "write_sample_figures",
    "STANDARD",
]
