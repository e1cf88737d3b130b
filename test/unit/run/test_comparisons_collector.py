"""People's choices between two faces: the collector's rules, pooling, timeouts and cancelling."""

import threading
import time

import pytest

from borfeo_ros.run.comparisons_collector import (
    REFUSAL_CODES,
    ComparisonCollector,
    ComparisonRefused,
    ComparisonsTimedOut,
)
from borfeo_ros.run.ports import RunCancelled


class Clock:
    """A clock the test moves: the timeout is reached without waiting for it."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def refused(collector, *answer):
    with pytest.raises(ComparisonRefused) as info:
        collector.submit(*answer)
    return info.value.code, info.value.message


def test_every_refusal_has_its_code_and_a_message_and_the_pair_goes_on():
    c = ComparisonCollector()
    seen = set()

    def check(answer, code):
        got, message = refused(c, *answer)
        assert got == code, (answer, message)
        assert message
        seen.add(code)

    check((1, 0, "R1", "trial"), "not_awaiting")
    c.open(1, 0, "fear", "images/trial_0001.png", "images/trial_0000.png")
    for answer, code in [
        ((1, 0, "R1", "left"), "bad_choice"), ((1, 0, "R1", ""), "bad_choice"), ((1, 0, "R1", None), "bad_choice"),
        ((1, 0, "", "trial"), "bad_rater"), ((1, 0, "a b", "trial"), "bad_rater"), ((1, 0, 7, "tie"), "bad_rater"),
        ((-1, 0, "R1", "tie"), "bad_request"), (("1", 0, "R1", "tie"), "bad_request"),
        ((1, True, "R1", "tie"), "bad_request"), ((1, 2, "R1", "tie"), "wrong_pair"),
        ((3, 2, "R1", "tie"), "wrong_pair"),
    ]:
        check(answer, code)
    entry = c.submit(1, 0, "R1", "other")
    assert {k: entry[k] for k in ("trial", "other", "rater", "choice")} == {
        "trial": 1, "other": 0, "rater": "R1", "choice": "other"} and entry["time"].endswith("Z")
    code, message = refused(c, 1, 0, "R1", "trial")
    assert code == "duplicate" and "one answer per rater per pair" in message
    seen.add(code)
    assert [a["rater"] for a in c.wait_for(1)] == ["R1"]
    code, message = refused(c, 1, 0, "R2", "trial")
    assert code == "late" and "trial 1 is finished (compared)" in message
    seen.add(code)
    assert seen == set(REFUSAL_CODES)


def test_the_snapshot_says_which_pair_waits_for_whom_and_how_it_closed():
    clock, changes = Clock(), []
    c = ComparisonCollector(clock=clock, on_change=changes.append)
    assert c.snapshot() == {"awaiting": False, "trial": None, "last_trial": None, "last_outcome": None}
    c.open(4, 2, "fear", "images/trial_0004.png", "images/trial_0002.png", min_raters=2, timeout=30)
    clock.now += 1.5
    c.submit(4, 2, "R1", "tie")
    snap = c.snapshot()
    assert snap == {"awaiting": True, "trial": 4, "other": 2, "emotion": "fear",
                    "trial_image": "images/trial_0004.png", "other_image": "images/trial_0002.png",
                    "min_raters": 2, "raters": ["R1"], "waiting_s": 1.5, "timeout_s": 30.0,
                    "last_trial": None, "last_outcome": None}
    assert changes[-1]["raters"] == ["R1"] and changes[0]["raters"] == []
    c.submit(4, 2, "R2", "trial")
    c.wait_for(4)
    assert changes[-1] == {"awaiting": False, "trial": None, "last_trial": 4, "last_outcome": "compared"}


def test_several_raters_pool_until_min_raters_and_each_answer_keeps_its_rater():
    c = ComparisonCollector()
    c.open(2, 0, "fear", min_raters=3)

    def raters():
        while not c.snapshot()["awaiting"]:
            time.sleep(0.005)
        for rater, choice in (("R1", "trial"), ("R2", "tie"), ("R3", "other")):
            c.submit(2, 0, rater, choice)

    t = threading.Thread(target=raters, daemon=True)
    t.start()
    answers = c.wait_for(2, poll=0.01)
    t.join(5)
    assert [(a["rater"], a["choice"]) for a in answers] == [("R1", "trial"), ("R2", "tie"), ("R3", "other")]


def test_a_pair_too_few_answered_in_time_times_out_with_the_answers_that_came():
    clock = Clock()
    c = ComparisonCollector(clock=clock)
    c.open(3, 1, "fear", min_raters=2, timeout=0.5)
    c.submit(3, 1, "R1", "trial")
    clock.now += 0.6
    with pytest.raises(ComparisonsTimedOut, match="1 of 2 raters compared trial 3 within 0.5 s") as info:
        c.wait_for(3, poll=0.01)
    assert [a["rater"] for a in info.value.answers] == ["R1"]
    assert refused(c, 3, 1, "R2", "tie") == ("late", "trial 3 is finished (timed out); no pair awaits "
                                                    "comparisons now")
    assert c.snapshot()["last_outcome"] == "timed out"


def test_cancel_and_a_stop_close_the_pair_and_the_waiter_raises_run_cancelled():
    c = ComparisonCollector()
    c.open(1, 0, "fear")
    threading.Timer(0.05, c.cancel).start()
    with pytest.raises(RunCancelled):
        c.wait_for(1, poll=0.01)
    assert c.snapshot()["last_outcome"] == "cancelled"
    assert refused(c, 1, 0, "R1", "trial")[0] == "late"
    c.open(2, 0, "fear")
    with pytest.raises(RunCancelled):
        c.wait_for(2, should_stop=lambda: True)
    assert c.snapshot() == {"awaiting": False, "trial": None, "last_trial": 2, "last_outcome": "cancelled"}


def test_opening_refuses_a_pair_of_one_trial_a_second_open_pair_and_a_closed_trial():
    c = ComparisonCollector()
    with pytest.raises(ValueError, match="itself"):
        c.open(1, 1, "fear")
    with pytest.raises(ValueError, match="emotion"):
        c.open(1, 0, "joy")
    with pytest.raises(ValueError, match="min_raters"):
        c.open(1, 0, "fear", min_raters=0)
    c.open(1, 0, "fear")
    with pytest.raises(RuntimeError, match="still open"):
        c.open(2, 0, "fear")
    c.submit(1, 0, "R1", "trial")
    c.wait_for(1)
    with pytest.raises(ValueError, match="already"):
        c.open(1, 0, "fear")
