"""stretchcap.analysis: the deprecated path re-exports the pipeline's names (one release)."""

import stretchcap.analysis as analysis
from stretchcap import pipeline, poisson
from stretchcap.pipeline import campaign, design, results, sample, table


def test_every_old_name_is_the_new_object():
    moved = {
        "analyze": campaign.analyze,
        "truth_check": campaign.truth_check,
        "process_sample": sample.process_sample,
        "summarize_design": design.summarize_design,
        "iter_design_table": table.iter_design_table,
        "rule_of_mixtures": poisson.rule_of_mixtures,
        "AnalysisSettings": results.AnalysisSettings,
        "SampleResult": results.SampleResult,
        "DesignSummary": results.DesignSummary,
        "CampaignResult": results.CampaignResult,
        "SCHEMA_VERSION": results.SCHEMA_VERSION,
    }
    assert set(analysis.__all__) == set(moved)
    for name, obj in moved.items():
        assert getattr(analysis, name) is obj, name
    assert pipeline.analyze is campaign.analyze
    assert "deprecated" in analysis.__doc__.lower()
