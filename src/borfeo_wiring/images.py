"""Image messages <-> numpy arrays, without cv_bridge on the hot path."""

import numpy as np
from sensor_msgs.msg import CameraInfo, Image


def bgr_to_image_msg(bgr, stamp, frame_id="camera"):
    msg = Image(height=bgr.shape[0], width=bgr.shape[1], encoding="bgr8", is_bigendian=0,
                step=bgr.shape[1] * 3, data=np.ascontiguousarray(bgr, dtype=np.uint8).tobytes())
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


def camera_info(width, height, stamp, frame_id="camera", fov_scale=1.0):
    """A plain pinhole model (no calibration is needed to score faces)."""
    f = float(width) * fov_scale
    info = CameraInfo(width=width, height=height, distortion_model="plumb_bob",
                      D=[0.0] * 5, K=[f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1],
                      R=[1, 0, 0, 0, 1, 0, 0, 0, 1], P=[f, 0, width / 2.0, 0, 0, f, height / 2.0, 0, 0, 0, 1, 0])
    info.header.stamp = stamp
    info.header.frame_id = frame_id
    return info
