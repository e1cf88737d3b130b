"""health_monitor: /diagnostics for the whole loop (nodes/health_monitor runs main()).

One DiagnosticStatus per part, from what the parts already publish: the
bridge (borfeo/actuator_state: feedback age and rate, tracking and following
error, commissioning, emergency stop, refused commands, faults), the camera
(camera/camera_info, sent with every frame: rate, last frame age), the scorer
and the optimizer (borfeo/trials: scoring time, faces found, trial rate,
failures in a row). Levels come from borfeo_ros.health with the thresholds of
~thresholds_file (config/diagnostics.yaml); rqt_robot_monitor shows a stuck or
lagging actuator as WARN/ERROR. bridge.launch starts it, so a bridge used
without an optimizer has diagnostics too: there the absent parts say so at OK.
"""

import collections
import threading
import time

import diagnostic_updater
import rospy
from sensor_msgs.msg import CameraInfo

from borfeo.msg import ActuatorState, Trial
from borfeo_ros import health
from borfeo_ros.robot.feedback import RateMeter
from borfeo_wiring.params import load_robot_param, resolve


class HealthMonitor:
    def __init__(self):
        self.robot = load_robot_param()
        self.t = health.load_thresholds(resolve(rospy.get_param("~thresholds_file", "config/diagnostics.yaml")))
        self.tolerance = max(self.robot.arrival_tolerance.values())
        # Whether the launch started a camera: without one (a bridge alone) no frames is no
        # error. A camera heard once is expected from then on, so one that stops is an error.
        self.camera_expected = bool(rospy.get_param("~camera", True))
        self.lock = threading.Lock()
        self.state, self.state_time = None, None
        self.frames = RateMeter(window=3.0)
        self.trials = collections.deque(maxlen=30)
        rospy.Subscriber("borfeo/actuator_state", ActuatorState, self.on_state, queue_size=5)
        rospy.Subscriber("camera/camera_info", CameraInfo, self.on_frame, queue_size=5)
        rospy.Subscriber("borfeo/trials", Trial, self.on_trial, queue_size=20)
        self.updater = diagnostic_updater.Updater()
        self.updater.setHardwareID(self.robot.name)
        for name, fn in (("robot_bridge", self.bridge), ("camera", self.camera), ("scorer", self.scorer),
                         ("optimizer", self.optimizer)):
            self.updater.add(name, fn)      # shown as "health_monitor: <name>"

    def on_state(self, msg):
        with self.lock:
            self.state, self.state_time = msg, time.monotonic()

    def on_frame(self, msg):
        with self.lock:
            self.frames.add(time.monotonic())
            self.camera_expected = True

    def on_trial(self, msg):
        with self.lock:
            self.trials.append((time.monotonic(), msg))

    @staticmethod
    def _fill(stat, h):
        stat.summary(h.level, h.message)
        for key, value in h.values.items():
            stat.add(key, value)
        return stat

    def bridge(self, stat):
        with self.lock:
            state = self.state
            age = time.monotonic() - self.state_time if self.state_time is not None else float("inf")
        return self._fill(stat, health.bridge_health(state, age, self.tolerance, self.t["bridge"],
                                                     self.robot.controller.feedback))

    def camera(self, stat):
        with self.lock:
            h = health.camera_health(self.frames, time.monotonic(), self.t["camera"], self.camera_expected)
        return self._fill(stat, h)

    def scorer(self, stat):
        with self.lock:
            trials = [tr for _, tr in self.trials if tr.status == "ok" or tr.failure_cause != "robot"]
        latencies = [tr.inference_seconds for tr in trials if tr.inference_seconds > 0]
        faces = [bool(tr.scores.face_found) for tr in trials if tr.failure_cause != "robot"]
        return self._fill(stat, health.scorer_health(latencies[-10:], faces[-10:], self.t["scorer"]))

    def optimizer(self, stat):
        with self.lock:
            trials = list(self.trials)
        running = bool(trials) and trials[-1][1].index + 1 < trials[-1][1].n_trials
        return self._fill(stat, health.optimizer_health(trials, time.monotonic(), running, self.t["optimizer"]))


def main():
    rospy.init_node("health_monitor")
    monitor = HealthMonitor()
    rospy.Timer(rospy.Duration(1.0), lambda _: monitor.updater.update())
    rospy.spin()
