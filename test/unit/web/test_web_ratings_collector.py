"""Human ratings: the collector's rules and the scorer that waits for people."""

import threading
import time

import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.objective import objective_value
from borfeo_ros.run.ports import RunCancelled, Score
from borfeo_ros.run.ratings_collector import (
    RatedScorer,
    RatingCollector,
    RatingRefused,
    RatingsTimedOut,
    rating_to_unit,
    summarize,
)

SAD = EMOTIONS.index("sadness")


def refused(collector, trial, rater, ratings):
    with pytest.raises(RatingRefused) as info:
        collector.submit(trial, rater, ratings)
    return info.value.code, info.value.message


def rate_when_open(collector, trial, raters, timeout=5.0):
    """A rater in another thread: waits until `trial` is open, then rates it."""
    def go():
        deadline = time.monotonic() + timeout
        while collector.snapshot().get("trial") != trial and time.monotonic() < deadline:
            time.sleep(0.005)
        for rater, ratings in raters:
            collector.submit(trial, rater, ratings)
    t = threading.Thread(target=go, daemon=True)
    t.start()
    return t


def test_the_scale_maps_to_the_machine_scores_range():
    assert [rating_to_unit(r) for r in (1, 4, 7)] == [0.0, 0.5, 1.0]


def test_every_refusal_has_its_code_and_a_message_and_the_trial_goes_on():
    c = RatingCollector()
    assert refused(c, 0, "R1", {"sadness": 5})[0] == "not_awaiting"
    c.open(0, "sadness", ["sadness"])
    cases = [
        (0, "R1", {"sadness": 0}, "out_of_range"), (0, "R1", {"sadness": 8}, "out_of_range"),
        (0, "R1", {"sadness": 3.5}, "out_of_range"), (0, "R1", {"sadness": "5"}, "out_of_range"),
        (0, "R1", {"sadness": True}, "out_of_range"), (0, "R1", {"sadness": float("nan")}, "out_of_range"),
        (0, "R1", {"sadness": float("inf")}, "out_of_range"), (-1, "R1", {"sadness": 5}, "bad_request"),
        (0, "R1", {"joy": 5}, "unknown_emotion"),
        (0, "R1", {"anger": 5}, "emotion_not_asked"), (3, "R1", {"sadness": 5}, "wrong_trial"),
        ("0", "R1", {"sadness": 5}, "bad_request"), (0, "R1", {}, "bad_request"),
        (0, "", {"sadness": 5}, "bad_rater"), (0, "a b", {"sadness": 5}, "bad_rater"),
    ]
    for trial, rater, ratings, code in cases:
        got, message = refused(c, trial, rater, ratings)
        assert got == code, (ratings, message)
        assert message
    assert c.snapshot()["raters"] == []  # nothing refused was counted
    entry = c.submit(0, "R1", {"sadness": 5.0})
    assert entry["ratings"] == {"sadness": 5} and entry["rater"] == "R1" and entry["time"].endswith("Z")
    code, message = refused(c, 0, "R1", {"sadness": 2})
    assert code == "duplicate" and "one rating per rater" in message
    assert c.wait_for(0) == [entry]
    code, message = refused(c, 0, "R2", {"sadness": 4})
    assert code == "late" and "trial 0 is finished (rated)" in message
    c.open(1, "sadness", ["sadness"])
    code, message = refused(c, 0, "R2", {"sadness": 4})
    assert code == "late" and "trial 1 is open now" in message
    assert c.submit(1, "R2", {"sadness": 4})["rater"] == "R2"


def test_rate_all_emotions_needs_all_seven():
    c = RatingCollector()
    c.open(0, "fear", EMOTIONS)
    code, message = refused(c, 0, "R1", {"fear": 6})
    assert code == "missing_emotion" and "anger" in message and "fear" not in message.split("missing:")[1]
    c.submit(0, "R1", {e: 1 for e in EMOTIONS})


def test_a_trial_waits_for_min_raters():
    c = RatingCollector()
    c.open(4, "sadness", ["sadness"], min_raters=2)
    rater = rate_when_open(c, 4, [("R1", {"sadness": 3})])
    rater.join()
    done = []
    waiter = threading.Thread(target=lambda: done.append(c.wait_for(4)), daemon=True)
    waiter.start()
    time.sleep(0.3)
    assert not done and c.snapshot()["raters"] == ["R1"]  # one of two
    c.submit(4, "R2", {"sadness": 7})
    waiter.join(5)
    assert [r["rater"] for r in done[0]] == ["R1", "R2"]
    assert not c.snapshot()["awaiting"]


def test_a_timeout_fails_the_trial_keeps_what_came_and_later_ratings_are_late():
    c = RatingCollector()
    c.open(2, "sadness", ["sadness"], min_raters=2, timeout=0.3)
    snap = c.snapshot()
    assert snap["timeout_s"] == 0.3 and 0 <= snap["waiting_s"] < 0.3  # the pages' countdown
    entry = c.submit(2, "R1", {"sadness": 3})
    t0 = time.monotonic()
    with pytest.raises(RatingsTimedOut, match="1 of 2 raters rated trial 2 within 0.3 s") as info:
        c.wait_for(2)
    assert time.monotonic() - t0 < 2
    assert info.value.ratings == [entry]
    assert refused(c, 2, "R2", {"sadness": 3}) == (
        "late", "trial 2 is finished (timed out); no trial awaits ratings now")
    assert c.snapshot()["last_outcome"] == "timed out"


