"""A run's settings: one definition, validated; a resume keeps the run's word."""
import os
import re

import pytest

from borfeo_ros.run.config import RunConfig, RunConfigError, parameters_doc
from borfeo_ros.run.trial_log import read_run_config

DOCS = os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir, "docs", "parameters.md")


@pytest.mark.parametrize("changes, problem", [
    (dict(n_trials=0), "n_trials must be at least 1"),
    (dict(n_trials=-5), "n_trials must be at least 1"),
    (dict(emotion="joy"), "emotion 'joy' is not one of"),
    (dict(objective="happiest"), "objective must be one of"),
    (dict(settle=float("nan")), "settle must be a finite number"),
    (dict(save="sometimes"), "save must be one of"),
    (dict(human_weight=2.0), "human_weight must be within 0..1"),
    (dict(on_robot_fault="ignore"), "on_robot_fault must be abort or pause"),
    (dict(objective_warp="log"), "objective_warp must be one of auto, none, logit"),
    (dict(kappa_exploit=-0.5), "kappa_exploit must be 0 or more"),
    (dict(kappa_exploit_from=-1), "kappa_exploit_from must be 0 or more"),
    (dict(kappa=-1.0), "kappa must be 0 or more"),
])
def test_a_bad_setting_is_refused_with_its_name(changes, problem):
    with pytest.raises(RunConfigError, match=problem):
        RunConfig(emotion="sadness").with_changes(**changes).validate()


def test_emotion_names_are_matched_in_any_case():
    cfg = RunConfig(emotion="Sadness")
    assert cfg.validate() == [] and cfg.emotion == "sadness"


def test_more_initial_points_than_trials_is_a_warning_that_says_the_model_is_not_used():
    warnings = RunConfig(emotion="fear", n_trials=8, n_initial=10).validate()
    assert len(warnings) == 1 and "the model is never used" in warnings[0]


@pytest.mark.parametrize("n_trials, n_initial, seeds, warned", [
    (6, 2, 1, True),         # the run: prototype, 2 initial, 3 confirm, no model trial
    (7, 2, 1, False),        # one model trial
    (7, 2, 2, True),         # ... taken by a saved earlier best, the second seed
    (100, 7, 2, False),
])
def test_a_budget_that_leaves_the_model_no_trial_says_so(n_trials, n_initial, seeds, warned):
    cfg = RunConfig(emotion="sadness", n_trials=n_trials, n_initial=n_initial)
    assert cfg.confirm_trials() == 3 and cfg.model_trials(seeds) == max(0, n_trials - seeds - n_initial - 3)
    said = [w for w in cfg.budget_warnings(seeds) if "leave none for the model" in w]
    assert bool(said) == warned
    if warned:
        assert "%d seed, %d initial and 3 confirm trials" % (seeds, n_initial) in said[0]
        assert "never used" in said[0] and "does not change the expression library" in said[0]
    assert cfg.validate() == cfg.budget_warnings(1)          # validate counts the prototype


def test_params_are_read_with_their_types_and_bad_ones_named():
    params = {"n_trials": "30", "kappa": 2, "return_to_neutral": "false", "emotion": "fear"}
    cfg = RunConfig.from_params(lambda name, default: params.get(name, default))
    assert (cfg.n_trials, cfg.kappa, cfg.return_to_neutral, cfg.emotion) == (30, 2.0, False, "fear")
    with pytest.raises(RunConfigError, match="n_trials: expected int, got 'many'"):
        RunConfig.from_params(lambda name, default: "many" if name == "n_trials" else default)


def test_a_resume_continues_the_run_as_it_was_planned():
    stored = RunConfig(emotion="sadness", n_trials=30, n_initial=5, seed=3, objective="margin")
    node = RunConfig(move_timeout=4.0)                  # the node's own, operational setting
    cfg = node.resumed(stored, asked=RunConfig())       # nothing asked anew
    assert (cfg.emotion, cfg.n_trials, cfg.n_initial, cfg.seed, cfg.objective) == ("sadness", 30, 5, 3, "margin")
    assert cfg.move_timeout == 4.0


