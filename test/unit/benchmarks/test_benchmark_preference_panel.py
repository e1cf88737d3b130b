"""benchmarks/preference_panel.py: its simulated raters answer as defined, and its quick run prints every figure
for both loops (the figures themselves are the benchmark's, not checked here)."""
import json
import os

import numpy as np
import pytest

from helpers import load_benchmark

PP = load_benchmark("preference_panel")


def test_a_rater_compares_on_their_own_scale_so_bias_and_drift_cancel_and_close_faces_tie():
    raters = PP.Raters(np.random.default_rng(0), n=2, session=10)
    raters.bias[:] = [3.0, -3.0]              # one rates everything high, the other low
    raters.drift[:] = [2.0, -2.0]
    rng = np.random.default_rng(1)
    high = [raters.rate(0.5, t, rng) for t in range(0, 200, 2)]
    low = [raters.rate(0.5, t, rng) for t in range(1, 200, 2)]
    assert min(high) >= 5 and max(low) <= 3     # the same face, far apart on the 1..7 scale
    better = [raters.compare(0.9, 0.3, t, rng) for t in range(200)]
    assert better.count("trial") > 190 and better.count("other") <= 2
    same = [raters.compare(0.5, 0.5, t, rng) for t in range(400)]
    assert 0.2 < same.count("tie") / 400.0 < 0.8 and abs(same.count("trial") - same.count("other")) < 60


def test_judgments_to_counts_from_one_and_says_never():
    assert PP.judgments_to([0.1, 0.2, 0.5, 0.4], 0.5) == 3
    assert PP.judgments_to([0.1, 0.2], 0.5) is None


@pytest.mark.slow
def test_the_quick_run_prints_both_loops_at_each_budget_and_keeps_every_run(tmp_path, capsys):
    assert PP.main(["--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| fear |")]
    assert [r.split("|")[2].strip() for r in rows[:2]] == ["10", "20"] and len(rows) == 3
    assert all(len(r.split("|")) == 9 for r in rows[:2]) and len(rows[2].split("|")) == 6
    assert "at 20 judgments the preference loop's mean is higher on" in out
    with open(os.path.join(str(tmp_path), "runs.jsonl")) as f:
        runs = [json.loads(line) for line in f]
    assert sorted(r["loop"] for r in runs) == ["likert", "preference"]
    for r in runs:
        assert len(r["picks"]) == 20 and all(0.0 <= p <= 1.0 for p in r["picks"])
    with open(os.path.join(str(tmp_path), "summary.json")) as f:
        summary = json.load(f)
    assert [row["judgments"] for row in summary["table"]] == [10, 20] and len(summary["reach"]) == 1
