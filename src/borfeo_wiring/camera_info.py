"""A camera's CameraInfo from `~camera_info_url`, read as ROS drivers read it.

The URL follows camera_info_manager's rules (borfeo_ros.scoring.camera_info_url); the
file (camera_calibration's YAML, or INI) is parsed by camera_calibration_parsers
(Debian: python3-camera-calibration-parsers; Noetic:
ros-noetic-camera-calibration-parsers), the parser camera_info_manager uses.
Without a URL a node keeps the fixed pinhole model of images.camera_info.

    template = load_camera_info(url, camera_name)     # once; CameraInfoError if unusable
    info_pub.publish(stamped(template, stamp, frame_id))
"""

import copy

import rospkg
from camera_calibration_parsers import readCalibration

from borfeo_ros.scoring.camera_info_url import CameraInfoUrlError, resolve_camera_info_url


class CameraInfoError(ValueError):
    """The calibration named by camera_info_url cannot be used."""


def _package_path(name):
    try:
        return rospkg.RosPack().get_path(name)
    except rospkg.ResourceNotFound as e:
        raise LookupError(str(e))


def load_camera_info(url, camera_name="camera"):
    """The CameraInfo in the file ``url`` names (header left empty), or None for an empty URL."""
    try:
        path = resolve_camera_info_url(url, camera_name, _package_path, rospkg.get_ros_home())
    except CameraInfoUrlError as e:
        raise CameraInfoError(str(e))
    if path is None:
        return None
    parsed = readCalibration(path)
    if parsed is None or parsed[1] is None:
        raise CameraInfoError("camera_info_url %r: %s is not a calibration camera_calibration_parsers can read "
                              "(camera_calibration's YAML or INI: image_width, image_height, camera_matrix, ...)"
                              % (url, path))
    info = parsed[1]
    if info.width <= 0 or info.height <= 0:
        raise CameraInfoError("camera_info_url %r: %s gives image size %dx%d" % (url, path, info.width, info.height))
    if len(info.K) != 9 or info.K[0] <= 0 or info.K[4] <= 0 or info.K[8] != 1:
        raise CameraInfoError("camera_info_url %r: %s has no valid camera_matrix (fx, fy > 0, K[2][2] = 1): %s"
                              % (url, path, list(info.K)))
    return info


def stamped(template, stamp, frame_id):
    """A copy of ``template`` with its header set (the template is never changed)."""
    info = copy.deepcopy(template)
    info.header.stamp = stamp
    info.header.frame_id = frame_id
    return info


def size_mismatch(info, width, height):
    """A warning text when the calibration is for another image size, else ''."""
    if (info.width, info.height) == (width, height):
        return ""
    return ("the calibration is for %dx%d images but the camera gives %dx%d: its K does not fit these frames"
            % (info.width, info.height, width, height))