def test_a_resume_that_would_change_the_run_is_an_error_naming_both_values():
    stored = RunConfig(emotion="sadness", n_trials=30)
    with pytest.raises(RunConfigError) as e:
        RunConfig().resumed(stored, asked=RunConfig(emotion="happiness", n_trials=50))
    assert "emotion: the run has 'sadness', this launch asks 'happiness'" in str(e.value)
    assert "n_trials: the run has 30, this launch asks 50" in str(e.value) and "extend_to" in str(e.value)
    cfg = RunConfig().resumed(stored, asked=RunConfig(emotion="Sadness"), extend_to=50)
    assert cfg.n_trials == 50
    with pytest.raises(RunConfigError, match="shorter than the run's 30"):
        RunConfig().resumed(stored, asked=RunConfig(), extend_to=10)


def test_a_run_yaml_from_before_a_setting_existed_takes_the_default():
    cfg = RunConfig.from_stored({"emotion": "fear", "n_trials": 40, "robot": {"name": "nikola"}, "unknown": 1})
    assert cfg.n_trials == 40 and cfg.save == "better"


def test_a_run_yaml_from_before_the_optimizer_settings_resumes_as_it_ran():
    """Settings added later take the value the old run had, not today's default:
    a resumed run must not change its optimizer, objective or best rule."""
    old = RunConfig.from_stored({"emotion": "fear", "n_trials": 40})
    assert (old.gp_prior, old.gp_prior_until, old.confirm_top, old.face_lock, old.objective_warp,
            old.kappa_exploit_from, old.thompson_every) == ("none", 0, 0, "off", "none", 0, 0)
    new = RunConfig()
    assert (new.gp_prior, new.confirm_top, new.face_lock, new.objective_warp, new.kappa_exploit_from) != \
        ("none", 0, "off", "none", 0)
    cfg = RunConfig().resumed(old, asked=RunConfig(emotion="fear"))
    assert (cfg.gp_prior, cfg.confirm_top, cfg.face_lock, cfg.objective_warp, cfg.kappa_exploit_from) == \
        ("none", 0, "off", "none", 0)
    assert cfg.optimizer_options()["kappa_exploit_from"] == 0     # the old run keeps one kappa
    assert cfg.optimizer_options()["thompson_from"] == 0          # ...and GP-UCB on every proposal
    with pytest.raises(RunConfigError, match="confirm_top: the run has 0, this launch asks 5"):
        RunConfig().resumed(old, asked=RunConfig(emotion="fear", confirm_top=5))


def test_a_removed_setting_at_the_optimizers_value_is_ignored_and_another_is_refused_by_name(tmp_path):
    """Every run.yaml written while acquisition, acq_search and local_starts were settings has them:
    at the values the optimizer runs such a run resumes; a run of a removed variant does not."""
    cfg = RunConfig.from_stored({"emotion": "fear", "acquisition": "ucb", "acq_search": "skopt", "local_starts": 0})
    assert cfg.emotion == "fear" and not {"acquisition", "acq_search", "local_starts"} & set(cfg.to_dict())
    (tmp_path / "run.yaml").write_text("emotion: fear\nrobot: {name: nikola}\nacquisition: logei\nlocal_starts: 3\n")
    with pytest.raises(RunConfigError) as e:
        RunConfig().resumed(RunConfig.from_stored(read_run_config(str(tmp_path))), asked=RunConfig(emotion="fear"))
    said = str(e.value)
    assert said.startswith("run.yaml: acquisition 'logei' is a removed setting (LogEI (logei) was measured and not "
                           "kept: docs/benchmarks.md, Tried and rejected")
    assert "local_starts 3 is a removed setting" in said and "the optimizer runs local_starts 0 only" in said
    assert said.endswith("; this run cannot be resumed")
    # as a node parameter: the launch's own values pass, another is refused
    launch = {"acquisition": "ucb", "acq_search": "skopt"}
    assert RunConfig.from_params(lambda name, default: launch.get(name, default)) == RunConfig()
    with pytest.raises(RunConfigError, match="^acq_search 'local' is a removed setting .*acq_search 'skopt' only$"):
        RunConfig.from_params(lambda name, default: "local" if name == "acq_search" else default)
    assert "| `~acquisition` | `ucb` |" in parameters_doc()


