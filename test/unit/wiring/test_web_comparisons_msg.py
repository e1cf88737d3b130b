"""The pair that awaits people's choice, through ComparisonRequest and back, as the console reads it."""

import pytest

from borfeo_ros.run.comparisons_collector import ComparisonCollector


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_the_collector_s_snapshot_survives_the_message_both_while_a_pair_waits_and_after():
    pytest.importorskip("borfeo.msg")
    from borfeo_wiring.web_comparisons import request_msg
    from borfeo_wiring.web_comparisons_msg import snapshot_from_msg

    clock = Clock()
    c = ComparisonCollector(clock=clock)
    assert snapshot_from_msg(request_msg(c.snapshot())) == {"awaiting": False, "last_trial": None,
                                                           "last_outcome": None}
    c.open(3, 1, "fear", "images/trial_0003.png", "images/trial_0001.png", min_raters=2, timeout=20)
    clock.now = 1.5
    c.submit(3, 1, "R1", "tie")
    snap = c.snapshot()
    back = snapshot_from_msg(request_msg(snap))
    assert back == {k: v for k, v in snap.items() if k != "trial" or v is not None}
    c.submit(3, 1, "R2", "trial")
    c.wait_for(3)
    assert snapshot_from_msg(request_msg(c.snapshot())) == {"awaiting": False, "last_trial": 3,
                                                           "last_outcome": "compared"}
