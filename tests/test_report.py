"""Tests of stretchcap.report: the paper's Figures 1c-3b for a campaign and report.html.

The campaign is synthetic, built here in the shapes the analysis writes (results.json,
poisson.csv, the mean ν table, capacitance.csv, models.csv): ratios from the paper's own
lines (ν_w 0.30 → 0.39, ν_t 0.62 → 0.56) and capacitance from stretchcap.capacitance.
Figures draw the tables' values unchanged (strain × 100 for %), so they are compared exactly
(rtol 1e-12, floating-point round-off).
"""

import re
import shutil
import subprocess

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from numpy.testing import assert_allclose

from stretchcap import capacitance as cap
from stretchcap import poisson as po
from stretchcap import report
from stretchcap.errors import StretchcapError
from stretchcap.poisson import PAPER_NU_T, PAPER_NU_W, PoissonCurve

CAMPAIGN = "virtual <lab> & co"  # markup in the name: the report must escape it
# the figures every campaign's report shows (the physical lab's figure, shown only for a
# campaign with truth/physics.json, is tested in tests/test_report_truth.py)
SHOWN = [name for name, f in report.REPORT_FIGURES.items() if f.applies is None]
MEASURED = ("standard", "half-length", "half-width", "double-thickness")
PREDICTED = {
    "quarter-length-half-width": ("empirical (standard ν)", "empirical (transition-corrected)"),
    "half-thickness": ("empirical (standard ν)", "empirical (thickness-extrapolated ν)"),
}
C0_PF = {"standard": 50.0, "half-length": 25.0, "half-width": 25.0, "double-thickness": 27.0,
         "quarter-length-half-width": 6.0, "half-thickness": 80.0}  # fmt: skip
FRAME_STRAIN = np.arange(1, 31) * 0.05  # a frame every 5 % to 150 %, as the paper
LCR_STRAIN = np.linspace(0.0, 1.5, 151)
N_SAMPLES = 3


def _poisson_frames(rng):
    rows = []
    for design in MEASURED:
        for direction, curve, d0 in (("w", PAPER_NU_W, 10.0), ("t", PAPER_NU_T, 0.6)):
            for k in range(N_SAMPLES):
                nu = curve(FRAME_STRAIN) + rng.normal(0, 0.01, FRAME_STRAIN.size)
                lateral = po.lateral_strain(nu, FRAME_STRAIN, "hencky")
                rows.append(pd.DataFrame({
                    "design": design, "sample": f"{design}-{direction}{k}",
                    "direction": direction, "frame": [f"frame_{i:04d}.png" for i in range(30)],
                    "strain": FRAME_STRAIN, "nu_hencky": nu,
                    "nu_cauchy": po.cauchy(FRAME_STRAIN, lateral),
                    "dimension_mm": d0 * (1 + lateral), "flags": "",
                }))  # fmt: skip
    frames = pd.concat(rows, ignore_index=True)
    frames.loc[5, "flags"] = "no strip"
    return frames


def _poisson_mean(frames):
    parts = []
    for (design, direction), g in frames.groupby(["design", "direction"]):
        for definition in ("hencky", "cauchy"):
            samples = [(s["strain"], s[f"nu_{definition}"]) for _, s in g.groupby("sample")]
            m = po.average_samples(samples, FRAME_STRAIN)
            parts.append(m.assign(design=design, direction=direction, definition=definition))
    return pd.concat(parts, ignore_index=True)


def _curve(design, name, params, c0, eps):
    if name == "empirical (transition-corrected)":
        return cap.transition_area(eps, c0, 0.025, 0.005, **params)
    model = "empirical" if name.startswith("empirical (") else name
    return cap.predict(eps, model, c0=c0, **params)


