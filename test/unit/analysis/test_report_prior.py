"""The report's "Started from" section, from what run.yaml records of a warm start."""
from borfeo_ros.analysis.reports.report_prior import started_from, started_from_html


def test_a_warm_started_run_names_its_runs_the_subsample_and_the_skipped_ones():
    meta = {"prior": "auto", "prior_trials": {
        "trials": 300, "available": 420, "hidden": 0,
        "runs": [{"dir": "/r/babble_1", "used": 200, "told": 150, "mode": "babble"},
                 {"dir": "/r/fear_2", "used": 220, "told": 150, "emotion": "fear"},
                 {"dir": "/r/sadness_3", "used": 0, "skipped": "robot.sha256: that run has 'aa', this one 'bb'"}]}}
    assert started_from(meta) == ["300 trials from 2 earlier runs (420 available, subsampled)",
                                  "babble_1: 150 trials (babble)", "fear_2: 150 trials (fear)",
                                  "skipped sadness_3: robot.sha256: that run has 'aa', this one 'bb'"]
    assert started_from_html(meta).startswith("<h2>Started from</h2><ul><li>300 trials")
    assert "&#x27;aa&#x27;" in started_from_html(meta)


def test_a_cold_start_says_why_and_a_dropped_warm_start_says_when():
    assert started_from({"prior": "auto", "prior_trials": {"trials": 0, "runs": []}}) == [
        "cold start: no compatible earlier run"]
    assert started_from({"prior": "none"}) == ["cold start: prior none"]
    assert started_from({"prior_runs": ""}) == ["cold start: prior none"]      # a run.yaml of the earlier name
    dropped = {"prior": "auto", "prior_dropped_at": 4,
               "prior_trials": {"trials": 12, "runs": [{"dir": "/r/sadness_1", "used": 12}]},
               "prior_check": {"trials": 5, "chi2": 48.2, "p_value": 3e-09, "alpha": 0.001, "changed": True}}
    lines = started_from(dropped)
    assert lines[0] == "12 trials from 1 earlier run" and lines[1] == "sadness_1: 12 trials"
    assert lines[2] == ("tested after 5 of the run's own trials: chi2 48.2, p = 3e-09 (alpha 0.001): the face had "
                        "changed: the earlier trials were dropped after trial 4 and the run went on from its own")
    kept = dict(dropped, prior_check=dict(dropped["prior_check"], changed=False))
    assert started_from(kept)[-1].endswith("the face agreed with them")
