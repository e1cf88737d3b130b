"""benchmarks/self_model_warm_start.py --quick on the simulated face: the output's shape (one
record per face and seed, every method of every target, the tables the docs take), not its
figures."""
import json

import pytest

from helpers import load_benchmark

WS = load_benchmark("self_model_warm_start")


@pytest.mark.slow
def test_quick_run_writes_every_method_of_every_target_and_resumes(tmp_path, capsys):
    out = str(tmp_path / "ws")
    argv = ["--quick", "--faces", "nikola,worn", "--targets", "fear", "--out", out]
    assert WS.main(argv) == 0
    jobs = [json.loads(line) for line in open(out + ".jsonl")]
    assert [(j["face"], j["seed"]) for j in jobs] == [("nikola", 0), ("worn", 0)]
    cfg = jobs[0]["config"]
    assert set(jobs[0]["targets"]) == set(jobs[1]["targets"]) == {"fear"}
    for j in jobs:
        assert j["babble"]["n"] == cfg["babble"]
        cap = cfg["worn_cap"] if j["face"] == "worn" else cfg["cap"]
        for t in j["targets"].values():
            assert t["threshold"] == pytest.approx(WS.SHARE * t["reference"])
            assert t["scratch"]["n_trials"] == cfg["scratch"] == len(t["scratch"]["rescored"])
            assert t["scratch"]["reached"] is not None        # its own best re-scored is its reference
            for m in ("warm", "prior_mean"):
                n = t[m]["n_trials"]
                assert 1 <= n <= cap and len(t[m]["objectives"]) == len(t[m]["rescored"]) == n
                # a short run stops where it got there; the worn face's runs go on to the cap
                assert n == cap if j["face"] == "worn" else (n == cap or t[m]["reached"] == n)
    assert len(jobs[0]["profile"]) == 7                   # the photo's scores, imitate's profile
    # the launch's change test ran once in each of the worn face's short runs (their trials outnumber
    # prior_check_after)
    for m in ("warm", "prior_mean"):
        [verdict] = jobs[1]["targets"]["fear"][m]["prior_check"]
        assert set(verdict) >= {"trials", "p_value", "changed", "index"}
    summary = json.load(open(out + ".json"))
    assert set(summary["faces"]) == {"nikola", "worn"}
    assert set(summary["faces"]["nikola"]["totals"]) == {"warm", "prior_mean", "scratch", "targets", "seeds"}
    md = open(out + ".md").read()
    rows = [line for line in md.splitlines() if line.startswith("| fear ")]
    assert len(rows) == 2 and rows[0].count("|") == 9 and rows[1].count("|") == 5
    assert "Robot trials for the 1 targets" in md
    capsys.readouterr()
    assert WS.main(argv) == 0                              # a rerun keeps the finished jobs
    assert "0 jobs to do (2 in" in capsys.readouterr().out
    assert len(open(out + ".jsonl").readlines()) == 2


def test_a_run_reaches_the_target_where_its_rescored_best_first_does():
    assert WS.reached_at([None, 0.2, 0.5, 0.4, 0.9], 0.5) == 3
    assert WS.reached_at([None, 0.2], 0.5) is None
    assert WS.fmt_trials((4.0, 2.0, 31.0), 30) == "4 [2->30]"
