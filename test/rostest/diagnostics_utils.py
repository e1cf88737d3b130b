"""/diagnostics as health_monitor publishes it, for the rostests that read it."""

import threading

import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

from borfeo_ros.health import NOT_COMMISSIONED

PARTS = tuple("health_monitor: " + p for p in ("robot_bridge", "camera", "scorer", "optimizer"))
BRIDGE, CAMERA, SCORER, OPTIMIZER = PARTS


class DiagnosticsListener:
    """The latest status of each name on /diagnostics."""

    def __init__(self):
        self.cond = threading.Condition()
        self.latest = {}
        self.sub = rospy.Subscriber("/diagnostics", DiagnosticArray, self._cb, queue_size=20)

    def _cb(self, msg):
        with self.cond:
            for status in msg.status:
                self.latest[status.name] = status
            self.cond.notify_all()

    def forget(self, name):
        with self.cond:
            self.latest.pop(name, None)

    def wait_for(self, name, predicate, timeout=20.0):
        """The first status of `name` satisfying predicate; else the latest (None: never heard)."""
        deadline = rospy.get_time() + timeout
        with self.cond:
            while rospy.get_time() < deadline and not rospy.is_shutdown():
                status = self.latest.get(name)
                if status is not None and predicate(status):
                    return status
                self.cond.wait(0.2)
        return self.latest.get(name)


def bridge_is_well(status):
    """OK, or WARN for the one reason the simulated robot has by design: it is not
    commissioned (the bridge measures in command units)."""
    if status.level == DiagnosticStatus.OK:
        return True
    return status.level == DiagnosticStatus.WARN and status.message == NOT_COMMISSIONED


def value(status, key):
    return {kv.key: kv.value for kv in status.values}.get(key)
