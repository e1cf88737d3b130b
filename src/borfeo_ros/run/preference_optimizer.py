"""The loop's optimizer for objective preference and preference_blend: people's choices, not scores.

Each trial the robot really made enters a probit preference GP
(preference.PreferenceGP) with the answers to the one comparison it was
shown in: the new face beside one earlier trial. What it does, in order:

* **partner** (`partner_for`): the earlier told trial the new one is compared
  with: EUBO's choice (the one maximizing the expected utility of the better
  of the two; the default) or the incumbent (``preference_partner``). The
  first trial of a run has no earlier one: it is told with no comparison (its
  utility is the prior's, 0) and enters the answers when the second trial is
  compared with it;
* **tell** (`tell_comparisons`): the trial's pose and answers are added and
  the model refitted; the trial's objective is its posterior mean utility
  then (preference), or the blend below;
* **ask**: the seeds come first (the loop's); then the next pose is chosen
  among `candidate_poses` (uniform, and Gaussian steps about the incumbent),
  by EUBO against the incumbent (`PreferenceGP.next_pose`, the choice of
  benchmarks/preference_acquisition.py); before the first comparison, the
  candidate the model is least sure of (space filling);
* **the end** (`incumbent`): the compared trial of highest posterior mean
  utility over all comparisons, refitted.

**preference_blend** mixes the machine's score in (HAPI, arXiv 2503.17046):
value = (1 - w) * machine + w * Phi(utility), with w = ``preference_weight``
and machine the target emotion's score. The utility is in units of the
preference GP's prior spread (amplitude 1, mean 0), so Phi(utility), the
standard normal CDF, puts it on the machine score's 0..1 scale: the fraction
of the prior's faces it beats, 0.5 for a face of average appeal. The next
pose maximizes the same blend of a candidate's Phi(EUBO) and the machine
score a GP of the told trials' machine scores predicts there (gp_prior's MAP
GP); the incumbent is the compared trial of highest blend.

Failed trials are not told (their pose is not proposed again). Resume
(`restore_trials`) rebuilds the model from the trials' logged comparisons.
No ROS; numpy and scipy (and scikit-learn for the blend's machine GP).
"""

from typing import Dict, List, Optional, Sequence

import numpy as np
from scipy.special import ndtr

from ..emotions import EMOTIONS, emotion_index
from .objective import PREFERENCE, PREFERENCE_BLEND, PREFERENCE_OBJECTIVES
from .preference import PARTNER_METHODS, Comparison, PreferenceGP, candidate_poses, in_unit_box

# What the candidate set is made of: uniform poses, and steps about the incumbent (preference.py's benchmark).
N_RANDOM = 300
N_LOCAL = 300


def utility_unit(utility: float) -> float:
    """A utility (the prior's units) on 0..1: Phi(utility), the fraction of the prior's faces it beats."""
    return float(ndtr(float(utility)))


def blend_value(machine: float, utility: float, weight: float) -> float:
    """preference_blend's value: (1 - weight) * machine + weight * Phi(utility)."""
    return (1.0 - float(weight)) * float(machine) + float(weight) * utility_unit(utility)


