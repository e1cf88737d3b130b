"""The expression library changes only when a run earns it, keeps what it
replaced, and can be listed and restored."""
import os
import stat

import pytest

from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.library_cli import main as expressions_cli
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.run.results import best_record, library_decision, save_to_library
from borfeo_ros.run.trial_log import RunLog
from helpers import EXPRESSIONS, NIKOLA

ROBOT = load_robot(NIKOLA)


def pose(jaw):
    p = list(ROBOT.neutral)
    p[31] = jaw
    return p


def record(best, runners=(), emotion="sadness"):
    """A best.yaml a run earned: the model proposed the pose (trial 3), the confirm phase re-filmed it (trial 7)."""
    top = [{"index": 7, "values": pose(100), "objective": best, "phase": "model"}]
    top += [{"index": 10 + k, "values": pose(150 + 20 * k), "objective": v, "phase": "model"}
            for k, v in enumerate(runners)]
    return {"emotion": emotion, "index": 7, "values": top[0]["values"], "objective": best, "top_k": top,
            "rule": {"rule": "confirmed", "confirm_top": 3, "refilmed_mean": best, "refilmed_trials": 1},
            "origin": {"index": 3, "phase": "model"}, "model_trials": 4}


@pytest.fixture
def lib(tmp_path):
    return ExpressionLibrary(ROBOT, EXPRESSIONS, str(tmp_path / "expressions.yaml"))


def test_a_first_finished_run_saves_its_top_set(lib):
    ok, why = library_decision(lib, record(0.65, [0.6, 0.5]), "done", scorer="minixception 1")
    assert ok and "no borfeo_sadness saved yet" in why
    names = save_to_library(lib, record(0.65, [0.6, 0.5]), "/runs/sadness_1", "minixception 1")
    assert names == ["borfeo_sadness", "borfeo_sadness_2", "borfeo_sadness_3"]
    entry = lib.entry("borfeo_sadness")
    assert entry["run_dir"] == "/runs/sadness_1" and entry["trial"] == 7 and entry["scorer"] == "minixception 1"
    assert entry["objective"] == 0.65 and entry["objective_kind"] == "target" and "saved" in entry


@pytest.mark.parametrize("outcome, best, scorer, objective, rule, expect", [
    ("done", 0.61, "minixception 1", "target", "better", "at least as good"),      # a smoke run does not replace
    ("cancelled", 0.99, "minixception 1", "target", "better", "did not finish"),
    ("failed", 0.99, "minixception 1", "target", "better", "did not finish"),
    ("done", 0.99, "pyfeat 2.1", "target", "better", "not comparable"),
    ("done", 0.99, "minixception 1", "margin", "better", "not comparable"),
    ("done", 0.99, "minixception 1", "target", "never", "never"),
])
def test_the_library_keeps_its_entry_unless_a_run_earns_it(lib, outcome, best, scorer, objective, rule, expect):
    save_to_library(lib, record(0.654, [0.6]), "/runs/long", "minixception 1")
    ok, why = library_decision(lib, record(best), outcome, rule, scorer, objective)
    assert not ok and expect in why


def trials_of(phases, best_at, confirm_at=None):
    """A finished run's trials by phase; the best observed at `best_at`, re-filmed by the confirm phase
    at `confirm_at` (that index's pose is `best_at`'s)."""
    trials = []
    for i, phase in enumerate(phases):
        params = [best_at if i == confirm_at else i]
        trials.append({"index": i, "phase": phase, "params": params, "values": pose(100 + 3 * params[0]),
                       "objective": 0.9 if params == [best_at] else 0.1 + 0.01 * i, "status": "ok",
                       "scores": {}, "seed": "prototype" if i == 0 else None})
    return trials


def earned(trials, confirm_at):
    rule = {"rule": "confirmed", "confirm_top": 3, "refilmed_mean": 0.9, "refilmed_trials": 1}
    return best_record(trials, "sadness", top_k=3, min_distance=1.0, chosen=(trials[confirm_at], rule))


