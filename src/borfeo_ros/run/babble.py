"""Babbling: a run with no target, the face's poses laid over its space for a self-model.

A babble run (``mode:=babble``) films the six prototypes of the expression
library, then ``babble_space_filling`` points of a scrambled Sobol sequence
over the optimized space, and then searches each of the six emotions in turn:
every trial is what the launch's optimizer for the emotion whose turn it is
asks next, an optimizer told every trial the run filmed, valued for that
emotion. So the run is six emotion runs interleaved, each learning from all
the trials. It goes through the same loop as any run (bridge, lease, arrival
checks, camera check, trial log, resume). Nothing is saved to the expression
library: the point is the trials' seven scores, from which the warm start
(prior) and the self-model recompute any emotion's objective later.
Space-filling points alone leave every emotion but the easiest far below what
a search reaches (docs/benchmarks.md, *Babble once, then short runs*); a
babble_space_filling of n_trials or more gives the whole run to the sequence.

`BabbleProposer` has the optimizer's ask/tell interface, so the loop runs it
as it runs `ExpressionOptimizer`, and is told each filmed trial's seven scores
(`tell_scores`, `restore_trials`). The Sobol sequence depends only on the space
and the seed: `ask` returns the first point of it that was neither told nor
marked failed or hidden, so a resumed run (whose earlier trials the loop tells
first) continues where it stopped, and a point the space's repair maps onto
an earlier one is skipped rather than filmed twice. In the search the emotion
whose turn it is follows from the number of trials done, so a resume goes on
with the same turn; each emotion's optimizer is told the trials filmed since
its last turn when the trial before its turn is told, so its model fit runs
during the move back to neutral (one fit a trial, not six).

What a babble trial logs as its objective is `babble_objective`: the highest
of the six emotions' scores (neutral left out). A trial needs a number to be
ok (trial_record.is_ok), and the console's and the log's "best so far" then
say the strongest expression the face has shown; no later run reads it
(the warm start recomputes each emotion's objective from the scores).
"""

from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.stats import qmc

from ..emotions import EMOTIONS
from .objective import objective_value
from .trial_record import logged_scores

MODE_OPTIMIZE, MODE_BABBLE = "optimize", "babble"
MODES = (MODE_OPTIMIZE, MODE_BABBLE)
# The six emotions a face can be asked for (neutral is where it rests).
TARGETS = tuple(e for e in EMOTIONS if e != "neutral")
PHASE = "initial"            # a babble trial's phase after the seeds: space-filling, as an optimizer's initial
_FIRST_BLOCK = 6             # 2**6 points drawn first; the sequence doubles when used up
# The search's optimizers on top of the launch's settings: no exploiting steps. They are told 30
# trials before the search's first ask, so the launch's exploiting step (kappa 0.5 on every other
# ask from 30 observations on) would refine half of the search where an emotion run refines late;
# exploring throughout raised the babble's best happiness on the simulated Nikola to 0.454 from
# 0.435, medians of 20 seeds (docs/benchmarks.md, Babble once, then short runs).
SEARCH_OPTIONS = {"kappa_exploit_from": 0}


def babble_objective(scores: Sequence[float]) -> float:
    """A babble trial's logged objective: the highest of the six emotions' scores (EMOTIONS order)."""
    scores = np.asarray(scores, dtype=float)
    if scores.shape != (len(EMOTIONS),):
        raise ValueError("expected %d scores, got shape %s" % (len(EMOTIONS), scores.shape))
    return float(max(scores[EMOTIONS.index(e)] for e in TARGETS))


def strongest_emotion(scores) -> str:
    """The emotion of the six whose score is highest ({emotion: score} or EMOTIONS order)."""
    if isinstance(scores, dict):
        scores = [scores.get(e, 0.0) for e in EMOTIONS]
    return max(TARGETS, key=lambda e: float(scores[EMOTIONS.index(e)]))


def prototype_seeds(library) -> List[Tuple[str, list]]:
    """[(label, values)] a babble run films first: the six prototypes of the expression library,
    labelled as an emotion run labels its own ("prototype_<emotion>")."""
    return [("prototype_" + e, library.get("prototype_" + e)) for e in TARGETS]


