"""Diagnostic levels of each part of the loop, from what its topics say."""
from types import SimpleNamespace

import pytest

from borfeo_ros import health
from borfeo_ros.health import ERROR, OK, WARN
from borfeo_ros.robot.feedback import RateMeter

T = health.load_thresholds()


def state(**kw):
    base = dict(arrival="arrived", feedback_age=0.05, feedback_rate=20.0, max_error=2.0, refused=0, faults=0,
                owner="", last_error="", fault="", feedback_problem="", off_axes=b"", moving=False,
                following_error=3.0, following_share=0.1, commissioning="config/nikola_commissioning.yaml (2026-12-01)",
                commissioning_age_days=5.0, emergency_stop=False)
    base.update(kw)
    return SimpleNamespace(**base)


@pytest.mark.parametrize("s, age, level, words", [
    (None, 0.0, ERROR, "is robot_bridge running"),
    (state(), 0.1, OK, "arrival arrived"),
    (state(), 5.0, ERROR, "silent for 5.0 s"),
    (state(fault="controller reports an error: valve"), 0.1, ERROR, "valve"),
    (state(arrival="no_feedback", feedback_problem="no position feedback on /rc/return"), 0.1, ERROR, "/rc/return"),
    (state(arrival="not_reached", off_axes=bytes([14, 32])), 0.1, ERROR, "x14, x32"),
    (state(feedback_rate=4.0), 0.1, WARN, "feedback at 4.0 Hz (expected >= 10 Hz)"),
    (state(max_error=25.0), 0.1, WARN, "tracking error 25 units at rest"),          # a lagging actuator
    (state(max_error=25.0, moving=True, arrival="moving"), 0.1, OK, "moving"),
    # following error against the band the lag model allows: warn above 0.8 of it, error above 1.5;
    # mid-move a lag of many tolerances inside the band is normal
    (state(following_error=95.0, following_share=0.6, moving=True, arrival="moving"), 0.1, OK, "moving"),
    (state(following_error=40.0, following_share=0.9, moving=True, arrival="moving"), 0.1, WARN,
     "following error 40 units, 0.9x the band"),
    (state(following_error=20.0, following_share=0.8), 0.1, OK, "arrival arrived"),
    (state(following_error=60.0, following_share=1.6, moving=True, arrival="moving"), 0.1, ERROR,
     "1.6x the band the lag model allows (over 1.5x)"),
    (state(following_error=60.0, following_share=1.6, arrival="no_feedback", feedback_problem="stale"), 0.1, ERROR,
     "stale"),
    (state(commissioning="", commissioning_age_days=-1.0), 0.1, WARN,
     "readings taken in command units, not commissioned"),
    (state(commissioning_age_days=30.0), 0.1, OK, "arrival arrived"),
    (state(commissioning_age_days=31.0), 0.1, WARN, "commissioning 31 days old"),
    (state(emergency_stop=True, fault="emergency stop"), 0.1, ERROR,
     "emergency stop latched: clear with rosservice call /borfeo/clear_fault"),
])
def test_the_bridge(s, age, level, words):
    h = health.bridge_health(s, age, 10, T["bridge"], feedback=True)
    assert h.level == level and words in h.message, h


@pytest.mark.parametrize("s, level, words", [
    (state(arrival="open_loop", feedback_rate=0.0, commissioning="", commissioning_age_days=-1.0), OK, "open_loop"),
    # no readings to lag or to commission on a robot without feedback, moving or not
    (state(arrival="moving", moving=True, feedback_rate=0.0, following_error=50.0, following_share=3.0,
           commissioning=""), OK, "moving"),
    (state(arrival="open_loop", emergency_stop=True), ERROR, "emergency stop latched"),
])
def test_an_open_loop_bridge(s, level, words):
    h = health.bridge_health(s, 0.1, 10, T["bridge"], feedback=False)
    assert h.level == level and words in h.message, h


