"""Babbling (mode babble): the proposer's sequence and its resume, a babble run through the
runner on the stand-in robot, and an emotion run's warm start from a babble run's trials."""

import os

import pytest
import yaml

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.babble import TARGETS, BabbleProposer, babble_objective, reached, strongest_emotion
from borfeo_ros.run.config import RunConfig, RunConfigError
from borfeo_ros.run.objective import objective_value
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.prior_runs import logged_scores
from borfeo_ros.run.runner import OUTCOME, Runner, ScorerIdentity
from borfeo_ros.run.trial_log import RUN, read_trials
from helpers import NIKOLA, TINY
from rigs import AnalyticFace, InstantRobot

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
PEAK = [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20]
SCORER = ScorerIdentity("analytic", "1")
FAST = dict(settle=0.0, robot_retry_wait=0.0)


def library_at(root):
    return ExpressionLibrary(ROBOT, ROBOT.expression_file, os.path.join(root, "expressions.yaml"))


def make_runner(root, **settings):
    return Runner(RunConfig(**dict(FAST, **settings)), ROBOT, str(root), library_at)


def run(runner, plan, should_stop=lambda: False, on_trial=lambda r, s: None):
    robot = InstantRobot(ROBOT.neutral, robot=ROBOT)
    return runner.run(plan, robot, AnalyticFace(ROBOT, SPACE, PEAK)(robot), should_stop=should_stop,
                      on_trial=on_trial, scorer=SCORER)


def asked(proposer, n):
    """The next n points asked, each told as filmed (as the loop does)."""
    out = []
    for _ in range(n):
        p, phase = proposer.ask()
        assert phase == "initial"
        proposer.tell(p, 0.5)
        out.append(p)
    return out


# ---- the proposer -------------------------------------------------------------------
def test_the_sequence_is_the_seeds_and_stays_in_the_space():
    points = asked(BabbleProposer(SPACE, seed=3), 80)
    assert points == asked(BabbleProposer(SPACE, seed=3), 80)           # seeded: the same sequence
    assert points != asked(BabbleProposer(SPACE, seed=4), 80)
    assert len({tuple(p) for p in points}) == 80                        # no pose twice
    for p in points:
        assert p == SPACE.repaired(p)
        assert all(lo <= v <= hi for v, (lo, hi) in zip(p, SPACE.bounds))
    # past the first block of 64 the sequence goes on (the engine's prefix is the same)
    assert points[:64] == asked(BabbleProposer(SPACE, seed=3), 64)


def test_it_fills_the_space_better_than_random_points():
    import numpy as np
    points = np.array(asked(BabbleProposer(SPACE, seed=0), 64), dtype=float)
    lo = np.array([b[0] for b in SPACE.bounds], dtype=float)
    span = np.array([b[1] - b[0] for b in SPACE.bounds], dtype=float)
    u = (points - lo) / span
    # every dimension's range is covered: each quarter of every axis holds points
    for d in range(SPACE.n_dims):
        assert len(set(np.minimum(3, (u[:, d] * 4).astype(int)))) == 4


def test_a_resume_continues_the_sequence():
    whole = asked(BabbleProposer(SPACE, seed=1), 30)
    resumed = BabbleProposer(SPACE, seed=1)
    # the loop's restore: ok trials told in one fit, failed and face-hiding ones marked
    resumed.tell_many(whole[:15], [0.1] * 15)
    resumed.mark_failed(whole[15])
    resumed.mark_face_hidden(whole[16])
    assert asked(resumed, 13) == whole[17:]


class SixPeaks:
    """Seven softmax scores of a pose of `space`: each of the six emotions peaks at a pose of its own."""

    def __init__(self, space, seed=5, width=0.7):
        import numpy as np
        rng = np.random.default_rng(seed)
        self.lo = np.array([b[0] for b in space.bounds], dtype=float)
        self.span = np.array([b[1] - b[0] for b in space.bounds], dtype=float)
        self.peaks = {e: rng.random(space.n_dims) for e in TARGETS}
        self.width = width

    def __call__(self, params):
        import numpy as np
        u = (np.asarray(params, dtype=float) - self.lo) / self.span
        logits = np.zeros(len(EMOTIONS))
        for e, peak in self.peaks.items():
            logits[EMOTIONS.index(e)] = 5.0 * np.exp(-(np.linalg.norm(u - peak) / self.width) ** 2)
        p = np.exp(logits)
        return list(p / p.sum())


def babbled(proposer, face, n):
    """n trials of `proposer` on `face`, each told its scores as the loop does: [(point, phase, scores)]."""
    out = []
    for _ in range(n):
        p, phase = proposer.ask()
        scores = face(p)
        proposer.tell_scores(p, scores)
        out.append((p, phase, scores))
    return out