def _campaign(seed=1):
    rng = np.random.default_rng(seed)
    frames = _poisson_frames(rng)
    params = cap.paper_model_set(PAPER_NU_W, PAPER_NU_T)
    caps, models, designs = [], [], {}
    curves = {d: tuple(params) for d in MEASURED} | PREDICTED
    for design, names in curves.items():
        c0 = C0_PF[design] * 1e-12
        truth = cap.predict(LCR_STRAIN, "empirical", c0=c0, **params["empirical"]) * 1e12
        for k in range(N_SAMPLES):
            c = truth * (1 + rng.normal(0, 0.005, LCR_STRAIN.size))
            caps.append(pd.DataFrame({"design": design, "sample": f"{design}-c{k}",
                                      "strain": LCR_STRAIN, "c_raw_pf": c + 3.0,
                                      "c_active_pf": c}))  # fmt: skip
        fit = np.polynomial.polynomial.Polynomial.fit(LCR_STRAIN[:101], truth[:101], 1)(LCR_STRAIN)
        models.append(pd.DataFrame({"design": design, "curve": "measured fit",
                                    "strain": LCR_STRAIN, "capacitance_pf": fit,
                                    "lower_pf": fit * 0.98, "upper_pf": fit * 1.02}))  # fmt: skip
        for name in names:
            c = _curve(design, name, params.get(name, params["empirical"]), c0, LCR_STRAIN) * 1e12
            band = 0.01 if name.startswith("empirical") else np.nan
            models.append(pd.DataFrame({"design": design, "curve": name, "strain": LCR_STRAIN,
                                        "capacitance_pf": c, "lower_pf": c * (1 - band),
                                        "upper_pf": c * (1 + band)}))  # fmt: skip
        errors = cap.model_errors(1.5, fit[-1] * 1e-12, c0, params)
        designs[design] = {
            "n_samples": 2 * N_SAMPLES, "measure_poisson": design in MEASURED,
            "c0_pf": C0_PF[design], "max_strain": 1.5, "gauge_factor": (fit[-1] / fit[0] - 1) / 1.5,
            "poisson": _poisson_fits(frames, design),
            "models": {m: {"capacitance_error_at_max": e["capacitance_error"],
                           "strain_error_at_max": e["strain_error"]} for m, e in errors.items()},
            "excluded": {f"{design}-x": "sample <x>: logs do not overlap in time"}
            if design == "half-width" else {},
            "notes": {f"{design}-w1": ["2 of 30 frames flagged and left out"]}
            if design == "standard" else {},
        }  # fmt: skip
    results = {"schema_version": 1, "stretchcap_version": "0.1.0", "campaign": CAMPAIGN,
               "settings": {"grid": {"step": 0.05}, "constant_nu_strain": 0.05},
               "designs": designs,
               "excluded_samples": {"half-width-x": "listed under its design too",
                                    "lone-1": "its design has fewer than 2 samples"},
               "design_errors": {"broken": "every sample was left out"}}  # fmt: skip
    tables = (frames, _poisson_mean(frames), pd.concat(caps), pd.concat(models))
    return results, *tables


def _poisson_fits(frames, design):
    if design not in MEASURED:
        return {"source": "from standard"}
    out = {"source": "measured"}
    for direction in ("w", "t"):
        f = frames[(frames.design == design) & (frames.direction == direction)]
        out[f"nu_{direction}"] = {
            d: PoissonCurve.fit(f["strain"], f[f"nu_{d}"], definition=d).to_dict()
            for d in ("hencky", "cauchy")
        }
    return out


@pytest.fixture(scope="module")
def campaign():
    return _campaign()


@pytest.fixture(scope="module")
def data(campaign):
    return report.FigureData.from_files(*campaign)


@pytest.fixture(scope="module")
def figures(data):
    return report.make_figures(data)


