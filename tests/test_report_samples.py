"""Tests of stretchcap.report.samples: the per-sample figures a reviewer audits (issue 11).

The figure functions are checked on data built here (the gauge's own reading of a frame
drawn here, arrays whose plotted values are known exactly); the worker path, the cache and
the report's sections on a small virtual-lab campaign analysed here (2 samples).
"""

import io
import json
import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from numpy.testing import assert_allclose

from stretchcap import imaging
from stretchcap.pipeline.results import SampleTrace
from stretchcap.report import samples as rs
from stretchcap.report.data import FigureData

PX_PER_MM = 10.0


def _strip(width_px: int = 100, shape=(600, 300)) -> np.ndarray:
    """A dark strip (its length vertical) on a light background, 8-bit."""
    image = np.full(shape, 220, np.uint8)
    left = (shape[1] - width_px) // 2
    image[:, left : left + width_px] = 30
    return image


def test_sync_figure_on_the_callers_axes_shows_the_offset():
    fig = Figure()
    ax = fig.add_subplot()
    t = np.linspace(0, 10, 50)
    out = rs.figure_sync(t, 1e-3 * t, t, 50e-12 * (1 + 0.1 * t), 13.6714, 0.0061, "s-1", ax=ax)
    assert out is fig
    assert ax.get_title() == "clock sync of s-1: LCR offset 13.671 ± 0.006 s"
    (ext,) = ax.get_lines()
    assert_allclose(ext.get_ydata(), 1e3 * 1e-3 * t, rtol=1e-12)  # mm
    twin = [a for a in fig.axes if a is not ax]
    assert_allclose(twin[0].get_lines()[0].get_ydata(), 50 * (1 + 0.1 * t), rtol=1e-12)  # pF


