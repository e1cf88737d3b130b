"""The safety gate's logic, without ROS; the robot_bridge node only wires
topics and services to it, and passes the time in.

- Every request is validated whole against the robot file before any step of
  it is planned; moves are played one step per controller tick within the
  speed limits (motion.py).
- Arrival is measured: a move has arrived when the controller's readings are
  within tolerance of the target, and the status names the axes that are not.
- One owner of the face: while a lease is held, requests from anyone else
  are refused; the emergency neutral is always open.
- Faults (a controller Error, another publisher on the controller's topic)
  stop the face where it is and refuse moves until cleared.
Every change a client did not make itself shows in a counter of the status
(move_id, feedback_gaps, excursions, faults), so a client can check that
nothing happened between two looks.
"""

import math
from dataclasses import dataclass, field
from typing import List, Optional

from .feedback import FeedbackMonitor
from .lease import FaceLease
from .motion import MotionPlayer, safe_start
from .safety import describe, validate

EMERGENCY = "emergency_neutral"
# Why a request was refused (MoveResult.reason, SetExpression's `refused`).
REFUSALS = ("fault", "lease", "duration", "unsafe", "no_feedback", "unknown_name")


def describe_off(axes, target, measured, most=8):
    """'x10 200->120, ...': the axes not at their target, target -> measured."""
    return ", ".join("x%d %d->%d" % (a, target[a - 1], measured[a - 1]) for a in list(axes)[:most])


@dataclass
class BridgeStatus:
    target: List[int]
    measured: List[int]            # empty when the feedback is stale or absent
    moving: bool
    # moving | settling | arrived | drifted | not_reached | interrupted | no_feedback | open_loop
    arrival: str
    off_axes: List[int]            # axes (ids) not within tolerance of the target
    max_error: float               # largest |measured - target| (0 without feedback)
    feedback_age: float            # s since the last readings; -1: none yet
    feedback_rate: float           # readings per second
    move_id: int                   # increments with every move, whoever made it
    move_source: str
    feedback_gaps: int
    excursions: int                # times the measured pose left the target after arriving
    faults: int
    fault: str                     # in force: moves are refused until cleared
    owner: str                     # lease holder ("" when the face is free)
    last_error: str
    last_error_stamp: Optional[float]
    refused: int
    feedback_problem: str = ""     # why there is no usable feedback ("" when fresh or none expected)


@dataclass
class MoveResult:
    ok: bool
    message: str
    values: List[int] = field(default_factory=list)
    move_id: int = 0
    reason: str = ""               # one of REFUSALS when refused