def _texts(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def _legend(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


# --- every figure --------------------------------------------------------------------------


@pytest.mark.parametrize("name", SHOWN)
def test_figure_titles_say_which_paper_figure_and_campaign(figures, name):
    fig = figures[name]
    assert isinstance(fig, Figure)
    paper = name.removeprefix("figure_").replace("cde", "c–e")
    title = " ".join(fig.get_suptitle().split())  # a long title is broken into lines
    assert title == f"Recreates Figure {paper} of the paper for campaign {CAMPAIGN}"
    for ax in fig.axes:
        assert ax.get_lines(), f"{name}: an empty panel"
        shared = ax.get_shared_x_axes().get_siblings(ax)  # 2a: the residual panel's label
        assert any(a.get_xlabel().endswith("[%]") for a in shared)
        if ax.get_ylabel().startswith("model − fit"):  # Figure 2a's residual panel
            assert ax.get_ylabel().endswith("[%]")
            continue
        assert ax.get_ylabel().endswith("[pF]" if name[7] in "23" else "[-]")
    notes = [t for t in _texts(fig) if "not in this campaign" in t]
    assert notes == (["not in this campaign: laminate"] if name == "figure_3b" else [])


@pytest.mark.parametrize("name", list(report.FIGURES))
@pytest.mark.parametrize("empty", [None, "empty"])
def test_figures_of_an_empty_campaign_say_so(name, empty):
    table = None if empty is None else pd.DataFrame()
    fig = report.FIGURES[name](report.FigureData(poisson=table, poisson_mean=table,
                                                 capacitance=table, models=table))  # fmt: skip
    assert fig.get_suptitle().endswith("campaign (unnamed)")
    assert all(any("not in this campaign" in t.get_text() for t in ax.texts) for ax in fig.axes)


def test_caption_for_every_figure():
    assert set(report.CAPTIONS) == set(report.FIGURES)


# --- Poisson's ratio figures ----------------------------------------------------------------


@pytest.mark.parametrize("name", ["figure_1d", "figure_1e"])
def test_incompressibility_line_is_dotted_at_one_half(figures, name):
    ax = figures[name].axes[0]
    dotted = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    assert len(dotted) == 1
    assert_allclose(dotted[0].get_ydata(), 0.5, rtol=0)  # the paper's ν = 0.5 line


def test_1c_draws_both_definitions_of_the_standard_design(campaign, figures):
    _, _, mean, _, _ = campaign
    ax = figures["figure_1c"].axes[0]
    for definition, label in (("cauchy", "Cauchy (Eq 2), mean ± std"),
                              ("hencky", "Hencky (Eq 3), mean ± std")):  # fmt: skip
        m = mean[(mean.design == "standard") & (mean.direction == "w")
                 & (mean.definition == definition)]  # fmt: skip
        line = _line(ax, label)
        assert_allclose(line.get_xdata(), 100 * m["strain"], rtol=1e-12)
        assert_allclose(line.get_ydata(), m["mean"], rtol=1e-12)
    assert "silicone" in ax.get_title() and "silicone" in report.CAPTIONS["figure_1c"]
    assert len([c for c in ax.collections if isinstance(c, PolyCollection)]) == 2  # std bands


def test_1c_leaves_flagged_frames_out(campaign, figures):
    frames = campaign[1]
    ax = figures["figure_1c"].axes[0]
    dots = [ln for ln in ax.get_lines() if ln.get_marker() == "."]
    n_width = int(((frames.design == "standard") & (frames.direction == "w")).sum())
    assert sorted(len(d.get_xdata()) for d in dots) == [n_width - 1, n_width - 1]  # row 5


def test_1e_shows_every_measured_design_with_its_linear_fit(campaign, figures):
    results = campaign[0]
    ax = figures["figure_1e"].axes[0]
    labels = _legend(ax)
    for design in MEASURED:
        assert (
            f"{design} $\\nu_\\mathrm{{w}}$" in labels
            and f"{design} $\\nu_\\mathrm{{t}}$" in labels
        )
    fits = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and ln.get_marker() == "None"]
    assert len(fits) == 2 * len(MEASURED)
    coef = results["designs"]["standard"]["poisson"]["nu_w"]["hencky"]["coefficients"]
    x = fits[0].get_xdata() / 100
    assert_allclose(fits[0].get_ydata(), coef[0] + coef[1] * x, rtol=1e-12)


# --- capacitance figures --------------------------------------------------------------------


def test_2a_measured_fit_with_band_and_every_model(campaign, figures):
    models = campaign[4]
    ax = figures["figure_2a"].axes[0]
    fit = models[(models.design == "standard") & (models.curve == "measured fit")]
    line = _line(ax, "measured, linear fit (to 100 %)")
    assert_allclose(line.get_xdata(), 100 * fit["strain"], rtol=1e-12)
    assert_allclose(line.get_ydata(), fit["capacitance_pf"], rtol=1e-12)
    labels = _legend(ax)
    assert {"95 % confidence band of the fit", "models' 95 % bands (bootstrap)"} <= set(labels)
    assert set(report.FIGURE_2A_MODELS) <= set(labels)
    # the measured band plus the empirical model's band; the NaN bands draw nothing
    assert len([c for c in ax.collections if isinstance(c, PolyCollection)]) == 2


def test_2b_shows_the_empirical_variants(figures):
    assert {"empirical", "empirical-incompressible"} <= set(_legend(figures["figure_2b"].axes[0]))


def test_2cde_has_one_panel_per_design(figures):
    axes = figures["figure_2cde"].axes
    assert [ax.get_title() for ax in axes] == [
        "c) half-length",
        "d) half-width",
        "e) double-thickness",
    ]


@pytest.mark.parametrize("name,design", [("figure_3a", "quarter-length-half-width"),
                                         ("figure_3b", "half-thickness")])  # fmt: skip
def test_predictions_show_their_curves(figures, name, design):
    ax = figures[name].axes[0]
    assert ax.get_title() == design
    assert set(PREDICTED[design]) <= set(_legend(ax))


def test_missing_curve_is_noted(figures):
    assert "not in this campaign: laminate" in _texts(figures["figure_3b"])  # no laminate here


def test_missing_design_leaves_its_panel_saying_so(campaign):
    results, *tables = campaign
    tables = [t[t.design != "half-width"] for t in tables]
    fig = report.figure_2cde(report.FigureData.from_files(results, *tables))
    assert [bool(ax.texts) for ax in fig.axes] == [False, True, False]
    assert "design 'half-width'\nnot in this campaign" in _texts(fig)


# --- files ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def written(campaign, data, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    paths = report.write_figures(out / "figures", data)
    html = report.write_report(out / "report.html", campaign[0], figures=paths)
    return paths, html


def test_write_figures_writes_png_and_svg(written):
    paths, _ = written
    assert set(paths) == set(SHOWN)
    for png, svg in paths.values():
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert "<svg" in svg.read_text()[:2000]


def test_report_is_self_contained_and_escaped(written):
    _, path = written
    text = path.read_text(encoding="utf-8")
    assert len(re.findall(r"<img ", text)) == len(SHOWN)
    sources = re.findall(r'(?:src|href)="([^"]*)"', text)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "<link" not in text and "<script" not in text and "@import" not in text
    assert "virtual &lt;lab&gt; &amp; co" in text and CAMPAIGN not in text
    assert "sample &lt;x&gt;: logs do not overlap in time" in text
    assert "<code>grid.step</code>" in text and "constant_nu_strain" in text


def test_report_lists_everything_left_out_once(written):
    text = written[1].read_text(encoding="utf-8")
    assert "listed under its design too" not in text  # half-width-x: its design's reason wins
    assert "<td>—</td><td>lone-1</td><td>its design has fewer than 2 samples</td>" in text
    assert "<td>broken</td><td>(the whole design)</td><td>every sample was left out</td>" in text
    assert "<td>standard-w1</td><td>2 of 30 frames flagged and left out</td>" in text


def test_report_tables_hold_fits_and_model_errors(campaign, written):
    text = written[1].read_text(encoding="utf-8")
    std = campaign[0]["designs"]["standard"]
    a, b = std["poisson"]["nu_w"]["hencky"]["coefficients"]
    sa, sb = std["poisson"]["nu_w"]["hencky"]["stderr"]
    assert f"{a:.3f} ± {sa:.3f} + ({b:.3f} ± {sb:.3f}) ε" in text
    iso = std["models"]["isotropic"]
    row = (f"<td>standard</td><td>isotropic</td><td class=\"num\">"
           f"{100 * iso['capacitance_error_at_max']:+.1f} %</td>")  # fmt: skip
    assert row in text
    assert iso["capacitance_error_at_max"] < -0.1  # the paper: "almost 15 %" low at 150 %


def test_report_draws_figures_when_not_given(campaign, tmp_path):
    results = {"campaign": CAMPAIGN, "designs": {}, "settings": {}}
    path = report.write_report(tmp_path / "r.html", results, *campaign[1:])
    text = path.read_text(encoding="utf-8")
    assert text.count("data:image/png;base64,") == len(SHOWN)
    assert "No sample was excluded." in text and "No settings recorded." in text


@pytest.mark.parametrize(
    ("poisson", "shown"),
    [
        ({"source": "from:standard", "source_text": "from standard"}, "from standard"),
        ({"source": "complement", "source_text": "measured (ν_w = 0.94 − ν_t: no width view)"},
         "measured (ν_w = 0.94 − ν_t: no width view)"),
        ({"source": "from standard"}, "from standard"),  # schema 1: the text in source
    ],
)  # fmt: skip
def test_summary_shows_the_sources_display_text(tmp_path, poisson, shown):
    results = {"schema_version": 2, "designs": {"d": {"n_samples": 1, "poisson": poisson}}}
    text = report.write_report(tmp_path / "r.html", results, figures={}).read_text("utf-8")
    assert f"<td>{shown}</td>" in text
    assert "from:standard" not in text


def test_report_refuses_a_missing_figure_file(tmp_path):
    with pytest.raises(StretchcapError, match="nope.png"):
        report.write_report(tmp_path / "r.html", {}, figures={"figure_1c": tmp_path / "nope.png"})


CHECK_IMAGES = """<script>
window.addEventListener("load", () => {
  const imgs = Array.from(document.images);
  const ok = imgs.filter((i) => i.complete && i.naturalWidth > 0).length;
  document.body.setAttribute("data-images", imgs.length + ":" + ok);
});
</script></body>"""


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_report_figures_display_in_headless_chromium(written, tmp_path):
    page = tmp_path / "check.html"  # the report plus a script that counts decoded images
    page.write_text(written[1].read_text(encoding="utf-8").replace("</body>", CHECK_IMAGES))
    cmd = [shutil.which("chromium"), "--headless", "--no-sandbox", "--disable-gpu",
           "--disable-background-networking", "--no-first-run",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=10000",
           "--dump-dom", page.as_uri()]  # fmt: skip
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True).stdout
    n = len(SHOWN)
    assert f'data-images="{n}:{n}"' in dom


