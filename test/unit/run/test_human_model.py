"""fit_human_model and the human_model objective: fitting, the model file, refusing another scorer."""

import json
import os

import numpy as np
import pandas as pd
import pytest
import yaml

from borfeo_ros.analysis.studies import human_model_fit as F
from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run import human_model as H
from borfeo_ros.run.objective import model_objective_value

SCORER = {"backend": "minixception", "version": "1.0"}


def panel_study(tmp_path, n_stimuli=60, n_participants=12, seed=0):
    """A study whose raters read fear from the scorer's *surprise* output, every other emotion from its own."""
    rng = np.random.default_rng(seed)
    scores = rng.dirichlet(np.ones(7) * 0.6, size=n_stimuli)
    stim = ["stim_%03d" % (i + 1) for i in range(n_stimuli)]
    targets = [EMOTIONS[i % 7] for i in range(n_stimuli)]
    manifest = pd.DataFrame(dict(stimulus=stim, image=["stimuli/%s.png" % s for s in stim],
                                 condition=["borfeo" if i % 2 else "prototype" for i in range(n_stimuli)],
                                 target=targets))
    for k, e in enumerate(EMOTIONS):
        manifest["score_" + e] = scores[:, k]
    manifest["machine_score"] = [scores[i, EMOTIONS.index(t)] for i, t in enumerate(targets)]
    perceived = scores.copy()
    perceived[:, EMOTIONS.index("fear")] = scores[:, EMOTIONS.index("surprise")]
    rows = []
    for p in range(n_participants):
        for i, s in enumerate(stim):
            r = np.clip(np.rint(1 + 6 * perceived[i] + rng.normal(0, 0.7, 7)), 1, 7).astype(int)
            rows += [("P%02d" % (p + 1), s, manifest.condition[i], targets[i], e, int(v)) for e, v in zip(EMOTIONS, r)]
    export = str(tmp_path / "export")
    os.makedirs(os.path.join(export, "responses"))
    manifest.to_csv(os.path.join(export, "manifest.csv"), index=False)
    pd.DataFrame(rows, columns=list(R.RATINGS_COLUMNS)).to_csv(os.path.join(export, "responses", "ratings.csv"),
                                                              index=False)
    with open(os.path.join(export, "export.yaml"), "w") as f:
        yaml.safe_dump(dict(runs=[dict(name="fear_1", scorer=SCORER), dict(name="sadness_1", scorer=SCORER)]), f)
    return export, scores, perceived


def test_fit_finds_what_the_panel_reads_and_says_where_it_does_not_help(tmp_path, capsys):
    export, scores, perceived = panel_study(tmp_path)
    out = str(tmp_path / "model.json")
    assert F.main([export, "-o", out]) == 0
    model = H.load_human_model(out)
    assert model.scorer == SCORER and model.study["n_stimuli"] == 60 and model.study["n_participants"] == 12
    assert len(model.study["ratings_sha256"]) == 64
    fear, happy = model.emotions["fear"], model.emotions["happiness"]
    assert fear.raw_r < 0.3 and fear.cv_r2 > 0.6 and fear.helps          # the panel reads fear from surprise
    assert happy.raw_r > 0.8 and not happy.helps                           # the raw score already fits
    report = open(str(tmp_path / "model.md")).read()
    assert "It does **not** help for: anger" in report and "fear" in report.split("better than the raw score for:")[1]
    # predictions follow the panel: fear's prediction rises with the surprise score, not with the fear score
    base = np.full(7, 0.1)
    more_surprise = base.copy()
    more_surprise[EMOTIONS.index("surprise")] = 0.6
    more_fear = base.copy()
    more_fear[EMOTIONS.index("fear")] = 0.6
    assert model.predict(more_surprise, "fear") > model.predict(more_fear, "fear") + 1.5
    v = model_objective_value(more_surprise, "fear", model)
    assert v == pytest.approx((model.predict(more_surprise, "fear") - 1) / 6) and 0 <= v <= 1


