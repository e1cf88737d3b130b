"""The safety gate's logic, without ROS; the robot_bridge node only wires
topics and services to it, and passes the time in.

- Every request is validated whole against the robot file before any step of
  it is planned; moves are played one step per controller tick within the
  speed limits (motion.py).
- Arrival is measured: a move has arrived when the controller's readings are
  within tolerance of the target, and the status names the axes that are not.
- One owner of the face: while a lease is held, requests from anyone else
  are refused; the emergency neutral is always open.
- Faults (a controller Error, another publisher on the controller's topics,
  a face that does not follow the lag model, a hand-over whose outgoing
  actuator does not release) stop the face where it is and refuse moves
  until cleared. The operator's emergency neutral is a fault too: it latches
  until /borfeo/clear_fault, and the lease it took back stays refused.
- Feedback is checked, not believed: readings are mapped to command units by
  the commissioning, filtered (one outlier never moves the pose), and compared
  with what the lag model predicts from the steps sent (following.py). A step
  is sent only while the latest readings are recent and consistent.
- A bridge that starts locates the face from its readings and ramps it to
  neutral (or holds it there, `on_start: hold`); it never assumes.
Every change a client did not make itself shows in a counter of the status
(move_id, feedback_gaps, excursions, faults), so a client can check that
nothing happened between two looks.
"""

import collections
import math
from dataclasses import dataclass, field
from typing import List, Optional

from .feedback import FeedbackMonitor
from .following import (
    COMMISSIONED_SHARE,
    UNCOMMISSIONED_DEAD_TIME,
    UNCOMMISSIONED_SHARE,
    UNCOMMISSIONED_TAU,
    UNCOMMISSIONED_WEAK_SHARE,
    AxisLag,
    FollowingCheck,
)
from .lease import FaceLease
from .motion import MotionPlayer, safe_start
from .safety import describe, validate

EMERGENCY = "emergency_neutral"
# Why a request was refused (MoveResult.reason, SetExpression's `refused`).
REFUSALS = ("fault", "emergency", "lease", "duration", "unsafe", "no_feedback", "unknown_name")
ON_START = ("neutral", "hold")
# Feedback older than this many reading periods holds the next step (a controller
# that restarts or hangs answers nothing; the move waits instead of running blind).
STALL_PERIODS = 2.0
# A face that arrived has left its pose only beyond this many tolerances.
HOLD_FACTOR = 1.5
# The face is located only from steady readings: the last few filtered poses within this
# many arrival tolerances of each other (a face still finishing a command, after a lapse,
# is waited for rather than taken to be at rest).
STEADY_READINGS = 5
STEADY_SPREAD = 1.0


def describe_off(axes, target, measured, most=8):
    """'x10 200->120, ...': the axes not at their target, target -> measured."""
    return ", ".join("x%d %d->%d" % (a, target[a - 1], measured[a - 1]) for a in list(axes)[:most])


@dataclass
class BridgeStatus:
    """What the bridge knows of the face now: the ActuatorState message's fields."""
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
    following_error: float = 0.0   # largest |measured - predicted| (units)
    following_share: float = 0.0   # largest |measured - predicted| / the band the lag model allows
    commissioning: str = ""        # the commissioning measured with ("" none)
    commissioning_age_days: float = -1.0
    emergency_stop: bool = False   # the operator's stop holds until cleared


