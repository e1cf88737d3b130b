"""ConsoleState through a run's states, its last error and a rating countdown; the saved
token and the printed address (borfeo_web.access); the report served from the run."""

import os
import stat

import pytest

from borfeo_web.access import reachable_address, resolve_access, saved_token
from borfeo_web.state import ConsoleState, shorten_lists
from test_web_api import call, console, trial  # noqa: F401  (console: a fixture)


class Clock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


def test_a_run_goes_through_its_states_and_its_end_keeps_the_confirmed_best():
    clock = Clock()
    s = ConsoleState(clock=clock)
    s.run_update("starting", emotion="sadness", n_trials=2, source="launch")
    first = s.live()["generation"]
    s.run_update("running", run_dir="/runs/sadness_1")
    s.add_trial(trial(0, 0.3))
    assert s.live()["current_trial"]["index"] == 1
    s.add_trial(trial(1, 0.5))
    live = s.live()
    # All trials are in: no "trial 3 of 2" while the run writes its report.
    assert live["current_trial"] is None and live["run"]["trials_done"] == 2
    s.run_update("writing_report", best={"index": 0, "objective": 0.28, "rule": "confirmed"})
    clock.now += 20
    s.run_update("done", message="2 trials; best 0.280", report="/runs/sadness_1/report/index.html")
    live = s.live()
    assert live["generation"] == first and live["run"]["status"] == "done"
    assert live["run"]["best"] == {"index": 0, "objective": 0.28, "rule": "confirmed"}
    assert live["run"]["report"] == "/report/" and s.report_path() == "/runs/sadness_1/report/index.html"
    assert live["run"]["run_dir"] == "/runs/sadness_1" and live["run"]["ended"] == clock.now
    assert [b["index"] for b in live["best"]] == [1, 0]     # the best observed, as before
    # The next run, however it is heard of first, starts a new picture.
    s.run_update("running", emotion="fear", n_trials=3)
    assert s.live()["generation"] == first + 1 and s.live()["run"]["best"] is None
    with pytest.raises(ValueError, match="run status"):
        s.run_update("succeeded")


def test_the_last_error_says_when_and_is_cleared_by_a_later_good_trial():
    clock = Clock()
    s = ConsoleState(clock=clock)
    s.run_update("starting", emotion="sadness", n_trials=9, source="goal")
    s.add_trial(trial(0, 0.3))
    s.set_actuator([], [], False, "refused: unknown expression 'x'")
    clock.now += 5
    # The bridge repeats its last error in every state message: still the same event.
    s.set_actuator([], [], False, "refused: unknown expression 'x'")
    e = s.live()["last_error"]
    assert (e["source"], e["trial"], e["age_s"]) == ("robot", 1, 5.0)
    s.add_trial(trial(1, 0.4))
    assert s.live()["last_error"] is None
    s.add_trial(dict(trial(2, 0.1), objective=None, status="failed", failure_cause="rating",
                     failure="too few ratings: 0 of 1 raters rated trial 2 within 4 s"))
    e = s.live()["last_error"]
    assert (e["source"], e["trial"]) == ("rating", 2) and e["message"].startswith("too few ratings")
    s.run_update("failed", message="3 trials in a row failed")
    assert s.live()["last_error"]["source"] == "run"
    s.add_trial(trial(0, 0.5))           # the next run's first trial: the old run's error goes with it
    assert s.live()["last_error"] is None


def test_the_rating_countdown_and_the_raters_still_needed():
    clock = Clock()
    s = ConsoleState(clock=clock)
    s.run_update("starting", emotion="sadness", n_trials=3, source="launch")
    s.set_ratings({"awaiting": True, "trial": 0, "emotion": "sadness", "emotions": ["sadness"],
                   "min_raters": 3, "raters": ["R1"], "waiting_s": 1.5, "timeout_s": 10.0})
    clock.now += 2
    r = s.live()["ratings"]
    assert (r["needed"], r["remaining_s"]) == (2, 6.5)
    clock.now += 60
    assert s.live()["ratings"]["remaining_s"] == 0.0
    s.set_ratings({"awaiting": True, "trial": 1, "emotion": "sadness", "emotions": ["sadness"],
                   "min_raters": 1, "raters": [], "waiting_s": 0.0, "timeout_s": None})
    assert s.live()["ratings"]["remaining_s"] is None


