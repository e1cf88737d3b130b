"""The sample-efficiency benchmark's trials-to-threshold figure and its
bootstrap interval (benchmarks/sample_efficiency.py): the issue's targets
are read from them, so they are checked on curves whose answer is known."""

import numpy as np

from helpers import load_benchmark

SE = load_benchmark("sample_efficiency")


def _step_curve(n, at, low=0.1, high=0.9):
    """A best-so-far curve that jumps from low to high at trial `at` (from 1)."""
    c = np.full(n, low)
    c[at - 1:] = high
    return c


def test_trials_to_is_the_first_trial_at_the_threshold_counted_from_one():
    c = _step_curve(20, 7)
    assert SE.trials_to(c, 0.5) == 7
    assert SE.trials_to(c, 0.9) == 7          # reaching it exactly counts
    assert SE.trials_to(c, 0.95) is None      # never
    assert SE.trials_to(c, 0.05) == 1


def test_identical_runs_give_an_interval_of_one_trial():
    C = np.array([_step_curve(30, 12)] * 8)
    assert SE.trials_to_interval(C, 0.5) == (12, 12)


def test_the_interval_spans_the_seeds_and_holds_the_median_curves_figure():
    C = np.array([_step_curve(50, at) for at in (5, 10, 15, 20, 25, 30, 35, 40, 45, 50)])
    lo, hi = SE.trials_to_interval(C, 0.5)
    point = SE.trials_to(np.median(C, axis=0), 0.5)
    assert lo < point < hi
    assert 5 <= lo and hi <= 50
    # seeded: the same runs give the same interval
    assert SE.trials_to_interval(C, 0.5) == (lo, hi)


def test_an_upper_end_past_the_budget_is_reported_as_not_reached():
    # half the runs never get there: many resamples' median curves do not either
    C = np.array([_step_curve(40, 10)] * 5 + [np.full(40, 0.1)] * 5)
    lo, hi = SE.trials_to_interval(C, 0.5)
    assert lo == 10 and hi is None
    assert SE.reaches_90({"median_curve_reaches_90": (lo, hi)}, 40) == "[10->40]"


def test_a_run_whose_first_trials_hid_the_face_does_not_hold_the_others_back():
    # hidden faces leave NaN in best_so_far until a first value, as in the
    # benchmark's runs; the median is then over the runs that have one
    C = np.array([SE.best_so_far([0.2] + [0.8] * 19) for _ in range(5)]
                 + [SE.best_so_far([None] * 3 + [0.8] * 17)])
    assert SE.trials_to_interval(C, 0.5) == (2, 2)
