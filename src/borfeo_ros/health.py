"""How healthy each part of the loop is, as diagnostic levels (OK, WARN,
ERROR) with a one-line reason and the figures behind it. Pure functions of
what the topics say and the thresholds in config/diagnostics.yaml; the
health_monitor node publishes them on /diagnostics for rqt_robot_monitor
and the lab's own tools.
"""

from dataclasses import dataclass, field
from typing import Dict, List

import yaml

OK, WARN, ERROR = 0, 1, 2      # diagnostic_msgs/DiagnosticStatus levels
# The bridge's WARN for a robot with feedback and no commissioning (tests on the simulated
# robot, which is not commissioned unless they ask, expect it).
NOT_COMMISSIONED = "readings taken in command units, not commissioned"

DEFAULT_THRESHOLDS = {
    "bridge": {"feedback_rate_min": 10.0,      # readings per second (the stub: 20)
               "tracking_error_warn": 1.0,     # x the arrival tolerance, at rest
               "state_age_max": 2.0,           # s without actuator_state: the bridge is gone
               # |measured - predicted| as a share of the band the bridge's lag model allows
               # (ActuatorState.following_share): near its edge the face lags more than it was
               # commissioned to; far beyond it, it is not following (the bridge faults on it).
               "following_share_warn": 0.8,
               "following_share_error": 1.5,
               "commissioning_age_warn": 30.0},   # days: pneumatic actuators wear, commission again
    "camera": {"rate_min": 10.0,               # frames per second
               "frame_age_max": 1.0},          # s
    "scorer": {"latency_warn": 0.5,            # s per scoring (capture + inference), median of recent
               "latency_error": 2.0,
               "faces_found_min": 0.8},        # fraction of recent scorings with a face
    "optimizer": {"failures_warn": 1,          # failed trials in a row
                  "failures_error": 3,
                  "trial_age_warn": 60.0},     # s since the last trial while a run is going
}


def load_thresholds(path=None):
    """The defaults, overridden by a YAML file of the same shape."""
    out = {k: dict(v) for k, v in DEFAULT_THRESHOLDS.items()}
    if path:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
        for part, values in data.items():
            if part not in out or not isinstance(values, dict):
                raise ValueError("%s: unknown section %r (known: %s)" % (path, part, ", ".join(out)))
            for key, value in values.items():
                if key not in out[part]:
                    raise ValueError("%s: %s.%s is not a threshold (known: %s)"
                                     % (path, part, key, ", ".join(out[part])))
                out[part][key] = float(value)
    return out


@dataclass
class Health:
    """One part's health: a diagnostic level, a one-line reason and the figures behind it."""
    level: int
    message: str
    values: Dict[str, str] = field(default_factory=dict)


def _worst(problems):
    """(level, message) of the worst problem, or OK."""
    if not problems:
        return OK, ""
    level = max(p[0] for p in problems)
    return level, "; ".join(m for lv, m in problems if lv == level)


def bridge_health(state, age, tolerance, t, feedback):
    """From the latest ActuatorState-like object (None: never heard) and its age in s;
    `feedback`: the robot file's controller.feedback (readings expected at all)."""
    if state is None:
        return Health(ERROR, "no borfeo/actuator_state: is robot_bridge running?")
    commissioned = bool(state.commissioning)
    values = {"arrival": state.arrival, "feedback age (s)": "%.2f" % state.feedback_age,
              "feedback rate (Hz)": "%.1f" % state.feedback_rate,
              "max tracking error (units)": "%.0f" % state.max_error,
              "following error (units)": "%.0f" % state.following_error,
              "following error (share of band)": "%.2f" % state.following_share,
              "commissioning": state.commissioning or "-",
              "commissioning age (days)": "%.0f" % state.commissioning_age_days if commissioned else "-",
              "emergency stop": "latched" if state.emergency_stop else "no",
              "refused commands (count)": str(state.refused), "faults (count)": str(state.faults),
              "owner": state.owner or "-", "last error": state.last_error or "-"}
    problems = []
    if age > t["state_age_max"]:
        problems.append((ERROR, "robot_bridge silent for %.1f s" % age))
    if state.emergency_stop:
        problems.append((ERROR, "emergency stop latched: clear with rosservice call /borfeo/clear_fault"))
    if state.fault:
        problems.append((ERROR, "fault: %s" % state.fault))
    if state.arrival == "no_feedback":
        problems.append((ERROR, state.feedback_problem or "no controller feedback"))
    elif state.arrival == "not_reached":
        problems.append((ERROR, "actuators did not reach the pose: x%s" % ", x".join(str(a) for a in state.off_axes)))
    elif feedback:
        problems += _feedback_problems(state, tolerance, t)
    if feedback and not commissioned:
        problems.append((WARN, NOT_COMMISSIONED))
    elif commissioned and state.commissioning_age_days > t["commissioning_age_warn"]:
        problems.append((WARN, "commissioning %.0f days old (over %.0f days): commission the robot again"
                         % (state.commissioning_age_days, t["commissioning_age_warn"])))
    level, message = _worst(problems)
    return Health(level, message or "arrival %s, feedback %.0f Hz" % (state.arrival, state.feedback_rate), values)


