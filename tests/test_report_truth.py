"""The physical lab's report figure (stretchcap.report.truth): absent for a lumped campaign.

Its drawing for a campaign of the physical lab is tested beside that campaign, in
tests/test_virtual_lab_fe.py (``test_report_draws_the_truth_figure``).
"""

from __future__ import annotations

from stretchcap import report


def test_lumped_campaign_has_no_truth_figure(small_analysis):
    data = report.FigureData.read(small_analysis)
    assert not report.truth.has_truth(data)
    assert "figure_truth" not in report.figures_for(data)
    assert not (small_analysis / "figures" / "figure_truth.png").exists()
    assert (small_analysis / "figures" / "figure_2a.png").exists()  # the others are drawn
    html = (small_analysis / "report.html").read_text(encoding="utf-8")
    assert 'id="figure_truth"' not in html and 'id="figure_2a"' in html


def test_truth_figure_is_registered_as_not_the_papers():
    entry = report.REPORT_FIGURES["figure_truth"]
    assert not entry.recreates and entry.applies is report.truth.has_truth
    assert "not a figure of the paper" in entry.caption
    # a campaign with a solved design makes it apply, one without does not
    solved = report.FigureData.from_files({"designs": {"standard": {"truth_curve": {}}}})
    assert report.figures_for(solved)[-1] == "figure_truth"
    assert entry.tables == ("models",)  # its task is sent the models' rows alone
