"""A babble run whose search gives the turn to the emotion whose model hopes to gain most.

Measured and not kept (docs/benchmarks.md, *Babble once, then short runs*): the launch's
babble (run/babble.py) searches the six emotions in a fixed round. Here the turn goes to
the emotion whose optimizer, at its last ask, put GP-UCB (mu + kappa * sigma on the scale
it is told) furthest above the best value it had been told (`ucb_gain`), so an emotion
still climbing would get more trials than one at its ceiling or out of reach. Each has a
turn first, and one at least once in MAX_WAIT + 1 trials. On 10 seeds of Nikola and of
the twin it was level with the round (64 against 61 of the 90 seed-targets within the
goal); it lost a target on each face and won one. On the unit tests' face of six narrow
peaks (3 dimensions, 70 trials) it found less than the round on 4 of 6 seeds, 6.7 against
9.5 summed over the seeds and emotions above what 70 Sobol points find: an optimizer that
has not seen its peak hopes for little. The gains are not logged, so a resumed run would
not replay its turns either.
"""

import numpy as np

from borfeo_ros.run.babble import TARGETS, BabbleProposer

# An emotion's turn comes at least once in this many trials and one, however little its model hopes to gain.
MAX_WAIT = 2 * len(TARGETS)


def ucb_gain(optimizer, point):
    """How far GP-UCB at `point` lies above the best value `optimizer` (an ExpressionOptimizer)
    was told, on the scale it is told (None before its model exists)."""
    model, sk = optimizer.model, optimizer._opt
    if model is None or not sk.yi:
        return None
    mu, sd = model.predict(sk.space.transform([[int(v) for v in point]]), return_std=True)
    # skopt is told the objective negated: the best is the lowest, UCB is mu - kappa * sd
    return float(min(sk.yi) - (mu[0] - optimizer.settings.ucb.kappa * sd[0]))


class GainTurnsBabble(BabbleProposer):
    """BabbleProposer with the turns led by the emotions' hoped-for gains (`gain_of(optimizer,
    point)`: ucb_gain)."""

    def __init__(self, *args, gain_of=ucb_gain, **kwargs):
        super().__init__(*args, **kwargs)
        self.gain_of = gain_of
        self._gain = {e: np.inf for e in TARGETS}       # unknown: first, in TARGETS order
        self._asked_at = {e: None for e in TARGETS}
        self._turn = (None, None)                       # (n_told, the emotion whose turn it is then)

    def searching(self):
        if self.search_after is None or self.n_told < self.search_after:
            return None
        if self._turn[0] != self.n_told:
            self._turn = (self.n_told, self._next_turn())
        return self._turn[1]

    def _next_turn(self):
        """The emotion that has waited longest once one has waited more than MAX_WAIT trials since
        its last ask, else the one that hoped to gain most at its last ask (max keeps the first of equals)."""
        waited = [e for e in TARGETS if self._asked_at[e] is not None and self.n_told - self._asked_at[e] > MAX_WAIT]
        if waited:
            return min(waited, key=lambda e: self._asked_at[e])
        return max(TARGETS, key=lambda e: self._gain[e])

    def ask(self):
        emotion = self.searching()
        point, phase = super().ask()
        opt = self._optimizers.get(emotion)
        if opt is not None and opt.n_told:          # the emotion's optimizer asked it, not the sequence
            gain = self.gain_of(opt, point)
            self._gain[emotion] = np.inf if gain is None else gain
            self._asked_at[emotion] = self.n_told
        return point, phase