def _feedback_problems(state, tolerance, t):
    """What fresh readings say: their rate, the face's lag behind its model, and the
    error left at rest."""
    problems = []
    if state.feedback_rate < t["feedback_rate_min"]:
        problems.append((WARN, "controller feedback at %.1f Hz (expected >= %.0f Hz)"
                         % (state.feedback_rate, t["feedback_rate_min"])))
    # Against the band the lag model allows, not the arrival tolerance: mid-move a face lags
    # its commands by far more than the tolerance, and an uncommissioned model is loose.
    for level, key in ((ERROR, "following_share_error"), (WARN, "following_share_warn")):
        if state.following_share > t[key]:
            problems.append((level, "following error %.0f units, %.1fx the band the lag model allows (over %.1fx)"
                             % (state.following_error, state.following_share, t[key])))
            break
    if not state.moving and state.max_error > t["tracking_error_warn"] * tolerance:
        problems.append((WARN, "tracking error %.0f units at rest (tolerance %d units)" % (state.max_error, tolerance)))
    return problems


def camera_health(meter, now, t, expected):
    """`expected`: the launch started a camera (false: a bridge alone, for set_expression)."""
    rate, age = meter.rate(now), meter.age(now)
    if age is None and not expected:
        # OK, not ERROR: a bridge without a camera is a whole setup (a lab's own nodes move
        # the face), and a status red by design teaches people to ignore red. A camera
        # that does send frames is checked as any other.
        return Health(OK, "no camera in this launch (a bridge alone): frames not checked")
    if age is None:
        return Health(ERROR, "no camera frames (camera/camera_info, sent with each frame, is silent)")
    values = {"rate (Hz)": "%.1f" % rate, "last frame age (s)": "%.2f" % age}
    if age > t["frame_age_max"]:
        return Health(ERROR, "no frame for %.1f s" % age, values)
    if rate < t["rate_min"]:
        return Health(WARN, "%.1f frames/s (expected >= %.0f frames/s)" % (rate, t["rate_min"]), values)
    return Health(OK, "%.1f frames/s" % rate, values)


def scorer_health(latencies: List[float], faces: List[bool], t):
    """From the recent scorings' seconds (capture + inference) and whether each found a face."""
    if not latencies and not faces:
        # OK: nothing to judge until a run scores (a bridge alone never does).
        return Health(OK, "no scoring yet (no run)")
    values = {}
    problems = []
    if latencies:
        median = sorted(latencies)[len(latencies) // 2]
        values["latency median (s)"] = "%.3f" % median
        if median > t["latency_error"]:
            problems.append((ERROR, "scoring takes %.2f s" % median))
        elif median > t["latency_warn"]:
            problems.append((WARN, "scoring takes %.2f s" % median))
    if faces:
        found = sum(faces) / float(len(faces))
        values["faces found"] = "%.0f%% of %d scorings" % (100 * found, len(faces))
        if found < t["faces_found_min"]:
            problems.append((WARN, "a face in %.0f%% of recent scorings" % (100 * found)))
    level, message = _worst(problems)
    if not message:
        message = ("scoring in %s s" % values["latency median (s)"] if latencies
                   else "faces found in %s" % values["faces found"])
    return Health(level, message, values)


def optimizer_health(trials, now, running, t):
    """From the recent Trial-like messages (oldest first) with their arrival times: [(time, trial)]."""
    if not trials:
        # OK: no run is not a fault (a bridge alone, or an action server waiting for a goal).
        return Health(OK, "no run")
    last_time, last = trials[-1]
    streak = 0
    for _, tr in reversed(trials):
        if tr.status == "ok":
            break
        streak += 1
    span = last_time - trials[0][0]
    rate = 60.0 * (len(trials) - 1) / span if span > 0 else 0.0
    values = {"trial": "%d of %d" % (last.index + 1, last.n_trials), "trials per minute": "%.1f" % rate,
              "failures in a row (trials)": str(streak), "best objective (score)": "%.3f" % last.best_objective}
    problems = []
    if streak >= t["failures_error"]:
        problems.append((ERROR, "%d failed trials in a row (last: %s)" % (streak, last.failure)))
    elif streak >= t["failures_warn"]:
        problems.append((WARN, "%d failed trial(s) in a row (last: %s)" % (streak, last.failure)))
    if running and now - last_time > t["trial_age_warn"]:
        problems.append((WARN, "no trial for %.0f s" % (now - last_time)))
    level, message = _worst(problems)
    return Health(level, message or "trial %d of %d, %.1f per minute" % (last.index + 1, last.n_trials, rate),
                  values)