@dataclass
class MoveResult:
    """The answer to a request: taken (the planned target and move id) or refused, and why."""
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
    """The safety gate between clients and the controller: requests, lease, feedback, faults, steps."""

    def __init__(self, robot, library=None, default_duration=None, idle_timeout=0.0, now=0.0,
                 log_warn=None, feedback_timeout=None, lease_ttl=5.0, commissioning=None, on_start="neutral",
                 keepalive=0.0):
        ctl = robot.controller
        # the node's settings are checked here, at start: a bad one is an error, not a late surprise
        for name, value, zero in (("move_duration", default_duration, "the robot file's"),
                                  ("feedback_timeout", feedback_timeout, "the robot file's"),
                                  ("idle_timeout", idle_timeout, "never"), ("lease_ttl", lease_ttl, None),
                                  ("keepalive", keepalive, "never")):
            if value is not None and not _is_seconds(value, zero_ok=zero is not None):
                raise ValueError("%s must be a finite number of seconds, %s, not %r" % (
                    name, "0 or more (0: %s)" % zero if zero else "more than 0", value))
        if on_start not in ON_START:
            raise ValueError("on_start must be one of %s, not %r" % (", ".join(ON_START), on_start))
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
        self.commissioning = commissioning
        self.tolerance = [robot.arrival_tolerance[a.id] if commissioning is None else
                          commissioning.tolerance(a.id, robot.arrival_tolerance[a.id]) for a in robot.axes]
        self.settle_time = commissioning.settle_time() if commissioning is not None else 0.0
        commissioned = commissioning is not None
        self.following = FollowingCheck([a.id for a in robot.axes], self._lags(), robot.neutral, now,
                                        COMMISSIONED_SHARE if commissioned else UNCOMMISSIONED_SHARE,
                                        neutral=robot.neutral,
                                        weak_share=0.0 if commissioned else UNCOMMISSIONED_WEAK_SHARE)
        self.on_start = on_start
        # A controller with a watchdog (it returns the face to neutral when its client falls
        # silent) needs to hear the held pose again while the face rests; none while a fault holds.
        self.keepalive = float(keepalive or 0.0)
        self._last_sent = now
        self.commissioning_label = "" if commissioning is None else "%s (%s)" % (
            getattr(commissioning, "path", "") or "commissioning", getattr(commissioning, "date", "?"))
        self.emergency = False
        # Where the face is, from its readings: nothing moves before (open loop: neutral, as stated).
        self._located = not ctl.feedback
        self._ever_located = self._located
        self._gate_since = None          # when the current hand-over started waiting
        self._recent_poses = collections.deque(maxlen=STEADY_READINGS)   # filtered, for steadiness
        self.last_error, self.last_error_stamp = "", None
        self.refused = 0
        self.move_id, self.move_source = 0, "start"
        self.move_end = now              # when the last step of the current move was sent
        self.excursions = 0
        self.faults, self.fault = 0, ""
        self.foreign_publishers = {}     # topic -> nodes publishing there that are not allowed to
        self._arrived = False
        self._reported_not_reached = False
        self._blind_ok = False           # the current move goes on without feedback
        self._interrupted = False        # the bridge stopped the face mid-move
        self._next_tick = float("-inf")   # when the next step may be sent
        self._last_request = now
        self._idle_returned = True
        self._warn = log_warn or (lambda msg: None)

    def _lags(self):
        """Per axis: the lag model and the band it always allows, commissioned or the loose default."""
        lags = []
        for a, tol in zip(self.robot.axes, self.tolerance):
            c = self.commissioning.axes.get(a.id) if self.commissioning is not None else None
            if c is None or c.tau is None or c.dead_time is None:     # not measured (a dead axis)
                lags.append(AxisLag(UNCOMMISSIONED_TAU, UNCOMMISSIONED_DEAD_TIME, 3.0 * tol))
            else:
                lags.append(AxisLag(c.tau, c.dead_time, tol + c.deadband + c.hysteresis / 2.0 + 3.0 * c.noise))
        return lags

    @property
    def target(self):
        """The pose the current (or last) move goes to."""
        return self.player.target

    @property
    def moving(self):
        """A move is being played (steps remain, or it waits at a hand-over)."""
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
        if self.emergency:
            return self._refuse("emergency", "refused command from %s: the operator's emergency stop holds the face "
                                "at neutral; clear it with rosservice call /borfeo/clear_fault" % who, now)
        if self.fault:
            return self._refuse("fault", "refused command from %s: the robot has a fault: %s; clear it with "
                                "rosservice call /borfeo/clear_fault" % (who, self.fault), now)
        if not self.lease.allows(lease, now):
            return self._refuse("lease", "refused command from %s: %s" % (who, self.lease.refusal(lease, now)), now)
        problem = self._duration_problem(duration)
        if problem:
            return self._refuse("duration", "refused command from %s: %s" % (who, problem), now)
        problems = validate(self.robot, values)
        if problems:
            return self._refuse("unsafe", "refused command from %s: %s" % (who, describe(problems)), now)
        if self.spec.feedback and not self.feedback.fresh(now):
            return self._refuse("no_feedback", "refused command from %s: %s" % (
                who, self.feedback.describe_silence(now, self.spec.return_topic)), now)
        self._locate(now)
        if not self._located:
            return self._refuse("no_feedback", "refused command from %s: the bridge has not located the face yet "
                                "(waiting for steady readings on %s)" % (who, self.spec.return_topic), now)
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
        """Plan the move from the last step sent while the face follows it (moving,
        or at rest where the lag model expects it); from the measured pose when the
        face is elsewhere (a controller that restarted, an actuator that sagged).
        Elsewhere is what both medians say: two outliers on one axis (a glitch beside
        a spike) move the short one, and a ramp planned from them would be a jump."""
        start = None
        if (not self.player.moving and self.spec.feedback and self._located and self.feedback.fresh(now)
                and not self.following.consistent(self.feedback.measured, now)
                and not self.following.consistent(self.feedback.held, now)):
            start = safe_start(self.robot, self.feedback.held)
        seconds = self.player.start(values, duration, start)
        self._gate_since = None
        self.move_id += 1
        self.move_source = source
        self.move_end = now + seconds
        self._arrived = False
        self._reported_not_reached = False
        self._blind_ok = False
        self._interrupted = False
        return seconds

    def request_named(self, name, duration, now, source="?", lease=""):
        """A move to a named expression of the library; the reply names the entry the name resolved to."""
        if self.library is None:
            return MoveResult(False, "no expression library is loaded", reason="unknown_name")
        try:
            self.library.reload()
            values = self.library.get(name)
            where = self.library.describe_resolution(name)
        except KeyError as e:
            return self._refuse("unknown_name", str(e.args[0]), now)
        result = self.request(values, duration, now, source, lease)
        if result.ok:        # the reply says which entry the name meant, and where it is kept
            result.message = "%s is %s; %s" % (name, where, result.message)
        return result

    def return_to_neutral(self, now, source="neutral"):
        """The bridge's own move to neutral (shutdown, emergency): no lease, no
        fault check, and played to its end even without feedback (a controller
        that stopped reporting may still listen)."""
        self._start(list(self.robot.neutral), 0.0, now, source)
        self._blind_ok = True
        return MoveResult(True, "returning to neutral", list(self.robot.neutral), self.move_id)

    def emergency_neutral(self, now):
        """The operator takes the face back: revoke any lease, ramp to neutral, and
        latch: nothing else moves the face until the operator clears it."""
        holder = self.lease.revoke()
        message = "emergency stop by the operator" + (" (took the face from %s)" % holder if holder else "") + \
            ": the face is held at neutral until rosservice call /borfeo/clear_fault"
        if not self.emergency:
            self.faults += 1
        self.emergency, self.fault = True, message
        self._error(message, now)
        self.player.stop()
        return self.return_to_neutral(now, EMERGENCY)

    # ---- the lease ----------------------------------------------------------
    def take_face(self, holder, ttl, now):
        """Lease the face to `holder` for `ttl` s (lease.py)."""
        return self.lease.take(holder, ttl, now)

    def renew_face(self, token, ttl, now):
        """Extend the lease `token` by `ttl` s."""
        return self.lease.renew(token, ttl, now)

    def release_face(self, token, now):
        """Give the face back; the token is spent."""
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
        """The controller reported an Error: a fault, the face stops where it is."""
        self._raise_fault("controller reports an error: %s" % text, now)

    def set_foreign_publishers(self, nodes, now, topic=None):
        """Nodes that publish on the controller's command topic, bypassing the gate."""
        topic = topic or self.spec.command_topic
        self.foreign_publishers[topic] = sorted(nodes)
        if nodes:
            self._raise_fault("other nodes publish on the controller's topic %s, bypassing the safety gate: %s"
                              % (topic, ", ".join(self.foreign_publishers[topic])), now)

    def set_feedback_publishers(self, nodes, now, controller="", topic=None):
        """The nodes publishing readings on the return topic: the controller alone (the
        one named, or a single node) may; a second one (a replay, a test tool) is a fault."""
        topic = topic or self.spec.return_topic
        nodes = sorted(nodes)
        foreign = [n for n in nodes if n != controller] if controller else (nodes if len(nodes) > 1 else [])
        self.foreign_publishers[topic] = foreign
        if foreign:
            self._raise_fault("%s publish%s the controller's readings on %s: readings from anyone but the "
                              "controller%s are not believed" % (
                                  ", ".join(foreign), "es" if len(foreign) == 1 else "", topic,
                                  " (%s)" % controller if controller else ""), now)

    def clear_fault(self, now):
        """The operator's word that the cause is gone: the face is located anew from its readings."""
        still = sorted(n for nodes in self.foreign_publishers.values() for n in nodes)
        if still:
            return False, "still published by %s" % ", ".join(still)
        if not self.fault:
            return True, "no fault"
        cleared, self.fault, self.emergency = self.fault, "", False
        said = "cleared: %s" % cleared
        if self.spec.feedback and not self.player.moving:
            latest = self.feedback.latest if self.feedback.fresh(now) else None
            if self._located and latest is not None and self.following.consistent(latest, now):
                # Where the lag model says (at rest, or finishing the last step sent): still
                # located, and the next move goes on from that step.
                self.following.forgive()
            else:
                # Elsewhere (a face that froze and now moves on, a restarted controller): located
                # anew from steady readings taken since the clear, once it rests (readings from
                # under the fault may be an echo's; located on the way, the face would leave that
                # pose and trip the lag model again).
                self._located = False
                self._recent_poses.clear()
                said += "; the face is located anew from steady readings before it takes a command"
        return True, said

    # ---- feedback -----------------------------------------------------------
    def on_feedback(self, values, now):
        """Readings from the controller, in its own units (mapped by the commissioning)."""
        if self.commissioning is not None:
            values = [min(max(int(round(v)), 0), 255) for v in self.commissioning.to_command_units(values)]
        if self.feedback.last is not None and not self.feedback.fresh(now):
            self._located = False     # after a lapse (a restart?) the face is located anew
            self._recent_poses.clear()
        self.feedback.on_values(values, now)
        if self.feedback.filled:
            self._recent_poses.append(list(self.feedback.measured))
        self._locate(now)
        if not self._located or not self.feedback.filled:
            return
        self.following.check(self.feedback.measured, now)
        if self.following.failed and not self.fault and not self._blind_ok:
            self._raise_fault(self.following.describe(self.feedback.measured, self.robot.neutral), now)

    def _locate(self, now):
        """Take the face's pose from steady readings: at start (then ramp to neutral or
        hold), after a feedback lapse and after a cleared fault."""
        if self._located or not (self.feedback.filled and self.feedback.fresh(now)):
            return
        if not self._steady():
            return
        measured = list(self.feedback.measured)
        self._located = True
        self.following.reset(measured, now)
        if self.player.moving:        # the bridge's own blind move goes on
            return
        self.player.current = safe_start(self.robot, measured)
        self.player.stop()
        first, self._ever_located = not self._ever_located, True
        off = [a.id for a, m, n, tol in zip(self.robot.axes, measured, self.robot.neutral, self.tolerance)
               if abs(m - n) > tol]
        if not first:
            return
        if not off:
            return
        where = ", ".join("x%d at %d (neutral %d)" % (a, measured[a - 1], self.robot.neutral[a - 1]) for a in off[:8])
        if self.on_start == "neutral" and not self.fault:
            self._warn("the face was found off neutral, %s: ramping it to neutral" % where)
            self._start(list(self.robot.neutral), 0.0, now, "start")
        else:
            self._warn("the face was found off neutral, %s: held there (on_start: %s)" % (where, self.on_start))

    def on_malformed_feedback(self, reason):
        """A message on the return topic that is not valid feedback (counted, shown in the status)."""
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
            if (self.keepalive > 0 and now - self._last_sent >= self.keepalive and not self.fault
                    and self._located and (not self.spec.feedback or self._following_now(now))):
                self._last_sent = now
                return list(self.player.current)
            return None
        period = 1.0 / self.spec.output_rate
        if now < self._next_tick - 1e-9:
            return None
        if self.player.gate and not self._gate_open(now):
            return None
        if self.spec.feedback and not self._blind_ok and not self._following_now(now):
            return None
        pose = self.player.tick()
        if pose is None:
            return None
        self.following.sent(pose, now)
        self._last_sent = now
        # Keep the cadence (from now, after a rest), never two steps closer than most of a period.
        base = self._next_tick if now - self._next_tick < period else now
        self._next_tick = max(base + period, now + 0.8 * period)
        if not self.player.moving:
            self.move_end = now
        return pose

    def _steady(self):
        """The last few filtered poses agree: the face is at rest, not finishing a command."""
        if len(self._recent_poses) < STEADY_READINGS:
            return False
        spread = [max(c) - min(c) for c in zip(*self._recent_poses)]
        return all(s <= STEADY_SPREAD * tol for s, tol in zip(spread, self.tolerance))

    def _following_now(self, now):
        """The next step may go: the latest readings are recent and where the lag model says."""
        rate = self.feedback.rate(now)
        age = self.feedback.age(now)
        if age is None or age > max(0.1, STALL_PERIODS / max(rate, 1.0)):
            return False
        return self.following.consistent(self.feedback.latest, now)

    def _gate_open(self, now):
        """A hand-over's incoming antagonist starts once the outgoing ones measure released
        (open loop: once the lag model says they are); too long a wait is a fault.
        Released is what both medians say: two low outliers move the short one."""
        if self._gate_since is None:
            self._gate_since = now
        threshold = self.spec.handover_threshold
        if self.spec.feedback:
            pose = [max(m, h) for m, h in zip(self.feedback.measured, self.feedback.held)] \
                if self.feedback.fresh(now) else None
        else:
            pose = self.following.model.predict(now)
        held = [a for a in self.player.gate if pose is None or pose[a - 1] > threshold]
        if not held:
            self.player.open_gate()
            self._gate_since = None
            return True
        if now - self._gate_since > self.spec.handover_timeout:
            where = ", ".join("x%d%s" % (a, "" if pose is None else " at %d" % pose[a - 1]) for a in held)
            self._raise_fault("hand-over: %s still above %d after %.1f s; the incoming antagonist was not started"
                              % (where, threshold, self.spec.handover_timeout), now)
        return False

    def status(self, now):
        """What the bridge knows now; also advances arrival and excursion tracking."""
        fresh = self.spec.feedback and self.feedback.fresh(now)
        # At rest the face is judged on the longer median (arrival a reading later, and two
        # spikes close together neither an excursion nor a pose to log).
        at_rest = not self.player.moving
        measured = list(self.feedback.held if at_rest else self.feedback.measured) if fresh else []
        target = self.player.target
        off, errors = [], []
        if measured:
            errors = [abs(m - t) for m, t in zip(measured, target)]
            # Arrived: within the tolerance; held: within HOLD_FACTOR of it, so a pneumatic face
            # that creeps a unit past the edge (supply drift, stiction) is not an excursion.
            band = HOLD_FACTOR if self._arrived and at_rest else 1.0
            off = [a.id for a, e, tol in zip(self.robot.axes, errors, self.tolerance) if e > band * tol]
        locating = fresh and not self._located
        if self.player.moving:
            arrival = "moving"
        elif self.spec.feedback and (not fresh or locating):
            arrival = "no_feedback"     # stale, or not located yet: a client waits as for silence
        elif self._interrupted:
            arrival = "interrupted"
        elif not self.spec.feedback:
            arrival = "open_loop"
        elif not off and now - self.move_end >= self.settle_time:
            arrival, self._arrived = "arrived", True
        elif self._arrived:
            arrival, self._arrived = "drifted", False
            self.excursions += 1
            self._error("the face left the pose it had reached: %s" % describe_off(off, target, measured), now)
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
            feedback_problem="" if not self.spec.feedback or (fresh and not locating) else
            "the bridge has not located the face yet (waiting for steady readings on %s)" % self.spec.return_topic
            if locating else self.feedback.describe_silence(now, self.spec.return_topic),
            following_error=float(self.following.last.error),
            following_share=float(min(self.following.last.share, 1e6)), emergency_stop=self.emergency,
            commissioning=self.commissioning_label)