def _is_seconds(value, zero_ok=True):
    """A finite number (not a bool), 0 or more, or more than 0 when not `zero_ok`."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            and (value >= 0 if zero_ok else value > 0))


class BridgeCore:
    def __init__(self, robot, library=None, default_duration=None, idle_timeout=0.0, now=0.0,
                 log_warn=None, feedback_timeout=None, lease_ttl=5.0):
        ctl = robot.controller
        # the node's settings are checked here, at start: a bad one is an error, not a late surprise
        for name, value, zero in (("move_duration", default_duration, "the robot file's"),
                                  ("feedback_timeout", feedback_timeout, "the robot file's"),
                                  ("idle_timeout", idle_timeout, "never"), ("lease_ttl", lease_ttl, None)):
            if value is not None and not _is_seconds(value, zero_ok=zero is not None):
                raise ValueError("%s must be a finite number of seconds, %s, not %r" % (
                    name, "0 or more (0: %s)" % zero if zero else "more than 0", value))
        if default_duration and default_duration > ctl.max_move_duration:
            # the same bound a command's duration and the robot file's own move_duration have
            raise ValueError("move_duration %.1f s is longer than the robot's max_move_duration %.1f s"
                             % (default_duration, ctl.max_move_duration))
        self.robot = robot
        self.library = library
        self.spec = ctl
        self.player = MotionPlayer(robot, robot.neutral, ctl.output_rate,
                                   default_duration if default_duration else ctl.move_duration, ctl.easing)
        self.feedback = FeedbackMonitor(feedback_timeout if feedback_timeout else ctl.feedback_timeout)
        self.lease = FaceLease(lease_ttl)
        self.idle_timeout = float(idle_timeout or 0.0)
        self.tolerance = [robot.arrival_tolerance[a.id] for a in robot.axes]
        self.last_error, self.last_error_stamp = "", None
        self.refused = 0
        self.move_id, self.move_source = 0, "start"
        self.move_end = now              # when the last step of the current move was sent
        self.excursions = 0
        self.faults, self.fault = 0, ""
        self.foreign_publishers = []
        self._arrived = False
        self._reported_not_reached = False
        self._blind_ok = False           # the current move goes on without feedback
        self._interrupted = False        # the bridge stopped the face mid-move
        self._next_tick = float("-inf")   # when the next step may be sent
        self._last_request = now
        self._idle_returned = True
        self._warn = log_warn or (lambda msg: None)

    @property
    def target(self):
        return self.player.target

    @property
    def moving(self):
        return self.player.moving

    # ---- errors -------------------------------------------------------------
    def _error(self, message, now):
        self.last_error, self.last_error_stamp = message, now
        self._warn(message)

    def _refuse(self, reason, message, now):
        self.refused += 1
        self._error(message, now)
        return MoveResult(False, message, reason=reason)

    # ---- requests -----------------------------------------------------------
    def request(self, values, duration, now, source="?", lease=""):
        """Start a move to `values` if it is safe and the caller may move the face."""
        values = list(values)
        who = source or "?"
        if self.fault:
            return self._refuse("fault", "refused command from %s: the robot has a fault: %s; clear it with "
                                "rosservice call /borfeo/clear_fault" % (who, self.fault), now)
        if not self.lease.allows(lease, now):
            return self._refuse("lease", "refused command from %s: %s" % (who, self.lease.busy_message(now)), now)
        problem = self._duration_problem(duration)
        if problem:
            return self._refuse("duration", "refused command from %s: %s" % (who, problem), now)
        problems = validate(self.robot, values)
        if problems:
            return self._refuse("unsafe", "refused command from %s: %s" % (who, describe(problems)), now)
        if self.spec.feedback and not self.feedback.fresh(now):
            return self._refuse("no_feedback", "refused command from %s: %s" % (
                who, self.feedback.describe_silence(now, self.spec.return_topic)), now)
        seconds = self._start([int(v) for v in values], duration, now, who)
        self.last_error, self.last_error_stamp = "", None
        self._last_request = now
        self._idle_returned = False
        asked = duration or self.player.default_duration
        message = "moving to the pose over %.2f s" % seconds
        if seconds > asked + 1.5 / self.spec.output_rate:
            message += " (stretched from %.2f s by the speed limits)" % asked
        return MoveResult(True, message, [int(v) for v in values], self.move_id)

    def _duration_problem(self, duration):
        if not _is_seconds(duration):
            return "duration must be a finite number of seconds, 0 or more (0: the robot's default), " \
                   "got %r" % (duration,)
        if duration > self.spec.max_move_duration:
            return "duration %.1f s is longer than the robot's max_move_duration %.1f s" % (
                duration, self.spec.max_move_duration)
        return ""

    def _start(self, values, duration, now, source):
        """Plan the move; from the measured pose when the face is at rest."""
        start = None
        if not self.player.moving and self.spec.feedback and self.feedback.fresh(now):
            start = safe_start(self.robot, self.feedback.measured)
        seconds = self.player.start(values, duration, start)
        self.move_id += 1
        self.move_source = source
        self.move_end = now + seconds
        self._arrived = False
        self._reported_not_reached = False
        self._blind_ok = False
        self._interrupted = False
        return seconds

    def request_named(self, name, duration, now, source="?", lease=""):
        if self.library is None:
            return MoveResult(False, "no expression library is loaded", reason="unknown_name")
        try:
            self.library.reload()
            values = self.library.get(name)
        except KeyError as e:
            return self._refuse("unknown_name", str(e.args[0]), now)
        return self.request(values, duration, now, source, lease)

    def return_to_neutral(self, now, source="neutral"):
        """The bridge's own move to neutral (shutdown, emergency): no lease, no
        fault check, and played to its end even without feedback (a controller
        that stopped reporting may still listen)."""
        self._start(list(self.robot.neutral), 0.0, now, source)
        self._blind_ok = True
        return MoveResult(True, "returning to neutral", list(self.robot.neutral), self.move_id)

    def emergency_neutral(self, now):
        """The operator takes the face back: revoke any lease, ramp to neutral."""
        holder = self.lease.revoke()
        self._error("emergency neutral by the operator" + (" (took the face from %s)" % holder if holder else ""),
                    now)
        self.player.stop()
        return self.return_to_neutral(now, EMERGENCY)

    # ---- the lease ----------------------------------------------------------
    def take_face(self, holder, ttl, now):
        return self.lease.take(holder, ttl, now)

    def renew_face(self, token, ttl, now):
        return self.lease.renew(token, ttl, now)

    def release_face(self, token, now):
        return self.lease.release(token, now)

    # ---- faults -------------------------------------------------------------
    def _raise_fault(self, message, now):
        if self.fault != message:      # the same fault seen again is not news
            self.faults += 1
            self.fault = message
            self._error(message, now)
            self._interrupt(now, "fault")

    def _interrupt(self, now, why):
        """Stop where the face is; a move in progress becomes a move of the bridge's own."""
        if self.player.moving:
            self.player.stop()
            self.move_id += 1
            self.move_source = "bridge: " + why
            self.move_end = now
            self._interrupted = True

    def controller_error(self, text, now):
        self._raise_fault("controller reports an error: %s" % text, now)

    def set_foreign_publishers(self, nodes, now, topic=None):
        self.foreign_publishers = sorted(nodes)
        if self.foreign_publishers:
            self._raise_fault("other nodes publish on the controller's topic %s, bypassing the safety gate: %s"
                              % (topic or self.spec.command_topic, ", ".join(self.foreign_publishers)), now)

    def clear_fault(self, now):
        if self.foreign_publishers:
            return False, "still published by %s" % ", ".join(self.foreign_publishers)
        if not self.fault:
            return True, "no fault"
        cleared, self.fault = self.fault, ""
        return True, "cleared: %s" % cleared

    # ---- feedback -----------------------------------------------------------
    def on_feedback(self, values, now):
        self.feedback.on_values(values, now)

    def on_malformed_feedback(self, reason):
        self.feedback.on_malformed(reason)

    # ---- time -----------------------------------------------------------------
    def tick(self, now):
        """The pose to send now (or None): one step per controller tick."""
        if (self.idle_timeout > 0 and not self._idle_returned and not self.player.moving
                and not self.lease.held(now) and now - self._last_request >= self.idle_timeout):
            self._idle_returned = True
            if self.player.current != self.robot.neutral and not self.fault:
                self._start(list(self.robot.neutral), 0.0, now, "idle")
        if self.spec.feedback and self.player.moving and not self._blind_ok and not self.feedback.fresh(now):
            self._error(self.feedback.describe_silence(now, self.spec.return_topic), now)
            self._interrupt(now, "feedback lost")
        if not self.player.moving:
            return None
        period = 1.0 / self.spec.output_rate
        if now < self._next_tick - 1e-9:
            return None
        pose = self.player.tick()
        # Keep the cadence (from now, after a rest), never two steps closer than most of a period.
        base = self._next_tick if now - self._next_tick < period else now
        self._next_tick = max(base + period, now + 0.8 * period)
        if not self.player.moving:
            self.move_end = now
        return pose

    def status(self, now):
        """What the bridge knows now; also advances arrival and excursion tracking."""
        fresh = self.spec.feedback and self.feedback.fresh(now)
        measured = list(self.feedback.measured) if fresh else []
        target = self.player.target
        off, errors = [], []
        if measured:
            errors = [abs(m - t) for m, t in zip(measured, target)]
            off = [a.id for a, e, tol in zip(self.robot.axes, errors, self.tolerance) if e > tol]
        if self.player.moving:
            arrival = "moving"
        elif self.spec.feedback and not fresh:
            arrival = "no_feedback"
        elif self._interrupted:
            arrival = "interrupted"
        elif not self.spec.feedback:
            arrival = "open_loop"
        elif not off:
            arrival, self._arrived = "arrived", True
        elif self._arrived:
            arrival, self._arrived = "drifted", False
            self.excursions += 1
        elif now - self.move_end > self.spec.arrival_timeout:
            arrival = "not_reached"
        else:
            arrival = "settling"
        if arrival == "not_reached" and not self._reported_not_reached:
            self._reported_not_reached = True
            self._error("the face did not reach the pose within %.1f s: %s"
                        % (self.spec.arrival_timeout, describe_off(off, target, measured)), now)
        age = self.feedback.age(now)
        return BridgeStatus(
            target=list(target), measured=measured, moving=self.player.moving, arrival=arrival, off_axes=off,
            max_error=float(max(errors)) if errors else 0.0, feedback_age=-1.0 if age is None else age,
            feedback_rate=self.feedback.rate(now), move_id=self.move_id, move_source=self.move_source,
            feedback_gaps=self.feedback.gaps, excursions=self.excursions, faults=self.faults, fault=self.fault,
            owner=self.lease.holder if self.lease.held(now) else "", last_error=self.last_error,
            last_error_stamp=self.last_error_stamp, refused=self.refused,
            feedback_problem="" if fresh or not self.spec.feedback else
            self.feedback.describe_silence(now, self.spec.return_topic))