def test_cycles_section_only_for_cyclic_designs():
    """The report's cyclic-tests section (issue 14): one per design with more than one cycle,
    none for single pulls (``"cycles": null``) or one-cycle tests."""
    from stretchcap.report import cycles_section

    metrics = {"hysteresis_fs": {"mean": 0.0142, "std": 0.0017, "n": 2}}
    cyclic = {"cycles": {"metrics": metrics, "fit_cycle_setting": "settled",
                         "samples": {"a-1": {"n_cycles": 3, "fit_cycle": 1}}}}  # fmt: skip
    one = {"cycles": {"metrics": metrics, "samples": {"b-1": {"n_cycles": 1, "fit_cycle": 0}}}}
    html = cycles_section({"a": cyclic, "b": one, "c": {"cycles": None}})
    assert "design a" in html and "design b" not in html and "design c" not in html
    assert "1.42 ± 0.17" in html  # 0.0142 ± 0.0017 as % FS
    assert cycles_section({"c": {"cycles": None}}) == ""


# --- issue 11 item 5: a report a reviewer can audit ------------------------------------------


def _user_axes(n):
    fig = Figure()
    return fig, list(fig.subplots(1, n, squeeze=False)[0])


@pytest.mark.parametrize(
    ("draw", "n_axes"),
    [
        (lambda d, ax: report.figure_1c(d, ax=ax[0]), 1),
        (lambda d, ax: report.figure_1d(d, ax=ax[0]), 1),
        (lambda d, ax: report.figure_1e(d, ax=ax[0]), 1),
        (lambda d, ax: report.figure_2a(d, ax=ax), 2),
        (lambda d, ax: report.figure_2a(d, ax=ax[0]), 1),
        (lambda d, ax: report.figure_2b(d, ax=ax[0]), 1),
        (lambda d, ax: report.figure_2cde(d, ax=ax), 3),
        (lambda d, ax: report.figure_3a(d, ax=ax[0]), 1),
        (lambda d, ax: report.figure_3b(d, ax=ax[0]), 1),
    ],
)
def test_figures_draw_on_the_callers_axes_and_return_its_figure(data, draw, n_axes):
    fig, axes = _user_axes(n_axes)
    assert draw(data, axes) is fig
    assert len(fig.axes) == n_axes and all(ax.get_lines() for ax in fig.axes)
    assert fig.get_suptitle() == ""  # the user's figure keeps its own title


