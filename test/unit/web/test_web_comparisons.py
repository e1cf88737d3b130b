"""POST /api/comparisons and the state's `comparison` block, served for real on loopback.

The optimizer's side is `PairControls` (a real ComparisonCollector); what is
tested is the console: the shape checks before anything is handed on, the status of
every refusal, the block GET /api/state and the event stream carry, and the photos
of a pair served before its new trial is written.
"""

import os

import pytest

from borfeo_web.access import resolve_access
from borfeo_web.comparisons import COMPARISON_STATUS, check_comparison
from borfeo_web.console import ControlError, Controls, EventHub, connect, make_console_app
from borfeo_web.server import WebServer
from borfeo_web.state import ConsoleState
from pair_controls import PairControls
from test_web_api import call, read_events, trial
from test_web_state import Clock


@pytest.fixture
def site():
    clock = Clock()
    state = ConsoleState(clock=clock)
    controls = PairControls(state, clock=clock)
    hub = EventHub(interval=0.05)
    server = WebServer(make_console_app(state, controls, hub), resolve_access("127.0.0.1", 0),
                       shutdown_timeout=0.5).start()
    connect(state, server, hub)
    yield server, state, controls, clock
    server.stop()


def answer(trial, other, rater="R1", choice="trial", **extra):
    return dict({"trial": trial, "other": other, "rater": rater, "choice": choice}, **extra)


def test_malformed_answers_are_400_and_never_handed_on(site):
    server, state, controls, _ = site
    state.run_started("sadness", 5, "action")
    controls.open(3, 1)
    malformed = [
        (answer(3, 1, choice="left"), "bad_choice"),
        (answer(3, 1, choice=None), "bad_choice"),
        (answer(3, 1, choice=["trial"]), "bad_choice"),
        (answer(3, 1, rater=""), "bad_rater"),
        (answer(3, 1, rater="R 1"), "bad_rater"),
        (answer(3, 1, rater=7), "bad_rater"),
        (answer("3", 1), "bad_request"),
        (answer(3, 1.0), "bad_request"),
        (answer(True, 1), "bad_request"),
        (answer(-1, 1), "bad_request"),
        (answer(3, 3), "bad_request"),
        (answer(3, 1, ratings={"sadness": 5}), "bad_request"),
        ({"trial": 3, "other": 1, "rater": "R1"}, "bad_request"),
    ]
    for body, code in malformed:
        status, reply = call(server, "/api/comparisons", body)
        assert (status, reply.get("code")) == (400, code), (body, reply)
        assert reply["error"]
    assert "unknown field(s) ratings" in call(server, "/api/comparisons", malformed[-2][0])[1]["error"]
    assert "missing field(s) choice" in call(server, "/api/comparisons", malformed[-1][0])[1]["error"]
    assert call(server, "/api/comparisons", b"{not json")[0] == 400
    assert call(server, "/api/comparisons", [3, 1])[0] == 400
    assert controls.calls == []
    assert call(server, "/api/state")[1]["comparison"]["raters"] == []


def test_every_refusal_of_the_run_keeps_its_code_and_the_pair_goes_on(site):
    server, state, controls, _ = site
    state.run_started("sadness", 5, "action")
    status, reply = call(server, "/api/comparisons", answer(1, 0))
    assert (status, reply["code"]) == (409, "not_awaiting") and "no pair awaits" in reply["error"]
    controls.open(1, 0)
    assert call(server, "/api/comparisons", answer(2, 0))[1]["code"] == "wrong_pair"
    assert call(server, "/api/comparisons", answer(1, 2))[1]["code"] == "wrong_pair"
    status, reply = call(server, "/api/comparisons", answer(1, 0, choice="other"))
    assert status == 201 and reply["ok"] and reply["comparison"]["time"].endswith("Z")
    assert {k: v for k, v in reply["comparison"].items() if k != "time"} == {
        "trial": 1, "other": 0, "rater": "R1", "choice": "other"}
    status, reply = call(server, "/api/comparisons", answer(1, 0, choice="trial"))
    assert (status, reply["code"]) == (409, "duplicate") and "one answer per rater" in reply["error"]
    assert call(server, "/api/comparisons", answer(1, 0, rater="R2", choice="tie"))[0] == 201
    controls.open(2, 1)
    status, reply = call(server, "/api/comparisons", answer(1, 0, rater="R3"))
    assert (status, reply["code"]) == (409, "late") and "finished" in reply["error"]
    assert call(server, "/api/comparisons", answer(2, 1, choice="tie"))[0] == 201
    assert controls.counted == [(1, 0, "R1", "other"), (1, 0, "R2", "tie"), (2, 1, "R1", "tie")]
    # Every code the optimizer refuses with has its status: the state's are 409, the caller's 400.
    assert {c for c, s in COMPARISON_STATUS.items() if s == 409} == {"not_awaiting", "wrong_pair", "late", "duplicate"}
    assert {c for c, s in COMPARISON_STATUS.items() if s == 400} == {"bad_choice", "bad_rater", "bad_request"}


