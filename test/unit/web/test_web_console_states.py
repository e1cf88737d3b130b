"""The console's and the rater's pages in headless Chromium through a run's end, a rating
countdown, the rater's QR code, the last error, and a plain `chromium --screenshot`.

The app is the real one; the ROS side is replaced by writing into its ConsoleState as
web_node does from borfeo/run_state, borfeo/trials and borfeo/rating_request.
"""

import os
import subprocess
import threading
import time

import cv2
import numpy as np
import pytest

from borfeo_ros.run.ratings_collector import RatingCollector
from borfeo_web.access import resolve_access
from borfeo_web.console import ControlError, EventHub, connect, make_console_app
from borfeo_web.server import WebServer
from borfeo_web.state import ConsoleState
from test_web_api import trial
from test_web_pages import CollectorControls
from web_browser import CHROMIUM, FLAGS, decoded_qr, have_browser, new_browser, shows, text, wait_for

LIBRARY = ["name_%02d" % i for i in range(45)]


class Controls(CollectorControls):
    def set_expression(self, name):
        raise ControlError("unknown expression %r; known: %s" % (name, ", ".join(LIBRARY)), 409)


class Site:
    def __init__(self, access):
        self.collector = RatingCollector()
        self.state = ConsoleState()
        self.collector._on_change = self.state.set_ratings
        self.hub = EventHub(interval=0.05)
        self.server = WebServer(make_console_app(self.state, Controls(self.collector), self.hub), access,
                                shutdown_timeout=0.5).start()
        connect(self.state, self.server, self.hub)
        self.state.set_links(access.links(self.server.port))
        self.browsers = []

    def open(self, path="/"):
        b = new_browser()
        self.browsers.append(b)
        token = self.server.access.token
        b.get(self.server.local_url(path) + ("?token=" + token if token else ""))
        wait_for(b, lambda d: text(d, "conn") == "live", message="the event stream did not connect")
        return b

    def close(self):
        for b in self.browsers:
            b.quit()
        self.server.stop()


@pytest.fixture
def site():
    s = Site(resolve_access("127.0.0.1", 0))
    yield s
    s.close()


def a_report(tmp_path):
    report = tmp_path / "report"
    report.mkdir()
    (report / "index.html").write_text("<html><body><h1>Report of sadness_1</h1></body></html>")
    return str(report / "index.html")


def test_the_end_of_a_run_is_a_state_with_the_confirmed_best_and_the_report(site, tmp_path):
    state = site.state
    console, tablet = site.open("/"), site.open("/rate")
    state.run_update("starting", emotion="sadness", n_trials=4, source="launch")
    wait_for(console, lambda d: text(d, "run-status").startswith("starting"))
    state.run_update("running", run_dir=str(tmp_path))
    for i, obj in enumerate([0.12, 0.181, 0.17, 0.175]):
        state.add_trial(trial(i, obj))
    wait_for(console, lambda d: text(d, "run-trial") == "4 of 4 done", message=text(console, "run-trial"))
    state.run_update("cancelling", message="cancel asked through /borfeo/cancel_run")
    wait_for(console, lambda d: text(d, "run-status").startswith("cancelling"))
    # The confirmed pose is not the best single trial: the console says what best.yaml says.
    best = {"index": 3, "objective": 0.175, "rule": "confirmed"}
    state.run_update("writing_report", best=best)
    wait_for(console, lambda d: text(d, "run-status") == "writing the report: cancel asked through /borfeo/cancel_run")
    assert text(console, "run-trial") == "4 of 4 done"           # never "trial 5 of 4"
    assert text(console, "run-eta") == "–" and "writing" in text(console, "run-phase")
    assert text(console, "run-best") == "0.181 (trial 1)"
    assert text(console, "run-result").startswith("0.175 (trial 3; confirmed")
    assert not console.find_element("id", "run-report").is_displayed()
    wait_for(tablet, lambda d: "no more faces" in text(d, "question"), message=text(tablet, "question"))
    state.run_update("cancelled", message="cancelled after 4 trials", report=a_report(tmp_path), best=best)
    shows(console, "run-status", lambda t: t == "cancelled after 4 trials")
    wait_for(tablet, lambda d: text(d, "trial-title") == "The run is over")
    assert text(tablet, "question") == "The run was cancelled. Thank you for rating!"
    assert text(console, "headline") == "sadness, cancelled"
    console.save_screenshot(str(tmp_path / "console_cancelled.png"))
    link = console.find_element("id", "run-report")
    assert link.is_displayed() and link.get_attribute("href").endswith("/report/")
    console.get(link.get_attribute("href"))
    assert "Report of sadness_1" in console.find_element("tag name", "h1").text
    for status, words in (("done", "The run is done."), ("failed", "The run has stopped.")):
        state.run_update("starting", emotion="fear", n_trials=2, source="goal")
        state.run_update(status, message="it ended")
        wait_for(tablet, lambda d: text(d, "question").startswith(words), message=text(tablet, "question"))


