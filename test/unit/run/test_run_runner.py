"""run.runner without ROS: what a run refuses before anything moves, when it changes the
expression library, and how it ends (outcome.yaml, the exit status, the events)."""

import os

import pytest
import yaml

from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.config import RunConfig, RunConfigError
from borfeo_ros.run.ports import RobotUnavailable, ScorerUnavailable
from borfeo_ros.run.runner import EXIT, OUTCOME, SETUP_ERRORS, RunEvents, Runner, ScorerIdentity, outcome_of
from borfeo_ros.run.trial_log import RUN, read_trials
from helpers import NIKOLA
from rigs import AnalyticFace, InstantRobot

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
PEAK = [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20]
SCORER = ScorerIdentity("analytic", "1")
# Short and quick: a prototype seed, 3 initial trials, 2 confirm trials; the model proposes the rest.
# No warm start unless a test asks for one (several runs share a runs root).
FAST = dict(settle=0.0, robot_retry_wait=0.0, n_initial=3, confirm_top=2, n_trials=10, prior="none")


def library_at(root):
    return ExpressionLibrary(ROBOT, ROBOT.expression_file, os.path.join(root, "expressions.yaml"))


def make_runner(root, allow_resume_outside=False, **settings):
    return Runner(RunConfig(**dict(FAST, **settings)), ROBOT, str(root), library_at,
                  allow_resume_outside=allow_resume_outside)


class Recorder(RunEvents):
    def __init__(self):
        self.said = []

    def running(self, run_dir, trials_done=0):
        self.said.append(("running", trials_done))

    def writing_report(self, trials_done, record):
        self.said.append(("writing_report", trials_done))

    def ended(self, outcome, message, report="", record=None):
        self.said.append(("ended", outcome, report))


def run(runner, plan=None, robot=None, **kw):
    """The runner's run of `plan` (default: a new sadness run) on the analytic face."""
    robot = robot or InstantRobot(ROBOT.neutral)
    plan = plan or runner.prepare("sadness")
    return runner.run(plan, robot, AnalyticFace(ROBOT, SPACE, PEAK)(robot), scorer=SCORER, **kw)


def stop_after(n):
    """should_stop and on_trial for a run asked to stop after its n-th trial."""
    seen = []
    return (lambda: len(seen) >= n), (lambda record, state: seen.append(record["index"]))


def outcome_file(result):
    with open(os.path.join(result.run_dir, OUTCOME)) as f:
        return yaml.safe_load(f)


@pytest.fixture
def cancelled_run(tmp_path_factory):
    """A 6-trial sadness run cancelled after its 3rd trial (resume material; resume_runner's)."""
    root = tmp_path_factory.mktemp("runs")
    should_stop, on_trial = stop_after(3)
    return root, run(resume_runner(root), should_stop=should_stop, on_trial=on_trial)


def resume_runner(root, **settings):
    """A runner whose settings are cancelled_run's (a resume refuses another value of a kept one)."""
    return make_runner(root, **dict(dict(n_trials=6), **settings))