@pytest.mark.parametrize("phases, best_at, confirm_at, expect", [
    # the 4-trial run: the model never guided, its best was saved as borfeo_sadness
    (["seed", "initial", "initial", "initial"], 2, None, "the model proposed none of the run's trials"),
    # a 6-trial run with 2 initial ones: 3 confirm trials re-filmed space-filling ones
    (["seed", "initial", "initial", "confirm", "confirm", "confirm"], 1, 3, "the model proposed none"),
    # the prototype, confirmed as the best
    (["seed", "initial", "model", "model", "confirm"], 0, 4, "trial 0's pose, the prototype seed, not one the "
                                                            "model proposed"),
    (["seed", "initial", "model", "model", "confirm"], 1, 4, "trial 1's pose, a space-filling trial"),
    # confirm_top 0: the best observed trial was never re-filmed
    (["seed", "initial", "model", "model", "model"], 3, None, "not confirmed by re-filming"),
])
def test_only_a_best_the_model_proposed_and_the_confirm_phase_refilmed_is_saved(lib, phases, best_at, confirm_at,
                                                                                  expect):
    trials = trials_of(phases, best_at, confirm_at)
    if confirm_at is None:
        best = best_record(trials, "sadness", top_k=3, min_distance=1.0)
    else:
        best = earned(trials, confirm_at)
    ok, why = library_decision(lib, best, "done", "better", "m 1")
    assert not ok and expect in why and "save:=always saves it" in why
    assert library_decision(lib, best, "done", "always", "m 1")[0]


def test_the_earlier_trials_best_refilmed_and_confirmed_is_saved_as_the_runs_own(lib):
    # a run after a babble: the prototype, the babble's best for sadness (seed prior_best), the model's trials
    trials = trials_of(["seed", "seed", "model", "model", "confirm"], 1, 4)
    trials[1]["seed"] = "prior_best"
    best = earned(trials, 4)
    assert best["origin"] == {"index": 1, "phase": "seed", "seed": "prior_best"}
    ok, why = library_decision(lib, best, "done", "better", "m 1")
    assert ok and "no borfeo_sadness saved yet" in why
    trials[1]["seed"] = "earlier_best"            # the saved entry's own pose earns nothing new
    ok, why = library_decision(lib, earned(trials, 4), "done", "better", "m 1")
    assert not ok and "the earlier_best seed, not one the model proposed" in why


def test_a_model_best_is_saved_without_the_prototype_among_its_runners_up(lib):
    trials = trials_of(["seed", "initial", "model", "model", "confirm"], 3, 4)
    trials[0]["objective"] = 0.8                  # the prototype is the second best trial
    best = earned(trials, 4)
    assert best["origin"] == {"index": 3, "phase": "model"} and best["model_trials"] == 2
    assert [t["phase"] for t in best["top_k"]] == ["model", "seed", "model"]
    ok, why = library_decision(lib, best, "done", "better", "m 1")
    assert ok, why
    names = save_to_library(lib, best, "/runs/sadness_2", "m 1")
    assert names == ["borfeo_sadness", "borfeo_sadness_2"]
    assert lib.entry("borfeo_sadness")["trial"] == 4 and lib.entry("borfeo_sadness_2")["trial"] == 2


def test_always_saves_and_a_better_run_replaces_the_whole_group(lib):
    save_to_library(lib, record(0.654, [0.6, 0.5, 0.4, 0.3]), "/runs/long", "m 1")
    ok, _ = library_decision(lib, record(0.7, [0.2]), "done", "better", "m 1")
    assert ok
    save_to_library(lib, record(0.7, [0.2]), "/runs/new", "m 1")
    names = sorted(n for n in lib.entries() if n.startswith("borfeo_sadness"))
    assert names == ["borfeo_sadness", "borfeo_sadness_2"]          # _3.._5 of the old run are gone too
    assert {lib.entry(n)["run_dir"] for n in names} == {"/runs/new"}
    replaced = lib.history()
    assert {h["name"] for h in replaced} == {"borfeo_sadness", "borfeo_sadness_%d" % 2, "borfeo_sadness_3",
                                             "borfeo_sadness_4", "borfeo_sadness_5"}
    assert all(h["by"] == "/runs/new" for h in replaced)
    assert library_decision(lib, record(0.1), "cancelled", "always", "m 1")[0]