def test_a_rating_window_counts_down_with_the_raters_still_needed(site):
    state, collector = site.state, site.collector
    state.run_update("starting", emotion="sadness", n_trials=3, source="launch")
    state.run_update("running")
    console, tablet = site.open("/"), site.open("/rate")
    tablet.find_element("id", "rater-id").send_keys("R1")
    tablet.find_element("id", "rater-save").click()
    collector.open(0, "sadness", ["sadness"], min_raters=2, timeout=30)
    shows(tablet, "countdown", lambda t: t.startswith("2 more raters needed, "))
    first = int(text(tablet, "countdown").split(", ")[1].split()[0])
    assert 27 <= first <= 30
    # It counts down between events (none come while nobody rates).
    wait_for(tablet, lambda d: int(text(d, "countdown").split(", ")[1].split()[0]) <= first - 2, timeout=10)
    assert text(console, "run-ratings").startswith("trial 0 awaits ratings: 0 of 2 raters, 2 more raters needed, ")
    tablet.execute_script("document.getElementById('rate-sadness-5').click()")
    tablet.find_element("id", "submit-rating").click()
    shows(tablet, "countdown", lambda t: t.startswith("1 more rater needed, "))
    assert text(tablet, "question") == "Thank you. Wait for the next face."
    shows(console, "run-ratings", lambda t: ", 1 more rater needed, " in t)


def test_the_last_error_says_when_it_happened_and_a_later_good_trial_clears_it(site):
    state = site.state
    console = site.open("/")
    state.run_update("starting", emotion="sadness", n_trials=5, source="launch")
    state.run_update("running")
    state.add_trial(trial(0, 0.2))
    failed = dict(trial(1, 0.3), objective=None, status="failed", failure_cause="rating",
                  failure="too few ratings: 0 of 1 raters rated trial 1 within 4 s")
    state.add_trial(failed)
    shows(console, "last-error", lambda t: t.startswith("rating, trial 1, "))
    assert text(console, "last-error").endswith(" ago: too few ratings: 0 of 1 raters rated trial 1 within 4 s")
    assert "failed (rating)" in text(console, "scores-title")
    state.add_trial(trial(2, 0.3))
    wait_for(console, lambda d: text(d, "last-error") == "none", message=text(console, "last-error"))
    # An unknown name is refused with the library's names cut to a few and a count.
    console.find_element("id", "expression-name").send_keys("no_such_pose")
    console.find_element("id", "set-expression").click()
    wait_for(console, lambda d: "and 37 more" in text(d, "control-msg"), message=text(console, "control-msg"))
    assert "name_07" in text(console, "control-msg") and "name_08" not in text(console, "control-msg")


def test_the_rater_url_is_a_qr_code_a_tablet_can_scan(tmp_path):
    access = resolve_access("0.0.0.0", 0, "lab-secret-1", public_host="192.0.2.7")
    site = Site(access)
    try:
        console = site.open("/")
        wait_for(console, lambda d: d.find_element("id", "rate-qr").is_displayed())
        url = site.state.live()["links"]["rate"]
        assert url == "http://192.0.2.7:%d/rate?token=lab-secret-1" % site.server.port
        png = console.find_element("id", "rate-qr").screenshot_as_png
        (tmp_path / "qr.png").write_bytes(png)
        assert decoded_qr(png) == url
        assert url in text(console, "rate-url")
    finally:
        site.close()


def test_on_loopback_the_console_says_a_tablet_cannot_open_it(site):
    console = site.open("/")
    wait_for(console, lambda d: "web_host:=0.0.0.0" in text(d, "rate-url"))
    assert not console.find_element("id", "rate-qr").is_displayed()


@pytest.mark.skipif(not have_browser(), reason="needs Debian's chromium")
def test_a_plain_headless_screenshot_of_the_console_finishes_while_the_camera_streams(tmp_path):
    site = Site(resolve_access("127.0.0.1", 0))
    stop = threading.Event()
    jpeg = cv2.imencode(".jpg", np.full((120, 160, 3), 90, np.uint8))[1].tobytes()

    def camera():
        while not stop.is_set():
            site.state.set_camera(jpeg, time.time())
            time.sleep(0.1)
    threading.Thread(target=camera, daemon=True).start()
    (tmp_path / "images").mkdir()
    cv2.imwrite(str(tmp_path / "images" / "trial_000.png"), np.zeros((60, 80, 3), np.uint8))
    site.state.run_update("starting", emotion="sadness", n_trials=3, source="launch")
    site.state.run_update("running", run_dir=str(tmp_path))
    site.state.add_trial(dict(trial(0, 0.4), image="images/trial_000.png"))
    out = tmp_path / "console.png"
    profile = tmp_path / "profile"
    try:
        proc = subprocess.run([CHROMIUM] + [f for f in FLAGS if f != "--headless"] +
                              ["--headless", "--user-data-dir=%s" % profile, "--screenshot=%s" % out,
                               site.server.local_url("/")],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("chromium --screenshot did not finish within 60 s: the page never ends loading")
    finally:
        stop.set()
        site.close()
    assert proc.returncode == 0, proc.stdout.decode(errors="replace")[-2000:]
    assert os.path.getsize(str(out)) > 10000
