#!/usr/bin/env python3
"""objective human, rating_timeout 15, min_raters 2: people's time is never lost.

R1 rates trial 0 on /rate while the page counts down and says one more rater is
needed; nobody else rates. Each trial closes as failed with failure_cause rating,
its frame on disk, the machine's scores and the rating that came; the console shows
the last error; after three in a row the run ends failed, and both pages say so.
"""

import json
import os
import unittest

import rospy
import rostest

from borfeo.msg import RatingRequest, RunState
from rostest_utils import Latest
from web_helpers import open_page, rate_on_page, screenshots_dir, shows, text


def seconds_left(countdown):
    """The seconds in "1 more rater needed, 4 s left"."""
    return int(countdown.rsplit(", ", 1)[1].split()[0])


class RatingTimeout(unittest.TestCase):
    def test_unrated_trials_keep_their_face_and_say_why(self):
        rospy.init_node("test_web_rating_timeout")
        shots = screenshots_dir()
        requests = Latest("/borfeo/rating_request", RatingRequest)
        states = Latest("/borfeo/run_state", RunState)
        tablet, console = open_page("/rate"), open_page("/")
        try:
            tablet.find_element("id", "rater-id").send_keys("R1")
            tablet.find_element("id", "rater-save").click()
            self.assertIsNotNone(requests.wait_for(lambda m: m.awaiting and m.trial == 0, timeout=180),
                                 "trial 0 never awaited ratings")
            shows(tablet, "countdown", lambda t: t.startswith("2 more raters needed, "), 10)
            rate_on_page(tablet, 0, "sadness", 6)
            shows(tablet, "countdown", lambda t: t.startswith("1 more rater needed, "), 10)
            first = seconds_left(text(tablet, "countdown"))
            self.assertLessEqual(first, 15)
            # It counts down while nobody rates (no event comes then), still on trial 0.
            shows(tablet, "countdown", lambda t: t.startswith("1 more rater needed, ") and seconds_left(t) < first, 5)
            shows(console, "run-ratings", lambda t: t.startswith("trial 0 awaits ratings: 1 of 2 raters, "
                                                                 "1 more rater needed, "), 10)
            tablet.save_screenshot(os.path.join(shots, "rate_countdown.png"))
            console.save_screenshot(os.path.join(shots, "console_countdown.png"))
            shows(console, "last-error", lambda t: t.startswith("rating, trial 0, ") and "too few ratings" in t, 30)
            ended = states.wait_for(lambda m: m.state == "failed", timeout=120)
            self.assertIsNotNone(ended, "the run did not end after three unrated trials")
            self.assertIn("3 trials in a row failed", ended.message)
            shows(console, "run-status", lambda t: t.startswith("failed: "))
            shows(tablet, "trial-title", lambda t: t == "The run is over")
            with open(os.path.join(ended.run_dir, "trials.jsonl")) as f:
                trials = [json.loads(line) for line in f]
            self.assertEqual([t["index"] for t in trials], [0, 1, 2])
            for t in trials:
                self.assertEqual((t["status"], t["failure_cause"]), ("failed", "rating"), t["failure"])
                self.assertIn("too few ratings", t["failure"])
                self.assertIsNone(t["objective"])
                self.assertTrue(t["face_found"] and t["machine"]["face_found"])
                self.assertTrue(t["image"] and os.path.isfile(os.path.join(ended.run_dir, t["image"])), t["image"])
                self.assertEqual(t["scores"], t["machine"]["scores"])
                self.assertGreater(sum(t["scores"].values()), 0.5)
            self.assertEqual([(r["rater"], r["ratings"]) for r in trials[0]["ratings"]], [("R1", {"sadness": 6})])
            self.assertEqual([t["ratings"] for t in trials[1:]], [[], []])
            # The console shows the machine's scores of an unrated trial, not zeros.
            self.assertIn("failed (rating)", text(console, "scores-title"))
            console.save_screenshot(os.path.join(shots, "console_failed.png"))
        finally:
            tablet.quit()
            console.quit()


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_web_rating_timeout", RatingTimeout)