def test_model_refuses_another_scorer_and_bad_files(tmp_path):
    export, _, _ = panel_study(tmp_path, n_stimuli=21, n_participants=3)
    out = str(tmp_path / "m.json")
    F.run(export, out)
    m = H.load_human_model(out, backend="minixception", version="1.0")
    rec = H.run_record(m)
    assert rec["file"] == out and len(rec["sha256"]) == 64 and rec["scorer"] == SCORER
    assert rec["study"]["n_stimuli"] == 21 and set(rec["helps"]) == set(EMOTIONS)
    with pytest.raises(H.HumanModelError, match="fitted for the scorer minixception 1.0, this run uses pyfeat"):
        H.load_human_model(out, backend="pyfeat", version="2.1.5")
    with pytest.raises(H.HumanModelError, match="this run uses minixception 2.0"):
        H.load_human_model(out, backend="minixception", version="2.0")
    d = json.load(open(out))
    d["emotions"]["fear"]["coef"] = d["emotions"]["fear"]["coef"][:3]
    with pytest.raises(H.HumanModelError, match="emotions.fear.coef: expected a list of 7"):
        H.model_from_dict(d)
    d = json.load(open(out))
    d["format"] = "something"
    with pytest.raises(H.HumanModelError, match="not a borfeo human model"):
        H.model_from_dict(d)
    with pytest.raises(H.HumanModelError, match="no such model file"):
        H.load_human_model(str(tmp_path / "none.json"))
    with pytest.raises(H.HumanModelError, match="expected 7 scores"):
        H.load_human_model(out).predict([0.5, 0.5], "fear")
    # a study whose runs used two scorers has no single scorer to fit for
    with open(os.path.join(export, "export.yaml"), "w") as f:
        yaml.safe_dump(dict(runs=[dict(scorer=SCORER), dict(scorer={"backend": "pyfeat", "version": "2"})]), f)
    assert F.main([export, "-o", out]) == 2


def test_a_run_optimizes_what_the_model_predicts(tmp_path):
    """objective human_model in the real loop: each trial's objective is the model's
    prediction from that trial's scores; the scores themselves stay in the record."""
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.robot.space import ParameterSpace
    from borfeo_ros.run.loop import OptimizationRun, RunSettings
    from borfeo_ros.run.optimizer import ExpressionOptimizer
    from borfeo_ros.run.trial_log import RunLog, read_trials
    from helpers import NIKOLA
    from rigs import AnalyticFace, InstantRobot

    export, _, _ = panel_study(tmp_path, n_stimuli=21, n_participants=3)
    out = str(tmp_path / "m.json")
    F.run(export, out)
    model = H.load_human_model(out, backend="minixception", version="1.0")
    robot = load_robot(NIKOLA)
    space = ParameterSpace(robot, "symmetric")
    rig = InstantRobot(robot.neutral)
    log = RunLog.open_new(str(tmp_path), "fear", {"emotion": "fear"})
    settings = RunSettings(emotion="fear", n_trials=4, settle=0.0, objective="human_model", objective_model=model)
    face = AnalyticFace(robot, space, [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20])
    OptimizationRun(settings, space, ExpressionOptimizer(space, n_initial=2, seed=0), rig, face(rig), log,
                    robot.neutral).run()
    trials = read_trials(log.run_dir)[0]
    assert len(trials) == 4
    for t in trials:
        scores = [t["scores"][e] for e in EMOTIONS]
        assert t["objective"] == pytest.approx(model_objective_value(scores, "fear", model))
    with pytest.raises(ValueError, match="needs a model"):
        OptimizationRun(RunSettings(emotion="fear", n_trials=1, settle=0.0, objective="human_model"), space,
                        ExpressionOptimizer(space, n_initial=1, seed=0), rig, face(rig), log, robot.neutral).run()