def test_every_bridge_figure_says_its_unit():
    h = health.bridge_health(state(), 0.1, 10, T["bridge"], feedback=True)
    unitless = {"arrival", "commissioning", "emergency stop", "owner", "last error"}      # words, not figures
    assert {k for k in h.values if "(" not in k} == unitless, h.values
    assert h.values["following error (units)"] == "3" and h.values["commissioning age (days)"] == "5"
    none = health.bridge_health(state(commissioning="", commissioning_age_days=-1.0), 0.1, 10, T["bridge"], True)
    assert none.values["commissioning"] == none.values["commissioning age (days)"] == "-"


def test_the_camera_rate_and_age():
    meter = RateMeter(window=2.0)
    assert health.camera_health(meter, 0.0, T["camera"], True).level == ERROR
    for k in range(60):
        meter.add(k / 30.0)                     # 30 Hz for 2 s
    assert health.camera_health(meter, 2.0, T["camera"], True).level == OK
    meter2 = RateMeter(window=2.0)
    for k in range(10):
        meter2.add(k / 5.0)                     # 5 Hz
    h = health.camera_health(meter2, 1.9, T["camera"], True)
    assert h.level == WARN and "(expected >= 10 frames/s)" in h.message
    assert health.camera_health(meter2, 5.0, T["camera"], True).level == ERROR     # frozen


def test_a_bridge_without_a_camera_says_so_and_still_checks_one_that_sends():
    h = health.camera_health(RateMeter(window=2.0), 0.0, T["camera"], False)
    assert h.level == OK and "no camera in this launch" in h.message
    meter = RateMeter(window=2.0)
    for k in range(10):
        meter.add(k / 5.0)                     # 5 Hz: someone's camera after all
    assert health.camera_health(meter, 1.9, T["camera"], False).level == WARN


def test_the_scorer():
    h = health.scorer_health([], [], T["scorer"])
    assert h.level == OK and "no run" in h.message
    h = health.scorer_health([0.007] * 5, [True] * 5, T["scorer"])
    assert h.level == OK and h.message == "scoring in 0.007 s" and h.values["faces found"] == "100% of 5 scorings"
    assert health.scorer_health([], [True], T["scorer"]).message == "faces found in 100% of 1 scorings"
    assert health.scorer_health([0.9] * 5, [True] * 5, T["scorer"]).level == WARN
    assert health.scorer_health([3.0] * 5, [True] * 5, T["scorer"]).level == ERROR
    h = health.scorer_health([0.02] * 5, [True, False, False, True, True], T["scorer"])
    assert h.level == WARN and "60%" in h.message


def trial(i, status="ok", failure=""):
    return SimpleNamespace(index=i, n_trials=10, status=status, failure=failure, best_objective=0.5)


def test_the_optimizer():
    assert health.optimizer_health([], 0.0, False, T["optimizer"]) == health.Health(OK, "no run")
    trials = [(2.0 * i, trial(i)) for i in range(4)]
    h = health.optimizer_health(trials, 7.0, True, T["optimizer"])
    assert h.level == OK and "30.0 per minute" in h.message
    trials += [(8.0, trial(4, "failed", "scorer unavailable"))]
    assert health.optimizer_health(trials, 9.0, True, T["optimizer"]).level == WARN
    trials += [(10.0 + i, trial(5 + i, "failed", "robot: not reached")) for i in range(2)]
    h = health.optimizer_health(trials, 12.0, True, T["optimizer"])
    assert h.level == ERROR and "3 failed trials in a row" in h.message and "not reached" in h.message
    assert health.optimizer_health(trials[:4], 200.0, True, T["optimizer"]).level == WARN    # stalled


def test_thresholds_file_is_checked(tmp_path):
    p = tmp_path / "d.yaml"
    p.write_text("camera: {rate_min: 25}\n")
    assert health.load_thresholds(str(p))["camera"]["rate_min"] == 25.0
    p.write_text("camera: {fps: 25}\n")
    with pytest.raises(ValueError, match="camera.fps is not a threshold"):
        health.load_thresholds(str(p))


def test_the_shipped_thresholds_file_loads_and_matches_the_defaults():
    import os
    path = os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, "config", "diagnostics.yaml")
    assert health.load_thresholds(path) == {k: {kk: float(vv) for kk, vv in v.items()}
                                            for k, v in health.DEFAULT_THRESHOLDS.items()}