def reached(trials) -> dict:
    """{emotion: the ok trial with its highest score} over `trials`, for each of the seven (absent: no ok trial)."""
    out = {}
    for t in trials:
        if t.get("status") != "ok" or not isinstance(t.get("scores"), dict):
            continue
        for e in EMOTIONS:
            v = t["scores"].get(e)
            if isinstance(v, (int, float)) and (e not in out or v > out[e]["scores"][e]):
                out[e] = t
    return out


class BabbleProposer:
    """The babble run's proposer over `space`, with the optimizer's interface.

    The first `search_after` trials done (the loop's seeds, the prototypes, included)
    come from a seeded scrambled Sobol sequence over the space's integer bounds, every
    later one from the search: `make_optimizer()` makes one optimizer per emotion (the
    launch's ExpressionOptimizer with SEARCH_OPTIONS), each told every filmed trial valued for its emotion
    (objective target), asked in turn (None: the whole run space-filling).

    `ask()` -> (point, phase); `tell_scores` and `restore_trials` give a trial's seven
    scores; `tell`, `tell_many`, `mark_failed` and `mark_face_hidden` record the point as
    done; `warm_start` ignores earlier runs (a babble run films its own); `posterior_mean`
    is None (a babble run has no confirm phase)."""

    turns = TARGETS             # the emotions the search takes in turn, in this order

    def __init__(self, space, seed=0, search_after=None, make_optimizer=None):
        if search_after is not None and make_optimizer is None:
            raise ValueError("a babble run that searches needs make_optimizer")
        self.space = space
        self.seed = int(seed)
        self.search_after = None if search_after is None else int(search_after)
        self._lo = np.array([lo for lo, _ in space.bounds], dtype=float)
        self._span = np.array([hi - lo + 1 for lo, hi in space.bounds], dtype=float)
        self._points = np.empty((0, space.n_dims))
        self._cursor = 0            # sequence points before this one are done
        self._done = set()          # points told, failed or hidden (repaired integers)
        self._optimizers = {e: make_optimizer() for e in TARGETS} if search_after is not None else {}
        # per emotion what its optimizer has not been told yet, in order: (point, scores or None: hid the face)
        self._untold = {e: [] for e in self._optimizers}
        self._draw(_FIRST_BLOCK)

    def _draw(self, m):
        """The first 2**m points of the sequence (a fresh engine of the same seed: the same prefix)."""
        engine = qmc.Sobol(d=self.space.n_dims, scramble=True, seed=self.seed)
        self._points = engine.random_base2(m)

    def point(self, k) -> List[int]:
        """The k-th point of the sequence, as integers within the bounds, repaired by the space."""
        while k >= len(self._points):
            self._draw(int(np.log2(len(self._points))) + 1)
        raw = np.minimum(np.floor(self._lo + self._points[k] * self._span), self._lo + self._span - 1)
        return [int(v) for v in self.space.repaired([int(v) for v in raw])]

    @property
    def n_told(self):
        """Points recorded so far (told, failed or hidden)."""
        return len(self._done)

    def searching(self) -> Optional[str]:
        """The emotion the next trial searches for, None while the run fills the space."""
        if self.search_after is None or self.n_told < self.search_after:
            return None
        return self.turns[(self.n_told - self.search_after) % len(self.turns)]

    def ask(self):
        """The next point and its phase: what the optimizer of the emotion in turn asks (once told
        the trials since its last turn), else the first point of the sequence not yet done."""
        emotion = self.searching()
        if emotion is not None:
            self._catch_up(emotion)
            if self._optimizers[emotion].n_told:
                return self._optimizers[emotion].ask()
        while True:                 # filling the space (or nothing filmed to search from yet)
            p = self.point(self._cursor)
            if tuple(p) not in self._done:
                return p, PHASE
            self._cursor += 1

    def _catch_up(self, emotion):
        """Tell the emotion's optimizer the trials filmed since its last turn, in order."""
        opt, xs, ys = self._optimizers[emotion], [], []
        for x, scores in self._untold[emotion]:
            if scores is not None:
                xs.append(x)
                ys.append(objective_value(scores, emotion))
            else:                        # a face-hiding pose is told as the worst value so far: after those
                opt.tell_many(xs, ys)
                xs, ys = [], []
                opt.mark_face_hidden(x)
        opt.tell_many(xs, ys)
        self._untold[emotion] = []

    def _record(self, x):
        self._done.add(tuple(int(v) for v in x))

    def _fit_next(self):
        """Tell the optimizer whose turn is next what it has not seen: its model fit runs now, during
        the loop's move back to neutral, not when the next pose is asked for."""
        emotion = self.searching()
        if emotion is not None:
            self._catch_up(emotion)

    def _add(self, x, scores):
        scores = [float(v) for v in scores]
        if len(scores) != len(EMOTIONS):
            raise ValueError("expected %d scores, got %d" % (len(EMOTIONS), len(scores)))
        self._record(x)
        for untold in self._untold.values():
            untold.append(([int(v) for v in x], scores))

    def tell_scores(self, x, scores):
        """A point was filmed and scored (seven scores, EMOTIONS order)."""
        self._add(x, scores)
        self._fit_next()

    def restore_trials(self, trials):
        """A resume: the earlier ok trials' logged scores (the loop then tells and marks them all;
        the optimizer in turn is told them once, at the first ask)."""
        for t in trials:
            scores = logged_scores(t) if t.get("status") == "ok" else None
            if scores is not None:
                self._add(t["params"], scores)

    def tell(self, x, objective):
        """A point was filmed (its scores unknown here: not searched from)."""
        self._record(x)
        self._fit_next()

    def tell_many(self, xs, objectives):
        """Points were filmed (a resume tells the earlier trials here, after restore_trials)."""
        for x in xs:
            self._record(x)

    def warm_start(self, xs, objectives, hidden=()):
        """Earlier runs' trials: a babble run films its own whatever they were."""

    def mark_failed(self, x):
        """A point that failed is not asked again (as the optimizer does)."""
        self._record(x)
        for opt in self._optimizers.values():
            opt.mark_failed(x)
        self._fit_next()

    def mark_face_hidden(self, x):
        """A point that hid the face: done too, and each emotion's worst value when next told."""
        self._record(x)
        for untold in self._untold.values():
            untold.append(([int(v) for v in x], None))
        self._fit_next()

    def posterior_mean(self, points):
        """No model of one objective: None."""
        return None