def test_2a_residual_panel_is_each_model_minus_the_fit_in_percent(campaign, figures):
    _, _, _, _, models = campaign
    main, residual = figures["figure_2a"].axes
    assert residual.get_ylabel() == "model − fit [%]"
    fit = models[(models.design == "standard") & (models.curve == "measured fit")]
    iso = models[(models.design == "standard") & (models.curve == "isotropic")]
    (line,) = [ln for ln in residual.get_lines() if ln.get_color() == "tab:red"]
    expected = 100 * (iso["capacitance_pf"].to_numpy() / fit["capacitance_pf"].to_numpy() - 1)
    assert_allclose(line.get_ydata(), expected, rtol=1e-12)
    assert line.get_ydata()[-1] < -10  # the paper: "almost 15 %" low at 150 %
    (guide,) = [p for p in residual.patches if p.get_label() == "±3 %"]
    assert_allclose([guide.get_y(), guide.get_y() + guide.get_height()], [-3.0, 3.0])
    assert residual.get_ylim()[1] > 3.0  # the guide is inside the panel


def test_a_mean_from_two_samples_far_from_the_fit_is_marked():
    """The issue's example: a ν_t of 0.82 from two samples at 5 %, against ν_t on the paper's
    line 0.62 → 0.56 from four samples elsewhere, ± 0.005 alternately (so the robust σ is
    1.4826 × 0.005 exactly and every other point lies at 0.67 σ)."""
    from stretchcap.report.marks import point_marks

    strain = FRAME_STRAIN
    mean = PAPER_NU_T(strain) + 0.005 * (-1.0) ** np.arange(strain.size)
    n = np.full(strain.size, 4)
    mean[0], n[0] = 0.82, 2  # 5 %
    table = pd.DataFrame({"design": "standard", "direction": "t", "definition": "hencky",
                          "strain": strain, "mean": mean, "std": 0.01, "n": n})  # fmt: skip
    marks = point_marks(table, PAPER_NU_T)
    assert marks["few"].tolist() == [True] + [False] * (strain.size - 1)
    assert marks["far"].tolist() == [True] + [False] * (strain.size - 1)
    results = {"designs": {"standard": {"poisson": {"nu_t": {"hencky": PAPER_NU_T.to_dict()}}}}}
    ax = report.figure_1e(report.FigureData.from_files(results, poisson_mean=table)).axes[0]
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and ln_points(crosses[0]) == [(5.0, 0.82)]
    (hollow,) = [ln for ln in ax.get_lines() if ln.get_markerfacecolor() == "white"]
    assert ln_points(hollow) == [(5.0, 0.82)]
    (sound,) = [ln for ln in ax.get_lines() if ln.get_label() == "standard $\\nu_\\mathrm{t}$"]
    assert len(sound.get_xdata()) == strain.size - 1