class PreferenceProposer:
    """Proposes poses and values trials from people's pairwise choices (module docstring).

    `space` is the run's ParameterSpace, `emotion` the target (the blend's
    machine score), `objective` preference or preference_blend, `partner`
    eubo or incumbent, `weight` the blend's w."""

    def __init__(self, space, emotion: str, objective: str = PREFERENCE, partner: str = "eubo",
                 weight: float = 0.5, seed: int = 0, n_random: int = N_RANDOM, n_local: int = N_LOCAL):
        if objective not in PREFERENCE_OBJECTIVES:
            raise ValueError("objective must be one of %s, got %r" % (", ".join(PREFERENCE_OBJECTIVES), objective))
        if partner not in PARTNER_METHODS:
            raise ValueError("preference_partner must be one of %s, got %r" % (", ".join(PARTNER_METHODS), partner))
        if not 0.0 <= float(weight) <= 1.0:
            raise ValueError("preference_weight must be within 0..1, got %r" % (weight,))
        self.space = space
        self.emotion_i = emotion_index(emotion)
        self.objective = objective
        self.partner = partner
        self.weight = float(weight) if objective == PREFERENCE_BLEND else 1.0
        self.seed = seed
        self.n_random, self.n_local = int(n_random), int(n_local)
        self._rng = np.random.default_rng(seed)
        self.trials: List[int] = []            # told trials' indices, in the model's pose order
        self.poses: List[List[int]] = []
        self.machine: List[float] = []         # their target emotion's machine score
        self.comparisons: List[dict] = []      # every answer told: {trial, other, rater, choice, time}
        self._avoid = set()
        self.model: Optional[PreferenceGP] = None
        self._machine_gp = None

    # ---- the model --------------------------------------------------------------------
    def _refit(self):
        if not self.poses:
            self.model = None
            return
        at = {t: k for k, t in enumerate(self.trials)}
        comps = [Comparison(at[c["trial"]], at[c["other"]], c["choice"], c.get("rater", ""))
                 for c in self.comparisons]
        self.model = PreferenceGP(self.space).fit(self.poses, comps)
        if self.objective == PREFERENCE_BLEND and len(self.poses) >= 2:
            from .gp_prior import make_map_gp
            self._machine_gp = make_map_gp(self.space.n_dims, seed=self.seed).fit(
                self._normalized(self.poses), np.asarray(self.machine, dtype=float))

    def _normalized(self, poses):
        return in_unit_box(poses, self.space.bounds)

    def _add(self, index, params, answers, scores):
        known = set(self.trials)
        for a in answers:
            if a["other"] not in known:
                raise ValueError("trial %d was compared with trial %d, which was not told" % (index, a["other"]))
        self.trials.append(int(index))
        self.poses.append([int(v) for v in params])
        self.machine.append(float(np.asarray(scores, dtype=float)[self.emotion_i]))
        self.comparisons.extend(dict(a) for a in answers)

    def tell_comparisons(self, index: int, params: Sequence[int], answers: Sequence[dict], scores) -> dict:
        """Tell trial `index` (its pose, the answers to its comparison, its seven machine scores) and
        refit; returns {"objective": its value, "preference": its part of the trial's record}."""
        self._add(index, params, answers, scores)
        self._refit()
        return {"objective": self.value_of(index), "preference": self.record_of(index)}

    def utility_of(self, index: int) -> float:
        """The posterior mean utility of told trial `index` (0, the prior's, before any trial)."""
        return float(self.model.utility_[self.trials.index(index)]) if self.model is not None else 0.0

    def value_of(self, index: int) -> float:
        """The objective of told trial `index`: its utility (preference) or the blend."""
        u = self.utility_of(index)
        if self.objective == PREFERENCE:
            return u
        return blend_value(self.machine[self.trials.index(index)], u, self.weight)

    def record_of(self, index: int) -> dict:
        """What a trial's record keeps of the model when it was told: its utility, the answers and poses
        the fit had, and the blend's parts."""
        part = {"utility": self.utility_of(index), "n_comparisons": len(self.comparisons),
                "n_trials": len(self.trials)}
        if self.objective == PREFERENCE_BLEND:
            part.update(machine=self.machine[self.trials.index(index)], weight=self.weight)
        return part

    def utilities(self) -> Dict[int, float]:
        """{told trial index: posterior mean utility} of the current fit."""
        return {t: self.utility_of(t) for t in self.trials}

    def compared(self) -> List[int]:
        """The told trials that some answer is about."""
        seen = {c["trial"] for c in self.comparisons} | {c["other"] for c in self.comparisons}
        return [t for t in self.trials if t in seen]

    def incumbent(self) -> Optional[dict]:
        """The run's best by people's choices: the compared trial of the highest posterior mean utility
        (preference_blend: of the highest blend), by the fit to every answer (tell_comparisons and
        restore_trials refit as they add answers, so the model is current); None before any answer."""
        compared = self.compared()
        if not compared:
            return None
        best = max(compared, key=lambda t: (self.value_of(t), -t))
        own = sum(1 for c in self.comparisons if best in (c["trial"], c["other"]))
        return {"trial": best, "objective": self.value_of(best), "utility": self.utility_of(best),
                "n_comparisons": len(self.comparisons), "trial_comparisons": own}

    # ---- choosing ---------------------------------------------------------------------
    def partner_for(self, params: Sequence[int]) -> Optional[int]:
        """The told trial a new pose is compared with (eubo or incumbent); None when there is none
        (the run's first trial, or only copies of this pose)."""
        if self.model is None:
            return None
        try:
            k = self.model.choose_partner([int(v) for v in params], self.partner)
        except ValueError:
            return None
        return self.trials[k]

    def ask(self):
        """The next pose (repaired by the space's rules) and its phase: initial before any answer, else model."""
        around = [] if self.model is None or not self.comparisons else [self.poses[self.model.incumbent()]]
        exclude = [tuple(p) for p in self.poses] + list(self._avoid)
        cands = candidate_poses(self.space, self._rng, self.n_random, around, self.n_local, exclude=exclude)
        if len(cands) == 0:
            raise RuntimeError("the space has no unseen points left")
        if self.model is None:
            return [int(v) for v in cands[0]], "initial"
        phase = "model" if self.comparisons else "initial"
        if self.objective == PREFERENCE_BLEND and self.comparisons and self._machine_gp is not None:
            eubo = self.model.eubo(self.poses[self.model.incumbent()], cands)
            machine = self._machine_gp.predict(self._normalized(cands))
            k = int(np.argmax((1 - self.weight) * machine + self.weight * ndtr(eubo)))
        else:
            k = self.model.next_pose(cands, "eubo")
        return [int(v) for v in cands[k]], phase

    # ---- what the loop tells ----------------------------------------------------------
    def tell(self, params, objective):
        """A trial the loop tells: already in the model (tell_comparisons valued it)."""

    def tell_many(self, xs, objectives):
        """Earlier trials the loop tells on resume: restore_trials rebuilt them from their comparisons."""

    def mark_failed(self, params):
        """A failed trial: not in the model, and not proposed again."""
        self._avoid.add(tuple(int(v) for v in params))

    mark_face_hidden = mark_failed

    def posterior_mean(self, points):
        """The model's mean utility (preference) or blend at each point; None before the model exists."""
        if self.model is None:
            return None
        u = self.model.predict(np.asarray(points, dtype=float))[0]
        if self.objective == PREFERENCE:
            return [float(v) for v in u]
        machine = (self._machine_gp.predict(self._normalized(points)) if self._machine_gp is not None
                   else np.full(len(u), float(np.mean(self.machine))))
        return [blend_value(m, v, self.weight) for m, v in zip(machine, u)]

    def restore_trials(self, trials: Sequence[dict]) -> None:
        """Rebuild the model from a run's logged trials (resume): every ok trial with the comparisons it
        logged, in their order (the loop marks the failed ones)."""
        for t in trials:
            if t.get("status") == "ok":
                scores = [t["scores"][e] for e in EMOTIONS]
                self._add(t["index"], t["params"], t.get("comparisons") or [], scores)
        self._refit()


def answers_of(trials: Sequence[dict]) -> List[dict]:
    """Every answer the run's told trials logged, in order (what a model of the run is fitted to)."""
    return [c for t in trials if t.get("status") == "ok" for c in t.get("comparisons") or []]


__all__ = ["PreferenceProposer", "answers_of", "blend_value", "utility_unit"]
