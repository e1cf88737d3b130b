"""~camera_info_url: camera_info_manager's URL rules, and the file read by camera_calibration_parsers.

The fixture webcam_640x480.yaml was written by ROS's camera_calibration
(MonoCalibrator) from chessboard views of a camera with known intrinsics
(test/fixtures/camera/make_calibration.py): a real calibration file.
"""

import os

import pytest
import yaml

from borfeo_ros.scoring.camera_info_url import CameraInfoUrlError, resolve_camera_info_url
from borfeo_wiring.camera_info import CameraInfoError, load_camera_info, size_mismatch, stamped

TEST = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIXTURES = os.path.join(TEST, "fixtures", "camera")
CALIBRATION = os.path.join(FIXTURES, "webcam_640x480.yaml")
TRUE_K = [610.0, 0.0, 322.0, 0.0, 606.0, 236.0, 0.0, 0.0, 1.0]  # make_calibration.py's camera


def packages(name):
    if name == "cams":
        return FIXTURES
    raise LookupError("no package %s" % name)


def resolve(url, name="webcam_640x480", ros_home="/nonexistent/ros_home"):
    return resolve_camera_info_url(url, name, packages, ros_home)


def test_file_package_and_plain_path_urls():
    assert resolve("file://" + CALIBRATION) == CALIBRATION
    assert resolve("package://cams/webcam_640x480.yaml") == CALIBRATION
    assert resolve(CALIBRATION) == CALIBRATION


def test_name_and_ros_home_are_substituted():
    assert resolve("package://cams/${NAME}.yaml") == CALIBRATION
    assert resolve("file://${ROS_HOME}/webcam_640x480.yaml", ros_home=FIXTURES) == CALIBRATION


def test_an_empty_url_means_no_calibration():
    assert resolve("") is None
    assert resolve("   ") is None


@pytest.mark.parametrize("url, words", [
    ("file://relative/cam.yaml", "absolute path"),
    ("package://nopkg/cam.yaml", "ROS package 'nopkg' not found"),
    ("package://cams", "package://<package>/<path in it>"),
    ("package://cams/missing.yaml", "no calibration file at " + os.path.join(FIXTURES, "missing.yaml")),
    ("http://example/cam.yaml", "expected file:///abs/path.yaml"),
    ("cam.yaml", "expected file:///abs/path.yaml"),
    ("package://cams/${CAMERA}.yaml", "unknown variable ${CAMERA}"),
])
def test_bad_urls_say_what_is_wrong(url, words):
    with pytest.raises(CameraInfoUrlError) as e:
        resolve(url)
    assert words in str(e.value) and repr(url) in str(e.value)


# The ROS side: the file parsed by camera_calibration_parsers (python3-camera-calibration-parsers).

def test_the_real_calibration_is_read_as_written():
    info = load_camera_info("file://" + CALIBRATION)
    with open(CALIBRATION) as f:
        written = yaml.safe_load(f)
    assert (info.width, info.height) == (640, 480)
    assert info.distortion_model == "plumb_bob"
    assert list(info.K) == written["camera_matrix"]["data"]
    assert list(info.D) == written["distortion_coefficients"]["data"]
    assert list(info.P) == written["projection_matrix"]["data"]
    # and it is the camera the chessboard views were made with (calibrated to < 1 px)
    assert max(abs(a - b) for a, b in zip(info.K, TRUE_K)) < 1.0
    assert info.K[0] != 640.0  # not the fixed model's fx = width


def test_package_urls_are_found_by_rospkg(monkeypatch):
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    monkeypatch.setenv("ROS_PACKAGE_PATH", repo)
    info = load_camera_info("package://borfeo/test/fixtures/camera/${NAME}.yaml", "webcam_640x480")
    assert list(info.K)[:3] == [609.51954, 0.0, 321.66666]
    with pytest.raises(CameraInfoError, match="ROS package 'no_such_pkg' not found"):
        load_camera_info("package://no_such_pkg/x.yaml")


def test_no_url_no_calibration():
    assert load_camera_info("") is None


def test_a_file_that_is_no_calibration_is_refused(tmp_path):
    bad = tmp_path / "notes.yaml"
    bad.write_text("just: notes\n")
    with pytest.raises(CameraInfoError, match="is not a calibration camera_calibration_parsers can read"):
        load_camera_info("file://%s" % bad)


def test_a_calibration_without_a_focal_length_is_refused(tmp_path):
    with open(CALIBRATION) as f:
        data = yaml.safe_load(f)
    data["camera_matrix"]["data"][0] = 0.0
    bad = tmp_path / "zero_fx.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(CameraInfoError, match="no valid camera_matrix"):
        load_camera_info("file://%s" % bad)


def test_stamped_copies_and_leaves_the_template_alone():
    import rospy
    template = load_camera_info(CALIBRATION)
    info = stamped(template, rospy.Time(12, 5), "face_camera")
    assert (info.header.stamp.secs, info.header.stamp.nsecs, info.header.frame_id) == (12, 5, "face_camera")
    assert template.header.frame_id == "" and template.header.stamp.secs == 0
    assert list(info.K) == list(template.K)


def test_a_size_mismatch_is_told():
    info = load_camera_info(CALIBRATION)
    assert size_mismatch(info, 640, 480) == ""
    assert "for 640x480 images but the camera gives 1280x720" in size_mismatch(info, 1280, 720)