@pytest.mark.parametrize("changes, thompson", [
    (dict(), (1, 3)),                                    # from the model's first proposal, every third
    (dict(thompson_every=2), (1, 2)),
    (dict(thompson_every=0), (0, 1)),                    # GP-UCB throughout, the paper's
])
def test_thompson_every_reaches_the_optimizer(changes, thompson):
    options = RunConfig(**changes).optimizer_options()
    assert (options["thompson_from"], options["thompson_every"]) == thompson


def test_a_negative_thompson_every_is_refused():
    with pytest.raises(RunConfigError, match="thompson_every must be 0 or more"):
        RunConfig(emotion="fear", thompson_every=-1).validate()


@pytest.mark.parametrize("changes, warp, warp_range", [
    (dict(), "logit", (0.0, 1.0)),
    (dict(objective="margin"), "logit", (-1.0, 1.0)),
    (dict(objective="human"), "none", (0.0, 1.0)),
    (dict(objective="human_model"), "none", (0.0, 1.0)),
    (dict(objective="human", objective_warp="logit"), "logit", (0.0, 1.0)),
    (dict(objective="blend", human_objective="margin", rate_all_emotions=True, objective_warp="logit"),
     "logit", (-1.0, 1.0)),
    (dict(objective_warp="none"), "none", (0.0, 1.0)),
])
def test_the_scorers_objectives_are_warped_on_their_own_range_and_ratings_are_not(changes, warp, warp_range):
    options = RunConfig(emotion="fear").with_changes(**changes).optimizer_options()
    assert options["objective_warp"] == warp and options["objective_range"] == warp_range


def test_a_budget_too_short_for_a_confirm_phase_has_none_and_says_so():
    assert RunConfig(emotion="fear", n_trials=30, n_initial=10, confirm_top=3).confirm_trials() == 3
    short = RunConfig(emotion="fear", n_trials=3, n_initial=1, confirm_top=3)
    assert short.confirm_trials() == 0
    assert any("no confirm phase" in w for w in short.validate())
    with pytest.raises(RunConfigError, match="confirm_top must be 0 or more"):
        RunConfig(emotion="fear", confirm_top=-1).validate()
    with pytest.raises(RunConfigError, match="face_lock must be one of auto, on, off"):
        RunConfig(emotion="fear", face_lock="always").validate()
    with pytest.raises(RunConfigError, match="gp_prior must be one of"):
        RunConfig(emotion="fear", gp_prior="strong").validate()


@pytest.mark.parametrize("content, problem", [
    ("{{{ not yaml", "not readable YAML"),
    ("", "expected a mapping"),
    ("- a\n- list\n", "expected a mapping of settings, got list"),
    ("n_trials: 30\nrobot: {name: nikola}\n", "not a borfeo run (no emotion)"),
])
def test_a_malformed_run_yaml_is_a_clear_error(tmp_path, content, problem):
    (tmp_path / "run.yaml").write_text(content)
    with pytest.raises(RunConfigError, match=re.escape(problem)):
        read_run_config(str(tmp_path))


def test_any_folder_is_not_a_run(tmp_path):
    with pytest.raises(RunConfigError, match="is not a borfeo run"):
        read_run_config(str(tmp_path))


def test_the_parameter_doc_is_generated_from_the_code():
    with open(DOCS) as f:
        assert f.read() == parameters_doc(), "docs/parameters.md drifted: regenerate it (see its header)"


def test_every_setting_is_documented_and_the_doc_table_parses():
    doc = parameters_doc()
    for name in RunConfig.__dataclass_fields__:
        assert "| `~%s` |" % name in doc
    rows = [line for line in doc.splitlines() if line.startswith("| `~")]
    assert all(line.replace("\\|", "").count("|") in (4, 5) for line in rows)


