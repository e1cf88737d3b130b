"""The console's JSON API and event stream, served for real on loopback.

The ROS side is replaced by `RecordingControls` (it records the buttons'
calls); ratings go to a real RatingCollector, the one the optimizer uses.
"""

import json
import os
import threading
import time
import urllib.error
import urllib.request

import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.ratings_collector import RatingCollector
from borfeo_web.access import resolve_access
from borfeo_web.console import HUB, ControlError, Controls, EventHub, connect, make_console_app
from borfeo_web.server import WebServer
from borfeo_web.state import ConsoleState


class RecordingControls(Controls):
    def __init__(self, collector):
        self.collector = collector
        self.calls = []

    def start_run(self, emotion, n_trials, seed):
        self.calls.append(("start", emotion, n_trials, seed))
        return "goal sent"

    def cancel_run(self):
        self.calls.append(("cancel",))
        raise ControlError("no run to cancel", 409)

    def set_expression(self, name):
        self.calls.append(("expression", name))
        return "moved to " + name

    def submit_rating(self, trial, rater, ratings):
        return self.collector.submit(trial, rater, ratings)


@pytest.fixture
def console():
    collector = RatingCollector()
    state = ConsoleState()
    collector._on_change = state.set_ratings
    hub = EventHub(interval=0.05)
    controls = RecordingControls(collector)
    server = WebServer(make_console_app(state, controls, hub), resolve_access("127.0.0.1", 0),
                       shutdown_timeout=0.5).start()
    connect(state, server, hub)
    yield server, state, collector, controls
    server.stop()


def call(server, path, body=None, method=None):
    data = None if body is None else (body if isinstance(body, bytes) else json.dumps(body).encode())
    request = urllib.request.Request(server.local_url(path), data=data, method=method,
                                     headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=5) as r:
            raw = r.read()
            return r.status, json.loads(raw) if r.headers.get_content_type() == "application/json" else raw
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def trial(index, objective, emotion="sadness"):
    scores = {e: 0.01 for e in EMOTIONS}
    scores[emotion] = objective
    return {"index": index, "emotion": emotion, "phase": "initial", "objective": objective,
            "best_objective": objective, "best_index": index, "scores": scores, "values": [128] * 3}


def test_state_reports_the_run_its_current_trial_and_the_best(console):
    server, state, collector, _ = console
    status, s = call(server, "/api/state")
    assert status == 200 and s["run"]["status"] == "idle" and s["current_trial"] is None
    state.run_started("sadness", 4, "action")
    for i, obj in enumerate([0.2, 0.6, 0.4]):
        state.add_trial(trial(i, obj))
    state.add_trial(dict(trial(3, float("nan")), status="failed"))
    collector.open(4, "sadness", ["sadness"])
    s = call(server, "/api/state")[1]
    assert s["run"]["emotion"] == "sadness" and s["run"]["n_trials"] == 4 and s["run"]["trials_done"] == 4
    assert s["current_trial"] == {"index": 4, "awaiting_ratings": True, "phase": "rating"}
    assert [b["index"] for b in s["best"]] == [1, 2, 0]
    assert [t["objective"] for t in s["trials"]] == [0.2, 0.6, 0.4, None]  # NaN is not JSON


def test_every_rating_refusal_is_a_4xx_with_its_reason_and_the_trial_goes_on(console):
    server, state, collector, _ = console
    state.run_started("sadness", 3, "action")
    status, body = call(server, "/api/ratings", {"trial": 0, "rater": "R1", "ratings": {"sadness": 5}})
    assert (status, body["code"]) == (409, "not_awaiting") and "no trial awaits ratings" in body["error"]
    collector.open(0, "sadness", ["sadness"])
    refusals = [
        ({"trial": 5, "rater": "R1", "ratings": {"sadness": 5}}, 409, "wrong_trial"),
        ({"trial": 0, "rater": "R1", "ratings": {"sadness": 9}}, 400, "out_of_range"),
        ({"trial": 0, "rater": "R1", "ratings": {"sadness": 0}}, 400, "out_of_range"),
        ({"trial": 0, "rater": "R1", "ratings": {"joy": 5}}, 400, "unknown_emotion"),
        ({"trial": 0, "rater": "", "ratings": {"sadness": 5}}, 400, "bad_rater"),
        ({"trial": 0, "rater": "R1", "ratings": {"sadness": 5}, "x": 1}, 400, "bad_request"),
    ]
    for body, want_status, code in refusals:
        status, answer = call(server, "/api/ratings", body)
        assert (status, answer.get("code")) == (want_status, code), (body, answer)
        assert answer["error"]
    assert call(server, "/api/ratings", b"{not json")[0] == 400
    assert call(server, "/api/ratings", [1, 2])[0] == 400
    status, body = call(server, "/api/ratings", {"trial": 0, "rater": "R1", "ratings": {"sadness": 5}})
    assert status == 201 and body["rating"]["ratings"] == {"sadness": 5}
    status, body = call(server, "/api/ratings", {"trial": 0, "rater": "R1", "ratings": {"sadness": 6}})
    assert (status, body["code"]) == (409, "duplicate")
    assert [r["rater"] for r in collector.wait_for(0)] == ["R1"]
    status, body = call(server, "/api/ratings", {"trial": 0, "rater": "R2", "ratings": {"sadness": 6}})
    assert (status, body["code"]) == (409, "late") and "finished" in body["error"]
    collector.open(1, "sadness", ["sadness"])  # the run goes on
    assert call(server, "/api/ratings", {"trial": 1, "rater": "R2", "ratings": {"sadness": 6}})[0] == 201