def test_a_replaced_entry_can_be_restored_from_the_command_line(lib, tmp_path, capsys):
    save_to_library(lib, record(0.654), "/runs/long", "m 1")
    save_to_library(lib, record(0.7), "/runs/new", "m 1")
    root = str(tmp_path)
    assert expressions_cli(["--runs-root", root, "--robot", NIKOLA, "list"]) == 0
    listing = capsys.readouterr().out
    assert "/runs/new" in listing and "replaced" in listing and "/runs/long" in listing
    assert expressions_cli(["--runs-root", root, "--robot", NIKOLA, "restore", "borfeo_sadness"]) == 0
    again = ExpressionLibrary(ROBOT, EXPRESSIONS, lib.saved_file)
    assert again.entry("borfeo_sadness")["run_dir"] == "/runs/long" and again.get("sadness") == pose(100)
    assert expressions_cli(["--runs-root", root, "--robot", NIKOLA, "restore", "borfeo_fear"]) == 2


@pytest.mark.parametrize("before", [True, False])
def test_the_cli_takes_the_runs_root_anywhere_and_says_where_names_come_from(lib, tmp_path, capsys, before):
    save_to_library(lib, record(0.7), "/runs/new", "m 1")
    where = ["--runs-root", str(tmp_path), "--robot", NIKOLA]
    assert expressions_cli(where + ["list"] if before else ["list"] + where) == 0
    listing = capsys.readouterr().out
    assert listing.splitlines()[0] == "runs root: %s (from --runs-root)" % tmp_path
    assert ("sadness    -> borfeo_sadness: a saved best in %s, from run /runs/new (trial 7)" % lib.saved_file
            in listing)
    assert "fear       -> prototype_fear: the robot's named poses in %s" % EXPRESSIONS in listing
    assert expressions_cli(["show", "sadness"] + where) == 0
    shown = capsys.readouterr().out
    assert "sadness resolves to borfeo_sadness: a saved best in %s, from run /runs/new" % lib.saved_file in shown
    assert "1 of 35 axes away from neutral" in shown and "100 (neutral" in shown
    assert expressions_cli(["show", "AU12"] + where) == 0
    assert "AU12 resolves to AU12: the robot's named poses in %s" % EXPRESSIONS in capsys.readouterr().out
    assert expressions_cli(["show", "nope"] + where) == 2
    assert "unknown expression 'nope'" in capsys.readouterr().err


def test_the_cli_reads_the_graphs_runs_root_else_the_default_and_says_which(lib, tmp_path, capsys):
    save_to_library(lib, record(0.7), "/runs/graph", "m 1")
    graph = lambda: (str(tmp_path), "the ROS param /borfeo/runs_root of the master at http://m:11311")  # noqa: E731
    assert expressions_cli(["list", "--robot", NIKOLA], graph_runs_root=graph) == 0
    listing = capsys.readouterr().out
    assert listing.startswith("runs root: %s (the ROS param /borfeo/runs_root of the master at http://m:11311)"
                              % tmp_path)
    assert "/runs/graph" in listing
    elsewhere = str(tmp_path / "given")
    assert expressions_cli(["list", "--robot", NIKOLA, "--runs-root", elsewhere], graph_runs_root=graph) == 0
    assert capsys.readouterr().out.startswith("runs root: %s (from --runs-root)" % elsewhere)
    no_master = lambda: (None, "no ROS master answered at http://m:11311 within 1 s")  # noqa: E731
    assert expressions_cli(["show", "fear", "--robot", NIKOLA], graph_runs_root=no_master) == 0
    assert capsys.readouterr().out.startswith("runs root: %s (the default: no ROS master answered at "
                                              "http://m:11311 within 1 s)" % os.path.expanduser("~/borfeo_runs"))


def test_shared_files_get_the_users_umask_not_0600(lib, tmp_path):
    old = os.umask(0o002)
    try:
        save_to_library(lib, record(0.6), "/runs/x", "m 1")
        log = RunLog.open_new(str(tmp_path), "fear", {"emotion": "fear"})
        log.write_text("summary.md", "hi\n")
    finally:
        os.umask(old)
    for path in (lib.saved_file, os.path.join(log.run_dir, "run.yaml"), os.path.join(log.run_dir, "summary.md")):
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o664, path