def ln_points(line):
    return [(round(float(x), 9), round(float(y), 9)) for x, y in line.get_xydata()]


def test_captions_carry_the_number_of_samples(written):
    text = written[1].read_text(encoding="utf-8")
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", text)
    assert len(captions) == len(SHOWN)
    assert all("Samples: " in c for c in captions)
    assert "from 0" not in text  # these fits do not say how many samples: not shown
    counts = report.sample_counts("figure_1d", report.FigureData.from_files(
        {"designs": {"standard": {"n_samples": 5, "poisson": {"nu_w": {"n_samples": 3},
                                                               "nu_t": {"n_samples": 2}}}}},
    ))  # fmt: skip
    assert counts == "Samples: standard: n = 5 (ν_w from 3, ν_t from 2)."
    assert "Samples: standard: n = 6." in text  # Figure 2a
    assert "Samples: half-length: n = 6; half-width: n = 6; double-thickness: n = 6." in text


def test_badges_where_a_ratio_rests_on_fewer_than_three_samples(tmp_path):
    fit = PoissonCurve.fit(FRAME_STRAIN, PAPER_NU_W(FRAME_STRAIN)).to_dict()
    designs = {
        "few": {"n_samples": 2, "poisson": {"nu_w": {"hencky": fit, "n_samples": 2}}},
        "alone": {"n_samples": 1, "warning": "fewer than 2 usable samples: no spread, no "
                  "bootstrap band", "poisson": {"nu_w": {"hencky": fit, "n_samples": 1}}},
        "enough": {"n_samples": 4, "poisson": {"nu_w": {"hencky": fit, "n_samples": 4}}},
    }  # fmt: skip
    text = report.write_report(tmp_path / "r.html", {"designs": designs}, figures={}).read_text(
        encoding="utf-8"
    )
    rows = {m[0]: m[1] for m in re.findall(r"<tr><td>(\w+)(.*?)</td>", text)}
    assert "⚠ ν_w rests on 2 samples" in rows["few"]
    assert "⚠ ν_w rests on 1 sample<" in rows["alone"] and "no bootstrap band" in rows["alone"]
    assert "badge" not in rows["enough"]