def test_after_the_space_filling_points_each_emotion_is_searched_in_turn():
    space = ParameterSpace(load_robot(TINY), "symmetric")           # 3 dimensions: a short search finds the peaks
    face = SixPeaks(space, width=0.12)

    def proposer():
        return BabbleProposer(space, seed=1, search_after=10, make_optimizer=lambda: ExpressionOptimizer(space, seed=1))
    trials = babbled(proposer(), face, 70)
    assert [phase for _, phase, _ in trials] == ["initial"] * 10 + ["model"] * 60
    # the first 10 are the sequence's (as a space-filling run's), and nothing is filmed twice
    assert [p for p, _, _ in trials[:10]] == asked(BabbleProposer(space, seed=1), 10)
    assert len({tuple(p) for p, _, _ in trials}) == 70
    assert all(p == space.repaired(p) for p, _, _ in trials)
    # the search's turns: the six emotions in order
    turns = proposer()
    for k, (p, _, scores) in enumerate(trials):
        assert turns.searching() == (None if k < 10 else TARGETS[(k - 10) % 6])
        turns.tell_scores(p, scores)
    # it finds where each emotion is strong: higher than 70 space-filling trials, on each of the six
    filling = [face(p) for p in asked(BabbleProposer(space, seed=1), 70)]
    gains = [max(s[c] for _, _, s in trials) - max(s[c] for s in filling) for c in map(EMOTIONS.index, TARGETS)]
    assert min(gains) > 0.0 and sum(gains) / len(gains) > 0.2, gains


def test_a_face_hiding_pose_is_told_to_the_emotion_in_turn_with_the_values():
    space = ParameterSpace(load_robot(TINY), "symmetric")
    face = SixPeaks(space)
    opts = []

    def make():
        opts.append(ExpressionOptimizer(space, seed=1))
        return opts[-1]
    proposer = BabbleProposer(space, seed=1, search_after=3, make_optimizer=make)
    points = asked(BabbleProposer(space, seed=1), 3)
    proposer.tell_scores(points[0], face(points[0]))
    proposer.mark_face_hidden(points[1])
    proposer.tell_scores(points[2], face(points[2]))
    anger = opts[TARGETS.index("anger")]          # the first turn: told all three when the third was
    assert anger.n_told == 3
    c = EMOTIONS.index("anger")
    assert sorted(anger._seen.values()) == sorted([face(points[0])[c], face(points[2])[c]])
    assert all(o.n_told == 0 for o in opts if o is not anger)      # the others wait for their turns


def test_the_search_stays_space_filling_when_told_no_scores():
    # told only an objective (tell), the proposer has nothing to model and keeps to the sequence
    proposer = BabbleProposer(SPACE, seed=2, search_after=3, make_optimizer=lambda: ExpressionOptimizer(SPACE))
    assert proposer.searching() is None
    points = []
    for k in range(6):
        p, phase = proposer.ask()
        assert phase == "initial" and proposer.searching() == (None if k < 3 else TARGETS[k - 3])
        proposer.tell(p, 0.5)
        points.append(p)
    assert points == asked(BabbleProposer(SPACE, seed=2), 6)
    with pytest.raises(ValueError, match="needs make_optimizer"):
        BabbleProposer(SPACE, search_after=3)
    with pytest.raises(ValueError, match="expected 7 scores"):
        proposer.tell_scores(points[0], [0.5] * 6)


def test_the_logged_objective_is_the_highest_of_the_six_emotions():
    scores = [0.1, 0.0, 0.3, 0.05, 0.05, 0.0, 0.5]          # neutral's 0.5 is not a target
    assert babble_objective(scores) == pytest.approx(0.3)
    assert strongest_emotion(dict(zip(EMOTIONS, scores))) == "fear"
    with pytest.raises(ValueError):
        babble_objective([0.1] * 6)


def test_settings_of_a_babble_run():
    cfg = RunConfig(mode="babble", n_trials=20)
    assert cfg.validate() == []                      # no budget warnings: nothing is modelled
    assert cfg.planned_seeds == len(TARGETS) and cfg.confirm_trials() == 0
    for bad, says in ((dict(emotion="fear"), "no target emotion"), (dict(prior="/runs/fear_1"), "tells no model"),
                      (dict(objective="human"), "is for an emotion run")):
        with pytest.raises(RunConfigError, match=says):
            RunConfig(mode="babble", **bad).validate()
    assert RunConfig(mode="babble").prior_source == "none"     # the default auto: a babble run tells no model
    with pytest.raises(RunConfigError, match="mode must be one of optimize, babble"):
        RunConfig(mode="dream").validate()
    # a run.yaml from before the setting was an emotion run
    assert RunConfig.from_stored({"emotion": "fear"}).mode == "optimize"


