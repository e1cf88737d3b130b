"""The safety gate's logic, without ROS: every request is validated whole
against the robot file before any step of it is planned, and moves are
played out in safe steps. The robot_bridge node only wires topics to it.
"""

from .motion import MotionPlayer
from .safety import check_speed, describe, validate


class BridgeCore:
    def __init__(self, robot, library=None, default_duration=None, steps=None,
                 easing=None, idle_timeout=0.0, now=0.0, log_warn=None):
        ctl = robot.controller
        self.robot = robot
        self.library = library
        self.player = MotionPlayer(
            robot, robot.neutral,
            default_duration if default_duration is not None else ctl.get("move_duration", 0.8),
            steps if steps is not None else ctl.get("move_steps", 20),
            easing if easing is not None else ctl.get("easing", "linear"))
        self.idle_timeout = float(idle_timeout or 0.0)
        self.last_error = ""
        self.measured = []
        self._last_request = now
        self._idle_returned = True
        self._warn = log_warn or (lambda msg: None)

    @property
    def target(self):
        return self.player.target

    @property
    def moving(self):
        return self.player.moving

    def request(self, values, duration, now, source="?"):
        """Start a move to `values` if it is safe: (accepted, message, values)."""
        values = list(values)
        duration = duration if duration and duration > 0 else self.player.default_duration
        problems = validate(self.robot, values)
        if not problems:
            problems = check_speed(self.robot, self.player.current, values, duration)
        if problems:
            self.last_error = "refused command from %s: %s" % (source or "?", describe(problems))
            self._warn(self.last_error)
            return False, self.last_error, values
        self.player.start([int(v) for v in values], duration, now)
        self._last_request = now
        self._idle_returned = False
        return True, "moving to the pose over %.2f s" % duration, [int(v) for v in values]

    def request_named(self, name, duration, now, source="?"):
        if self.library is None:
            return False, "no expression library is loaded", []
        try:
            self.library.reload()
            values = self.library.get(name)
        except KeyError as e:
            self.last_error = str(e.args[0])
            return False, self.last_error, []
        return self.request(values, duration, now, source)

    def return_to_neutral(self, now, duration=0.0):
        return self.request(self.robot.neutral, duration, now, "neutral")

    def poll(self, now):
        """The pose to send now (or None); handles the idle return to neutral."""
        if (self.idle_timeout > 0 and not self._idle_returned and not self.player.moving
                and now - self._last_request >= self.idle_timeout):
            self._idle_returned = True
            if self.player.current != self.robot.neutral:
                self.player.start(self.robot.neutral, 0.0, now)
        return self.player.poll(now)

    def controller_error(self, text):
        self.last_error = "controller: %s" % text