def test_optimize_launch_defaults_are_the_run_configs():
    """A launch argument named after a setting passes it with the same default (one home for defaults)."""
    import xml.etree.ElementTree as ET
    launch = os.path.join(os.path.dirname(DOCS), os.pardir, "launch", "optimize.launch")
    fields = RunConfig.__dataclass_fields__
    checked = 0
    for arg in ET.parse(launch).getroot().iter("arg"):
        name, default = arg.get("name"), arg.get("default")
        if name in fields and default is not None:
            value = RunConfig.from_params(lambda n, d: default if n == name else d)
            expected = fields[name].default
            got = getattr(value, name)
            assert got == expected or (default == "none" and expected == ""), (name, default, expected)
            checked += 1
    assert checked >= 10


def test_objective_mix_takes_its_emotion_from_the_weights_and_refuses_a_clear_mistake():
    cfg = RunConfig(objective="mix", mix="happiness:0.6,surprise:0.4")
    assert cfg.validate() == [] and cfg.emotion == "happiness" and cfg.warp_used == "logit"
    assert list(cfg.objective_vector) == [0, 0, 0, 0.6, 0, 0.4, 0]
    imitate = RunConfig(objective="imitate", profile="0.1,0,0,0.2,0,0.6,0.1")
    assert imitate.validate() == [] and imitate.emotion == "surprise"
    assert RunConfig(objective="mix", mix="fear:1", emotion="Fear").validate() == []
    for settings, problem in [
            (dict(objective="mix", mix="joy:1"), "mix item 'joy:1': 'joy' is not one of"),
            (dict(objective="mix", mix="happiness:0"), "mix item 'happiness:0': weight must be a positive"),
            (dict(objective="mix", mix="happiness 0.6"), "is not EMOTION:WEIGHT"),
            (dict(objective="mix"), "objective mix needs mix:="),
            (dict(objective="imitate"), "objective imitate needs profile:="),
            (dict(objective="imitate", profile="1,2,3"), "profile needs 7 scores"),
            (dict(mix="happiness:1", emotion="fear"), "mix 'happiness:1' is for objective mix, not target"),
            (dict(objective="blend", profile="1,0,0,0,0,0,0", emotion="fear"), "profile .* is for objective imitate"),
            (dict(objective="mix", mix="happiness:1", emotion="fear"),
             "the run's emotion is the mix's highest-weighted happiness, got emotion 'fear'"),
            (dict(mode="babble", objective="mix", mix="happiness:1"), "objective 'mix' is for an emotion run")]:
        with pytest.raises(RunConfigError, match=problem):
            RunConfig(**settings).validate()


def test_mix_and_profile_are_kept_on_resume_and_an_old_run_yaml_has_neither():
    stored = RunConfig(objective="mix", mix="happiness:0.6,surprise:0.4")
    stored.validate()
    back = RunConfig.from_stored(stored.to_dict())
    assert back.mix == stored.mix and back.emotion == "happiness"
    assert RunConfig().resumed(back, RunConfig()).mix == stored.mix
    with pytest.raises(RunConfigError, match="mix: the run has 'happiness:0.6,surprise:0.4'"):
        RunConfig().resumed(back, RunConfig(objective="mix", mix="happiness:1"))
    old = RunConfig.from_stored({"emotion": "fear"})
    assert old.mix == "" and old.profile == ""


def test_a_mix_or_imitate_run_saves_under_its_own_library_name_with_its_weights():
    mix = RunConfig(objective="mix", mix="surprise:1,happiness:3")
    mix.validate()
    assert mix.library_name == "borfeo_mix_happiness_surprise"
    assert mix.library_objective == "mix happiness:0.75,surprise:0.25"
    imitate = RunConfig(objective="imitate", profile="0,0,0,0.5,0,0.25,0.25")
    imitate.validate()
    assert imitate.library_name == "borfeo_imitate_happiness"
    assert imitate.library_objective == "imitate 0,0,0,0.5,0,0.25,0.25"
    assert RunConfig(objective="mix", mix="fear:1", save_as="mine").library_name == "mine"
    assert RunConfig(emotion="fear").library_name == "" and RunConfig().library_objective == "target"