# ---- a babble run through the runner ------------------------------------------------------------
def test_a_babble_run_films_the_prototypes_then_the_sequence_and_saves_nothing(tmp_path):
    runner = make_runner(tmp_path, mode="babble", n_trials=10, seed=2)
    with pytest.raises(RunConfigError, match="no emotion given"):
        make_runner(tmp_path, n_trials=10).prepare()          # an emotion run still needs its emotion
    result = run(runner, runner.prepare())
    assert result.outcome == "done" and result.success and result.best is None
    assert os.path.basename(result.run_dir).startswith("babble_")
    trials, _ = read_trials(result.run_dir)
    assert len(trials) == 10 and all(t["status"] == "ok" for t in trials)
    assert [t.get("seed") for t in trials[:6]] == ["prototype_" + e for e in TARGETS]
    library = library_at(str(tmp_path))
    # as an emotion run films its prototype: the pose as the space represents it
    assert [t["values"] for t in trials[:6]] == [SPACE.to_values(SPACE.from_values(library.get("prototype_" + e)))
                                                 for e in TARGETS]
    proposer = BabbleProposer(SPACE, seed=2)
    assert [t["params"] for t in trials[6:]] == asked(proposer, 4)
    for t in trials:
        assert t["emotion"] == "" and len(t["scores"]) == 7
        assert t["objective"] == pytest.approx(babble_objective(logged_scores(t)))
    # no target: no best.yaml, nothing in the library; what each emotion reached, and where
    assert not os.path.exists(os.path.join(result.run_dir, "best.yaml"))
    assert not any(n.startswith("borfeo_") for n in library_at(str(tmp_path)).names())
    with open(os.path.join(result.run_dir, "reached.yaml")) as f:
        reached_file = yaml.safe_load(f)
    assert set(reached_file) == set(EMOTIONS)
    best_sad = reached(trials)["sadness"]
    assert reached_file["sadness"]["trial"] == best_sad["index"]
    assert reached_file["sadness"]["score"] == pytest.approx(best_sad["scores"]["sadness"])
    with open(os.path.join(result.run_dir, OUTCOME)) as f:
        outcome = yaml.safe_load(f)
    assert outcome["outcome"] == "done" and outcome["best"] is None
    assert outcome["reached"]["sadness"]["trial"] == best_sad["index"]
    assert "nothing is saved" in outcome["library"]["why"]
    with open(os.path.join(result.run_dir, "summary.md")) as f:
        summary = f.read()
    assert "Babble run" in summary and "| sadness |" in summary
    with open(os.path.join(result.run_dir, RUN)) as f:
        assert yaml.safe_load(f)["mode"] == "babble"


def whole_and_resumed(tmp_path, stop_after, **settings):
    """(trials of a babble run with `settings`, trials of the same run stopped after `stop_after`
    trials and resumed as a resume launch does: the node's settings as given (no mode), the
    run's own kept; the resumed run's directory)."""
    whole_root, part_root = tmp_path / "whole", tmp_path / "part"
    whole_root.mkdir()
    part_root.mkdir()
    whole = run(make_runner(whole_root, **settings), make_runner(whole_root, **settings).prepare())
    runner = make_runner(part_root, **settings)
    seen = []
    stopped = run(runner, runner.prepare(), should_stop=lambda: len(seen) >= stop_after,
                  on_trial=lambda r, s: seen.append(r["index"]))
    assert stopped.outcome == "cancelled"
    resumed = make_runner(part_root, n_trials=settings["n_trials"])
    result = run(resumed, resumed.prepare(resume_dir=stopped.run_dir))
    assert result.outcome == "done" and result.run_dir == stopped.run_dir
    return read_trials(whole.run_dir)[0], read_trials(result.run_dir)[0], result.run_dir


def test_a_resumed_babble_run_continues_its_sequence(tmp_path):
    want, got, _ = whole_and_resumed(tmp_path, 8, mode="babble", n_trials=12)
    assert [t["params"] for t in got] == [t["params"] for t in want]