def reached_record(trials) -> dict:
    """reached.yaml's and outcome.yaml's mapping: per emotion the highest score a babble run's
    trials reached and where ({score, trial, phase[, seed], values, image}); absent: no ok trial."""
    out = {}
    for e, t in reached(trials).items():
        entry = {"score": float(t["scores"][e]), "trial": int(t["index"]), "phase": t.get("phase")}
        if t.get("seed"):
            entry["seed"] = t["seed"]
        entry.update(values=[int(v) for v in t.get("values") or []], image=t.get("image"))
        out[e] = entry
    return out


def summary_text(trials, reached_by, elapsed, scorer, feedback=True) -> str:
    """A babble run's summary.md: trials and failures, how arrival was checked, the scorer and
    per emotion the highest score reached and its trial."""
    ok = sum(1 for t in trials if t.get("status") == "ok")
    lines = ["# Babble run summary", "",
             "- trials: %d (%d failed)" % (len(trials), len(trials) - ok),
             "- arrival: " + ("measured (controller feedback)" if feedback
                              else "OPEN LOOP: poses were sent, not verified"),
             "- scorer: %s" % scorer,
             "- time: %.1f s (%.2f s per trial)" % (elapsed, elapsed / max(1, len(trials))),
             "- no target: nothing was saved to the expression library; the trials' seven scores are for "
             "the warm start (prior) and self_model", "",
             "| emotion | highest score | trial | phase |", "|---|---:|---:|---|"]
    for e in EMOTIONS:
        r = reached_by.get(e)
        if r is None:
            lines.append("| %s | - | - | - |" % e)
        else:
            lines.append("| %s | %.3f | %d | %s%s |" % (e, r["score"], r["trial"], r["phase"],
                                                      " (%s)" % r["seed"] if r.get("seed") else ""))
    return "\n".join(lines) + "\n"
