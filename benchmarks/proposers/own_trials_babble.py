"""A babble run whose emotions' optimizers are told only the trials searched for them.

The launch's babble (run/babble.py) tells each emotion's optimizer every trial the run
filmed, valued for that emotion. Here each is told the prototypes, the Sobol points and
the trials its own turns asked, not those searched for the other emotions: a test of
whether the many trials at the other emotions' peaks, where it scores near zero, slow
its search (docs/benchmarks.md, *Babble once, then short runs*). The later runs' warm
start is told every trial either way.
"""

from borfeo_ros.run.babble import BabbleProposer


class OwnTrialsBabble(BabbleProposer):
    """BabbleProposer whose optimizers are told the space-filling trials and their own."""

    def _add(self, x, scores):
        searched_for = self.searching()         # the turn this trial was asked in (None: filling the space)
        super()._add(x, scores)
        if searched_for is not None:            # the others do not hear of it
            for emotion, untold in self._untold.items():
                if emotion != searched_for:
                    untold.pop()
