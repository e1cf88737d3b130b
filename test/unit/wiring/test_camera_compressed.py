"""The JPEG twin of a camera topic (borfeo_wiring.images): decodes to the frame, honours the quality,
and costs nothing while nobody subscribes."""

import cv2
import numpy as np
import pytest

from borfeo_wiring import images


def frame():
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), (0, 0), 3)
    cv2.circle(img, (80, 60), 30, (40, 200, 90), -1)
    return img


def decode(msg):
    return cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)


def test_the_message_decodes_to_the_frame():
    import rospy
    img = frame()
    msg = images.bgr_to_compressed_msg(img, rospy.Time(12, 5), "face_camera", quality=90)
    assert msg.format == "jpeg" and msg.header.frame_id == "face_camera" and msg.header.stamp == rospy.Time(12, 5)
    out = decode(msg)
    assert out.shape == img.shape
    assert np.abs(out.astype(int) - img.astype(int)).mean() < 3.0


def test_a_lower_quality_is_smaller():
    import rospy
    sizes = [len(images.bgr_to_compressed_msg(frame(), rospy.Time(0), quality=q).data) for q in (10, 50, 95)]
    assert sizes[0] < sizes[1] < sizes[2]


@pytest.mark.parametrize("bad", [0, 101, 50.5, True, "80", None])
def test_jpeg_quality_outside_1_to_100_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="~jpeg_quality"):
        images.jpeg_quality(bad)


def test_jpeg_quality_takes_whole_numbers():
    assert images.jpeg_quality(80) == 80 and images.jpeg_quality(1.0) == 1 and images.jpeg_quality(100) == 100


class FakePublisher:
    def __init__(self, topic, msg_type, queue_size):
        self.topic, self.msg_type, self.sent, self.connections = topic, msg_type, [], 0

    def get_num_connections(self):
        return self.connections

    def publish(self, msg):
        self.sent.append(msg)


def test_frames_are_encoded_only_while_someone_subscribes(monkeypatch):
    import rospy
    from sensor_msgs.msg import CompressedImage
    monkeypatch.setattr(images.rospy, "Publisher", FakePublisher)
    pub = images.CompressedImagePublisher("camera/image_raw", 60)
    assert pub.pub.topic == "camera/image_raw/compressed" and pub.pub.msg_type is CompressedImage
    encoded = []
    real = images.bgr_to_compressed_msg
    monkeypatch.setattr(images, "bgr_to_compressed_msg", lambda *a: encoded.append(a) or real(*a))
    assert pub.publish(frame(), rospy.Time(1)) is False
    assert not encoded and not pub.pub.sent
    pub.pub.connections = 1
    assert pub.publish(frame(), rospy.Time(2), "cam") is True
    assert len(encoded) == 1 and encoded[0][3] == 60
    assert pub.pub.sent[0].header.stamp == rospy.Time(2) and decode(pub.pub.sent[0]).shape == (120, 160, 3)
