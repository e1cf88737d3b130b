#!/usr/bin/env python3
"""People in the loop: objective human, a scripted rater rates every trial through the /rate
page's form; and objective preference (test_web_preference.py), in the same launch.

min_raters is 2: R1 rates on the page, R2 through the API. Around them the
API refuses what it must (no trial awaiting, wrong trial, out of range,
unknown emotion, duplicate, late) and the run goes on after each. At the
end trials.jsonl holds exactly those ratings and objectives.
"""

import json
import os
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

from borfeo.msg import OptimizeAction, OptimizeGoal, RatingRequest
from rostest_utils import Latest
from test_web_preference import PreferenceObjective
from web_helpers import call_json, open_page, rate_on_page, text, wait_for

N_TRIALS = 3
PAGE_VALUES = [2, 7, 4]     # R1, through the form
API_VALUES = [3, 6, 1]      # R2, through POST /api/ratings


def post_rating(trial, rater, ratings):
    return call_json("/api/ratings", {"trial": trial, "rater": rater, "ratings": ratings})


class HumanObjective(unittest.TestCase):
    def refused(self, trial, rater, ratings, status, code):
        got_status, body = post_rating(trial, rater, ratings)
        self.assertEqual((got_status, body.get("code")), (status, code), body)
        self.assertTrue(body["error"])
        return body["error"]

    def test_a_rated_run(self):
        requests = Latest("/borfeo/rating_request", RatingRequest)
        client = actionlib.SimpleActionClient("/borfeo/optimize", OptimizeAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(60)), "no /borfeo/optimize")
        tablet, console = open_page("/rate"), open_page("/")
        try:
            self.refused(0, "R1", {"sadness": 4}, 409, "not_awaiting")
            tablet.find_element("id", "rater-id").send_keys("R1")
            tablet.find_element("id", "rater-save").click()
            client.send_goal(OptimizeGoal(emotion="sadness", n_trials=N_TRIALS, n_initial=2, seed=1))
            for k in range(N_TRIALS):
                self.assertIsNotNone(requests.wait_for(lambda m: m.awaiting and m.trial == k, timeout=120),
                                     "trial %d never awaited ratings" % k)
                wait_for(tablet, lambda d: d.find_element("id", "rating-form").is_displayed()
                         and text(d, "trial-title") == "Trial %d" % k, message=text(tablet, "trial-title"))
                self.assertEqual(text(tablet, "question"), "How sad does the robot's face look?")
                wait_for(console, lambda d: text(d, "run-ratings") == "trial %d awaits ratings: 0 of 2 raters, "
                         "2 more raters needed" % k, message=text(console, "run-ratings"))
                self.refused(k + 1, "R9", {"sadness": 4}, 409, "wrong_trial")
                self.refused(k, "R9", {"sadness": 8}, 400, "out_of_range")
                self.refused(k, "R9", {"sadness": 2.5}, 400, "out_of_range")
                self.refused(k, "R9", {"joy": 4}, 400, "unknown_emotion")
                rate_on_page(tablet, k, "sadness", PAGE_VALUES[k])      # R1 rates on the page, as a person would
                wait_for(tablet, lambda d: "counted" in text(d, "rating-msg"), message=text(tablet, "rating-msg"))
                self.assertIn("one rating per rater", self.refused(k, "R1", {"sadness": 1}, 409, "duplicate"))
                status, body = post_rating(k, "R2", {"sadness": API_VALUES[k]})
                self.assertEqual(status, 201, body)
                self.assertIn("finished", self.refused(k, "R3", {"sadness": 5}, 409, "late"))
            self.assertTrue(client.wait_for_result(rospy.Duration(120)), "the run did not end")
            self.assertEqual(client.get_state(), GoalStatus.SUCCEEDED, client.get_result().message)
            self.refused(N_TRIALS, "R1", {"sadness": 4}, 409, "not_awaiting")
            run_dir = client.get_result().run_dir
            with open(os.path.join(run_dir, "trials.jsonl")) as f:
                trials = [json.loads(line) for line in f]
            self.assertEqual([t["index"] for t in trials], list(range(N_TRIALS)))
            for k, t in enumerate(trials):
                self.assertEqual([(r["rater"], r["ratings"]) for r in t["ratings"]],
                                 [("R1", {"sadness": PAGE_VALUES[k]}), ("R2", {"sadness": API_VALUES[k]})])
                mean = (PAGE_VALUES[k] + API_VALUES[k]) / 2.0
                self.assertAlmostEqual(t["objective"], (mean - 1) / 6.0, places=6)
                self.assertEqual(t["human"]["summary"]["sadness"]["mean"], mean)
                self.assertEqual(set(t["machine"]["scores"]), set(t["scores"]))
                self.assertEqual(t["status"], "ok")
            # The console shows the same objectives.
            shown = call_json("/api/state")[1]["trials"]
            self.assertEqual([round(s["objective"], 5) for s in shown], [round(t["objective"], 5) for t in trials])
            self.assertEqual([len(s["ratings"]) for s in shown], [2] * N_TRIALS)
        finally:
            tablet.quit()
            console.quit()


class PeopleInTheLoop(HumanObjective, PreferenceObjective):
    """Both runs, one after the other, on web_human.test's one simulated face."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_web_human")


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_web_human", PeopleInTheLoop)
