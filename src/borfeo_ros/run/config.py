"""A run's settings: one definition, with types, defaults, a line of doc each,
and validation. The optimizer node builds it from its ROS parameters, a goal
overrides some fields, and a resumed run takes it back from run.yaml.

A setting marked `kept` is part of what the run *is* (its emotion, space,
objective, budget): a resume continues with the stored value, and a value
given anew that disagrees is an error naming both (`extend_to` lengthens a
run on purpose). The others say how the node behaves (timeouts, retries) and
may change between sessions of one run.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional

from ..emotions import EMOTIONS
from .babble import MODE_BABBLE, MODES, TARGETS
from .objective import (
    MODEL_OBJECTIVES,
    OBJECTIVES,
    PREFERENCE_OBJECTIVES,
    RATED_OBJECTIVES,
    RECOMPUTABLE,
    VECTOR_OBJECTIVES,
    objective_range,
    parse_mix,
    parse_profile,
    vector_emotion,
)
from .objective_warp import WARPS
from .optimizer_settings import GP_PRIORS

# The optimizer's defaults (docs/benchmarks.md, "What the launch runs" and "Tried and rejected", says why these).
GP_PRIOR_DEFAULT = "dim_scaled"
GP_NOISE_LOC_DEFAULT = -1.0
GP_PRIOR_UNTIL_DEFAULT = 40
CONFIRM_TOP_DEFAULT = 3
OBJECTIVE_WARP_DEFAULT = "auto"
KAPPA_EXPLOIT_DEFAULT = 0.5
KAPPA_EXPLOIT_FROM_DEFAULT = 30
N_INITIAL_DEFAULT = 7
THOMPSON_EVERY_DEFAULT = 3
# The warm start (docs/running.md): its values besides run directories, and how many earlier trials it tells.
PRIOR_AUTO = "auto"
PRIOR_NONE = "none"
# How a run starts from the earlier trials (prior): told to its GP, or a self-model of them as the GP's prior mean.
WARM_STARTS = ("told", "prior_mean")
WARM_START_DEFAULT = "prior_mean"
PRIOR_MAX_TRIALS_DEFAULT = 300
PRIOR_CHECK_AFTER_DEFAULT = 5


class RunConfigError(ValueError):
    """A setting is invalid, or a resume disagrees with the stored run."""


_NOT_GIVEN = object()


def _setting(default, doc, kept=False, before=_NOT_GIVEN):
    """A field of RunConfig. ``before``: for a kept setting added after runs
    were made, the value that reproduces what a run.yaml without it did (a
    resumed old run keeps its behaviour, not today's default)."""
    meta = {"doc": doc, "kept": kept}
    if before is not _NOT_GIVEN:
        meta["before"] = before
    return field(default=default, metadata=meta)


OBJECTIVE_NAMES = OBJECTIVES + VECTOR_OBJECTIVES + RATED_OBJECTIVES + MODEL_OBJECTIVES + PREFERENCE_OBJECTIVES
# objective preference: how the earlier trial a new one is compared with is chosen (preference.PARTNER_METHODS).
PREFERENCE_PARTNERS = ("eubo", "incumbent")
SAVE_RULES = ("better", "always", "never")
FACE_LOCK_RULES = ("auto", "on", "off")
# Settings a run.yaml may still have, removed from the optimizer: the value it runs,
# and what became of the others (benchmarks/proposers/ runs the variants kept there).
REMOVED_SETTINGS = {
    "acquisition": ("ucb", "LogEI (logei) was measured and not kept: docs/benchmarks.md, Tried and "
                           "rejected; the benchmarks run it as borfeo:acq_func=LogEI"),
    "acq_search": ("skopt", "the local search (local) was measured and not kept: docs/benchmarks.md, Tried and "
                            "rejected; the benchmarks run it as borfeo:acq_search=local"),
    "local_starts": (0, "local refinement was measured and not kept: docs/benchmarks.md, Tried and "
                        "rejected; its code is gone"),
}


@dataclass
class RunConfig:
    """A run's settings: each field's type, default, doc line and whether a resume keeps it."""

    mode: str = _setting("optimize", "optimize (a run for one emotion) | babble (no emotion: the six prototypes, "
                                     "then babble_space_filling Sobol points over the space, then each of the six "
                                     "emotions searched in turn by the launch's optimizer told every trial; every "
                                     "trial keeps its seven scores for the warm start (prior) and self_model, "
                                     "nothing is saved to the expression library; docs/self_model.md)", kept=True,
                         before="optimize")
    babble_space_filling: int = _setting(24, "mode babble: Sobol trials after the prototypes before the search "
                                             "(the launch's optimizer of each emotion in turn, told every trial); "
                                             "n_trials or more: the whole run space-filling",
                                         kept=True, before=1_000_000)
    emotion: str = _setting("", "the emotion to optimize (anger, disgust, fear, happiness, sadness, surprise, "
                                "neutral; any case)", kept=True)
    n_trials: int = _setting(100, "trials in the run, the initial ones included (the paper: 100)", kept=True)
    n_initial: int = _setting(N_INITIAL_DEFAULT, "space-filling trials before the GP guides the search (the "
                                                 "paper: 10; docs/benchmarks.md)", kept=True)
    seed: int = _setting(0, "the optimizer's random seed", kept=True)
    space: str = _setting("symmetric", "parameter space of the robot file (symmetric: the paper's)", kept=True)
    antagonists: str = _setting("signed", "antagonist pairs as one signed axis (signed) or the weaker one "
                                          "zeroed (dominant)", kept=True)
    kappa: float = _setting(1.96, "GP-UCB exploration weight", kept=True)
    kappa_exploit: float = _setting(KAPPA_EXPLOIT_DEFAULT, "GP-UCB's kappa for every other proposal from "
                                    "kappa_exploit_from observations on (a refining step between exploring "
                                    "ones)", kept=True)
    kappa_exploit_from: int = _setting(KAPPA_EXPLOIT_FROM_DEFAULT, "observations after which every other "
                                       "proposal takes kappa_exploit (0: kappa throughout, the paper's)",
                                       kept=True, before=0)
    thompson_every: int = _setting(THOMPSON_EVERY_DEFAULT, "every k-th exploring proposal, "
                                   "from the model's first on, is a Thompson draw of the GP (over random "
                                   "points and copies of the best ones) instead of GP-UCB's maximum; the "
                                   "exploiting ones stay GP-UCB (docs/benchmarks.md; 0: GP-UCB "
                                   "throughout, the paper's)", kept=True, before=0)
    gp_restarts: int = _setting(0, "extra starts of the GP kernel fit", kept=True)
    initial_point_generator: str = _setting("lhs", "how the initial points are drawn (skopt's names)", kept=True)
    gp_prior: str = _setting(GP_PRIOR_DEFAULT, "none (maximum likelihood) | dim_scaled (MAP with length-scale and "
                                               "noise priors, Hvarfner et al. 2024)", kept=True, before="none")
    gp_noise_loc: float = _setting(GP_NOISE_LOC_DEFAULT, "gp_prior dim_scaled: centre of the log-normal prior on "
                                                         "the noise variance (standardized targets)", kept=True)
    gp_prior_until: int = _setting(GP_PRIOR_UNTIL_DEFAULT, "gp_prior dim_scaled: from this many observations on, "
                                                           "maximum likelihood (0: the prior throughout)",
                                   kept=True, before=0)
    objective_warp: str = _setting(OBJECTIVE_WARP_DEFAULT, "the scale the GP models the objective on: logit "
                                   "(of its 0..1 or -1..1 range; docs/benchmarks.md) | none (the objective "
                                   "itself, the paper's) | auto (logit for the scorer's objectives, none for "
                                   "people's ratings)", kept=True, before="none")
    confirm_top: int = _setting(CONFIRM_TOP_DEFAULT, "the last trials of the budget re-film this many best "
                                                     "candidates by posterior mean; the best re-filmed is the "
                                                     "run's best (0: the best observed trial)",
                                kept=True, before=0)
    prior: str = _setting(PRIOR_AUTO, "warm start: auto (every run under the runs root of this robot file, "
                                      "space, scorer and face lock, of any emotion: each trial valued for this "
                                      "run from its scores; a cold start when there is none) | none | run "
                                      "directories (comma separated); see warm_start",
                          kept=True, before=PRIOR_NONE)
    warm_start: str = _setting(WARM_START_DEFAULT, "how a run starts from the earlier trials (prior): prior_mean "
                                                   "(a self-model of their seven scores is the GP's prior mean, "
                                                   "the GP told the run's own trials; docs/self_model.md) | told "
                                                   "(told to the GP first); the rated objectives are always told",
                               kept=True, before="told")
    prior_max_trials: int = _setting(PRIOR_MAX_TRIALS_DEFAULT, "the most earlier trials told to the model: the "
                                     "best half for this run's objective, the rest spread over the space "
                                     "(prior_runs.subsample; 0: all of them)", kept=True, before=0)
    prior_check_after: int = _setting(PRIOR_CHECK_AFTER_DEFAULT, "after this many of the run's own trials, "
                                      "their objectives are tested against what the earlier trials "
                                      "predicted; a face that changed drops the earlier trials (0: never "
                                      "tested)", kept=True, before=0)
    face_lock: str = _setting("auto", "lock the face box found at neutral for the run: on | off | auto (on when "
                                      "the robot file says the head does not move)", kept=True, before="off")
    objective: str = _setting("target", "target | normalized | margin | mix (a weighted blend of emotions, see "
                                        "mix) | imitate (a seven-score profile, see profile) | human | blend "
                                        "(people's ratings with the machine score) | human_model | preference (people "
                                        "choose between the new face and an earlier one) | preference_blend "
                                        "(that with the machine score)", kept=True)
    mix: str = _setting("", "objective mix: EMOTION:WEIGHT,... (e.g. happiness:0.6,surprise:0.4; positive "
                            "weights, scaled to sum to 1); the objective is the weighted sum of the scores, "
                            "the run's emotion the highest-weighted one", kept=True, before="")
    profile: str = _setting("", "objective imitate: the seven scores to imitate, comma separated in the order "
                                "anger,disgust,fear,happiness,sadness,surprise,neutral (a person's photo as "
                                "the run's scorer scores it); the objective is 1 - the total variation "
                                "distance to it, the run's emotion its highest score", kept=True, before="")
    photo: str = _setting("", "objective imitate: a person's photo (PNG, JPEG) whose seven scores, as the run's "
                              "scorer scores it before anything moves, are the profile (not with profile); "
                              "run.yaml keeps the photo and its profile, a resume the stored profile",
                          kept=True, before="")
    human_objective: str = _setting("target", "objective human/blend: target | normalized | margin of the "
                                              "ratings", kept=True)
    human_weight: float = _setting(0.5, "objective blend: weight of the mean rating", kept=True)
    preference_partner: str = _setting("eubo", "objective preference/preference_blend: the earlier trial a new "
                                               "one is compared with: eubo (the one of the highest expected "
                                               "utility of the better of the two) | incumbent (the best so far)",
                                       kept=True)
    preference_weight: float = _setting(0.5, "objective preference_blend: w in (1 - w) * machine score + w * "
                                             "Phi(utility)", kept=True)
    min_raters: int = _setting(1, "objective human/blend/preference/preference_blend: raters per trial (or "
                                  "per pair)", kept=True)
    rating_timeout: float = _setting(0.0, "objective human/blend/preference/preference_blend: s to wait for "
                                          "ratings or choices (0: wait)")
    rate_all_emotions: bool = _setting(False, "objective human/blend: rate all seven emotions", kept=True)
    human_model: str = _setting("", "objective human_model: the model file of fit_human_model", kept=True)
    settle: float = _setting(0.5, "s to wait after the face arrives, before scoring", kept=True)
    n_frames: int = _setting(3, "camera frames averaged per score", kept=True)
    return_to_neutral: bool = _setting(True, "back to neutral after every trial (the paper's)", kept=True)
    seed_with_prototype: bool = _setting(True, "the first trial is the emotion's prototype", kept=True)
    seed_with_best: bool = _setting(True, "the next are the saved best of earlier runs and, with a warm start, "
                                          "the earlier trial of the highest value for this run, if any",
                                    kept=True)
    top_k: int = _setting(5, "dissimilar best expressions saved at the end")
    min_distance: float = _setting(60.0, "actuator-space distance between two saved expressions")
    save: str = _setting("better", "the expression library: better (a finished run whose best the model "
                                   "proposed, or the earlier trials' best (seed prior_best), the confirm phase "
                                   "re-filmed, and that beats the saved one) | "
                                   "always (any run's best) | never; a seed trial (the prototype, an earlier "
                                   "best) among the runners-up is not saved again")
    save_as: str = _setting("", "save the best under this name instead of borfeo_<emotion>")
    score_retries: int = _setting(2, "scoring attempts after the first when no face is found")
    score_timeout: float = _setting(10.0, "s to wait for the scorer")
    move_timeout: float = _setting(10.0, "s to wait for the face to arrive")
    robot_retries: int = _setting(2, "retries when the robot does not answer")
    robot_retry_wait: float = _setting(2.0, "s between those retries")
    max_consecutive_failures: int = _setting(3, "failed trials in a row (camera, scorer, robot) that end "
                                                "the run")
    max_consecutive_hidden_faces: int = _setting(10, "poses in a row that hide the face and end the run")
    on_robot_fault: str = _setting("abort", "a controller error or a bypass of the gate: abort | pause "
                                            "(until /borfeo/clear_fault)")
    lease_ttl: float = _setting(5.0, "s the run's hold on the face lives without renewal")
    preflight_timeout: float = _setting(5.0, "s each check before the first trial may take")

    # ---- checks -------------------------------------------------------------
    def validate(self, n_prior=0):
        """Raise RunConfigError for a bad value; return warnings (strings), the budget's for a run
        that starts from `n_prior` earlier trials."""
        problems, warnings = [], []
        if self.mode not in MODES:
            problems.append("mode must be one of %s, got %r" % (", ".join(MODES), self.mode))
        elif self.babble:
            if self.emotion:
                problems.append("mode babble has no target emotion, got emotion %r (leave it out)" % self.emotion)
            if self.prior_source == "dirs":
                problems.append("mode babble tells no model: prior %r is for an emotion run" % self.prior)
            if self.objective in RATED_OBJECTIVES + MODEL_OBJECTIVES + VECTOR_OBJECTIVES + PREFERENCE_OBJECTIVES:
                problems.append("mode babble logs the scorer's seven scores; objective %r is for an emotion run"
                                % self.objective)
        if self.emotion:
            if self.emotion.lower() not in EMOTIONS:
                problems.append("emotion %r is not one of %s" % (self.emotion, ", ".join(EMOTIONS)))
            else:
                self.emotion = self.emotion.lower()
        problems += self._vector_problems()
        for name in ("n_trials", "n_frames", "min_raters"):
            if getattr(self, name) < 1:
                problems.append("%s must be at least 1, got %r" % (name, getattr(self, name)))
        for name in ("n_initial", "score_retries", "robot_retries", "gp_restarts", "top_k", "gp_prior_until",
                     "confirm_top", "kappa_exploit_from", "thompson_every", "prior_max_trials",
                     "prior_check_after", "babble_space_filling"):
            if getattr(self, name) < 0:
                problems.append("%s must be 0 or more, got %r" % (name, getattr(self, name)))
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not math.isfinite(v):
                problems.append("%s must be a finite number, got %r" % (f.name, v))
        for name in ("kappa", "kappa_exploit", "settle", "score_timeout", "move_timeout", "robot_retry_wait",
                     "rating_timeout", "lease_ttl", "preflight_timeout", "min_distance"):
            if getattr(self, name) < 0:
                problems.append("%s must be 0 or more, got %r" % (name, getattr(self, name)))
        if self.objective not in OBJECTIVE_NAMES:
            problems.append("objective must be one of %s, got %r" % (", ".join(OBJECTIVE_NAMES), self.objective))
        if self.save not in SAVE_RULES:
            problems.append("save must be one of %s, got %r" % (", ".join(SAVE_RULES), self.save))
        if self.face_lock not in FACE_LOCK_RULES:
            problems.append("face_lock must be one of %s, got %r" % (", ".join(FACE_LOCK_RULES), self.face_lock))
        if self.warm_start not in WARM_STARTS:
            problems.append("warm_start must be one of %s, got %r" % (", ".join(WARM_STARTS), self.warm_start))
        if self.gp_prior not in GP_PRIORS:
            problems.append("gp_prior must be one of %s, got %r" % (", ".join(GP_PRIORS), self.gp_prior))
        if self.objective_warp not in ("auto",) + WARPS:
            problems.append("objective_warp must be one of auto, %s, got %r" % (", ".join(WARPS), self.objective_warp))
        if self.on_robot_fault not in ("abort", "pause"):
            problems.append("on_robot_fault must be abort or pause, got %r" % (self.on_robot_fault,))
        if not 0.0 <= self.preference_weight <= 1.0:
            problems.append("preference_weight must be within 0..1, got %r" % (self.preference_weight,))
        if self.preference_partner not in PREFERENCE_PARTNERS:
            problems.append("preference_partner must be one of %s, got %r" % (", ".join(PREFERENCE_PARTNERS),
                                                                              self.preference_partner))
        if not 0.0 <= self.human_weight <= 1.0:
            problems.append("human_weight must be within 0..1, got %r" % (self.human_weight,))
        if problems:
            raise RunConfigError("; ".join(problems))
        return warnings + self.budget_warnings(self.planned_seeds, n_prior)

    def _vector_problems(self):
        """objective mix/imitate: its target parses (the run's emotion is then the vector's);
        mix or profile without its objective is refused too."""
        problems = []
        for name, kind in (("mix", "mix"), ("profile", "imitate"), ("photo", "imitate")):
            if getattr(self, name) and self.objective != kind:
                problems.append("%s %r is for objective %s, not %s" % (name, getattr(self, name), kind,
                                                                      self.objective))
        if self.objective not in VECTOR_OBJECTIVES or self.babble:
            return problems
        name = "mix" if self.objective == "mix" else "profile"
        if name == "profile" and self.photo and not self.profile:
            return problems         # the photo's scores, once the scorer has scored it (Runner.prepare)
        if not getattr(self, name):
            return problems + ["objective %s needs %s:=%s" % (
                self.objective, name, "EMOTION:WEIGHT,... (e.g. happiness:0.6,surprise:0.4)"
                if name == "mix" else "seven scores (anger,...,neutral), or photo:=FILE")]
        try:
            own = vector_emotion(self.objective_vector)
        except ValueError as e:
            return problems + [str(e)]
        if self.emotion and self.emotion.lower() != own:
            problems.append("objective %s: the run's emotion is the %s's %s %s, got emotion %r (leave it out)"
                            % (self.objective, name, "highest-weighted" if name == "mix" else "highest-scoring",
                               own, self.emotion))
        else:
            self.emotion = own
        return problems

    @property
    def objective_vector(self):
        """objective mix: its seven weights (summing to 1); imitate: the profile; else None.
        ValueError when it does not parse."""
        if self.objective == "mix":
            return parse_mix(self.mix)
        if self.objective == "imitate":
            return parse_profile(self.profile)
        return None

    @property
    def library_name(self):
        """The expression library's entry for the run's best: save_as, else '' (borfeo_<emotion>);
        a mix or imitate run's is its own (borfeo_mix_happiness_surprise, borfeo_imitate_<emotion>),
        so it neither replaces nor seeds the runs of one emotion."""
        if self.save_as or self.objective not in VECTOR_OBJECTIVES:
            return self.save_as
        if self.objective == "mix":
            weights = self.objective_vector
            return "borfeo_mix_" + "_".join(e for e, w in zip(EMOTIONS, weights) if w > 0)
        return "borfeo_imitate_" + self.emotion

    @property
    def library_objective(self):
        """The objective an entry of the library records, and `save:=better` compares: a mix's
        or a profile's with its weights or scores (another mix is not comparable)."""
        if self.objective == "mix":
            return "mix " + ",".join("%s:%.4g" % (e, w) for e, w in zip(EMOTIONS, self.objective_vector) if w > 0)
        if self.objective == "imitate":
            return "imitate " + ",".join("%.4g" % v for v in self.objective_vector)
        return self.objective

    @property
    def prior_source(self):
        """Where the warm start's trials come from: none, auto (the runs root) or dirs (named runs).
        A babble run tells no model, so its auto is none."""
        value = (self.prior or "").strip()
        if value in ("", PRIOR_NONE) or (self.babble and value == PRIOR_AUTO):
            return PRIOR_NONE
        return PRIOR_AUTO if value == PRIOR_AUTO else "dirs"

    @property
    def babble(self):
        """A babble run (mode babble): no emotion, no model, nothing saved."""
        return self.mode == MODE_BABBLE

    @property
    def planned_seeds(self):
        """The seed trials known from the settings: the prototype (a saved earlier best,
        the other seed, is known only when the run opens its library); a babble run's six prototypes."""
        if self.babble:
            return len(TARGETS) if self.seed_with_prototype else 0
        return int(self.seed_with_prototype and self.emotion not in ("", "neutral"))

    @property
    def warm_start_used(self) -> str:
        """How the run starts from earlier trials: ~warm_start, but told where the objective is not
        computed from the seven scores (people's ratings: no self-model of them)."""
        return self.warm_start if self.objective in RECOMPUTABLE else "told"

    def initial_trials(self, n_prior=0):
        """The space-filling trials the run films: n_initial from a cold start. `n_prior` earlier trials
        told count against them; with their self-model as the prior mean there are none (the model
        guides from the first trial after the seeds)."""
        if not n_prior:
            return self.n_initial
        return 0 if self.warm_start_used == "prior_mean" else max(0, self.n_initial - n_prior)

    def confirm_trials(self, n_prior=0):
        """The confirm phase's length: confirm_top, or 0 when the budget would leave no model-guided
        trial before it (a short test run), with `n_prior` earlier trials to start from. A preference
        run's best is the preference model's incumbent, refitted to every answer: it has none."""
        if self.babble or self.objective in PREFERENCE_OBJECTIVES:
            return 0
        k = max(0, self.confirm_top)
        return k if self.n_trials - k > self.initial_trials(n_prior) else 0

    def model_trials(self, n_seeds, n_prior=0):
        """The trials the model proposes: the budget less the seeds, the initial and the confirm trials."""
        return max(0, self.n_trials - n_seeds - self.initial_trials(n_prior) - self.confirm_trials(n_prior))

    def budget_warnings(self, n_seeds, n_prior=0):
        """What a budget this short gives up, with `n_seeds` seed trials first and `n_prior` earlier
        trials to start from."""
        warnings = []
        if self.babble or self.objective in PREFERENCE_OBJECTIVES:
            return warnings                # no GP phases (a preference run has neither n_initial nor confirm)
        initial, confirm = self.initial_trials(n_prior), self.confirm_trials(n_prior)
        if self.confirm_top and not confirm and initial < self.n_trials:
            warnings.append("confirm_top %d: no confirm phase, %d trials leave none for the model after the %d "
                            "initial ones" % (self.confirm_top, self.n_trials, initial))
        if initial >= self.n_trials:
            warnings.append("n_initial %d >= n_trials %d: every trial is a space-filling one, the model is "
                            "never used (a random search)" % (initial, self.n_trials))
        elif not self.model_trials(n_seeds, n_prior):
            warnings.append("n_trials %d: %d seed, %d initial and %d confirm trials leave none for the model, "
                            "which is never used (a random search%s); the run does not change the expression "
                            "library unless save is always"
                            % (self.n_trials, n_seeds, initial, confirm,
                               ", whose confirm phase re-films space-filling trials" if confirm else ""))
        return warnings

    def optimizer_options(self):
        """ExpressionOptimizer's options for this run (besides space, seed and seeds),
        flat names of optimizer_settings.py's groups."""
        return dict(n_initial=self.n_initial, initial_point_generator=self.initial_point_generator,
                    kappa=self.kappa, kappa_exploit=self.kappa_exploit, kappa_exploit_from=self.kappa_exploit_from,
                    # thompson_from 1: from the model's first proposal (ThompsonDraws.draws_at)
                    thompson_from=1 if self.thompson_every else 0, thompson_every=max(1, self.thompson_every),
                    gp_restarts=self.gp_restarts, gp_prior=self.gp_prior, gp_noise_loc=self.gp_noise_loc,
                    gp_prior_until=self.gp_prior_until, objective_warp=self.warp_used,
                    objective_range=objective_range(self.objective, self.human_objective))

    @property
    def warp_used(self):
        """objective_warp with auto resolved: logit for the scorer's objectives (what
        the warp was measured on), none for people's ratings (a rating scale's end
        is not a probability near 0) and models of them."""
        if self.objective_warp != "auto":
            return self.objective_warp
        return "logit" if self.objective in OBJECTIVES + VECTOR_OBJECTIVES else "none"

    # ---- building -------------------------------------------------------------
    @classmethod
    def from_params(cls, get):
        """From `get(name, default)` (the node's ~params); values are coerced to the field's type.
        A removed setting given another value than the one the optimizer runs is refused."""
        _refuse_removed({name: get(name, kept) for name, (kept, _) in REMOVED_SETTINGS.items()})
        values = {}
        for f in dataclasses.fields(cls):
            values[f.name] = _coerce(f, get(f.name, f.default))
        return cls(**values)

    @classmethod
    def from_stored(cls, stored):
        """From a run.yaml mapping: its settings, the defaults for keys it predates;
        a removed setting (REMOVED_SETTINGS) that ran something else is refused, naming it."""
        if not isinstance(stored, dict):
            raise RunConfigError("run.yaml: expected a mapping of settings, got %s" % type(stored).__name__)
        _refuse_removed(stored, "run.yaml: ", "; this run cannot be resumed")
        known = {f.name: f for f in dataclasses.fields(cls)}
        values = {name: f.metadata["before"] for name, f in known.items() if "before" in f.metadata}
        if "prior" not in stored and stored.get("prior_runs"):
            values["prior"] = stored["prior_runs"]      # the warm start's earlier name
        values.update({name: _coerce(f, stored[name]) for name, f in known.items() if name in stored})
        return cls(**values)

    def to_dict(self):
        """The settings as a plain mapping (what run.yaml stores)."""
        return dataclasses.asdict(self)

    def with_changes(self, **changes):
        """A copy with the given fields (None: not given) replaced and coerced."""
        known = {f.name: f for f in dataclasses.fields(self)}
        given = {k: _coerce(known[k], v) for k, v in changes.items() if v is not None}
        return dataclasses.replace(self, **given)

    def resumed(self, stored, asked, extend_to=0):
        """The settings of a resumed run: `stored`'s kept settings, the node's
        others; a kept setting `asked` anew (differing from the default) that
        disagrees with the stored run is an error naming both."""
        conflicts = []
        defaults = RunConfig()
        for f in dataclasses.fields(self):
            if not f.metadata.get("kept"):
                continue
            mine, theirs = getattr(asked, f.name), getattr(stored, f.name)
            if f.name == "emotion" and mine:
                mine = mine.lower()
            given = mine != getattr(defaults, f.name)
            if given and mine != theirs and not (f.name == "n_trials" and extend_to):
                conflicts.append("%s: the run has %r, this launch asks %r" % (f.name, theirs, mine))
        if conflicts:
            raise RunConfigError("resume would change the run: %s (resume keeps a run's settings; "
                                 "extend_to:=N lengthens it)" % "; ".join(conflicts))
        out = dataclasses.replace(self, **{f.name: getattr(stored, f.name) for f in dataclasses.fields(self)
                                          if f.metadata.get("kept")})
        if extend_to:
            if extend_to < stored.n_trials:
                raise RunConfigError("extend_to %d is shorter than the run's %d trials" % (extend_to, stored.n_trials))
            out.n_trials = int(extend_to)
        return out


def _refuse_removed(values, where="", consequence=""):
    """RunConfigError naming each removed setting that `values` gives another value
    than the one the optimizer runs (the value itself is accepted and ignored)."""
    problems = []
    for name, (kept, why) in REMOVED_SETTINGS.items():
        value = values.get(name, kept)
        if value is None or str(value) == str(kept):
            continue
        problems.append("%s %r is a removed setting (%s); the optimizer runs %s %r only"
                        % (name, value, why, name, kept))
    if problems:
        raise RunConfigError(where + "; ".join(problems) + consequence)


def _coerce(f, value):
    kind = type(f.default)
    if value is None:
        return f.default
    try:
        if kind is bool:
            if isinstance(value, str):
                if value.lower() in ("true", "1", "yes"):
                    return True
                if value.lower() in ("false", "0", "no"):
                    return False
                raise ValueError(value)
            return bool(value)
        if kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return int(value)
        if kind is float:
            return float(value)
        return str(value)
    except (TypeError, ValueError):
        raise RunConfigError("%s: expected %s, got %r" % (f.name, kind.__name__, value)) from None


def nonempty(text: Optional[str]) -> str:
    """'' for the launch files' 'none' placeholder (an empty arg default shows as required)."""
    return "" if text in (None, "", "none") else str(text)


# The optimizer node's parameters that are not a run's settings.
NODE_PARAMS = (
    ("resume", "", "a run directory under the runs root to continue with its own settings"),
    ("extend_to", 0, "with resume: lengthen the run to this many trials"),
    ("allow_resume_outside_runs_root", False, "let resume take a run directory elsewhere"),
    ("report", True, "write the run's HTML report into its directory when it ends"),
    ("robot_file", "config/nikola.yaml", "the robot description"),
    ("runs_root", "~/borfeo_runs", "where runs and the expression library live (also /borfeo/runs_root)"),
)


def _cell(text):
    return str(text).replace("|", "\\|")


def parameter_table():
    """The Markdown tables of every parameter (docs/parameters.md is generated from them)."""
    rows = ["| parameter | default | kept on resume | what it is |", "|---|---|---|---|"]
    for f in dataclasses.fields(RunConfig):
        default = f.default if f.default != "" else '""'
        rows.append("| `~%s` | `%s` | %s | %s |" % (f.name, default, "yes" if f.metadata["kept"] else "",
                                                     _cell(f.metadata["doc"])))
    rows += ["", "| node parameter | default | what it is |", "|---|---|---|"]
    rows += ["| `~%s` | `%s` | %s |" % (name, default if default != "" else '""', _cell(doc))
             for name, default, doc in NODE_PARAMS]
    rows += ["", "| removed setting | the value the optimizer runs | what became of the others |", "|---|---|---|"]
    rows += ["| `~%s` | `%s` | %s |" % (name, kept, _cell(why)) for name, (kept, why) in REMOVED_SETTINGS.items()]
    return "\n".join(rows) + "\n"


PARAMETERS_DOC_HEADER = """# optimizer_node parameters

Generated from `src/borfeo_ros/run/config.py` (`RunConfig`, the one definition of a run's
settings); `test/unit/run/test_run_config.py` fails when this file and the code drift apart.
Regenerate with `.venv/bin/python -m borfeo_ros.run.config > docs/parameters.md`.

A setting *kept on resume* is part of what a run is: `resume:=DIR` continues with the value
in the run's `run.yaml`, and a value given anew that differs from it (and from the default)
is an error naming both; `extend_to:=N` lengthens a run. The others may change between
sessions of one run. Every setting is also a field of a goal's run where the goal has it
(`mode`, `emotion`, `n_trials`, `n_initial`, `seed`, `resume_dir`, `extend_to`, and `objective`
with its `mix` and `profile`: a goal that names an objective replaces the node's with them).

A *removed setting* selected an optimizer that was measured and not kept. Given the value
the optimizer runs (as every earlier run.yaml has it) it is accepted and ignored; another
value, as a parameter or in the run.yaml of a run to resume, is refused with its name.

"""


def parameters_doc():
    """docs/parameters.md's text."""
    return PARAMETERS_DOC_HEADER + parameter_table()


if __name__ == "__main__":
    print(parameters_doc(), end="")
