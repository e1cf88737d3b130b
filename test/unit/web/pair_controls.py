"""The optimizer's side of pairwise answers, for the console's tests: `PairControls` hands
answers to a real ComparisonCollector (the one optimizer_node offers as
borfeo/submit_comparison), records every call, and tells the console's state what the
collector says (as borfeo/comparison_request would), unless told not to."""

from borfeo_ros.run.comparisons_collector import ComparisonCollector
from borfeo_web.console import Controls


class PairControls(Controls):
    def __init__(self, state, clock=None):
        self.state = state
        self.publish = True         # False: the state is not told (a page that has not heard yet)
        self.calls = []             # every (trial, other, rater, choice) handed on
        self.counted = []           # those that were counted
        kwargs = {} if clock is None else {"clock": clock}
        self.collector = ComparisonCollector(on_change=self._on_change, **kwargs)

    def _on_change(self, snapshot):
        if self.publish:
            self.state.set_comparison(snapshot)

    def open(self, trial, other, emotion="sadness", min_raters=1, timeout_s=None):
        """Ask about (trial, other) from now on, as the run does once a new trial is scored
        (a pair still open is closed first, as a run that moved on would have)."""
        self.collector.cancel()
        self.collector.open(trial, other, emotion, "images/trial_%03d.png" % trial, "images/trial_%03d.png" % other,
                            min_raters=min_raters, timeout=timeout_s)

    def close(self):
        self.collector.cancel()

    def submit_comparison(self, trial, other, rater, choice):
        self.calls.append((trial, other, rater, choice))
        entry = self.collector.submit(trial, other, rater, choice)
        self.counted.append((trial, other, rater, choice))
        return entry