# ---- refused before anything moves ------------------------------------------------------------
def test_a_runs_root_that_cannot_be_written_is_refused_when_the_runner_is_made(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(RunConfigError, match="runs_root .*file/runs: .*a folder this user can write"):
        make_runner(tmp_path / "file" / "runs")
    with pytest.raises(RunConfigError, match="n_trials must be at least 1"):
        make_runner(tmp_path, n_trials=0)


@pytest.mark.parametrize("asked, problem", [
    (dict(), "no emotion given"),
    (dict(emotion="sadness", extend_to=20), "extend_to lengthens a resumed run"),
    (dict(emotion="joy"), "emotion 'joy' is not one of"),
])
def test_a_new_run_is_refused_with_its_reason(tmp_path, asked, problem):
    with pytest.raises(RunConfigError, match=problem):
        make_runner(tmp_path).prepare(**asked)
    assert os.listdir(str(tmp_path)) == []          # nothing written


def test_objective_human_model_is_refused_without_a_usable_model_file(tmp_path):
    with pytest.raises(RunConfigError, match="objective human_model needs ~human_model:=FILE"):
        make_runner(tmp_path, objective="human_model").prepare("sadness")
    with pytest.raises(RunConfigError, match="~human_model: .*none.json"):
        make_runner(tmp_path, objective="human_model", human_model=str(tmp_path / "none.json")).prepare("sadness")


def test_prior_takes_another_emotions_run_and_refuse_one_of_another_scorer(tmp_path, cancelled_run):
    _, earlier = cancelled_run
    plan = make_runner(tmp_path, prior=earlier.run_dir).prepare("fear", scorer=SCORER)
    assert len(plan.prior) == 3 and plan.prior.runs == [{"dir": earlier.run_dir, "used": 3, "emotion": "sadness"}]
    with pytest.raises(RunConfigError, match="~prior: .*scorer.version: that run has '1', this one '2'"):
        make_runner(tmp_path, prior=earlier.run_dir).prepare("fear", scorer=ScorerIdentity("analytic", "2"))


def test_a_resume_is_refused_outside_the_runs_root_unless_allowed(tmp_path, cancelled_run):
    root, earlier = cancelled_run
    with pytest.raises(RunConfigError, match="is not under the runs root .*allow_resume_outside_runs_root"):
        resume_runner(tmp_path).prepare(resume_dir=earlier.run_dir)
    assert resume_runner(tmp_path, allow_resume_outside=True).prepare(resume_dir=earlier.run_dir).run_dir == \
        os.path.realpath(earlier.run_dir)
    with pytest.raises(RunConfigError, match="is not a borfeo run \\(no run.yaml\\)"):
        resume_runner(root).prepare(resume_dir=str(root))


def test_a_resume_that_would_change_the_run_is_refused_naming_the_setting(cancelled_run):
    root, earlier = cancelled_run
    with pytest.raises(RunConfigError, match="emotion: the run has 'sadness', this launch asks 'fear'"):
        resume_runner(root).prepare("fear", resume_dir=earlier.run_dir)
    with pytest.raises(RunConfigError, match=r"would change the run: seed: the run has 0, this launch asks 7 \("):
        resume_runner(root, seed=7).prepare(resume_dir=earlier.run_dir)
    with pytest.raises(RunConfigError, match="extend_to 4 is shorter than the run's 6 trials"):
        resume_runner(root).prepare(resume_dir=earlier.run_dir, extend_to=4)


# ---- how a run ends ------------------------------------------------------------------------------
def test_a_finished_run_is_done_exit_0_and_says_so_in_outcome_yaml(tmp_path):
    events = Recorder()
    result = run(make_runner(tmp_path), events=events,
                 report=lambda run_dir: os.path.join(run_dir, "report", "index.html"))
    assert result.outcome == "done" and result.exit_status == EXIT["done"] == 0 and result.success
    assert result.trials_done == 10 and result.message == "10 trials; best %.3f" % result.best["objective"]
    out = outcome_file(result)
    assert out["outcome"] == "done" and out["exit_status"] == 0 and out["trials_done"] == 10
    assert out["best"] == {"objective": result.best["objective"], "trial": result.best["index"]}
    assert out["report"] == os.path.join(result.run_dir, "report", "index.html")
    assert events.said == [("running", 0), ("writing_report", 10), ("ended", "done", out["report"])]
    for name in ("best.yaml", "summary.md", RUN):
        assert os.path.isfile(os.path.join(result.run_dir, name))
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    assert stored["scorer"] == {"backend": "analytic", "version": "1"} and stored["robot"]["sha256"] == ROBOT.sha256


def test_a_finished_runs_own_report_shows_how_it_ended(tmp_path):
    from borfeo_ros.analysis.reports.report import write_report

    def report(run_dir):           # what the node's report does, in process
        out = os.path.join(run_dir, "report")
        write_report([run_dir], out_dir=out, robot_file=NIKOLA, with_model=False)
        return os.path.join(out, "index.html")

    result = run(make_runner(tmp_path, n_trials=6), report=report)
    with open(os.path.join(result.run_dir, "report", os.path.basename(result.run_dir) + ".html")) as f:
        page = f.read()
    assert "no outcome.yaml" not in page and "done: 6 trials; best %.3f" % result.best["objective"] in page
    assert outcome_file(result)["report"] == os.path.join(result.run_dir, "report", "index.html")


def test_a_run_whose_robot_stops_answering_failed_exit_1_with_the_reason(tmp_path):
    runner = make_runner(tmp_path, robot_retries=0)
    result = run(runner, robot=InstantRobot(ROBOT.neutral, fail_after=4))
    assert result.outcome == "failed" and result.exit_status == 1 and not result.success
    assert result.message == "stopped after 5 trials: controller stopped answering"
    out = outcome_file(result)
    assert out["exit_status"] == 1 and out["trials_done"] == 5
    assert out["library"]["why"] == "the run did not finish (failed): only a finished run changes the library"


def test_a_cancelled_run_exit_3_leaves_the_library_and_resumes_to_its_end(cancelled_run):
    root, earlier = cancelled_run
    assert earlier.outcome == "cancelled" and earlier.exit_status == 3
    assert earlier.message == "cancelled after 3 trials" and earlier.saved == []
    assert "the run did not finish (cancelled)" in outcome_file(earlier)["library"]["why"]
    assert library_at(str(root)).entry("borfeo_sadness") is None
    runner = resume_runner(root)
    events = Recorder()
    resumed = run(runner, runner.prepare(resume_dir=earlier.run_dir, extend_to=8), events=events)
    assert resumed.run_dir == os.path.realpath(earlier.run_dir) and resumed.outcome == "done"
    assert events.said[0] == ("running", 3)
    trials, _ = read_trials(resumed.run_dir)
    assert [t["index"] for t in trials] == list(range(8))
    with open(os.path.join(resumed.run_dir, RUN)) as f:
        assert yaml.safe_load(f)["n_trials"] == 8          # extend_to is the run's new plan


def test_a_setup_error_is_refused_for_a_setting_and_failed_for_a_robot_or_scorer():
    assert outcome_of(RunConfigError("x")) == "refused" and EXIT["refused"] == 2
    assert outcome_of(RobotUnavailable("x")) == outcome_of(ScorerUnavailable("x")) == "failed"
    assert RunConfigError in SETUP_ERRORS and ScorerUnavailable in SETUP_ERRORS


# ---- the library ---------------------------------------------------------------------------------
def test_the_library_takes_an_earned_best_and_keeps_a_saved_one_no_worse(tmp_path):
    first = run(make_runner(tmp_path))
    assert first.why == "no borfeo_sadness saved yet" and first.saved[0] == "borfeo_sadness"
    saved = library_at(str(tmp_path)).entry("borfeo_sadness")
    assert saved["run_dir"] == first.run_dir and saved["scorer"] == SCORER.label
    assert outcome_file(first)["library"] == {"saved": first.saved, "why": first.why}
    # The same run again (not seeded with the saved best) finds the same best: no better, so kept.
    again = run(make_runner(tmp_path, seed_with_best=False))
    assert again.best["objective"] == first.best["objective"] and again.saved == []
    assert again.why.startswith("the saved borfeo_sadness (%.3f, %s) is at least as good"
                                % (first.best["objective"], first.run_dir))
    assert library_at(str(tmp_path)).entry("borfeo_sadness")["run_dir"] == first.run_dir


def test_save_never_and_always_decide_alone(tmp_path):
    result = run(make_runner(tmp_path, save="never"))
    assert result.saved == [] and result.why == "~save is never"
    result = run(make_runner(tmp_path, save="always", n_trials=3))     # a random search: nothing earned
    assert result.why == "~save is always" and result.saved[0] == "borfeo_sadness"


def test_a_warm_start_telling_many_earlier_trials_warns_that_each_fit_is_slow(tmp_path, cancelled_run, monkeypatch,
                                                                             caplog):
    import borfeo_ros.run.runner as runner_module
    _, earlier = cancelled_run
    monkeypatch.setattr(runner_module, "SLOW_PRIOR_TRIALS", 2)
    said = {}
    for warm_start in ("told", "prior_mean"):
        runner = make_runner(tmp_path / warm_start, prior=earlier.run_dir, n_trials=2, warm_start=warm_start)
        caplog.clear()
        with caplog.at_level("INFO", logger="borfeo.run"):
            run(runner, plan=runner.prepare("fear"))
        said[warm_start] = caplog.text
    assert "warm start: 3 trials of 1 earlier run told to the model first" in said["told"]
    assert "warm start: 3 earlier trials make every model fit slow" in said["told"]
    # the prior mean's GP is told the run's own trials: the earlier ones cost a self-model's fit only
    assert "warm start: a self-model of 3 trials of 1 earlier run is the model's prior mean" in said["prior_mean"]
    assert "make every model fit slow" not in said["prior_mean"]


def test_a_mix_run_needs_no_emotion_logs_its_weights_and_its_trials_value_the_blend(tmp_path):
    from borfeo_ros.emotions import EMOTIONS
    from borfeo_ros.run.objective import objective_value, parse_mix
    runner = make_runner(tmp_path, objective="mix", mix="sadness:0.7,surprise:0.3", n_trials=6, confirm_top=0,
                         save="always")
    plan = runner.prepare()
    assert plan.cfg.emotion == "sadness"
    result = run(runner, plan)
    assert result.outcome == "done" and os.path.basename(result.run_dir).startswith("sadness_")
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    assert stored["objective"] == "mix" and stored["mix"] == "sadness:0.7,surprise:0.3"
    trials, _ = read_trials(result.run_dir)
    weights = parse_mix(stored["mix"])
    for t in (t for t in trials if t["status"] == "ok"):
        s = t["scores"]
        s = [s[e] for e in EMOTIONS] if isinstance(s, dict) else s
        assert t["objective"] == pytest.approx(objective_value(s, "sadness", "mix", vector=weights))
    with pytest.raises(RunConfigError, match="the run has 'sadness:0.7,surprise:0.3'"):
        make_runner(tmp_path, objective="mix", mix="sadness:1", n_trials=6, confirm_top=0).prepare(
            resume_dir=result.run_dir)
    assert make_runner(tmp_path, n_trials=6, confirm_top=0).prepare(resume_dir=result.run_dir).cfg.mix == stored["mix"]
    # its best is its own library entry, not sadness's, recording the weights
    assert result.saved[0] == "borfeo_mix_sadness_surprise" and "borfeo_sadness" not in result.saved
    entry = library_at(str(tmp_path)).entry("borfeo_mix_sadness_surprise")
    assert entry["objective_kind"] == "mix sadness:0.7,surprise:0.3"


# ---- the warm start: prior auto by default, a changed face noticed -------------------------------
def earlier_run(root, n_trials=10, peak=PEAK):
    """A finished sadness run under `root` on the analytic face peaking at `peak`."""
    runner = make_runner(root, n_trials=n_trials, confirm_top=0)
    robot = InstantRobot(ROBOT.neutral)
    return runner.run(runner.prepare("sadness"), robot, AnalyticFace(ROBOT, SPACE, peak)(robot), scorer=SCORER)


def test_the_default_warm_start_takes_every_compatible_run_and_notes_one_of_another_robot_file(tmp_path, caplog):
    assert RunConfig().prior == "auto"
    earlier = earlier_run(tmp_path, n_trials=4)
    other = tmp_path / "fear_other_robot"
    other.mkdir()
    with open(os.path.join(earlier.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    stored["robot"]["sha256"] = "0" * 64
    with open(other / RUN, "w") as f:
        yaml.safe_dump(stored, f)
    runner = make_runner(tmp_path, prior=RunConfig().prior, n_trials=3, prior_check_after=0)
    plan = runner.prepare("fear", scorer=SCORER)
    assert len(plan.prior) == 4
    with caplog.at_level("INFO", logger="borfeo.run"):
        result = run(runner, plan)
    with open(os.path.join(result.run_dir, RUN)) as f:
        told = yaml.safe_load(f)["prior_trials"]
    assert told["trials"] == told["available"] == 4
    runs = {r["dir"]: r for r in told["runs"]}
    assert runs[earlier.run_dir] == {"dir": earlier.run_dir, "used": 4, "emotion": "sadness"}
    assert runs[str(other)]["used"] == 0
    assert "robot.sha256: that run has '000000000000'" in runs[str(other)]["skipped"]
    assert "warm start: skipped %s: robot.sha256" % other in caplog.text


def test_a_first_run_under_a_runs_root_is_a_cold_start_that_says_so(tmp_path, caplog):
    with caplog.at_level("INFO", logger="borfeo.run"):
        result = run(make_runner(tmp_path, prior="auto", n_trials=2))
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    assert stored["prior"] == "auto" and stored["prior_trials"]["trials"] == 0 and stored["prior_trials"]["runs"] == []
    assert "cold start: no compatible earlier run" in caplog.text


@pytest.fixture(scope="module")
def sadness_run(tmp_path_factory):
    """A finished 10-trial sadness run on the analytic face: the earlier trials of a warm start."""
    return earlier_run(tmp_path_factory.mktemp("earlier"), n_trials=10)


@pytest.mark.parametrize("warm_start", ["told", "prior_mean"])
def test_a_run_on_a_changed_face_drops_the_earlier_trials_and_goes_on_from_its_own(tmp_path, sadness_run, caplog,
                                                                                     warm_start):
    # the face answers otherwise: sadness peaks at the opposite corner of the box
    moved = [lo + hi - v for v, (lo, hi) in zip(PEAK, SPACE.bounds)]
    settings = dict(prior=sadness_run.run_dir, n_trials=7, n_initial=5, confirm_top=0, prior_check_after=3,
                    warm_start=warm_start)
    runner = make_runner(tmp_path, **settings)
    robot = InstantRobot(ROBOT.neutral)
    with caplog.at_level("INFO", logger="borfeo.run"):
        result = runner.run(runner.prepare("sadness", scorer=SCORER), robot,
                            AnalyticFace(ROBOT, SPACE, moved)(robot), scorer=SCORER)
    assert result.outcome == "done" and result.trials_done == 7
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    dropped = stored["prior_dropped_at"]
    assert dropped == 2 and stored["prior_check"]["changed"]
    assert stored["prior_check"]["p_value"] < stored["prior_check"]["alpha"]
    assert "warm start dropped after trial 2" in caplog.text
    trials, _ = read_trials(result.run_dir)
    # The prototype, then the earlier trials' best; with its own 3 trials alone the model is short of its
    # 2 + 5 initial points: space-filling ones come next, as in a cold start.
    assert [t["phase"] for t in trials] == ["seed", "seed", "model"] + ["initial"] * 4
    assert [t.get("seed") for t in trials[:2]] == ["prototype", "prior_best"]
    # a resume does not tell the dropped trials again, and plans its phases as the run began them
    resumed = make_runner(tmp_path, **settings).prepare(resume_dir=result.run_dir, scorer=SCORER)
    assert len(resumed.prior) == 0 and resumed.earlier_trials == 10


@pytest.mark.parametrize("warm_start", ["told", "prior_mean"])
def test_a_run_on_the_same_face_keeps_the_earlier_trials(tmp_path, sadness_run, warm_start):
    result = run(make_runner(tmp_path, prior=sadness_run.run_dir, n_trials=4, confirm_top=0, prior_check_after=3,
                             warm_start=warm_start))
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    assert stored["prior_check"]["changed"] is False and "prior_dropped_at" not in stored
    assert stored["warm_start"] == stored["prior_trials"]["used_as"] == warm_start


def test_a_prior_mean_run_is_guided_from_its_first_own_trial_and_says_how_it_started(tmp_path, sadness_run, caplog):
    from borfeo_ros.analysis.reports.report_prior import started_from
    runner = make_runner(tmp_path, prior=sadness_run.run_dir, n_trials=4, confirm_top=0, warm_start="prior_mean")
    with caplog.at_level("INFO", logger="borfeo.run"):
        result = run(runner, runner.prepare("sadness", scorer=SCORER))
    assert result.outcome == "done"
    # the earlier trials are not told: the model guides from the trial after the two seeds
    trials, _ = read_trials(result.run_dir)
    assert [t["phase"] for t in trials] == ["seed", "seed", "model", "model"]
    assert "warm start: a self-model of 10 trials of 1 earlier run is the model's prior mean" in caplog.text
    with open(os.path.join(result.run_dir, RUN)) as f:
        stored = yaml.safe_load(f)
    assert started_from(stored)[0] == "10 trials from 1 earlier run, a self-model of their scores as the model's " \
                                      "prior mean"


def test_a_short_prior_mean_run_has_no_initial_trials_so_it_keeps_its_confirm_phase(tmp_path, sadness_run, caplog):
    # 7 trials less 2 confirm leave 5: all of them initial from a cold start, so a cold run has no confirm
    # phase; from the earlier trials' self-model the model guides from the trial after the seeds.
    settings = dict(n_trials=7, n_initial=5, confirm_top=2, warm_start="prior_mean")
    cold = make_runner(tmp_path, **settings).prepare("sadness", scorer=SCORER)
    assert any("no confirm phase" in w for w in cold.warnings)
    runner = make_runner(tmp_path, prior=sadness_run.run_dir, **settings)
    plan = runner.prepare("sadness", scorer=SCORER)
    assert plan.earlier_trials == 10 and not plan.warnings
    with caplog.at_level("INFO", logger="borfeo.run"):
        result = run(runner, plan)
    trials, _ = read_trials(result.run_dir)
    assert [t["phase"] for t in trials] == ["seed", "seed", "model", "model", "model", "confirm", "confirm"]
    assert "optimizing sadness: 7 trials (0 initial)" in caplog.text
    assert "no confirm phase" not in caplog.text
    with open(os.path.join(result.run_dir, "best.yaml")) as f:
        assert yaml.safe_load(f)["rule"]["rule"] == "confirmed"


def test_a_run_keeps_the_face_box_of_the_trials_it_compares_its_scores_with():
    from borfeo_ros.run.prior_runs import PriorTrials
    from borfeo_ros.run.runner import Plan, face_box_to_keep
    cfg = RunConfig(emotion="fear")
    prior = PriorTrials()
    prior.dirs, prior.face_boxes = ["/runs/babble_1"] * 3, {"/runs/babble_1": [190, 84, 272, 272]}
    assert face_box_to_keep(Plan(cfg, [], prior=prior)) == [190, 84, 272, 272]
    resumed = Plan(cfg, [], run_dir="/runs/fear_2", stored={"face_box_locked": [176, 76, 288, 288]}, prior=prior)
    assert face_box_to_keep(resumed) == [176, 76, 288, 288]            # its own trials' crop
    assert face_box_to_keep(Plan(cfg, [], run_dir="/runs/fear_3", stored={"face_box_locked": None})) is None
    assert face_box_to_keep(Plan(cfg, [], prior=PriorTrials())) is None


def test_a_rated_objective_starts_from_told_trials_whatever_warm_start_says():
    assert RunConfig(emotion="fear", warm_start="prior_mean").warm_start_used == "prior_mean"
    assert RunConfig(emotion="fear", warm_start="prior_mean", objective="human").warm_start_used == "told"
    with pytest.raises(RunConfigError, match="warm_start must be one of told, prior_mean, got 'mean'"):
        RunConfig(emotion="fear", warm_start="mean").validate()


def test_run_files_are_written_without_yaml_anchors(tmp_path):
    """best.yaml and run.yaml are read by people: a list that appears twice is written twice."""
    from borfeo_ros.run.trial_log import write_yaml_atomic
    values = [1, 2, 3]
    path = str(tmp_path / "best.yaml")
    write_yaml_atomic(path, {"values": values, "trial": {"values": values}})
    with open(path) as f:
        text = f.read()
    assert "&" not in text and "*" not in text
    with open(path) as f:
        assert yaml.safe_load(f) == {"values": values, "trial": {"values": values}}


def test_a_goal_names_its_own_objective_and_a_resume_that_disagrees_is_refused(tmp_path, cancelled_run):
    node = make_runner(tmp_path, objective="imitate", profile="0,0,0,0,1,0,0")
    plan = node.prepare(objective="mix", mix="sadness:0.7,surprise:0.3")
    assert (plan.cfg.objective, plan.cfg.emotion, plan.cfg.profile) == ("mix", "sadness", "")
    assert node.prepare(objective="imitate", profile="0,0,0,1,0,0,0").cfg.emotion == "happiness"
    assert node.prepare().cfg.objective == "imitate"            # no objective in the goal: the node's
    with pytest.raises(RunConfigError, match="objective mix needs mix"):
        node.prepare(objective="mix")
    root, earlier = cancelled_run
    with pytest.raises(RunConfigError, match="resume would change the run: objective: the run has 'target', "
                                             "this launch asks 'mix'"):
        resume_runner(root).prepare(resume_dir=earlier.run_dir, objective="mix", mix="sadness:1")
