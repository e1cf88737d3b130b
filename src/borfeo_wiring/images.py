"""Image messages <-> numpy arrays, without cv_bridge on the hot path; the JPEG twin of a camera topic."""

import cv2
import numpy as np
import rospy
from sensor_msgs.msg import CameraInfo, CompressedImage, Image

# CompressedImage.format of JPEG frames, as image_transport's compressed plugin names the codec
# (its subscriber reads a format without a "; <encoding>" part as bgr8, what a camera sends here).
JPEG_FORMAT = "jpeg"
DEFAULT_JPEG_QUALITY = 80


def bgr_to_image_msg(bgr, stamp, frame_id="camera"):
    msg = Image(height=bgr.shape[0], width=bgr.shape[1], encoding="bgr8", is_bigendian=0,
                step=bgr.shape[1] * 3, data=np.ascontiguousarray(bgr, dtype=np.uint8).tobytes())
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


def jpeg_quality(value):
    """~jpeg_quality as an int in 1..100; ValueError that names the parameter otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value) \
            or not 1 <= value <= 100:
        raise ValueError("~jpeg_quality must be an integer from 1 to 100, got %r" % (value,))
    return int(value)


def bgr_to_compressed_msg(bgr, stamp, frame_id="camera", quality=DEFAULT_JPEG_QUALITY):
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(bgr, dtype=np.uint8), [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError("the frame (%s) cannot be JPEG-encoded" % (bgr.shape,))
    msg = CompressedImage(format=JPEG_FORMAT, data=buf.tobytes())
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


class CompressedImagePublisher:
    """``<image topic>/compressed``, image_transport's name for a topic's JPEG frames, for tools on
    other machines (a raw 640x480 stream is 27 MB/s). A frame is encoded only while someone
    subscribes, so a camera nobody watches remotely spends nothing on it."""

    def __init__(self, image_topic, quality=DEFAULT_JPEG_QUALITY):
        self.quality = jpeg_quality(quality)
        self.pub = rospy.Publisher(image_topic + "/compressed", CompressedImage, queue_size=2)

    def publish(self, bgr, stamp, frame_id="camera"):
        """Send the frame as JPEG if anyone listens; True when it was sent."""
        if self.pub.get_num_connections() == 0:
            return False
        self.pub.publish(bgr_to_compressed_msg(bgr, stamp, frame_id, self.quality))
        return True


def camera_info(width, height, stamp, frame_id="camera", fov_scale=1.0):
    """A plain pinhole model (no calibration is needed to score faces)."""
    f = float(width) * fov_scale
    info = CameraInfo(width=width, height=height, distortion_model="plumb_bob",
                      D=[0.0] * 5, K=[f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1],
                      R=[1, 0, 0, 0, 1, 0, 0, 0, 1], P=[f, 0, width / 2.0, 0, 0, f, height / 2.0, 0, 0, 0, 1, 0])
    info.header.stamp = stamp
    info.header.frame_id = frame_id
    return info