def test_png_at_200_dpi_and_svg_keeps_text_as_text(written):
    import struct

    paths, _ = written
    for png, svg in paths.values():
        data = png.read_bytes()
        i = data.index(b"pHYs")  # pixels per metre, x and y, unit 1 = metre
        ppm_x, ppm_y, unit = struct.unpack(">IIB", data[i + 4 : i + 13])
        assert unit == 1 and ppm_x == ppm_y == round(200 / 0.0254)
        text = svg.read_text(encoding="utf-8")
        assert "<text" in text and "Recreates Figure" in text
    width, height = struct.unpack(">II", paths["figure_1c"][0].read_bytes()[16:24])  # IHDR
    # the 6.4 × 4.6 in panel at 200 dpi (matplotlib before 3.11.1 truncates 4.6 × 200, which
    # is 919.99…, to 919 pixels)
    assert width == 1280 and height in (919, 920)


def test_a_figure_is_one_registration(campaign, data, written, tmp_path):
    """A figure registered (one call) is drawn, written, captioned and shown in the report
    with no other edit; the registry refuses a taken or malformed name."""
    from matplotlib.figure import Figure

    def toy(data):
        fig = Figure()
        fig.add_subplot().plot([0, 1], [0, 1])
        return fig

    report.register_figure("figure_9z", toy, designs=None, shows_nu=False, caption="A toy.")
    try:
        assert report.CAPTIONS["figure_9z"] == "A toy." and report.FIGURES["figure_9z"] is toy
        assert list(report.FIGURES)[-1] == "figure_9z"
        earlier = next(iter(written[0].values()))[0].parent  # the others copied, not drawn
        paths = report.write_figures(tmp_path / "figures", data, previous=earlier)
        assert paths["figure_9z"][0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        html = report.write_report(tmp_path / "report.html", campaign[0], figures=paths)
        text = html.read_text(encoding="utf-8")
        assert "A toy." in text and "figure_9z" in text
        for name, message in (("figure_9z", "already registered"), ("fig_1", "figure_<label>")):
            with pytest.raises(ValueError, match=message):
                report.register_figure(name, toy, designs=None, shows_nu=False, caption="x")
        with pytest.raises(ValueError, match=r"no table \['frames'\]"):
            report.register_figure("figure_9y", toy, designs=None, shows_nu=False, caption="x",
                                   tables=("frames",))  # fmt: skip
    finally:
        report.REPORT_FIGURES.pop("figure_9z", None)
    assert "figure_9z" not in report.FIGURES


# --- titles: inside the figure, or none (for a paper) -------------------------------------

LONG_NAME = "stretchcap virtual campaign (seed 0) of the lab's second bench, the spring series"


def _titles(fig):
    """The figure's suptitle and axes titles that are drawn (non-empty)."""
    texts = [fig._suptitle] if fig.get_suptitle() else []
    return texts + [ax.title for ax in fig.axes if ax.get_title()]


@pytest.mark.parametrize(
    "name", [SHOWN[0], *(pytest.param(n, marks=pytest.mark.slow) for n in SHOWN[1:])]
)  # one figure in the fast suite, every one in the slow
def test_titles_lie_inside_the_figure(campaign, name):
    """Every title's rendered bounding box inside the figure's, with a campaign name long
    enough that one line would run past both edges (it did before titles were wrapped)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    results, *tables = campaign
    fig = report.FIGURES[name](report.FigureData.from_files({**results, "campaign": LONG_NAME},
                                                            *tables))  # fmt: skip
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = _titles(fig)
    assert texts and fig.get_suptitle().count("\n") >= (0 if name == "figure_2cde" else 1)
    for text in texts:
        box = text.get_window_extent(renderer)
        assert fig.bbox.x0 <= box.x0 < box.x1 <= fig.bbox.x1, (text.get_text(), box, fig.bbox)
        assert fig.bbox.y0 <= box.y0 < box.y1 <= fig.bbox.y1, (text.get_text(), box, fig.bbox)


def test_a_title_is_wrapped_in_balanced_lines():
    from stretchcap.report._plot import fit_title

    short = "Recreates Figure 1c of the paper for campaign A"
    assert fit_title(short, 6.4, 11) == short
    lines = fit_title(f"Recreates Figure 1c of the paper for campaign {LONG_NAME}", 6.4, 11)
    assert len(lines.split("\n")) == 2
    lengths = [len(line) for line in lines.split("\n")]
    assert max(lengths) < 1.5 * min(lengths)  # no word left alone on the last line


@pytest.mark.slow  # every figure drawn twice; the fast suite has the command's own test below
def test_no_titles_draws_figures_without_any(campaign, data, tmp_path, written):
    """``titles=False`` (``analyze --no-titles``): no suptitle and no axes title in any
    figure nor in its SVG's text; the report's caption still says what the title did."""
    for name, fig in report.make_figures(data, titles=False).items():
        assert fig.get_suptitle() == "", name
        assert all(ax.get_title(loc=loc) == "" for ax in fig.axes for loc in
                   ("left", "center", "right")), name  # fmt: skip
    paths = report.write_figures(tmp_path / "figures", data, titles=False)
    titled, _ = written
    for name, (png, svg) in paths.items():
        assert "Recreates Figure" not in svg.read_text(encoding="utf-8"), name
        assert png.read_bytes() != titled[name][0].read_bytes(), name
    html = report.write_report(tmp_path / "report.html", campaign[0], figures=paths)
    assert "<figcaption>Recreates Figure 2a of the paper for campaign" in html.read_text(
        encoding="utf-8"
    )


def test_no_titles_is_part_of_the_figures_cache_key(campaign):
    from stretchcap.pipeline.figure_cache import figure_keys

    results, *tables = campaign
    titled = figure_keys(SHOWN, 200, results, *tables)
    untitled = figure_keys(SHOWN, 200, results, *tables, titles=False)
    assert all(titled[n] != untitled[n] for n in SHOWN)
    assert figure_keys(SHOWN, 200, results, *tables, titles=True) == titled


@pytest.mark.slow  # an analysis of its own; the cache-key test above stays fast
def test_analyze_no_titles_writes_untitled_figures(small_campaign, small_analysis, tmp_path):
    """``analyze --no-titles`` reaches the figure files: a rerun over the shared analysis
    (its samples from the cache) redraws every figure without titles, since the option is
    part of each figure's cache key."""
    from conftest import copy_of
    from stretchcap.cli import main

    out = copy_of(small_analysis, tmp_path / "out")
    code = main(["analyze", str(small_campaign), "--out", str(out), "--force", "--no-titles"])
    assert code == 0
    svgs = sorted((out / "figures").glob("figure_*.svg"))
    assert svgs and all("Recreates Figure" not in p.read_text(encoding="utf-8") for p in svgs)
    titled = (small_analysis / "figures" / svgs[0].name).read_text(encoding="utf-8")
    assert "Recreates Figure" in titled


def _drawn(fig):
    """What a figure drew: each axes' lines (label, x, y), filled bands' paths and texts."""
    out = []
    for ax in fig.axes:
        out.append([(ln.get_label(), np.asarray(ln.get_xdata(), float).tolist(),
                    np.asarray(ln.get_ydata(), float).tolist())
                    for ln in ax.get_lines()])  # fmt: skip
        out.append([[p.vertices.tolist() for p in c.get_paths()] for c in ax.collections])
        out.append([t.get_text() for t in ax.texts] + [ax.get_title(), fig.get_suptitle()])
    return out


@pytest.mark.parametrize(
    "name", [SHOWN[0], *(pytest.param(n, marks=pytest.mark.slow) for n in SHOWN[1:])]
)  # one figure in the fast suite, every one in the slow
def test_a_figure_drawn_from_its_part_is_the_figure_of_the_whole(data, figures, name):
    """What a figure's task is sent (its designs' rows of its tables) draws the same lines,
    bands and texts as the campaign's whole data (issue 27 item 4: no figure changed)."""
    part = report.REPORT_FIGURES[name].inputs(data)
    assert _drawn(figures[name]) == _drawn(report.FIGURES[name](data))
    entry = report.REPORT_FIGURES[name]
    for table in ("poisson", "poisson_mean", "capacitance", "models"):
        sent = getattr(part, table)
        assert (sent is None) == (table not in entry.tables), table
        if sent is not None and entry.designs is not None:
            assert set(sent["design"]) <= set(entry.designs) and len(sent) < len(
                getattr(data, table)
            )
