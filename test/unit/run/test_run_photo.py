"""objective imitate photo:=FILE: the photo's seven scores by the run's scorer are the profile, scored
before anything moves; a photo without a face, an unreadable file, or photo and profile both given
are refused; run.yaml keeps the photo and its profile, and a resume uses the stored profile."""
import os

import pytest
import yaml

from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.config import RunConfig, RunConfigError
from borfeo_ros.run.objective import objective_value
from borfeo_ros.run.prior_runs import logged_scores
from borfeo_ros.run.runner import Runner, ScorerIdentity
from borfeo_ros.run.trial_log import RUN, read_trials
from helpers import NIKOLA
from rigs import AnalyticFace, InstantRobot

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
PEAK = [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20]
SCORER = ScorerIdentity("analytic", "1")
PROFILE = [0.05, 0.01, 0.04, 0.1, 0.6, 0.05, 0.15]       # a sad person's photo, as the scorer scores it


def runner_for(root, **settings):
    cfg = RunConfig(**dict(dict(settle=0.0, n_trials=3, n_initial=1, confirm_top=0, prior="none",
                                objective="imitate"), **settings))
    return Runner(cfg, ROBOT, str(root), lambda r: ExpressionLibrary(ROBOT, ROBOT.expression_file,
                                                                      os.path.join(r, "expressions.yaml")))


class PhotoScorer:
    """The run's scorer asked for a photo's scores: PROFILE for a photo of a face, else ValueError."""

    def __init__(self):
        self.asked = []

    def __call__(self, path):
        self.asked.append(path)
        if "noface" in os.path.basename(path):
            raise ValueError("the scorer finds no face in it")
        return list(PROFILE)


@pytest.fixture
def photo(tmp_path):
    path = tmp_path / "face.png"
    path.write_bytes(b"an image")
    return str(path)


def test_the_photos_scores_are_the_profile_and_run_yaml_keeps_both(tmp_path, photo):
    scorer = PhotoScorer()
    runner = runner_for(tmp_path / "runs", photo=photo)
    plan = runner.prepare(score_photo=scorer, scorer=SCORER)
    assert scorer.asked == [photo] and plan.cfg.emotion == "sadness"
    assert plan.cfg.objective_vector == pytest.approx(PROFILE)
    robot = InstantRobot(ROBOT.neutral)
    result = runner.run(plan, robot, AnalyticFace(ROBOT, SPACE, PEAK)(robot), scorer=SCORER)
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    assert stored["photo"] == photo and [float(v) for v in stored["profile"].split(",")] == PROFILE
    trials, _ = read_trials(result.run_dir)
    t = trials[-1]
    assert t["objective"] == pytest.approx(objective_value(logged_scores(t), "sadness", "imitate", vector=PROFILE))
    # a resume takes the stored profile: the photo is not scored again (it may be gone)
    os.remove(photo)
    again = runner_for(tmp_path / "runs", photo=photo).prepare(resume_dir=result.run_dir, score_photo=scorer,
                                                               scorer=SCORER)
    assert scorer.asked == [photo] and again.cfg.objective_vector == pytest.approx(PROFILE)


@pytest.mark.parametrize("settings, says", [
    (dict(photo="PHOTO", profile="0,0,0,0,1,0,0"), "photo .* and profile .* both given"),
    (dict(photo="MISSING"), "photo .*missing.png: no such file"),
    (dict(photo="NOFACE"), "photo .*noface.png: the scorer finds no face in it"),
    (dict(photo="PHOTO", objective="target"), "photo .* is for objective imitate, not target"),
])
def test_a_photo_that_cannot_be_the_target_is_refused_before_anything_moves(tmp_path, photo, settings, says):
    noface = tmp_path / "noface.png"
    noface.write_bytes(b"a landscape")
    paths = {"PHOTO": photo, "MISSING": str(tmp_path / "missing.png"), "NOFACE": str(noface)}
    settings = {k: paths.get(v, v) for k, v in settings.items()}
    root = tmp_path / "runs"
    with pytest.raises(RunConfigError, match=says):
        runner_for(root, **settings).prepare("sadness" if settings.get("objective") == "target" else "",
                                             score_photo=PhotoScorer(), scorer=SCORER)
    assert not [d for d in os.listdir(root) if d != "expressions.yaml"] if root.exists() else True
