#!/usr/bin/env python3
"""A run launched with ~emotion (no actionlib goal), cancelled from the console's page.

The page shows cancelling, then the report being written, then cancelled with the run's
best as best.yaml says it and a link to the report; the one-run node stays up
(~stay_after_run, what optimize.launch web:=true sets), so the page stays live and
/rate says the run is over. The console is bound for the lab's network: its token is
kept in runs_root/web_token and its QR code is the rater's URL, with an address a
tablet can open.
"""

import json
import os
import stat
import time
import unittest
import urllib.request

import rospy
import rostest
import yaml
from selenium.common.exceptions import TimeoutException

from borfeo.msg import RunState, Trial
from rostest_utils import Latest
from web_helpers import console_url, decoded_qr, open_page, screenshots_dir, shows, text, wait_for


class LaunchedRun(unittest.TestCase):
    def test_cancel_a_launched_run_from_the_page(self):
        rospy.init_node("test_web_launched")
        shots = screenshots_dir()
        trials = Latest("/borfeo/trials", Trial)
        states = Latest("/borfeo/run_state", RunState)
        console_url("/")                                  # the node listens: its token is kept
        token_file = os.path.join(rospy.get_param("~runs_root"), "web_token")
        self.assertEqual(stat.S_IMODE(os.stat(token_file).st_mode), 0o600)
        with open(token_file) as f:
            token = f.read().strip()
        console, tablet = open_page("/", token), open_page("/rate", token)
        try:
            with urllib.request.urlopen(console_url("/api/state", token=token), timeout=10) as r:
                links = json.loads(r.read())["links"]
            self.assertTrue(links["reachable"] and links["rate"].endswith("/rate?token=" + token), links)
            self.assertNotIn("127.0.0.1", links["rate"])
            self.assertNotIn("this machine", links["rate"])
            qr = console.find_element("id", "rate-qr")
            wait_for(console, lambda d: qr.is_displayed())

            read = [""]

            def reads_the_url(_driver):
                read[0] = decoded_qr(qr.screenshot_as_png)
                return read[0] == links["rate"]
            # The code is drawn after the element shows (on a loaded machine, a frame or two
            # later), and the first trial's card above it moves it: the assertion takes the
            # read that passed, not another screenshot that may catch the page mid-move.
            try:
                wait_for(console, reads_the_url, timeout=30)
            except TimeoutException:                  # the assertion says what it read, the page shows it
                console.save_screenshot(os.path.join(shots, "console_tablet_unread.png"))
            self.assertEqual(read[0], links["rate"], "the QR code (console_tablet_unread.png in %s)" % shots)
            qr.find_element("xpath", "..").screenshot(os.path.join(shots, "console_tablet.png"))
            self.assertIsNotNone(trials.wait_for(lambda m: m.index >= 1, timeout=180), "no trials")
            shows(console, "run-status", lambda t: t == "running")
            console.save_screenshot(os.path.join(shots, "console_running.png"))
            console.find_element("id", "cancel").click()
            # A launched run has no goal: the optimizer's own cancel stops it all the same.
            shows(console, "control-msg", lambda t: t.startswith("cancel sent"), 10)
            seen = states.seen(lambda m: m.state == "cancelling", timeout=30)
            self.assertIsNotNone(seen, "the node never said cancelling")
            self.assertIsNotNone(states.seen(lambda m: m.state == "writing_report", timeout=60))
            ended = states.wait_for(lambda m: m.state == "cancelled", timeout=240)
            self.assertIsNotNone(ended, "the run did not end as cancelled")
            shows(console, "run-status", lambda t: t.startswith("cancelled"))
            with open(os.path.join(ended.run_dir, "best.yaml")) as f:
                best = yaml.safe_load(f)
            with open(os.path.join(ended.run_dir, "outcome.yaml")) as f:
                outcome = yaml.safe_load(f)
            self.assertEqual(outcome["outcome"], "cancelled")
            self.assertTrue(outcome["report"] and os.path.isfile(outcome["report"]), outcome)
            shows(console, "run-result", lambda t: t.startswith("%.3f (trial %d" % (best["objective"], best["index"])))
            link = console.find_element("id", "run-report")
            self.assertTrue(link.is_displayed())
            shows(tablet, "trial-title", lambda t: t == "The run is over")
            self.assertEqual(text(tablet, "question"), "The run was cancelled. Thank you for rating!")
            # The node stays up after its run: the page is still live a while later.
            time.sleep(5)
            self.assertEqual(text(console, "conn"), "live")
            self.assertEqual(text(console, "run-trial"), "%d of 60 done" % ended.trials_done)
            console.execute_script("window.scrollTo(0, 0)")
            console.save_screenshot(os.path.join(shots, "console_cancelled.png"))
            tablet.save_screenshot(os.path.join(shots, "rate_over.png"))
            console.get(link.get_attribute("href"))
            self.assertIn("surprise", console.find_element("tag name", "body").text)
        finally:
            console.quit()
            tablet.quit()


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_web_launched", LaunchedRun)
