"""The report of a babble run: per emotion the highest score reached, its trial and pose, and
that trial's face; listed on the index beside emotion runs."""

import os

import pytest

from borfeo_ros.analysis.reports import report as R
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.babble import reached
from borfeo_ros.run.config import RunConfig
from borfeo_ros.run.runner import Runner, ScorerIdentity
from borfeo_ros.run.trial_log import read_trials
from helpers import NIKOLA
from rigs import AnalyticFace, InstantRobot

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
PEAK = [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20]


def library_at(root):
    return ExpressionLibrary(ROBOT, ROBOT.expression_file, os.path.join(root, "expressions.yaml"))


def a_run(root, **settings):
    runner = Runner(RunConfig(**dict(dict(settle=0.0, n_trials=8), **settings)), ROBOT, str(root), library_at)
    robot = InstantRobot(ROBOT.neutral)
    plan = runner.prepare(settings.get("emotion", ""))
    return runner.run(plan, robot, AnalyticFace(ROBOT, SPACE, PEAK)(robot), scorer=ScorerIdentity("analytic", "1"))


def no_mesh(bgr):
    raise RuntimeError("no landmark model in this test")


@pytest.fixture
def runs(tmp_path):
    return a_run(tmp_path, mode="babble"), a_run(tmp_path, emotion="sadness", n_initial=2, confirm_top=0)


def test_a_babble_run_reports_what_each_emotion_reached(runs, tmp_path):
    babbled, sad = runs
    res = R.write_report([babbled.run_dir], str(tmp_path / "out"), with_model=False, landmarks=no_mesh)
    assert not res.errors
    page = open(res.run_pages[babbled.run_dir], encoding="utf-8").read()
    assert "What the face reached" in page and "babble: no target emotion" in page
    trials, _ = read_trials(babbled.run_dir)
    best = reached(trials)
    for e in EMOTIONS:
        assert "<td>%s</td>" % e in page
    sad_best = best["sadness"]
    row = page.split("<td>sadness</td>", 1)[1].split("</tr>", 1)[0]
    assert "%.3f" % sad_best["scores"]["sadness"] in row and ">%d<" % sad_best["index"] in row
    assert page.count("class=\"face\"") == 6          # the face that scored each of the six highest
    # the index lists the babble run beside the emotion run
    index = open(res.index, encoding="utf-8").read()
    assert os.path.basename(babbled.run_dir) in index and os.path.basename(sad.run_dir) in index
    assert "<td>babble</td>" in index


def test_a_report_of_both_runs_pages_each(runs, tmp_path):
    babbled, sad = runs
    res = R.write_report([os.path.dirname(babbled.run_dir)], str(tmp_path / "out"), with_model=False,
                         landmarks=no_mesh)
    assert set(res.run_pages) == {babbled.run_dir, sad.run_dir}
    assert "Best expressions" in open(res.run_pages[sad.run_dir], encoding="utf-8").read()


def test_the_summary_says_how_the_babble_run_chose_its_poses(runs, tmp_path):
    from borfeo_ros.analysis.reports.report_html import _babble_poses
    babbled, _ = runs
    res = R.write_report([babbled.run_dir], str(tmp_path / "out"), with_model=False, landmarks=no_mesh)
    page = open(res.run_pages[babbled.run_dir], encoding="utf-8").read()
    # 8 trials, babble_space_filling 24: the prototypes and the sequence only
    assert "the six prototypes, then a scrambled Sobol sequence of seed 0" in page
    searched = _babble_poses({"babble_space_filling": 24, "n_trials": 200}, 3)
    assert "24 points of a scrambled Sobol sequence of seed 3" in searched and "in turn searched" in searched
    assert "then a scrambled Sobol sequence" in _babble_poses({"n_trials": 200}, 3)     # a run.yaml from before
