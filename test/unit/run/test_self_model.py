"""The self-model of the face (run/self_model.py) and `rosrun borfeo self_model`
(run/self_model_cli.py, scripts/self_model) on real simulated run directories."""
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run import self_model as sm
from borfeo_ros.run.self_model import SelfModel, SelfModelError, collect, run_dirs_under
from borfeo_ros.run.self_model_cli import main
from helpers import NIKOLA
from synthetic_runs import synthetic_scores, write_synthetic_run

REPO = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir, os.pardir)
ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric", "signed")
SCORER = {"backend": "minixception", "version": "fer-1.0"}
SETTINGS = {"space": "symmetric", "antagonists": "signed", "scorer": SCORER}


def synthetic(n, emotion="sadness", seed=0):
    """n uniform poses of the space and the synthetic runs' seven scores."""
    rng = np.random.default_rng(seed)
    params = np.array([[int(rng.integers(lo, hi + 1)) for lo, hi in SPACE.bounds] for _ in range(n)])
    return params, np.array([synthetic_scores(p, SPACE, emotion, rng) for p in params])


@pytest.fixture(scope="module")
def runs_root(tmp_path_factory):
    """Three emotions' runs of one scorer, one run of another scorer, one of another space."""
    root = tmp_path_factory.mktemp("runs")
    for i, e in enumerate(("sadness", "fear", "happiness")):
        write_synthetic_run(root, e, n_trials=20, n_initial=6, seed=i, stamp="20261213-04000%d" % i)
    write_synthetic_run(root, "anger", n_trials=10, seed=7, scorer=("pyfeat", "0.6"), stamp="20261212-040000")
    other = write_synthetic_run(root, "surprise", n_trials=10, seed=8, stamp="20261211-040000")
    with open(os.path.join(other, "run.yaml")) as f:
        cfg = yaml.safe_load(f)
    cfg["space"] = "asymmetric"
    with open(os.path.join(other, "run.yaml"), "w") as f:
        yaml.safe_dump(cfg, f)
    return str(root)


def test_the_shared_likelihood_and_its_gradient_are_sklearns():
    from scipy.optimize import approx_fprime
    from sklearn.gaussian_process import GaussianProcessRegressor
    rng = np.random.default_rng(1)
    x = rng.random((40, 4))
    z = np.sin(x @ rng.normal(size=(4, 7))) + 0.1 * rng.normal(size=(40, 7))
    theta = np.log(np.r_[1.3, rng.uniform(0.3, 2.0, 4), 0.05])
    d2 = sm._squared_differences(x)
    f, g = sm.neg_log_marginal_likelihood(theta, d2, z)
    gp = GaussianProcessRegressor(sm.sklearn_kernel(theta), alpha=sm.JITTER, optimizer=None).fit(x, z)
    assert -f == pytest.approx(gp.log_marginal_likelihood(theta), rel=1e-9)
    numeric = approx_fprime(theta, lambda t: sm.neg_log_marginal_likelihood(t, d2, z)[0], 1e-6)
    assert np.allclose(g, numeric, atol=1e-3 * max(1.0, np.abs(g).max()))


def test_the_model_learns_the_scores_and_finds_the_reachable_best():
    params, scores = synthetic(150)
    model = SelfModel(params, scores, SPACE.bounds)
    test_params, test_scores = synthetic(60, seed=5)
    med, lo, hi = model.predict(test_params)
    assert med.shape == lo.shape == hi.shape == (60, 7)
    assert np.all(lo <= med) and np.all(med <= hi) and np.all((0 < lo) & (hi < 1))
    s = EMOTIONS.index("sadness")
    assert np.corrcoef(med[:, s], test_scores[:, s])[0, 1] > 0.8
    inside = np.mean((lo[:, s] <= test_scores[:, s]) & (test_scores[:, s] <= hi[:, s]))
    assert inside > 0.6
    best = model.best(emotions=["sadness", "anger"], n_candidates=512, n_local=3)
    # The synthetic optimum: sadness ~0.77 there (exp(4 - 0.5 noise-free softmax)); every pose far below.
    assert best["sadness"]["score"] > best["sadness"]["best_trial"] - 0.05
    assert best["sadness"]["low"] < best["sadness"]["score"] < best["sadness"]["high"]
    assert best["anger"]["score"] < 0.2
    assert len(best["sadness"]["params"]) == SPACE.n_dims
    assert all(lo_ <= v <= hi_ for v, (lo_, hi_) in zip(best["sadness"]["params"], SPACE.bounds))


