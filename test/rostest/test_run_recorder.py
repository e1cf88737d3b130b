#!/usr/bin/env python3
"""run_recorder bags each run into its run directory, the camera throttled."""

import os
import time
import unittest

import numpy as np
import rosbag
import rospy
import rostest
from sensor_msgs.msg import Image

from borfeo.msg import EmotionScores, Trial
from borfeo_ros.run.bag import BAG_NAME, END_FILE
from borfeo_ros.run.trial_log import RUN
from borfeo_wiring.images import bgr_to_image_msg


class RunRecorder(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_run_recorder")
        cls.root = rospy.get_param("~runs_root")
        cls.camera = rospy.Publisher("/camera/image_raw", Image, queue_size=10)
        cls.trials = rospy.Publisher("/borfeo/trials", Trial, queue_size=10)
        cls.scores = rospy.Publisher("/borfeo/scores", EmotionScores, queue_size=10)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not all(
                p.get_num_connections() for p in (cls.camera, cls.trials, cls.scores)):
            time.sleep(0.1)
        assert all(p.get_num_connections() for p in (cls.camera, cls.trials, cls.scores)), "rosbag never subscribed"
        time.sleep(1.0)  # the throttle's output reaches rosbag too

    def run_once(self, name, n_trials, seconds):
        """What the optimizer does: a run directory, then topics, then summary.md."""
        run = os.path.join(self.root, name)
        os.makedirs(run)
        with open(os.path.join(run, RUN), "w") as f:
            f.write("emotion: sadness\n")
        frame = np.zeros((48, 64, 3), np.uint8)
        start = time.monotonic()
        sent = 0
        while time.monotonic() - start < seconds:
            self.camera.publish(bgr_to_image_msg(frame, rospy.Time.now()))
            if sent < n_trials and time.monotonic() - start > (sent + 1) * seconds / (n_trials + 1):
                self.trials.publish(Trial(index=sent, emotion="sadness"))
                self.scores.publish(EmotionScores(face_found=True))
                sent += 1
            time.sleep(0.05)  # 20 frames/s
        time.sleep(0.5)
        with open(os.path.join(run, END_FILE), "w") as f:
            f.write("done\n")
        bag = os.path.join(run, BAG_NAME)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not os.path.exists(bag):
            time.sleep(0.1)
        self.assertTrue(os.path.exists(bag), "no %s (run directory: %s)" % (BAG_NAME, os.listdir(run)))
        with rosbag.Bag(bag) as b:
            counts = {topic: info.message_count for topic, info in b.get_type_and_topic_info().topics.items()}
            trial_indices = [m.index for _, m, _ in b.read_messages(topics=["/borfeo/trials"])]
        return counts, trial_indices, seconds

    def test_each_run_gets_its_own_bag(self):
        counts, indices, seconds = self.run_once("sadness_a", 3, 4.0)
        self.assertEqual(indices, [0, 1, 2])
        self.assertEqual(counts["/borfeo/scores"], 3)
        # 20 frames/s in, throttled to 2/s: about 8 frames, far from 80
        self.assertGreaterEqual(counts["/borfeo/record/image_raw"], 4)
        self.assertLessEqual(counts["/borfeo/record/image_raw"], 2 * seconds + 2)
        self.assertNotIn("/camera/image_raw", counts)
        # an actionlib server records the next goal's run in a new bag
        counts, indices, _ = self.run_once("sadness_b", 1, 2.0)
        self.assertEqual(indices, [0])
        closed = [f for f in os.listdir(os.path.join(self.root, "bags")) if f.endswith(".bag")]
        self.assertEqual(closed, [], "bags left in bags/ (only the next recording, .active, belongs there)")


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_run_recorder", RunRecorder)