def test_a_cancelled_run_stops_waiting():
    c = RatingCollector()
    c.open(0, "sadness", ["sadness"])
    stop = threading.Event()
    threading.Timer(0.2, stop.set).start()
    with pytest.raises(RunCancelled):
        c.wait_for(0, should_stop=stop.is_set, poll=0.05)
    assert refused(c, 0, "R1", {"sadness": 3})[0] == "late"


def test_changes_are_announced_outside_the_lock():
    seen = []
    c = RatingCollector(on_change=lambda snap: seen.append((snap["awaiting"], c.snapshot()["awaiting"])))
    c.open(0, "sadness", ["sadness"])
    c.submit(0, "R1", {"sadness": 2})
    c.wait_for(0)
    assert seen == [(True, True), (True, True), (False, False)]


def test_summary_mean_and_spread():
    ratings = [{"rater": "a", "ratings": {"sadness": 2, "fear": 1}},
               {"rater": "b", "ratings": {"sadness": 6}}]
    s = summarize(ratings, ["sadness", "fear"])
    assert s["sadness"] == {"mean": 4.0, "sd": pytest.approx(2.8284271), "n": 2}
    assert s["fear"] == {"mean": 1.0, "sd": 0.0, "n": 1}


class Machine:
    def __init__(self, face_found=True, sadness=0.8):
        self.calls = []
        self.face_found = face_found
        scores = np.full(len(EMOTIONS), 0.02)
        scores[SAD] = sadness
        self.scores = scores

    def __call__(self, not_before):
        self.calls.append(not_before)
        return Score(scores=self.scores.copy(), face_found=self.face_found, backend="fake-machine",
                     frame_stamp=not_before + 0.1)


def test_human_objective_is_the_mapped_mean_rating_and_the_record_keeps_both_parts():
    c = RatingCollector()
    machine = Machine()
    scorer = RatedScorer(c, machine, "sadness", mode="human", min_raters=2, trial_index=lambda: 7)
    rater = rate_when_open(c, 7, [("R1", {"sadness": 5}), ("R2", {"sadness": 6})])
    score = scorer(12.5)
    rater.join()
    assert machine.calls == [12.5] and score.face_found and score.backend == "fake-machine"
    assert objective_value(score.scores, "sadness") == pytest.approx((5.5 - 1) / 6)
    assert np.count_nonzero(score.scores) == 1
    rec = score.record
    assert [(r["rater"], r["ratings"]) for r in rec["ratings"]] == [("R1", {"sadness": 5}),
                                                                   ("R2", {"sadness": 6})]
    assert rec["machine"]["scores"]["sadness"] == pytest.approx(0.8)
    assert rec["human"]["summary"]["sadness"]["mean"] == 5.5 and rec["human"]["weight"] == 1.0


def test_blend_mixes_per_emotion_and_keeps_machine_scores_for_emotions_not_asked():
    c = RatingCollector()
    scorer = RatedScorer(c, Machine(sadness=0.8), "sadness", mode="blend", human_weight=0.25,
                         trial_index=lambda: 0)
    rate_when_open(c, 0, [("R1", {"sadness": 7})])
    score = scorer(0.0)
    assert score.scores[SAD] == pytest.approx(0.75 * 0.8 + 0.25 * 1.0)
    assert score.scores[EMOTIONS.index("anger")] == pytest.approx(0.02)
    assert score.record["human"]["weight"] == 0.25


def test_blend_without_a_face_asks_nobody():
    c = RatingCollector()
    score = RatedScorer(c, Machine(face_found=False), "sadness", mode="blend")(0.0)
    assert not score.face_found and not c.snapshot()["awaiting"] and c.snapshot()["last_trial"] is None


@pytest.mark.parametrize("machine_saw_a_face", [True, False])
def test_a_timed_out_trial_is_scored_without_an_objective_and_keeps_the_frame(machine_saw_a_face):
    c = RatingCollector()
    machine = Machine(face_found=machine_saw_a_face)
    scorer = RatedScorer(c, machine, "sadness", min_raters=2, timeout=0.2, trial_index=lambda: 3)
    rate_when_open(c, 3, [("R1", {"sadness": 6})])
    score = scorer(0.0)
    assert score.failure_cause == "rating" and "1 of 2 raters rated trial 3 within 0.2 s" in score.message
    # People saw the face: the loop must not look for it again (it would ask them twice).
    assert score.face_found
    assert np.allclose(score.scores, machine.scores) and score.backend == "fake-machine"
    rec = score.record
    assert [(r["rater"], r["ratings"]) for r in rec["ratings"]] == [("R1", {"sadness": 6})]
    assert rec["human"]["summary"]["sadness"]["n"] == 1 and "scores" not in rec["human"]
    assert rec["human"]["min_raters"] == 2
    assert rec["machine"]["face_found"] is machine_saw_a_face and len(machine.calls) == 1


@pytest.mark.parametrize("kwargs,words", [(dict(mode="crowd"), "mode"), (dict(human_weight=1.5), "human_weight"),
                                          (dict(min_raters=0), "min_raters"), (dict(timeout=0), "rating_timeout"),
                                          (dict(objective="best"), "human_objective"),
                                          (dict(objective="normalized"), "needs rate_all_emotions")])
def test_bad_settings_name_themselves(kwargs, words):
    with pytest.raises(ValueError, match=words):
        RatedScorer(RatingCollector(), Machine(), "sadness", **kwargs)
