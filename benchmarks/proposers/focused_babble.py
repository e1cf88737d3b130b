"""A babble run whose search takes turns among some of the six emotions only.

The launch's babble (run/babble.py) searches the six emotions in a round, so each gets a
sixth of the searched trials. A lab that will ask the face for a few emotions could have
the babble search those alone: each then gets more of the run, and the others are learned
only from the prototypes, the Sobol points and the trials searched for the rest
(docs/benchmarks.md, *Babble once, then short runs*).
"""

from borfeo_ros.run.babble import TARGETS, BabbleProposer


class FocusedBabble(BabbleProposer):
    """BabbleProposer whose search takes `emotions` in turn (in the order given)."""

    def __init__(self, *args, emotions=TARGETS, **kwargs):
        emotions = tuple(emotions)
        unknown = [e for e in emotions if e not in TARGETS]
        if not emotions or unknown or len(set(emotions)) != len(emotions):
            raise ValueError("emotions: distinct ones of %s, got %s" % (", ".join(TARGETS), ", ".join(emotions)))
        super().__init__(*args, **kwargs)
        self.turns = emotions
