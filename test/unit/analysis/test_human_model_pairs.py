"""fit_human_model on a pairwise study: the weights people choose by, recovered from their choices."""

import os

import numpy as np
import pandas as pd
import pytest
import yaml

from borfeo_ros.analysis.studies import human_model_fit as F
from borfeo_ros.analysis.studies.pair_study import COMPARISONS_HEADER
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run import human_model as H
from borfeo_ros.run.objective import model_objective_value

SCORER = {"backend": "minixception", "version": "1.0"}
FEAR, SURPRISE = EMOTIONS.index("fear"), EMOTIONS.index("surprise")
# The panel's judgment of fear, in rating points per standard deviation of each score: mostly the
# scorer's surprise output, a little its fear output; happiness is the happiness score alone.
TRUE_FEAR = {SURPRISE: 1.2, FEAR: 0.3}
TRUE_HAPPY = {EMOTIONS.index("happiness"): 1.0}
TIE_BAND = 0.15           # a judged difference below this (rating points) is "about the same"


def pair_export(tmp_path, n_per_target=24, n_participants=10, seed=0, with_comparisons=True):
    """An export of fear and happiness stimuli whose comparisons a probit panel (noise 1 point) answered."""
    rng = np.random.default_rng(seed)
    targets = ["fear"] * n_per_target + ["happiness"] * n_per_target
    n = len(targets)
    scores = rng.dirichlet(np.ones(7) * 0.7, size=n)
    stim = ["stim_%03d" % (i + 1) for i in range(n)]
    manifest = pd.DataFrame(dict(stimulus=stim, image=["stimuli/%s.png" % s for s in stim],
                                 condition=["borfeo" if i % 2 else "prototype" for i in range(n)], target=targets))
    for k, e in enumerate(EMOTIONS):
        manifest["score_" + e] = scores[:, k]
    latent = np.zeros(n)
    for t, weights in (("fear", TRUE_FEAR), ("happiness", TRUE_HAPPY)):
        m = np.array([x == t for x in targets])
        z = (scores[m] - scores[m].mean(axis=0)) / scores[m].std(axis=0)
        latent[m] = sum(w * z[:, k] for k, w in weights.items())
    rows = []
    for p in range(n_participants):
        for t in ("fear", "happiness"):
            idx = [i for i in range(n) if targets[i] == t]
            for a, b in zip(*[iter(rng.permutation(idx))] * 2):     # each stimulus once per participant
                d = latent[a] - latent[b] + rng.normal()           # Phi(d / 1): one rating point of noise
                choice = "tie" if abs(d) < TIE_BAND else ("a" if d > 0 else "b")
                rows.append(("P%02d" % (p + 1), len(rows) + 1, t, stim[a], stim[b], choice))
    export = str(tmp_path / "export")
    os.makedirs(os.path.join(export, "responses"))
    manifest.to_csv(os.path.join(export, "manifest.csv"), index=False)
    pd.DataFrame(rows if with_comparisons else [], columns=COMPARISONS_HEADER).to_csv(
        os.path.join(export, "responses", "comparisons.csv"), index=False)
    with open(os.path.join(export, "export.yaml"), "w") as f:
        yaml.safe_dump(dict(runs=[dict(name="fear_1", scorer=SCORER)]), f)
    return export


def test_pairwise_fit_recovers_the_weights_the_panel_chooses_by_and_the_run_loads_it(tmp_path, capsys):
    export = pair_export(tmp_path, n_per_target=30, n_participants=16)
    out = str(tmp_path / "model.json")
    assert F.main([export, "-o", out]) == 0                   # auto: the export holds only comparisons
    assert "fitted on a pairwise study" in capsys.readouterr().out
    model = H.load_human_model(out, backend="minixception", version="1.0")
    assert sorted(model.emotions) == ["fear", "happiness"]
    assert model.study["answers"] == "pairwise" and len(model.study["ratings_sha256"]) == 64
    assert model.study["n_comparisons"] == 16 * 30
    fear = model.emotions["fear"]
    # The seven scores sum to 1, so weights are only known up to that constraint: the fitted judgment
    # is compared with the panel's on fresh faces, in its order and its size (rating points).
    fresh = np.random.default_rng(7).dirichlet(np.ones(7) * 0.7, size=200)
    z = (fresh - np.asarray(fear.mean)) / np.asarray(fear.scale)
    truth = sum(w * z[:, k] for k, w in TRUE_FEAR.items())
    fitted = z @ np.asarray(fear.coef)
    assert np.corrcoef(fitted, truth)[0, 1] > 0.9
    assert np.polyfit(truth, fitted, 1)[0] == pytest.approx(1.0, abs=0.35)
    assert fear.helps and fear.raw_r < 0.5 and fear.cv_r2 > fear.raw_cv_r2 + 0.05
    happy = model.emotions["happiness"]
    assert happy.raw_r > 0.8 and not happy.helps               # the raw score is all the panel reads
    report = open(str(tmp_path / "model.md")).read()
    assert "It does **not** help for: happiness" in report and "raw score for: fear" in report
    # the run's objective follows the panel: more surprise reads as more fear, more fear score barely
    base = np.full(7, 0.1)
    more_surprise, more_fear = base.copy(), base.copy()
    more_surprise[SURPRISE] = more_fear[FEAR] = 0.5
    assert model.predict(more_surprise, "fear") > model.predict(more_fear, "fear") + 1.0
    v = model_objective_value(more_surprise, "fear", model)
    assert v == pytest.approx((model.predict(more_surprise, "fear") - 1) / 6) and 0 <= v <= 1


def test_pairwise_fit_refuses_a_study_without_comparisons(tmp_path, capsys):
    export = pair_export(tmp_path, with_comparisons=False)
    out = str(tmp_path / "model.json")
    assert F.main([export, "--mode", "pairwise", "-o", out]) == 2
    assert "comparisons.csv: no comparisons" in capsys.readouterr().err
    os.remove(os.path.join(export, "responses", "comparisons.csv"))
    assert F.main([export, "--mode", "pairwise", "-o", out]) == 2
    assert "comparisons.csv: no comparisons (a pairwise study's answers" in capsys.readouterr().err
    assert F.main([export, "-o", out]) == 2                    # auto, and neither kind of answer
    assert "neither responses/ratings.csv" in capsys.readouterr().err
    assert not os.path.exists(out)


def test_pairwise_fit_refuses_a_manifest_without_the_seven_scores(tmp_path, capsys):
    export = pair_export(tmp_path, n_per_target=8, n_participants=2)
    path = os.path.join(export, "manifest.csv")
    manifest = pd.read_csv(path)
    manifest.drop(columns=["score_fear", "score_neutral"]).to_csv(path, index=False)
    assert F.main([export, "-o", str(tmp_path / "model.json")]) == 2
    assert "the manifest has no score_fear, score_neutral" in capsys.readouterr().err
