"""benchmarks/self_model_warm_start.py --quick on the simulated face: the output's shape (one
record per face and seed, every method of every target, the tables the docs take), not its
figures; and the prior-mean variant it measures (benchmarks/proposers/prior_mean.py)."""
import json
import os

import numpy as np
import pytest

from helpers import REPO, load_benchmark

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
    # the launch's change test ran once in the worn face's warm run (its trials outnumber prior_check_after)
    [verdict] = jobs[1]["targets"]["fear"]["warm"]["prior_check"]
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


def test_the_prior_mean_gp_predicts_the_prior_where_it_has_no_data_and_the_data_where_it_has():
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.robot.space import ParameterSpace
    from proposers.prior_mean import PriorMeanOptimizer

    space = ParameterSpace(load_robot(os.path.join(REPO, "config", "nikola.yaml")), "symmetric", "signed")
    slope = np.linspace(-1.0, 1.0, space.n_dims)

    def prior(X):
        return np.atleast_2d(X) @ slope

    # one fit and a small search of the acquisition: the test is about the GP, not the search
    opt = PriorMeanOptimizer(space, prior, seed=0, n_initial=0, n_seeds=1, gp_prior="none",
                             acq_optimizer="sampling", acq_points=20)
    rng = np.random.default_rng(0)
    lo, hi = np.array(space.bounds).T
    near = [space.repaired([int(v) for v in rng.integers(lo, lo + (hi - lo) // 10 + 1)]) for _ in range(12)]
    opt.tell_many(near, [0.9] * len(near))
    far = [int(v) for v in hi]
    model = opt.model
    X = opt.skopt_optimizer.space.transform([far, near[0]])
    mean, _ = model.predict(X, return_std=True)
    told = -opt.warp(0.9)                 # what the GP is told of a trial (skopt minimizes)
    offset = float(np.mean(told - prior(opt.skopt_optimizer.space.transform(near))))
    # far from every trial the mean is the prior's plus the residuals' mean (skopt's GP
    # normalizes what it fits); at a trial, what it was told
    assert mean[0] == pytest.approx(prior(X[:1])[0] + offset, abs=0.3)
    assert mean[1] == pytest.approx(told, abs=0.3)
    # the mean's gradient (skopt's L-BFGS search) includes the prior's slope far from the data
    _, _, grad = model.predict(X[:1], return_std=True, return_mean_grad=True)
    assert np.allclose(grad, slope, atol=0.2)
    assert type(opt._skopt_gp()).__name__.startswith("PriorMean")
