"""sim_nikola: a stand-in for Nikola's controller, with a virtual camera.

Speaks the controller's JSON protocol on rc/command and rc/return, moves
lagged simulated actuators, and (unless ~camera is false) films the
simulated face on camera/image_raw. Fault injection parameters exist for
tests: ~drop_fraction, ~latency, ~freeze_after, ~exit_after, and, read while
running, ~freeze (rosparam set /sim_nikola/freeze true: the controller stops
answering), ~feedback_fault ("garbage" or "short": malformed rc/return while
the actuators still move), ~error (a text: sent once as a controller Error
message each time it changes) and ~lens_cap (the camera films darkness: no
face anywhere). A restart is a kill and respawn: the new controller starts
at neutral.

The node's body; nodes/sim_nikola is its entry point.
"""

import threading
import time

import rospy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String, UInt8MultiArray, UInt32

from borfeo_ros.robot import nikola_protocol as proto
from borfeo_ros.simface.controller import SimulatedController
from borfeo_wiring.images import bgr_to_image_msg, camera_info
from borfeo_wiring.params import load_robot_param, resolve


class SimNikola:
    def __init__(self):
        self.robot = load_robot_param()
        ctl = self.robot.controller
        p = rospy.get_param
        self.sim = SimulatedController(
            self.robot.n_axes, self.robot.neutral, tau=p("~tau", 0.08), noise=p("~noise", 1.0),
            seed=p("~seed", 0), drop_fraction=p("~drop_fraction", 0.0), latency=p("~latency", 0.0),
            freeze_after=p("~freeze_after", -1), exit_after=p("~exit_after", -1))
        self.lock = threading.Lock()
        self.feedback_period = 1.0 / float(p("~feedback_rate", 20.0))
        self.ret = rospy.Publisher(ctl.return_topic or "rc/return", String, queue_size=50)
        self.last_pub = rospy.Publisher("~last_command", UInt8MultiArray, queue_size=1, latch=True)
        self.count_pub = rospy.Publisher("~command_count", UInt32, queue_size=1, latch=True)
        self.refused_pub = rospy.Publisher("~refused_count", UInt32, queue_size=1, latch=True)
        self.count_pub.publish(UInt32(0))
        self.refused_pub.publish(UInt32(0))
        rospy.Subscriber(ctl.command_topic, String, self.on_command, queue_size=100)
        self.error_text = ""
        self.camera = None
        if p("~camera", True):
            self.camera = VirtualCamera(self, p)

    def on_command(self, msg):
        with self.lock:
            values, error = self.sim.handle(msg.data, time.monotonic())
            received, refused = self.sim.received, self.sim.refused
        if error:
            rospy.logwarn("sim_nikola: refused rc/command: %s", error)
            self.ret.publish(String(data=proto.encode_error(error)))
            self.refused_pub.publish(UInt32(refused))
        elif values is not None:
            self.last_pub.publish(UInt8MultiArray(data=bytes(values)))
            self.count_pub.publish(UInt32(received))

    def pose(self):
        with self.lock:
            return self.sim.positions()

    def run(self):
        last = time.monotonic()
        next_feedback = next_param_check = last
        while not rospy.is_shutdown():
            now = time.monotonic()
            if now >= next_param_check:
                freeze = bool(rospy.get_param("~freeze", False))
                fault = str(rospy.get_param("~feedback_fault", ""))
                error = str(rospy.get_param("~error", ""))
                with self.lock:
                    if freeze != self.sim.frozen and (freeze or self.sim.freeze_after < 0):
                        rospy.logwarn("sim_nikola: %s (~freeze)", "frozen" if freeze else "answering again")
                        self.sim.frozen = freeze
                    if fault != self.sim.feedback_fault and fault in self.sim.FEEDBACK_FAULTS:
                        rospy.logwarn("sim_nikola: feedback fault %r (~feedback_fault)", fault)
                        self.sim.feedback_fault = fault
                if error != self.error_text:
                    self.error_text = error
                    if error:
                        rospy.logwarn("sim_nikola: reporting an error: %s (~error)", error)
                        self.ret.publish(String(data=proto.encode_error(error)))
                next_param_check = now + 0.2
            with self.lock:
                self.sim.step(now, now - last)
                feedback = self.sim.feedback() if now >= next_feedback else None
                should_exit = self.sim.should_exit
            last = now
            if feedback:
                try:
                    self.ret.publish(String(data=feedback))
                except rospy.ROSException:
                    if rospy.is_shutdown():    # killed: the topic closed under us
                        break
                    raise
                next_feedback = now + self.feedback_period
            if should_exit:
                rospy.logwarn("sim_nikola: exiting after %d commands (~exit_after)", self.sim.received)
                rospy.signal_shutdown("exit_after")
                break
            time.sleep(0.005)


class VirtualCamera:
    """Renders the simulated face from the current (lagged) pose."""

    def __init__(self, sim, p):
        from borfeo_ros.simface import FaceRenderer   # heavy: only when the camera is on
        face_file = p("~face_file", "")
        self.renderer = FaceRenderer(
            sim.robot, resolve(face_file) if face_file else None,
            width=p("~width", 640), height=p("~height", 480), noise=p("~image_noise", 2.0),
            lighting_jitter=p("~lighting_jitter", 0.02), head_motion=p("~head_motion", 0.0))
        self.sim = sim
        self.period = 1.0 / float(p("~camera_rate", 30.0))
        self.frame_id = p("~frame_id", "camera")
        self.image_pub = rospy.Publisher("camera/image_raw", Image, queue_size=2)
        self.info_pub = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=2)
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        seed = 0
        next_frame = next_param_check = time.monotonic()
        lens_cap = False
        while not rospy.is_shutdown():
            if time.monotonic() >= next_param_check:
                lens_cap = bool(rospy.get_param("~lens_cap", False))
                next_param_check = time.monotonic() + 0.5
            stamp = rospy.Time.now()   # the pose is sampled now; the frame shows it
            frame = self.renderer.render(self.sim.pose(), seed=seed)
            if lens_cap:
                frame = (frame // 32).astype(frame.dtype)   # a covered lens: dark, no face
            seed += 1
            self.image_pub.publish(bgr_to_image_msg(frame, stamp, self.frame_id))
            self.info_pub.publish(camera_info(frame.shape[1], frame.shape[0], stamp, self.frame_id))
            next_frame += self.period
            delay = next_frame - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_frame = time.monotonic()


def main():
    rospy.init_node("sim_nikola")
    SimNikola().run()