def test_controls_are_checked_then_handed_on(console):
    server, _, _, controls = console
    assert call(server, "/api/runs", {"emotion": "joy", "n_trials": 3})[0] == 400
    assert call(server, "/api/runs", {"emotion": "fear", "n_trials": 0})[0] == 400
    assert call(server, "/api/runs", {"emotion": "fear", "n_trials": "x"})[0] == 400
    assert call(server, "/api/runs", {"emotion": "fear", "n_trials": 3, "seed": -2})[0] == 400
    assert call(server, "/api/expression", {"name": " "})[0] == 400
    assert controls.calls == []
    assert call(server, "/api/runs", {"emotion": "fear", "n_trials": 3, "seed": 2}) == (
        202, {"ok": True, "message": "goal sent"})
    assert call(server, "/api/runs/cancel", {}) == (409, {"error": "no run to cancel"})
    assert call(server, "/api/expression", {"name": "happiness"})[0] == 200
    assert controls.calls == [("start", "fear", 3, 2), ("cancel",), ("expression", "happiness")]


def test_images_come_only_from_the_run_directory(console, tmp_path):
    server, state, _, _ = console
    state.run_started("sadness", 3, "action")
    os.makedirs(str(tmp_path / "images"))
    (tmp_path / "images" / "trial_000.png").write_bytes(b"\x89PNG fake")
    state.set_run_dir(str(tmp_path))
    state.add_trial(dict(trial(0, 0.5), image="images/trial_000.png"))
    state.add_trial(dict(trial(1, 0.4), image="../run.yaml"))
    assert call(server, "/api/trials/0/image") == (200, b"\x89PNG fake")
    assert call(server, "/api/trials/1/image")[0] == 404
    assert call(server, "/api/trials/7/image")[0] == 404
    assert call(server, "/api/camera.jpg")[0] == 404
    state.set_camera(b"\xff\xd8jpeg", 1.0)
    assert call(server, "/api/camera.jpg") == (200, b"\xff\xd8jpeg")
    assert call(server, "/api/state")[1]["best"][0]["image"] == "/api/trials/0/image"


def read_events(server, n_events=None, until=None, timeout=10):
    """Server-sent events as (name, data): the first `n_events`, or up to the one `until` accepts."""
    events = []
    with urllib.request.urlopen(server.local_url("/api/events"), timeout=timeout) as r:
        name = None
        while n_events is None or len(events) < n_events:
            line = r.readline().decode().rstrip("\n")
            if line.startswith("event: "):
                name = line[len("event: "):]
            elif line.startswith("data: "):
                events.append((name, json.loads(line[len("data: "):])))
                if until is not None and until(events):
                    break
    return events


def _live_after_trials(events):
    names = [n for n, _ in events]
    return "trials" in names and names[-1] == "live"


def test_the_stream_starts_with_a_snapshot_then_sends_only_new_trials(console):
    server, state, _, _ = console
    state.run_started("sadness", 5, "action")
    state.add_trial(trial(0, 0.3))
    got = []
    reader = threading.Thread(target=lambda: got.extend(read_events(server, until=_live_after_trials)),
                              daemon=True)
    reader.start()
    deadline = time.monotonic() + 5
    while not server.app[HUB].clients and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.1)
    state.add_trial(trial(1, 0.7))
    reader.join(10)
    names = [n for n, _ in got]
    assert names[0] == "snapshot" and [t["index"] for t in got[0][1]["trials"]] == [0]
    # A change made before this browser connected may still wake it once, with a `live`
    # event only; trial 0 is never sent twice, and trial 1 comes once, before its `live`.
    sent_later = [t["index"] for n, data in got[1:] if n == "trials" for t in data]
    assert sent_later == [1] and set(names[1:]) == {"trials", "live"}
    assert names[-2:] == ["trials", "live"] and got[-1][1]["best"][0]["index"] == 1
    # a browser that (re)connects now gets everything again
    again = read_events(server, 1)[0]
    assert again[0] == "snapshot" and [t["index"] for t in again[1]["trials"]] == [0, 1]


def test_a_run_started_before_the_console_is_picked_up_from_its_first_trial_or_rating():
    state = ConsoleState()
    state.set_ratings({"awaiting": True, "trial": 0, "emotion": "fear", "emotions": ["fear"],
                       "min_raters": 1, "raters": []})
    live = state.live()
    assert live["run"]["status"] == "running" and live["run"]["source"] == "observed"
    assert live["current_trial"] == {"index": 0, "awaiting_ratings": True, "phase": "rating"}
    state.run_ended("done")
    before = state.live()["generation"]
    state.add_trial(trial(0, 0.5, emotion="anger"))  # the next run's first trial
    live = state.live()
    assert live["run"]["emotion"] == "anger" and live["generation"] == before + 1
    assert [t["index"] for t in state.snapshot()["trials"]] == [0]
    with pytest.raises(ValueError, match="run status"):
        state.run_ended("exploded")