def test_frames_figure_draws_the_gauges_edges_and_window():
    image = _strip()
    gauge = imaging.measure_width(image, PX_PER_MM, roi_mm=40.0)
    assert gauge.value_mm == pytest.approx(10.0, abs=0.05)  # 100 px at 10 px/mm
    fig = rs.figure_frames([image, image], [gauge, gauge], ["a", "b"], fig=Figure())
    assert len(fig.axes) == 2
    ax = fig.axes[0]
    edges = [ln for ln in ax.get_lines() if ln.get_color() == "red"]
    assert len(edges) == 2
    for side, line in enumerate(edges):  # every measured row, at the gauge's positions
        assert_allclose(line.get_ydata(), gauge.rows_px, rtol=0, atol=0)
        assert_allclose(line.get_xdata(), gauge.edges_px[:, side], rtol=0, atol=0)
    window = [ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert_allclose(window, gauge.region_px)  # 40 mm = 400 px centred in 600 rows
    assert gauge.region_px[1] - gauge.region_px[0] == pytest.approx(400, abs=1)


def test_rc_figure_plots_the_corrections_size_in_percent():
    fig = Figure()
    ax = fig.add_subplot()
    strain = np.linspace(0, 1.5, 20)
    ratio = 1 + 0.02 * strain
    assert rs.figure_rc(strain, ratio, "s-1", ax=ax) is fig
    (line,) = ax.get_lines()
    assert_allclose(line.get_xdata(), 100 * strain, rtol=1e-12)
    assert_allclose(line.get_ydata(), 100 * 0.02 * strain, rtol=1e-9)


def test_sample_nu_figure_leaves_flagged_frames_out_and_shows_the_mean():
    frames = pd.DataFrame({"strain": [0.05, 0.1, 0.15], "nu_hencky": [0.3, 0.31, 0.9],
                           "flags": ["", "", "no-strip"]})  # fmt: skip
    mean = pd.DataFrame({"strain": [0.05, 0.1, 0.15], "mean": [0.3, 0.31, 0.32],
                         "std": [0.01, 0.01, None], "n": [4, 4, 1]})  # fmt: skip
    fig = Figure()
    ax = fig.add_subplot()
    assert rs.figure_sample_nu(frames, mean, "w", "s-1", ax=ax) is fig
    by_label = {ln.get_label(): ln for ln in ax.get_lines()}
    assert_allclose(by_label["s-1, per frame"].get_ydata(), [0.3, 0.31])
    assert "design mean (n = 4)" in by_label
    assert not ax.containers  # no u(ν) in the table: no bars


def test_sample_nu_figure_draws_the_gauges_uncertainty():
    frames = pd.DataFrame({"strain": [0.05, 0.1], "nu_hencky": [0.3, 0.31],
                           "nu_hencky_u": [0.02, 0.01], "flags": ["", ""]})  # fmt: skip
    fig = Figure()
    ax = fig.add_subplot()
    rs.figure_sample_nu(frames, None, "w", "s-1", ax=ax)
    (bars,) = ax.containers
    segments = bars.lines[2][0].get_segments()
    assert_allclose([seg[:, 1] for seg in segments], [[0.28, 0.32], [0.30, 0.32]])


def _trace(scale: float, frames: list) -> SampleTrace:
    """A trace whose plotted values scale with ``scale`` (two samples differ in every range)."""
    t = np.linspace(0, 30 * scale, 400)
    strain = np.linspace(0, 1.5 * scale, 60)
    return SampleTrace(tensile_time_s=t, extension_m=1e-3 * scale * t, lcr_time_s=t[::2],
                       capacitance_f=50e-12 * (1 + 0.1 * scale * t[::2]), offset_s=scale,
                       offset_std_s=0.01 * scale, rc_strain=strain,
                       cs_over_cp=1 + 0.02 * scale * strain, frames=frames, view="width",
                       px_per_mm=PX_PER_MM, roi_mm=40.0)  # fmt: skip


def test_reused_figures_show_only_their_own_sample(tmp_path):
    """Issue 27 item 8: the worker draws each kind of QC figure on one reused figure; a
    sample's PNG is byte for byte what a new figure gives, whatever was drawn before it."""
    from PIL import Image

    from stretchcap.report import _plot

    frames = []
    for i, width in enumerate((100, 60, 140)):  # frames of different sizes and strips
        path = tmp_path / f"f{i}.png"
        Image.fromarray(_strip(width, (500 + 50 * i, 300))).save(path)
        frames.append((path, 0.5 * i))
    first, second = _trace(1.0, frames[::-1]), _trace(2.5, frames)  # one slot each kind
    _plot._QC_AXES.slots = {}  # this thread's reused figures made anew
    alone = rs.draw_sample_figures(second, "b")
    rs.draw_sample_figures(first, "a")
    after = rs.draw_sample_figures(second, "b")
    assert set(alone) == set(rs.WORKER_FIGURES)
    assert after == alone
    new = _plot.png_bytes(rs.figure_rc(second.rc_strain, second.cs_over_cp, "b"))
    assert new == after["rc"]  # the reused figure draws as a new one
    poisson = pd.DataFrame({"sample": ["a"] * 3 + ["b"] * 3, "design": ["d"] * 6,
                            "strain": [0.1, 0.2, 0.3] * 2, "flags": [""] * 6,
                            "nu_hencky": [0.30, 0.31, 0.32, 0.40, 0.42, 0.44],
                            "nu_hencky_u": [0.01] * 6})  # fmt: skip
    mean = pd.DataFrame({"design": ["d"] * 3, "direction": ["w"] * 3,
                         "definition": ["hencky"] * 3, "strain": [0.1, 0.2, 0.3],
                         "mean": [0.35, 0.36, 0.38], "std": [0.05] * 3, "n": [2] * 3})  # fmt: skip
    nu_b = _plot.png_bytes(rs.sample_nu_figure("b", "w", poisson, mean))
    rs.sample_nu_figure("a", "w", poisson, mean)
    assert _plot.png_bytes(rs.sample_nu_figure("b", "w", poisson, mean)) == nu_b
    with Image.open(io.BytesIO(alone["sync"])) as image:  # a QC thumbnail, 100 dpi
        assert image.size == (560, 320) and image.mode == "RGB"


def test_an_empty_trace_draws_nothing():
    assert rs.draw_sample_figures(SampleTrace(), "s") == {}


def test_flagged_frames_spell_out_the_gauges_flags():
    poisson = pd.DataFrame({"sample": ["a", "a", "b"], "frame": ["f1", "f2", "f3"],
                            "strain": [0.05, 0.1, 0.1],
                            "flags": ["", "no-strip;tilt-above-limit", "blank"]})  # fmt: skip
    ((frame, strain, why),) = rs.flagged_frames(poisson, "a")
    assert (frame, strain) == ("f2", "10.0 %")
    assert why.startswith("no-strip: " + imaging.FLAGS["no-strip"])
    assert "tilt-above-limit: " in why


# --- the worker, the cache and the report ------------------------------------------------


@pytest.fixture(scope="module")
def analysed(tmp_path_factory, small_campaign):
    from stretchcap.report import analyze

    out = tmp_path_factory.mktemp("samples") / "out"
    # every sample's figures, which these tests check (the default draws flagged samples')
    return small_campaign, out, analyze(small_campaign, out, sample_figures="all")


def test_worker_figures_are_cached_and_copied_into_the_output(analysed):
    _, out, result = analysed
    for r in result.samples:
        assert set(r.figures) == set(rs.WORKER_FIGURES)
        for name, png in r.figures.items():
            assert (out / "figures" / "samples" / f"{r.id}-{name}.png").read_bytes() == png
            assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert (out / "figures" / "samples" / f"{r.id}-nu.png").is_file()
    cached = sorted(p.suffixes[-2][1:] for p in (out / "cache").glob("*.png"))  # <key>.<name>.png
    assert cached == sorted(list(rs.WORKER_FIGURES) * 2)


def test_cached_rerun_does_not_draw_the_sample_figures(analysed, monkeypatch):
    from stretchcap.report import analyze

    lab, out, _ = analysed
    before = {p.name: p.read_bytes() for p in (out / "figures" / "samples").iterdir()}

    def refuse(*args, **kwargs):
        raise AssertionError("a sample served from the cache was drawn again")

    monkeypatch.setattr(rs, "draw_sample_figures", refuse)
    monkeypatch.setattr(rs, "figure_sample_nu", refuse)  # unchanged: copied, not drawn
    again = analyze(lab, out, force=True, sample_figures="all")
    assert all(r.figures for r in again.samples)
    after = {p.name: p.read_bytes() for p in (out / "figures" / "samples").iterdir()}
    assert after == before


def test_each_sample_has_a_page_of_its_own(analysed):
    """Issue 27 item 8: each sample's checks are a page of their own, ``samples/<ID>.html``,
    whose figures are the PNG files of ``figures/samples/`` linked, not copied in."""
    _, out, result = analysed
    for r in result.samples:
        text = (out / "samples" / f"{r.id}.html").read_text(encoding="utf-8")
        section = re.search(rf'<section class="sample" id="sample-{r.id}">(.*?)</section>', text)
        assert section, r.id
        body = section.group(1)
        assert f"<h3>Sample {r.id} (design standard)</h3>" in body
        assert f"clock offset of the LCR log: {r.offset_s:.3f} ± {r.offset_std_s:.3f} s" in body
        sources = re.findall(r'<img src="([^"]+)"', body)
        names = [*rs.WORKER_FIGURES, "nu"]
        assert sorted(sources) == sorted(f"../figures/samples/{r.id}-{n}.png" for n in names)
        assert all((out / "samples" / s).resolve().is_file() for s in sources)
        assert "data:image" not in text
        assert "n = 1" in body
        assert '<a href="../report.html#samples">' in text


def test_report_links_every_sample_page_and_holds_no_sample_image(analysed):
    """report.html: an index row per sample linking its page, and no per-sample figure
    (its images are the paper's figures only)."""
    _, out, result = analysed
    text = (out / "report.html").read_text(encoding="utf-8")
    index = text[text.index('<h2 id="samples">') :]
    for r in result.samples:
        assert f'<a href="samples/{r.id}.html">{r.id}</a>' in index
        assert f"sample-{r.id}" not in text and f"{r.id}-sync" not in text
    assert '<section class="sample"' not in text
    figures = json.loads((out / "results.json").read_text(encoding="utf-8"))
    shown = re.findall(r'<figure id="([^"]+)"><img src="data:image/png;base64,', text)
    assert len(re.findall(r"<img ", text)) == len(shown) > 0
    assert all(name.startswith("figure_") for name in shown), shown
    assert set(figures["samples"]) == {r.id for r in result.samples}


def test_sample_pages_of_ids_that_share_a_file_name(tmp_path):
    """Two ids that give the same file name get pages of their own; ids are escaped."""
    from stretchcap.report.page import write_report

    results = {"samples": {"a b": {"design": "d"}, "a_b": {"design": "d"},
                           "<x>": {"design": "d", "excluded": "no <data>"}}}  # fmt: skip
    report = write_report(tmp_path / "report.html", results, figures={})
    pages = sorted(p.name for p in (tmp_path / "samples").iterdir())
    assert pages == ["_x_.html", "a_b.html", "a_b~2.html"]
    text = report.read_text(encoding="utf-8")
    assert '<a href="samples/a_b~2.html">a_b</a>' in text and "&lt;x&gt;" in text
    assert "<x>" not in text and "no <data>" not in text
    page = (tmp_path / "samples" / "_x_.html").read_text(encoding="utf-8")
    assert "Sample &lt;x&gt;" in page and "no &lt;data&gt;" in page and "<x>" not in page


CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


@pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="no Chromium at /usr/bin/chromium")
def test_sample_sections_display_in_chromium(analysed):
    """Issue 11 item 6: the per-sample pages display, each opened from the report's link
    (headings, every image decoded). It reads this module's analysis, which draws every
    sample's figures (the session's shared one draws the flagged samples' only)."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="needs Playwright")
    _, out, _ = analysed
    ids = sorted(json.loads((out / "results.json").read_text(encoding="utf-8"))["samples"])
    assert ids == ["standard-1", "standard-2"]
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(
            executable_path=CHROMIUM, args=["--headless", "--no-sandbox", "--disable-gpu"]
        )
        try:
            page = browser.new_page()
            page.goto((out / "report.html").as_uri())
            page.wait_for_load_state("load")
            assert page.locator("h2#samples").inner_text() == "Per-sample checks"
            for sid in ids:
                page.goto((out / "report.html").as_uri())
                page.wait_for_load_state("load")
                page.locator(f'a[href="samples/{sid}.html"]').click()  # the index's link
                page.wait_for_load_state("load")
                section = page.locator(f"section#sample-{sid}")
                assert section.locator("h3").inner_text() == f"Sample {sid} (design standard)"
                assert section.is_visible()
                section.locator("img").last.scroll_into_view_if_needed()  # loaded lazily
                page.wait_for_function(
                    "() => [...document.images].every(i => i.complete && i.naturalWidth > 0)"
                )
                widths = section.locator("img").evaluate_all(
                    "imgs => imgs.map(i => i.complete ? i.naturalWidth : 0)"
                )
                assert len(widths) == 4 and all(w > 0 for w in widths)
        finally:
            browser.close()


def test_sample_figures_of_ids_that_share_a_file_name(tmp_path):
    """Ids that give one file name get figure files of their own, named as their pages."""
    from types import SimpleNamespace

    from stretchcap.report.files import start_sample_figures

    samples = [SimpleNamespace(id=sid, design="d", view=None, figures={"sync": sid.encode()})
               for sid in ("a_b", "a b")]  # fmt: skip
    paths = start_sample_figures(tmp_path, samples, FigureData()).done()
    assert paths["a b"]["sync"].name == "a_b-sync.png"  # the pages' order: sorted ids
    assert paths["a_b"]["sync"].name == "a_b~2-sync.png"
    assert {sid: p["sync"].read_bytes() for sid, p in paths.items()} == {
        "a b": b"a b",
        "a_b": b"a_b",
    }


# --- which samples get figures (issue 27 item 8: ``analyze --sample-figures``) ------------


def test_the_writer_asks_for_the_figures_of_flagged_samples_by_default():
    from stretchcap.errors import StretchcapError
    from stretchcap.pipeline.results import SampleResult
    from stretchcap.report.writer import SAMPLE_FIGURES, ReportWriter

    clean = SampleResult("a", "d", "width")
    flagged = [SampleResult("b", "d", "width", notes=["2 of 31 frames flagged and left out"]),
               SampleResult("c", "d", "width", suspect=["C0 far"], notes=["C0 far"]),
               SampleResult("e", "d", None, error="the gauge found no width")]  # fmt: skip
    assert ReportWriter().sample_figures == SAMPLE_FIGURES[0] == "flagged"
    assert not ReportWriter().wants_sample(clean)
    assert all(r.flagged and ReportWriter().wants_sample(r) for r in flagged)
    assert all(ReportWriter(sample_figures="all").wants_sample(r) for r in [clean, *flagged])
    assert not any(ReportWriter(sample_figures="none").wants_sample(r) for r in flagged)
    with pytest.raises(StretchcapError, match="sample_figures = 'some': must be one of"):
        ReportWriter(sample_figures="some")


def test_a_sample_without_figures_says_why_and_links_no_image(tmp_path):
    """Its page says its figures were not drawn and how to draw them, with no image (no
    broken link); a sample skipped gets no ``nu`` figure either."""
    from types import SimpleNamespace

    from stretchcap.report.files import start_sample_figures
    from stretchcap.report.page import write_report

    poisson = pd.DataFrame({"sample": ["a"], "design": ["d"], "frame": ["f1"],
                            "strain": [0.1], "nu_hencky": [0.4], "flags": [""]})  # fmt: skip
    skipped = SimpleNamespace(id="a", design="d", view="width", figures={}, figures_skipped=True)
    paths = start_sample_figures(tmp_path / "figures", [skipped], FigureData(poisson)).done()
    assert paths == {"a": {}} and not list((tmp_path / "figures").glob("*.png"))
    results = {"samples": {"a": {"design": "d"}}}
    why = {"a": "no flag; `--sample-figures all` draws them"}
    write_report(tmp_path / "report.html", results, poisson, figures={}, sample_figures=paths,
                 not_drawn=why)  # fmt: skip
    page = (tmp_path / "samples" / "a.html").read_text(encoding="utf-8")
    assert "figures not drawn (no flag; `--sample-figures all` draws them)" in page
    assert "<img" not in page


def test_a_bad_sample_figures_value_exits_2(small_campaign, tmp_path, capsys):
    from stretchcap.cli import main

    code = main(["analyze", str(small_campaign), "--out", str(tmp_path / "out"),
                 "--sample-figures", "some"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "--sample-figures" in err and "'some' is not one of" in err
    assert not (tmp_path / "out").exists()
