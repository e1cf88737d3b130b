#!/usr/bin/env python3
"""camera_node publishes the calibration ~camera_info_url names, or its fixed model."""

import os
import time
import unittest

import rospy
import rostest
import yaml
from sensor_msgs.msg import CameraInfo, Image

from rostest_utils import Latest

CALIBRATION = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                           "fixtures", "camera", "webcam_640x480.yaml")


class CameraInfoTopic(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_camera_info")
        cls.info = {ns: Latest("/%s/camera/camera_info" % ns, CameraInfo) for ns in ("calibrated", "uncalibrated")}
        cls.image = {ns: Latest("/%s/camera/image_raw" % ns, Image) for ns in ("calibrated", "uncalibrated")}
        with open(CALIBRATION) as f:
            cls.file = yaml.safe_load(f)  # read here with PyYAML, not with the node's parser

    def first(self, latest):
        msg = latest.wait_for(lambda m: True, 30)
        self.assertIsNotNone(msg, "nothing published")
        return msg

    def test_the_calibration_file_is_published(self):
        info = self.first(self.info["calibrated"])
        f = self.file
        self.assertEqual((info.width, info.height), (f["image_width"], f["image_height"]))
        self.assertEqual(info.distortion_model, f["distortion_model"])
        for field, key in (("K", "camera_matrix"), ("D", "distortion_coefficients"),
                           ("R", "rectification_matrix"), ("P", "projection_matrix")):
            self.assertEqual(list(getattr(info, field)), [float(v) for v in f[key]["data"]], field)
        self.assertEqual(info.header.frame_id, "face_camera")

    def test_the_info_carries_the_stamp_of_its_frame(self):
        info = self.first(self.info["calibrated"])
        self.assertGreater(info.header.stamp.to_sec(), 0)
        # The two subscriptions connect at different moments and deliver on separate
        # connections, so look for any info whose frame also arrived (in either order).
        deadline = time.monotonic() + 10
        shared = set()
        while time.monotonic() < deadline and not shared:
            images = {m.header.stamp for _, m in list(self.image["calibrated"].history)}
            infos = {m.header.stamp for _, m in list(self.info["calibrated"].history)}
            shared = images & infos
            time.sleep(0.05)
        self.assertTrue(shared, "no camera_info carries the stamp of a frame that arrived")

    def test_without_a_url_the_fixed_pinhole_model_is_kept(self):
        info = self.first(self.info["uncalibrated"])
        image = self.first(self.image["uncalibrated"])
        self.assertEqual((info.width, info.height), (image.width, image.height))
        w, h = float(image.width), float(image.height)
        self.assertEqual(list(info.K), [w, 0, w / 2, 0, w, h / 2, 0, 0, 1])
        self.assertEqual(list(info.D), [0.0] * 5)
        self.assertNotEqual(list(info.K), [float(v) for v in self.file["camera_matrix"]["data"]])


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_camera_info", CameraInfoTopic)