def test_a_saved_model_reloads_with_its_hyperparameters_and_the_same_predictions(tmp_path):
    params, scores = synthetic(80)
    model = SelfModel(params, scores, SPACE.bounds, meta={"runs": [{"dir": "x", "trials": 80}]})
    folder = model.save(str(tmp_path / "model"), best={"sadness": {"score": 0.5}})
    again = SelfModel.load(folder)
    probe, _ = synthetic(30, seed=3)
    assert np.array_equal(again.theta, model.theta)
    for a, b in zip(again.predict(probe), model.predict(probe)):
        assert np.allclose(a, b, rtol=1e-10, atol=1e-12)
    with np.load(os.path.join(folder, sm.NPZ), allow_pickle=False) as data:     # no pickle inside
        assert sorted(data.files) == ["bounds", "emotions", "params", "scores", "theta"]
    with open(os.path.join(folder, sm.META)) as f:
        meta = yaml.safe_load(f)
    assert meta["trials"] == 80 and meta["runs"] == [{"dir": "x", "trials": 80}] and meta["date"]
    saved, fitted = meta["model"]["hyperparameters"], model.hyperparameters()
    assert saved["length_scales"] == pytest.approx(fitted["length_scales"])
    assert (saved["amplitude"], saved["noise"]) == pytest.approx((fitted["amplitude"], fitted["noise"]))
    with pytest.raises(SelfModelError, match="no self-model"):
        SelfModel.load(str(tmp_path))
    with pytest.raises(SelfModelError, match="scores"):
        SelfModel(params, scores[:, :6], SPACE.bounds)


def test_the_trials_are_every_compatible_runs_of_any_emotion(runs_root):
    dirs = run_dirs_under(runs_root)
    assert len(dirs) == 5
    training = collect(dirs, ROBOT.sha256, SPACE, SETTINGS)
    assert sorted(os.path.basename(r["dir"]).split("_")[0] for r in training.runs) == ["fear", "happiness",
                                                                                       "sadness"]
    assert len(training) == sum(r["used"] for r in training.runs) == 3 * 19      # one failed trial each
    why = {os.path.basename(r["dir"]).split("_")[0]: r["skipped"] for r in training.skipped}
    assert why == {"anger": "scorer.backend: that run has 'pyfeat', this one 'minixception'; "
                            "scorer.version: that run has '0.6', this one 'fer-1.0'",
                   "surprise": "space: that run has 'asymmetric', this one 'symmetric'"}
    assert training.scores.shape == (57, 7) and training.params.shape == (57, SPACE.n_dims)


def test_the_command_fits_reports_and_saves_next_to_the_runs(runs_root, capsys):
    assert main(["--runs-root", runs_root, "--robot", NIKOLA]) == 0
    said = capsys.readouterr().out
    assert "scorer minixception fer-1.0 (the newest compatible run's)" in said
    assert "used 57 trials of 3 runs:" in said and "sadness_20261213-040000" in said
    assert "skipped 2 runs:" in said and "space: that run has 'asymmetric'" in said
    for e in EMOTIONS:
        assert "\n  %-10s 0." % e in said
    folder = os.path.join(runs_root, "self_model", "nikola")
    assert "wrote %s" % folder in said
    with open(os.path.join(folder, sm.META)) as f:
        meta = yaml.safe_load(f)
    assert meta["robot"]["sha256"] == ROBOT.sha256 and meta["space"] == "symmetric" and meta["scorer"] == SCORER
    assert sorted(r["trials"] for r in meta["runs"]) == [19, 19, 19] and set(meta["best"]) == set(EMOTIONS)
    assert len(run_dirs_under(runs_root)) == 5               # the model's folder is no run


def test_the_command_says_clearly_when_no_compatible_trial_exists(runs_root, tmp_path, capsys):
    assert main(["--runs-root", runs_root, "--robot", NIKOLA, "--scorer", "pyfeat:0.7", "--no-save"]) == 2
    err = capsys.readouterr().err
    assert "no compatible trials under %s (5 run directories):" % runs_root in err
    assert "scorer.version: that run has '0.6', this one '0.7'" in err
    assert main(["--runs-root", str(tmp_path / "empty"), "--robot", NIKOLA]) == 2
    assert "no run directories under" in capsys.readouterr().err


def test_the_script_runs_from_the_source_tree(runs_root, tmp_path):
    out = str(tmp_path / "model")
    env = dict(os.environ, PYTHONPATH="")
    proc = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "self_model"), "--runs-root", runs_root,
                           "--out", out, "__name:=self_model", "__log:=/tmp/x.log"],
                          capture_output=True, text=True, timeout=120, env=env, cwd=str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert "predicted best reachable score per emotion" in proc.stdout
    assert os.path.isfile(os.path.join(out, sm.NPZ))
