"""The console and rater pages in a real headless Chromium, against the real app.

Ratings go through the page's own form into a real RatingCollector, and the
RatedScorer (the loop's scorer for objective human) returns what was rated.
"""

import threading

import cv2
import numpy as np
import pytest

from borfeo_ros.run.ratings_collector import RatedScorer, RatingCollector
from borfeo_web.access import resolve_access
from borfeo_web.console import Controls, EventHub, connect, make_console_app
from borfeo_web.server import WebServer
from borfeo_web.state import ConsoleState
from test_web_api import trial
from test_web_ratings_collector import Machine
from web_browser import new_browser, wait_for


class CollectorControls(Controls):
    def __init__(self, collector):
        self.collector = collector

    def submit_rating(self, trial, rater, ratings):
        return self.collector.submit(trial, rater, ratings)


@pytest.fixture
def site():
    collector = RatingCollector()
    state = ConsoleState()
    collector._on_change = state.set_ratings
    hub = EventHub(interval=0.05)
    server = WebServer(make_console_app(state, CollectorControls(collector), hub),
                       resolve_access("127.0.0.1", 0), shutdown_timeout=0.5).start()
    connect(state, server, hub)
    browsers = []

    def browser():
        b = new_browser()
        browsers.append(b)
        return b

    yield server, state, collector, browser
    for b in browsers:
        b.quit()
    server.stop()


def text(driver, element_id):
    return driver.find_element("id", element_id).get_attribute("textContent").strip()


def test_two_browsers_follow_the_run_as_trials_arrive(site):
    server, state, _, browser = site
    first, second = browser(), browser()
    first.get(server.local_url("/"))
    wait_for(first, lambda d: text(d, "conn") == "live")
    state.run_started("sadness", 5, "action")
    for i, obj in enumerate([0.21, 0.64, 0.43]):
        state.add_trial(trial(i, obj))
    # Trials count from 0, as in the trial log and the plots.
    wait_for(first, lambda d: text(d, "run-trial") == "trial 3 (3 of 5 done)", message=text(first, "run-trial"))
    assert text(first, "run-best") == "0.640 (trial 1)"
    assert "Scores of trial 2" in text(first, "scores-title")
    second.get(server.local_url("/"))  # joins late: gets everything from the snapshot
    wait_for(second, lambda d: text(d, "run-trial") == "trial 3 (3 of 5 done)")
    state.add_trial(trial(3, 0.9))
    for b in (first, second):
        wait_for(b, lambda d: text(d, "run-best") == "0.900 (trial 3)")
        points = b.execute_script("return document.querySelector('#chart .u-over') !== null")
        assert points
    first.refresh()  # a reload loses nothing
    wait_for(first, lambda d: text(d, "run-best") == "0.900 (trial 3)")
    # The camera frame shows (an MJPEG stream), and newer ones replace it: frames come
    # continuously, as from a camera (Chromium shows each once the next has arrived).
    for width in (160, 200):
        jpeg = cv2.imencode(".jpg", np.zeros((120, width, 3), np.uint8))[1].tobytes()
        for b in (first, second):
            wait_for(b, lambda d: state.set_camera(jpeg, 1.0) or d.execute_script(
                "return document.getElementById('camera').naturalWidth") == width,
                message="camera frame %d px" % width)


def test_a_rater_rates_through_the_form_and_the_scorer_gets_exactly_that(site):
    server, state, collector, browser = site
    state.run_started("sadness", 2, "action")
    tablet = browser()
    tablet.get(server.local_url("/rate"))
    wait_for(tablet, lambda d: text(d, "conn") == "live")
    tablet.find_element("id", "rater-id").send_keys("R7")
    tablet.find_element("id", "rater-save").click()
    wait_for(tablet, lambda d: text(d, "who") == "rater R7")

    scores = []
    scorer = RatedScorer(collector, Machine(), "sadness", trial_index=lambda: len(scores))
    # daemon: a failed wait must not leave a thread that keeps pytest from exiting
    loop = threading.Thread(target=lambda: [scores.append(scorer(0.0)) for _ in range(2)], daemon=True)
    loop.start()
    for k, value in enumerate((2, 6)):
        wait_for(tablet, lambda d: d.find_element("id", "rating-form").is_displayed())
        assert text(tablet, "question") == "How sad does the robot's face look?"
        tablet.execute_script("document.getElementById('rate-sadness-%d').click()" % value)
        tablet.find_element("id", "submit-rating").click()
        # The rating reached the scorer (the page may already show the next trial's question).
        wait_for(tablet, lambda d: len(scores) > k)
    loop.join(30)
    assert not loop.is_alive(), "the scorer is still waiting for ratings"
    assert [s.record["ratings"][0]["ratings"] for s in scores] == [{"sadness": 2}, {"sadness": 6}]
    assert [s.record["ratings"][0]["rater"] for s in scores] == ["R7", "R7"]
    tablet.refresh()  # the id is kept by the browser
    wait_for(tablet, lambda d: text(d, "who") == "rater R7")


def test_behind_a_token_the_pages_stream_after_one_visit_with_it():
    state = ConsoleState()
    hub = EventHub(interval=0.05)
    server = WebServer(make_console_app(state, Controls(), hub), resolve_access("127.0.0.1", 0, "lab-secret-1"),
                       shutdown_timeout=0.5).start()
    connect(state, server, hub)
    browser = new_browser()
    try:
        browser.get(server.local_url("/"))
        assert "needs its access token" in browser.find_element("tag name", "body").text
        browser.get(server.local_url("/?token=lab-secret-1"))
        wait_for(browser, lambda d: text(d, "conn") == "live")
        browser.get(server.local_url("/rate"))  # the cookie carries the token from now on
        wait_for(browser, lambda d: text(d, "conn") == "live")
        state.run_started("fear", 3, "action")
        wait_for(browser, lambda d: text(d, "trial-title") == "The robot is moving")
    finally:
        browser.quit()
        server.stop()
