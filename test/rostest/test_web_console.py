#!/usr/bin/env python3
"""The console on a real simulated run, driven from headless Chromium.

A run is started from the page's form; the console shows each trial as
/borfeo/trials publishes it, in two browsers; a second run is cancelled from
the page; a named expression is set from the page.
"""

import json
import os
import unittest
import urllib.request

import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from selenium.webdriver.support.ui import Select

from borfeo.msg import ActuatorState, OptimizeActionResult, Trial
from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from rostest_utils import Latest
from web_helpers import console_url, open_page, text, wait_for

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def state():
    with urllib.request.urlopen(console_url("/api/state"), timeout=10) as r:
        return json.loads(r.read())


def start_from_page(browser, emotion, n_trials, seed):
    Select(browser.find_element("id", "start-emotion")).select_by_value(emotion)
    field = browser.find_element("name", "n_trials")
    field.clear()
    field.send_keys(str(n_trials))
    browser.find_element("name", "seed").send_keys(str(seed))
    browser.find_element("id", "start").click()
    wait_for(browser, lambda d: text(d, "control-msg").startswith("goal sent"),
             message="start: %s" % text(browser, "control-msg"))


class WebConsole(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_web_console")
        cls.trials = Latest("/borfeo/trials", Trial)
        cls.results = Latest("/borfeo/optimize/result", OptimizeActionResult)
        cls.actuator = Latest("/borfeo/actuator_state", ActuatorState)
        cls.browsers = [open_page("/"), open_page("/")]

    @classmethod
    def tearDownClass(cls):
        for b in cls.browsers:
            b.quit()

    def test_1_the_console_shows_a_run_started_from_it_as_it_happens(self):
        first, second = self.browsers
        wait_for(first, lambda d: d.find_element("id", "start-emotion").get_attribute("value") == "sadness")
        start_from_page(first, "sadness", 4, 2)
        seen, messages = [], []
        for k in range(1, 5):
            msg = self.trials.wait_for(lambda m: m.index == k - 1, timeout=120)
            self.assertIsNotNone(msg, "trial %d never came" % (k - 1))
            messages.append(msg)
            # Each browser shows the trial count and its scores while the run goes on.
            for b in (first, second):
                wait_for(b, lambda d: ("(%d of 4 done)" % k) in text(d, "run-trial") or
                         text(d, "run-trial") == "%d of 4 done" % k,
                         message="trial %d: %s" % (k, text(b, "run-trial")))
            seen.append(text(first, "scores-title"))
        self.assertTrue(all("Scores of trial" in s for s in seen), seen)
        result = self.results.wait_for(lambda m: m.status.status == GoalStatus.SUCCEEDED, timeout=60)
        self.assertIsNotNone(result, "the run did not succeed")
        for b in (first, second):
            wait_for(b, lambda d: text(d, "run-status").startswith("done"), message=text(b, "run-status"))
        s = state()
        self.assertEqual([t["index"] for t in s["trials"]], [0, 1, 2, 3])
        self.assertEqual(s["run"]["run_dir"], result.result.run_dir)
        with open(os.path.join(result.result.run_dir, "trials.jsonl")) as f:
            on_disk = [json.loads(line) for line in f]
        for shown, written, msg in zip(s["trials"], on_disk, messages):
            self.assertAlmostEqual(shown["objective"], written["objective"], places=5)
            self.assertEqual(shown["image"], written["image"])
            # The message names its run and image, so no reader guesses them.
            self.assertEqual((msg.run_dir, msg.image), (result.result.run_dir, written["image"]))
        # The best expression's image is the one the run saved.
        best = s["best"][0]
        self.assertEqual(best["objective"], max(t["objective"] for t in on_disk))
        # The run's best is best.yaml's (the confirmed pose may not be the best observed one).
        with open(os.path.join(result.result.run_dir, "best.yaml")) as f:
            chosen = yaml.safe_load(f)
        self.assertEqual(s["run"]["best"]["index"], chosen["index"])
        self.assertAlmostEqual(s["run"]["best"]["objective"], chosen["objective"], places=5)
        self.assertTrue(text(first, "run-result").startswith("%.3f (trial %d" % (chosen["objective"], chosen["index"])),
                        text(first, "run-result"))
        images = first.find_elements("css selector", "#best img")
        self.assertEqual(len(images), min(3, len(on_disk)))
        self.assertTrue(first.execute_script("return arguments[0].naturalWidth > 0", images[0]))
        self.assertTrue(first.execute_script("return document.getElementById('camera').naturalWidth > 0"))
        self.assertEqual(text(first, "run-trial"), text(second, "run-trial"))

    def test_2_cancel_from_the_page_ends_the_run(self):
        first, second = self.browsers
        self.trials.clear()
        start_from_page(first, "happiness", 60, 1)
        self.assertIsNotNone(self.trials.wait_for(lambda m: m.index >= 1, timeout=120), "no trials")
        first.find_element("id", "cancel").click()
        wait_for(first, lambda d: text(d, "control-msg").startswith("cancel sent"),
                 message=text(first, "control-msg"))
        result = self.results.wait_for(lambda m: m.status.status == GoalStatus.PREEMPTED, timeout=60)
        self.assertIsNotNone(result, "the run was not cancelled")
        self.assertLess(result.result.trials_done, 60)
        for b in (first, second):
            wait_for(b, lambda d: text(d, "run-status").startswith("cancelled"))
        # Cancelling again is refused with a reason, and nothing breaks.
        first.find_element("id", "cancel").click()
        wait_for(first, lambda d: text(d, "control-msg") == "no run is going on")

    def test_3_set_a_named_expression_from_the_page(self):
        first = self.browsers[0]
        field = first.find_element("id", "expression-name")
        field.clear()
        field.send_keys("no_such_pose")
        first.find_element("id", "set-expression").click()
        wait_for(first, lambda d: "no_such_pose" in text(d, "control-msg") and
                 "error" in d.find_element("id", "control-msg").get_attribute("class"))
        field.clear()
        field.send_keys("prototype_surprise")
        first.find_element("id", "set-expression").click()
        wait_for(first, lambda d: "error" not in d.find_element("id", "control-msg").get_attribute("class")
                 and text(d, "control-msg"), message=text(first, "control-msg"))
        robot = load_robot(os.path.join(PKG, "config", "nikola.yaml"))
        want = list(ExpressionLibrary(robot, robot.expression_file).get("prototype_surprise"))
        moved = self.actuator.wait_for(lambda m: list(bytearray(m.target)) == want, timeout=10)
        self.assertIsNotNone(moved, "the face did not take prototype_surprise")


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_web_console", WebConsole)