def test_a_resumed_babble_run_goes_on_searching(tmp_path):
    want, got, run_dir = whole_and_resumed(tmp_path, 11, mode="babble", n_trials=15, babble_space_filling=2)
    assert [t["phase"] for t in want] == ["seed"] * 6 + ["initial"] * 2 + ["model"] * 7
    # the same trials up to the stop, then the search goes on (its optimizers told the earlier trials at once)
    assert [t["phase"] for t in got] == [t["phase"] for t in want]
    assert [t["params"] for t in got[:11]] == [t["params"] for t in want[:11]]
    assert len({tuple(t["params"]) for t in got}) == 15 and all(t["status"] == "ok" for t in got)
    with open(os.path.join(run_dir, RUN)) as f:
        assert yaml.safe_load(f)["babble_space_filling"] == 2


def test_the_babble_runs_search_takes_no_exploiting_steps(tmp_path, monkeypatch):
    from borfeo_ros.run import babble
    made = []

    class Recording(BabbleProposer):
        def __init__(self, space, **kw):
            super().__init__(space, **kw)
            made.extend(self._optimizers.values())

    monkeypatch.setattr(babble, "BabbleProposer", Recording)
    runner = make_runner(tmp_path, mode="babble", n_trials=7, babble_space_filling=1)
    assert run(runner, runner.prepare()).outcome == "done"
    assert len(made) == len(TARGETS)
    for opt in made:
        # the launch's optimizer otherwise: an emotion run keeps its exploiting steps
        assert opt.settings.ucb.kappa_exploit_from == 0 and RunConfig().kappa_exploit_from > 0
        assert opt.settings.ucb.kappa == RunConfig().kappa


# ---- a later emotion run's warm start --------------------------------------------------------------
def test_an_emotion_run_warm_starts_from_a_babble_run(tmp_path):
    babbled = run(make_runner(tmp_path, mode="babble", n_trials=9), make_runner(
        tmp_path, mode="babble", n_trials=9).prepare())
    runner = make_runner(tmp_path, n_trials=9, n_initial=2, confirm_top=0, prior="auto")
    plan = runner.prepare("fear", scorer=SCORER)
    assert len(plan.prior) == 9
    babble_trials, _ = read_trials(babbled.run_dir)
    # each trial valued for fear from its logged scores, as a fear run would have logged it
    assert plan.prior.ys == [pytest.approx(objective_value(logged_scores(t), "fear")) for t in babble_trials]
    result = run(runner, plan)
    with open(os.path.join(result.run_dir, RUN)) as f:
        told = yaml.safe_load(f)["prior_trials"]
    assert told["trials"] == 9
    assert told["runs"] == [{"dir": babbled.run_dir, "used": 9, "mode": "babble"}]
    # after the prototype it films the earlier trial of the highest value for fear (not the fear prototype)
    trials, _ = read_trials(result.run_dir)
    best = max(babble_trials, key=lambda t: objective_value(logged_scores(t), "fear"))
    assert best["seed"] != "prototype_fear"
    assert [t.get("seed") for t in trials[:3]] == ["prototype", "prior_best", None]
    assert trials[1]["params"] == best["params"]
    # once: an earlier best that is a seed already is not filmed twice
    from borfeo_ros.run.prior_runs import PriorTrials
    from borfeo_ros.run.runner import seeds_for
    library, prior = library_at(str(tmp_path)), PriorTrials()
    prior.xs, prior.ys = [SPACE.from_values(library.get("prototype_fear")), best["params"]], [0.9, 0.1]
    assert [label for label, _ in seeds_for(plan.cfg, library, SPACE, prior)] == ["prototype"]
    assert [label for label, _ in seeds_for(plan.cfg, library, SPACE, None)] == ["prototype"]


def test_self_model_finds_a_babble_run(tmp_path):
    from borfeo_ros.run.self_model import collect, run_dirs_under
    babbled = run(make_runner(tmp_path, mode="babble", n_trials=8), make_runner(
        tmp_path, mode="babble", n_trials=8).prepare())
    got = collect(run_dirs_under(str(tmp_path)), ROBOT.sha256, SPACE,
                  {"space": "symmetric", "antagonists": "signed", "face_lock": "auto"})
    assert [r["dir"] for r in got.runs] == [babbled.run_dir] and got.runs[0]["used"] == 8


def test_a_node_that_warm_starts_its_emotion_runs_takes_a_babble_goal(tmp_path):
    runner = make_runner(tmp_path, n_trials=9, prior="auto")
    plan = runner.prepare(mode="babble")
    assert plan.cfg.babble and plan.cfg.prior == "none" and len(plan.prior) == 0
    assert runner.prepare("fear", mode="optimize").cfg.prior == "auto"
    with pytest.raises(RunConfigError, match="no target emotion"):
        runner.prepare("fear", mode="babble")
    with pytest.raises(RunConfigError, match="tells no model"):       # a babble launch that asks for one
        make_runner(tmp_path, mode="babble", prior=str(tmp_path)).prepare()