def test_the_state_carries_the_pair_its_photos_raters_needed_and_time_left(site, tmp_path):
    server, state, controls, clock = site
    assert call(server, "/api/state")[1]["comparison"] is None
    assert call(server, "/api/state")[1]["comparison_last"] is None
    state.run_started("fear", 5, "action")
    os.makedirs(str(tmp_path / "images"))
    for i in (0, 2):
        (tmp_path / "images" / ("trial_%03d.png" % i)).write_bytes(b"\x89PNG %d" % i)
    state.set_run_dir(str(tmp_path))
    for i in (0, 1):
        state.add_trial(dict(trial(i, 0.3, emotion="fear"), image="images/trial_%03d.png" % i))
    controls.open(2, 0, emotion="fear", min_raters=2, timeout_s=30.0)
    clock.now += 4.0
    state.set_comparison(controls.collector.snapshot())   # a message that comes 4 s later
    clock.now += 6.0
    s = call(server, "/api/state")[1]
    assert s["comparison"] == {"trial": 2, "other": 0, "images": ["/api/trials/2/image", "/api/trials/0/image"],
                               "emotion": "fear", "min_raters": 2, "raters": [], "needed": 2, "remaining_s": 20.0}
    assert s["current_trial"] == {"index": 2, "awaiting_ratings": False, "phase": "comparing"}
    assert s["run"]["rater_page"] == "/compare"
    # Trial 2 is not written until it is compared: its photo comes from the request.
    assert call(server, "/api/trials/2/image") == (200, b"\x89PNG 2")
    assert call(server, "/api/trials/0/image") == (200, b"\x89PNG 0")
    assert call(server, "/api/trials/1/image")[0] == 404     # written, its file is not there
    assert call(server, "/api/trials/3/image")[0] == 404
    call(server, "/api/comparisons", answer(2, 0, rater="R1"))
    clock.now += 100.0
    c = call(server, "/api/state")[1]["comparison"]
    assert (c["raters"], c["needed"], c["remaining_s"]) == (["R1"], 1, 0.0)
    events = read_events(server, 1)
    assert events[0][0] == "snapshot" and events[0][1]["comparison"]["raters"] == ["R1"]
    controls.close()
    s = call(server, "/api/state")[1]
    assert s["comparison"] is None and s["run"]["rater_page"] == "/compare"
    assert s["comparison_last"] == {"trial": 2, "outcome": "cancelled"}
    assert call(server, "/api/trials/2/image")[0] == 404     # no longer asked about, not yet written
    controls.open(3, 2)     # without a timeout it waits as long as it takes
    assert call(server, "/api/state")[1]["comparison"]["remaining_s"] is None


def test_a_run_that_asks_for_ratings_points_raters_to_rate():
    state = ConsoleState()
    state.run_started("sadness", 3, "action")
    assert state.live()["run"]["rater_page"] is None
    state.set_ratings({"awaiting": True, "trial": 0, "emotion": "sadness", "emotions": ["sadness"],
                       "min_raters": 1, "raters": []})
    assert state.live()["run"]["rater_page"] == "/rate" and state.live()["comparison"] is None
    state.run_update("starting", emotion="fear", n_trials=3, source="action")   # the next run
    assert state.live()["run"]["rater_page"] is None


def test_check_comparison_returns_the_answer_it_passes():
    assert check_comparison(answer(4, 2, rater="P07@lab", choice="tie")) == (4, 2, "P07@lab", "tie")


class Unreachable(Controls):
    def submit_comparison(self, trial, other, rater, choice):
        raise ControlError("borfeo/submit_comparison failed: the optimizer died", 503)


@pytest.mark.parametrize("controls, status, code", [(Controls(), 409, "not_awaiting"),
                                                    (Unreachable(), 503, "unavailable")])
def test_a_console_without_a_run_that_asks_says_so(controls, status, code):
    server = WebServer(make_console_app(ConsoleState(), controls), resolve_access("127.0.0.1", 0),
                       shutdown_timeout=0.5).start()
    try:
        got, reply = call(server, "/api/comparisons", answer(1, 0))
        assert (got, reply["code"]) == (status, code) and reply["error"]
    finally:
        server.stop()
