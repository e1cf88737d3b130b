"""sim_nikola: a stand-in for Nikola's controller, with a virtual camera.

Speaks the controller's JSON protocol on rc/command and rc/return, moves a plant model of
the pneumatic face (~plant_file, default config/plants/pneumatic.yaml: lag, dead time,
stiction, hysteresis, potentiometers on their own scale; "" gives the ideal lag of earlier
versions with ~tau and ~noise), and (unless ~camera is false) films the simulated face on
camera/image_raw (and, while someone subscribes, as JPEG on camera/image_raw/compressed,
~jpeg_quality). ~watchdog (s, 0: off): after that long without a command the controller
ramps the face to neutral by itself (20 units per 40 ms), as a face left without a live
bridge would be.

Fault injection parameters exist for tests: ~drop_fraction, ~latency, ~freeze_after,
~exit_after, and, read while running, ~freeze (rosparam set /sim_nikola/freeze true: the
controller stops answering), ~feedback_fault ("garbage" or "short": malformed rc/return
while the face still moves; "echo": the readings echo the last command received while the
face stands still), ~error (a text: sent once as a controller Error message each time it
changes), ~restart (seconds: each new value > 0 is a fast restart: the face drops to
neutral at once, pending commands are lost and the controller is silent that long, then
answers again at neutral), ~glitch ("AXIS:VALUE", e.g. "14:240": each new value puts
VALUE for that axis in the next single feedback message) and ~lens_cap (the camera films
darkness: no face anywhere). A slow restart is a kill and respawn: the new controller
starts at neutral.

The node's body; nodes/sim_nikola is its entry point.
"""

import threading
import time

import rospy
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import String, UInt8MultiArray, UInt32

from borfeo_ros.robot import nikola_protocol as proto
from borfeo_ros.simface.controller import SimulatedController, parse_glitch
from borfeo_ros.simface.plant import PlantFileError, ideal_plant, load_plant
from borfeo_wiring.images import DEFAULT_JPEG_QUALITY, CompressedImagePublisher, bgr_to_image_msg, camera_info
from borfeo_wiring.params import load_robot_param, resolve


class SimNikola:
    def __init__(self):
        self.robot = load_robot_param()
        ctl = self.robot.controller
        p = rospy.get_param
        plant = self.load_plant()
        rospy.loginfo("sim_nikola: plant %s", plant.describe())
        self.sim = SimulatedController(
            self.robot.n_axes, self.robot.neutral, plant=plant, watchdog=p("~watchdog", 0.0),
            log=lambda text: rospy.logwarn("sim_nikola: %s (~watchdog)", text),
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
        self.restart_seconds = p("~restart", 0.0)   # only a new value restarts
        self.glitch_text = str(p("~glitch", ""))
        self.camera = None
        if p("~camera", True):
            self.camera = VirtualCamera(self, p)

    def load_plant(self):
        """~plant_file's plant; "" is the ideal lag with ~tau and ~noise. Exits clearly on error."""
        path = str(rospy.get_param("~plant_file", "config/plants/pneumatic.yaml"))
        if not path:
            return ideal_plant(self.robot, tau=rospy.get_param("~tau", 0.08), noise=rospy.get_param("~noise", 1.0))
        if rospy.has_param("~tau") or rospy.has_param("~noise"):
            rospy.logwarn("sim_nikola: ~tau and ~noise are not used: ~plant_file %s rules (\"\" for the ideal lag)",
                          path)
        try:
            return load_plant(resolve(path), self.robot)
        except PlantFileError as e:
            rospy.logfatal(str(e))
            raise SystemExit(2)

    def on_command(self, msg):
        with self.lock:
            values, error = self.sim.handle(msg.data, time.monotonic())
            received, refused = self.sim.received, self.sim.refused
        try:
            if error:
                rospy.logwarn("sim_nikola: refused rc/command: %s", error)
                self.ret.publish(String(data=proto.encode_error(error)))
                self.refused_pub.publish(UInt32(refused))
            elif values is not None:
                self.last_pub.publish(UInt8MultiArray(data=bytes(values)))
                self.count_pub.publish(UInt32(received))
        except rospy.ROSException as e:   # a command that arrives as the node shuts down: nothing to tell
            if "closed topic" not in str(e):
                raise

    def pose(self):
        with self.lock:
            return self.sim.positions()

    def read_restart_and_glitch(self, now):
        """~restart and ~glitch act once each time they take a new value."""
        restart = rospy.get_param("~restart", 0.0)
        if restart != self.restart_seconds:
            self.restart_seconds = restart
            if isinstance(restart, (int, float)) and not isinstance(restart, bool) and restart > 0:
                rospy.logwarn("sim_nikola: restarting: neutral at once, silent for %.2f s (~restart)", restart)
                with self.lock:
                    self.sim.restart(restart, now)
        glitch = rospy.get_param("~glitch", "")
        if str(glitch) != self.glitch_text:
            self.glitch_text = str(glitch)
            if not isinstance(glitch, str):    # YAML 1.1 reads 14:40 as 880 (base 60)
                rospy.logwarn("sim_nikola: ~glitch ignored: %r is not a text AXIS:VALUE; quote it: "
                              "rosparam set /sim_nikola/glitch \"'14:40'\"", glitch)
            elif glitch:
                try:
                    axis_id, value = parse_glitch(glitch, self.robot.n_axes)
                except ValueError as e:
                    rospy.logwarn("sim_nikola: ~glitch ignored: %s", e)
                    return
                rospy.logwarn("sim_nikola: the next feedback reads %d on x%d (~glitch)", value, axis_id)
                with self.lock:
                    self.sim.glitch(axis_id, value)

    def run(self):
        next_feedback = next_param_check = time.monotonic()
        while not rospy.is_shutdown():
            now = time.monotonic()
            if now >= next_param_check:
                freeze = bool(rospy.get_param("~freeze", False))
                fault = str(rospy.get_param("~feedback_fault", ""))
                error = str(rospy.get_param("~error", ""))
                self.read_restart_and_glitch(now)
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
                self.sim.step(now)
                feedback = self.sim.feedback() if now >= next_feedback else None
                should_exit = self.sim.should_exit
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
        from borfeo_ros.simface import FaceRenderer  # heavy: only when the camera is on
        face_file = p("~face_file", "")
        self.renderer = FaceRenderer(
            sim.robot, resolve(face_file) if face_file else None,
            width=p("~width", 640), height=p("~height", 480), noise=p("~image_noise", 2.0),
            lighting_jitter=p("~lighting_jitter", 0.02), head_motion=p("~head_motion", 0.0))
        self.sim = sim
        self.period = 1.0 / float(p("~camera_rate", 30.0))
        self.frame_id = p("~frame_id", "camera")
        self.image_pub = rospy.Publisher("camera/image_raw", Image, queue_size=2)
        try:
            self.jpeg_pub = CompressedImagePublisher("camera/image_raw", p("~jpeg_quality", DEFAULT_JPEG_QUALITY))
        except ValueError as e:
            rospy.logfatal("sim_nikola: %s", e)
            raise SystemExit(2)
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
            self.jpeg_pub.publish(frame, stamp, self.frame_id)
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
