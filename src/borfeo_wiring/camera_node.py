"""camera_node: a real webcam (V4L2), or recorded footage, on camera/image_raw.

~source: a device index ("0"), a path (/dev/video0), a video file or an
image folder. A device error is logged and the node reconnects with
backoff; it never dies silently. The real frame rate is logged.

~camera_info_url (camera_info_manager's URL rules, as usb_cam takes it:
file:///path.yaml, package://pkg/path.yaml, ${NAME}, ${ROS_HOME}) names the
calibration published on camera/camera_info; ~camera_name (default
"camera") fills ${NAME}. An unreadable calibration stops the node. Without a
URL, camera/camera_info is a fixed pinhole model (fx = fy = image width,
principal point at the centre, no distortion): enough to score faces.

camera/image_raw/compressed carries the frames as JPEG (~jpeg_quality) for
tools on other machines, encoded only while someone subscribes.

The node's body; nodes/camera_node is its entry point.
"""

import time

import rospy
from sensor_msgs.msg import CameraInfo, Image

from borfeo_ros.scoring.frame_source import Backoff, DeviceSource, RateMeter, SourceError, make_source
from borfeo_wiring.camera_info import CameraInfoError, load_camera_info, size_mismatch, stamped
from borfeo_wiring.images import DEFAULT_JPEG_QUALITY, CompressedImagePublisher, bgr_to_image_msg, camera_info


def optional(name):
    value = rospy.get_param(name, None)
    return None if value in (None, "", -1) else value


def main():
    rospy.init_node("camera_node")
    p = rospy.get_param
    spec = str(p("~source", "0"))
    fps = float(p("~fps", 30.0))
    source = make_source(spec, loop=p("~loop", True), width=int(p("~width", 640)), height=int(p("~height", 480)),
                         fps=fps, mjpg=p("~mjpg", True), exposure=optional("~exposure"),
                         white_balance=optional("~white_balance"), focus=optional("~focus"),
                         zoom=optional("~zoom"))
    frame_id = p("~frame_id", "camera")
    url = str(p("~camera_info_url", ""))
    try:
        calibration = load_camera_info(url, str(p("~camera_name", "camera")))
    except CameraInfoError as e:
        rospy.logfatal("camera_node: %s", e)
        raise SystemExit(2)
    if calibration is None:
        rospy.loginfo("camera_node: no ~camera_info_url; camera_info is a fixed pinhole model (fx = image width)")
    else:
        rospy.loginfo("camera_node: calibration from %s (%dx%d, fx %.1f, fy %.1f)", url, calibration.width,
                      calibration.height, calibration.K[0], calibration.K[4])
    size_checked = False
    image_pub = rospy.Publisher("camera/image_raw", Image, queue_size=2)
    try:
        jpeg_pub = CompressedImagePublisher("camera/image_raw", p("~jpeg_quality", DEFAULT_JPEG_QUALITY))
    except ValueError as e:
        rospy.logfatal("camera_node: %s", e)
        raise SystemExit(2)
    info_pub = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=2)
    backoff, meter = Backoff(), RateMeter()
    # Replayed footage is paced at ~fps (a webcam paces itself).
    pace = 0.0 if type(source) is DeviceSource else 1.0 / fps
    last_report = time.monotonic()
    opened = False
    while not rospy.is_shutdown():
        if not opened:
            try:
                for note in source.open():
                    rospy.logwarn("camera_node: %s", note)
                opened = True
                backoff.reset()
                rospy.loginfo("camera_node: publishing %s", source.describe())
            except SourceError as e:
                delay = backoff.next()
                rospy.logerr("camera_node: %s; retrying in %.1f s", e, delay)
                rospy.sleep(delay)
                continue
        t0 = time.monotonic()
        try:
            frame = source.read()
        except SourceError as e:
            rospy.logerr("camera_node: %s; reconnecting", e)
            source.close()
            opened = False
            continue
        stamp = rospy.Time.now()
        image_pub.publish(bgr_to_image_msg(frame, stamp, frame_id))
        jpeg_pub.publish(frame, stamp, frame_id)
        if calibration is None:
            info_pub.publish(camera_info(frame.shape[1], frame.shape[0], stamp, frame_id))
        else:
            if not size_checked:
                size_checked = True
                mismatch = size_mismatch(calibration, frame.shape[1], frame.shape[0])
                if mismatch:
                    rospy.logwarn("camera_node: %s", mismatch)
            info_pub.publish(stamped(calibration, stamp, frame_id))
        meter.tick()
        if time.monotonic() - last_report > 10.0:
            rospy.loginfo("camera_node: %.1f frames/s", meter.rate())
            last_report = time.monotonic()
        if pace:
            rest = pace - (time.monotonic() - t0)
            if rest > 0:
                time.sleep(rest)
    source.close()
