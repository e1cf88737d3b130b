"""The report of a preference run: the utilities refitted from the log, the comparison graph, the answers."""

import pytest

from borfeo_ros.analysis.reports import report as R
from borfeo_ros.analysis.reports.report_preference import comparison_rows, majority, refit
from test_report_babble import no_mesh
from test_run_preference import runner_preference_run


def test_a_majority_is_the_most_frequent_choice_and_a_level_split_is_a_tie():
    def of(*choices):
        return majority([{"choice": c} for c in choices])
    assert (of("trial"), of("other", "other", "trial"), of("trial", "other"), of("tie", "tie", "trial")) == (
        "trial", "other", "tie", "tie")


def test_the_page_shows_each_trial_s_partner_answers_and_refitted_utility(tmp_path):
    # the new face is chosen when its index is even: trials 2 and 4 win their pairs
    result = runner_preference_run(tmp_path, 5, lambda snap: "trial" if snap["trial"] % 2 == 0 else "other")
    run = R.read_run(result.run_dir)
    proposer, _ = refit(run)
    rows = comparison_rows(run, proposer)
    assert [(i, answers) for i, _, answers, _, _ in rows] == [
        (1, "R1: other"), (2, "R1: trial"), (3, "R1: other"), (4, "R1: trial")]
    assert all(told == pytest.approx(t["preference"]["utility"]) for (_, _, _, told, _), t in zip(rows, run.trials[1:]))
    assert proposer.incumbent()["trial"] == result.best["index"]
    page = R.run_page(run, with_model=False, landmarks=no_mesh)
    assert "People's choices" in page
    assert "The final incumbent, best.yaml's best: trial %d" % result.best["index"] in page
    assert page.count("R1: trial") == 2 and "no GP of scores was fitted" in page