def test_long_lists_of_names_are_cut_with_a_count():
    names = ", ".join("borfeo_%d" % i for i in range(45))
    short = shorten_lists("unknown expression 'x'; known: " + names)
    assert short == ("unknown expression 'x'; known: borfeo_0, borfeo_1, borfeo_2, borfeo_3, borfeo_4, "
                     "borfeo_5, borfeo_6, borfeo_7 ... and 37 more")
    assert shorten_lists("a, b, c") == "a, b, c"


def test_the_token_is_kept_in_a_file_readable_by_its_owner_only(tmp_path):
    path = str(tmp_path / "runs" / "web_token")
    first = resolve_access("0.0.0.0", 8080, "saved", path)
    assert first.token and first.token_file == path
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
    assert resolve_access("0.0.0.0", 8080, "saved", path).token == first.token   # the next launch
    assert resolve_access("0.0.0.0", 8080, "new", path).token != first.token
    assert resolve_access("127.0.0.1", 8080, "saved", path).token is None         # loopback needs none
    with open(path, "w") as f:
        f.write("short\n")
    with pytest.raises(ValueError, match="web_token holds a token of 5 characters"):
        saved_token(path)
    with pytest.raises(ValueError, match="at least 8 characters, or be saved"):
        resolve_access("0.0.0.0", 8080, "none")


def test_the_printed_address_is_one_a_tablet_can_open():
    assert reachable_address("0.0.0.0", {"ROS_IP": "10.0.0.5", "ROS_HOSTNAME": "lab"}, []) == "10.0.0.5"
    assert reachable_address("0.0.0.0", {"ROS_HOSTNAME": "robot-pc"}, ["127.0.0.1"]) == "robot-pc"
    assert reachable_address("0.0.0.0", {"ROS_IP": "127.0.0.1"}, ["127.0.0.1", "192.168.3.4"]) == "192.168.3.4"
    assert reachable_address("0.0.0.0", {}, ["127.0.0.1"]) is None
    assert reachable_address("192.168.3.9", {"ROS_IP": "10.0.0.5"}) == "192.168.3.9"
    access = resolve_access("0.0.0.0", 8080, "lab-secret-1", public_host="10.0.0.5")
    assert access.links() == {"console": "http://10.0.0.5:8080/?token=lab-secret-1",
                              "rate": "http://10.0.0.5:8080/rate?token=lab-secret-1",
                              "compare": "http://10.0.0.5:8080/compare?token=lab-secret-1", "reachable": True}
    assert "<this machine's address>" in resolve_access("0.0.0.0", 8080, "lab-secret-1").url()


def test_the_report_is_served_from_the_run_and_nothing_beside_it(console, tmp_path):  # noqa: F811
    server, state, _, _ = console
    assert call(server, "/report/")[0] == 404
    report = tmp_path / "report"
    report.mkdir()
    (report / "index.html").write_text("<h1>the report</h1>")
    (report / "run_sadness.html").write_text("<h1>a run page</h1>")
    (tmp_path / "run.yaml").write_text("emotion: sadness\n")
    state.run_update("starting", emotion="sadness", n_trials=1, source="launch")
    state.run_update("done", report=str(report / "index.html"))
    assert call(server, "/report/") == (200, b"<h1>the report</h1>")
    assert call(server, "/report/run_sadness.html") == (200, b"<h1>a run page</h1>")
    assert call(server, "/report/..%2Frun.yaml")[0] == 404
    assert call(server, "/report/nothing.html")[0] == 404
