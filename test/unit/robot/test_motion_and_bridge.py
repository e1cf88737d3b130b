"""Moves that cannot hurt the robot, and the safety gate's logic, on an injected clock."""
import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from borfeo_ros.robot.bridge_core import STEADY_READINGS, BridgeCore
from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.motion import MotionPlayer, max_steps_per_tick, plan_move, safe_start
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.safety import validate
from borfeo_ros.robot.space import ParameterSpace
from helpers import EXPRESSIONS, NIKOLA, TINY

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "asymmetric")
RATE = ROBOT.controller.output_rate
MAX_STEP = max_steps_per_tick(ROBOT, RATE)
PERIOD = 1.0 / RATE
# Readings before the bridge has located the face: the filter full, then steady poses.
LOCATING_READINGS = 3 + STEADY_READINGS - 1


def pose_with(**axes):
    pose = list(ROBOT.neutral)
    for name, v in axes.items():
        pose[int(name[1:]) - 1] = v
    return pose


def largest_steps(start, poses):
    worst, prev = [0] * len(start), start
    for p in poses:
        worst = [max(w, abs(a - b)) for w, a, b in zip(worst, p, prev)]
        prev = p
    return worst


def test_the_speed_limit_of_nikola_is_a_full_swing_in_half_a_second():
    assert MAX_STEP == [20] * 35           # 510 units/s at 25 Hz


def test_linear_move_has_the_steps_asked_for_and_ends_on_target():
    target = pose_with(x32=100)
    poses = plan_move(ROBOT, ROBOT.neutral, target, MAX_STEP, ticks=20)
    assert len(poses) == 20 and poses[-1] == target
    assert [p[31] for p in poses] == [5 * k for k in range(1, 21)]


def test_smooth_move_starts_and_ends_slowly():
    jaw = [p[31] for p in plan_move(ROBOT, ROBOT.neutral, pose_with(x32=100), MAX_STEP, 20, "smooth")]
    assert jaw[0] < 5 and jaw[10] - jaw[9] > 5 and jaw[-1] == 100


@pytest.mark.parametrize("easing", ["linear", "smooth"])
def test_a_move_asked_to_be_instant_is_stretched_to_the_speed_limit(easing):
    target = pose_with(x32=255, x1=0)
    poses = plan_move(ROBOT, ROBOT.neutral, target, MAX_STEP, ticks=1, easing=easing)
    assert poses[-1] == target
    assert max(largest_steps(ROBOT.neutral, poses)) <= 20
    assert len(poses) >= math.ceil(255 / 20.0)


def test_an_antagonist_hand_over_ramps_down_then_up():
    a, b = pose_with(x8=255, x12=255), pose_with(x9=255, x13=255)
    poses = plan_move(ROBOT, a, b, MAX_STEP, ticks=20)
    assert all(validate(ROBOT, p) == [] for p in poses)
    assert max(largest_steps(a, poses)) <= 20            # no 0 -> 255 jump for the incoming one
    x8, x9 = [p[7] for p in poses], [p[8] for p in poses]
    first_up = next(i for i, v in enumerate(x9) if v > 0)
    assert x8[first_up - 1] == 0 and x8 == sorted(x8, reverse=True) and x9 == sorted(x9)
    assert poses[-1] == b


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_every_step_between_safe_poses_is_safe_and_within_the_limit(data):
    p, q = ([data.draw(st.integers(lo, hi)) for lo, hi in SPACE.bounds] for _ in range(2))
    ticks = data.draw(st.integers(1, 40))
    easing = data.draw(st.sampled_from(["linear", "smooth"]))
    start, target = SPACE.to_values(p), SPACE.to_values(q)
    poses = plan_move(ROBOT, start, target, MAX_STEP, ticks, easing)
    assert all(validate(ROBOT, pose) == [] for pose in poses)
    assert all(s <= m for s, m in zip(largest_steps(start, poses), MAX_STEP))
    assert poses == [] if start == target else poses[-1] == target


def test_a_noisy_measured_pose_is_made_safe_to_start_from():
    noisy = pose_with(x8=3, x9=1, x1=255, x6=60)       # both antagonists, lids over 300
    start = safe_start(ROBOT, noisy)
    assert validate(ROBOT, start) == []
    assert start[7] == 3 and start[8] == 0 and start[0] + start[5] == 300


def test_player_plays_one_pose_per_tick_and_a_new_move_starts_from_the_last_sent():
    player = MotionPlayer(ROBOT, ROBOT.neutral, RATE, 0.4)
    player.start(pose_with(x32=100))                 # 0.4 s at 25 Hz: 10 ticks
    assert [player.tick()[31] for _ in range(5)] == [10, 20, 30, 40, 50]
    player.start(ROBOT.neutral, 0.2)                 # latest command wins
    assert player.tick()[31] == 40                   # from 50 towards 0, not from 100
    while player.moving:
        player.tick()
    assert player.current == ROBOT.neutral and player.tick() is None


# ---- the bridge ---------------------------------------------------------------

class Clock:
    """Drives a BridgeCore: ticks, and a simulated controller whose actuators
    follow every step at once and report them as feedback."""

    def __init__(self, core, feedback=True):
        self.core, self.now, self.feedback = core, 0.0, feedback
        self.pose = list(core.robot.neutral)
        self.sent = []          # (time, pose sent)
        self.before = []        # where the actuators were when each pose was sent
        self.stuck = {}         # axis index -> the value it is stuck at
        if feedback:       # a few readings: the bridge locates the face from steady ones
            for _ in range(LOCATING_READINGS):
                core.on_feedback(self.pose, self.now)

    def run(self, seconds, dt=0.005):
        end = self.now + seconds
        while self.now < end - 1e-9:
            self.now += dt
            pose = self.core.tick(self.now)
            if pose is not None:
                self.sent.append((self.now, pose))
                self.before.append(list(self.pose))
                self.pose = [self.stuck.get(i, v) for i, v in enumerate(pose)]
            if self.feedback:
                self.core.on_feedback(self.pose, self.now)
            self.core.status(self.now)
        return self.core.status(self.now)


def nikola_core(**kw):
    return BridgeCore(ROBOT, ExpressionLibrary(ROBOT, EXPRESSIONS), now=0.0, **kw)


def test_bridge_refuses_unsafe_commands_whole():
    core = nikola_core()
    clock = Clock(core)
    r = core.request(pose_with(x18=10, x19=10), 0.0, 0.0, "test")
    assert not r.ok and "x18=10 and x19=10" in r.message and "test" in core.last_error
    assert core.last_error_stamp == 0.0 and core.refused == 1
    clock.run(1.0)
    assert clock.sent == []


@pytest.mark.parametrize("duration, problem", [
    (float("inf"), "finite"), (float("nan"), "finite"), (-0.5, "0 or more"), (31.0, "max_move_duration"),
])
def test_a_duration_that_is_not_finite_positive_and_bounded_is_refused(duration, problem):
    core = nikola_core()
    Clock(core)
    r = core.request(pose_with(x32=100), duration, 0.0, "test")
    assert not r.ok and problem in r.message and not core.moving


@pytest.mark.parametrize("default_duration", [None, 0, 0.0])
def test_a_command_without_a_duration_takes_the_robot_files(default_duration):
    """The launch files pass move_duration 0 unless asked: the robot file is its one home."""
    core = nikola_core(default_duration=default_duration)
    Clock(core)
    r = core.request(pose_with(x32=60), 0.0, 0.0, "test")
    assert r.ok and "over %.2f s" % ROBOT.controller.move_duration in r.message


def test_a_bridge_default_duration_overrides_the_robot_files():
    core = nikola_core(default_duration=1.6)
    Clock(core)
    assert "over 1.60 s" in core.request(pose_with(x32=60), 0.0, 0.0, "test").message


@pytest.mark.parametrize("setting, value, problem", [
    ("default_duration", -0.5, "move_duration must be a finite number of seconds, 0 or more"),
    ("feedback_timeout", float("nan"), "feedback_timeout must be"),
    ("idle_timeout", "soon", "idle_timeout must be a finite number of seconds, 0 or more (0: never)"),
    ("lease_ttl", 0, "lease_ttl must be a finite number of seconds, more than 0"),
    ("default_duration", 31.0, "move_duration 31.0 s is longer than the robot's max_move_duration 30.0 s"),
])
def test_a_bad_bridge_setting_is_refused_at_start(setting, value, problem):
    with pytest.raises(ValueError, match=re.escape(problem)):
        nikola_core(**{setting: value})


def test_a_too_short_duration_is_stretched_and_says_so():
    core = nikola_core()
    clock = Clock(core)
    r = core.request(pose_with(x32=255), 0.01, 0.0, "test")
    assert r.ok and "stretched from 0.01 s" in r.message
    clock.run(2.0)
    steps = largest_steps(ROBOT.neutral, [p for _, p in clock.sent])
    assert max(steps) <= 20 and clock.sent[-1][1][31] == 255
    assert core.last_error == ""           # an accepted command clears the last error


def test_output_keeps_flowing_at_the_controller_rate_under_a_fast_command_stream():
    core = nikola_core()
    clock = Clock(core)
    for k in range(400):                    # 200 Hz for 2 s, every command a new target
        core.request(pose_with(x32=(k * 7) % 200), 0.8, clock.now, "stream")
        clock.run(0.005)
    assert len(clock.sent) >= 0.9 * 2.0 * RATE
    gaps = [b - a for (a, _), (b, _) in zip(clock.sent, clock.sent[1:])]
    assert min(gaps) >= 0.8 * PERIOD - 1e-9
    assert max(largest_steps(ROBOT.neutral, [p for _, p in clock.sent])) <= 20


def test_arrival_is_measured_and_a_pose_not_reached_names_its_axes():
    core = nikola_core()
    clock = Clock(core)
    target = pose_with(x10=200, x14=200)
    assert core.request(target, 0.4, clock.now, "test").ok
    assert core.status(clock.now).arrival == "moving"
    # The actuators stop following x14 halfway: it is stuck there.
    clock.run(0.2)
    stuck = clock.stuck[13] = clock.pose[13]
    assert clock.run(1.0).arrival == "settling"
    status = clock.run(2.0)
    assert status.arrival == "not_reached" and status.off_axes == [14]
    assert "x14 200->%d" % stuck in core.last_error and "within 2.0 s" in core.last_error


def test_a_face_that_leaves_its_pose_after_arriving_is_counted():
    core = nikola_core()
    clock = Clock(core)
    core.request(pose_with(x32=100), 0.2, clock.now, "test")
    assert clock.run(0.5).arrival == "arrived"
    clock.pose[31] = 60                      # somebody pushed the jaw (two readings alone may be spikes)
    for _ in range(3):
        core.on_feedback(clock.pose, clock.now)
    status = core.status(clock.now)
    assert status.arrival == "drifted" and status.excursions == 1


def test_without_feedback_a_robot_is_open_loop_by_its_file():
    tiny = load_robot(TINY)
    core = BridgeCore(tiny, now=0.0)
    clock = Clock(core, feedback=False)
    assert core.request([10, 10, 200, 0, 0, 90, 128], 0.3, 0.0, "test").ok
    assert clock.run(1.0).arrival == "open_loop" and len(clock.sent) == 6    # 0.3 s at 20 Hz


def test_lost_feedback_stops_the_move_and_refuses_new_ones_naming_the_topic():
    core = nikola_core()
    clock = Clock(core)
    core.request(pose_with(x32=200), 0.8, clock.now, "test")
    clock.run(0.2)
    clock.feedback = False                   # the controller went silent
    status = clock.run(1.0)
    assert not status.moving and status.arrival == "no_feedback" and status.feedback_gaps == 1
    assert status.move_id == 2 and status.move_source == "bridge: feedback lost"
    r = core.request(ROBOT.neutral, 0.0, clock.now, "test")
    assert not r.ok and "rc/return" in r.message and "stopped answering" in r.message


def test_after_a_controller_restart_the_next_move_ramps_from_the_measured_pose():
    core = nikola_core()
    clock = Clock(core)
    pose = pose_with(x32=250, x10=240)
    core.request(pose, 0.8, clock.now, "test")
    clock.run(1.5)
    clock.feedback = False
    clock.run(1.0)                           # the controller restarts ...
    clock.pose, clock.feedback = list(ROBOT.neutral), True     # ... at neutral
    core.on_feedback(clock.pose, clock.now)
    refused = core.request(pose, 0.8, clock.now, "test")     # one reading does not locate the face
    assert not refused.ok and "not located the face yet" in refused.message
    for _ in range(LOCATING_READINGS - 1):
        core.on_feedback(clock.pose, clock.now)
    assert core.request(pose, 0.8, clock.now, "test").ok
    sent_before = len(clock.sent)
    clock.run(0.1)
    first = clock.sent[sent_before][1]
    assert max(abs(a - b) for a, b in zip(first, ROBOT.neutral)) <= 20


def test_the_lease_holder_alone_moves_the_face_and_the_operator_can_take_it_back():
    core = nikola_core()
    clock = Clock(core)
    ok, _, token = core.take_face("run sadness_1", 5.0, 0.0)
    assert ok and core.status(0.0).owner == "run sadness_1"
    assert not core.take_face("run fear_2", 5.0, 0.1)[0]
    refused = core.request_named("happiness", 0.0, 0.1, "set_expression")
    assert not refused.ok and "in use by run sadness_1" in refused.message
    mine = core.request(pose_with(x32=50), 0.0, 0.1, "optimizer", token)
    assert mine.ok and mine.move_id == 1
    emergency = core.emergency_neutral(0.2)
    assert emergency.ok and core.status(0.2).owner == "" and core.move_source == "emergency_neutral"
    assert core.move_id == 2 and not core.renew_face(token, 5.0, 0.3)[0]
    clock.run(2.0)
    assert clock.pose == ROBOT.neutral


def test_a_lease_that_is_not_renewed_expires():
    core = nikola_core()
    clock = Clock(core)
    _, _, token = core.take_face("run A", 2.0, 0.0)
    clock.run(1.5)
    assert core.renew_face(token, 2.0, clock.now)[0]
    clock.run(1.5)
    assert not core.request(ROBOT.neutral, 0.0, clock.now, "cli").ok
    clock.run(0.6)
    assert core.request(ROBOT.neutral, 0.0, clock.now, "cli").ok        # expired at 3.5


def test_a_controller_error_is_a_fault_until_cleared():
    core = nikola_core()
    clock = Clock(core)
    core.request(pose_with(x32=200), 0.8, clock.now, "test")
    clock.run(0.2)
    core.controller_error("axis 32 overcurrent", clock.now)
    status = clock.run(0.2)
    assert not status.moving and status.faults == 1 and "overcurrent" in status.fault
    r = core.request(ROBOT.neutral, 0.0, clock.now, "test")
    assert not r.ok and "clear_fault" in r.message
    assert core.clear_fault(clock.now)[0]
    assert core.request(ROBOT.neutral, 0.0, clock.now, "test").ok


def test_another_publisher_on_the_controller_topic_is_a_fault_while_it_is_there():
    core = nikola_core()
    Clock(core)
    core.set_foreign_publishers(["/rostopic_123"], 0.0)
    assert "/rostopic_123" in core.fault and "bypassing the safety gate" in core.fault
    assert not core.clear_fault(0.1)[0]
    core.set_foreign_publishers([], 0.2)
    assert core.clear_fault(0.3)[0] and core.faults == 1


def test_bridge_named_expression_and_idle_return():
    core = nikola_core(idle_timeout=3.0)
    clock = Clock(core)
    r = core.request_named("surprise", 0.5, 0.0)
    assert r.ok and r.values == ExpressionLibrary(ROBOT, EXPRESSIONS).get("prototype_surprise")
    clock.run(2.0)
    assert clock.pose == r.values and not core.moving          # holding the pose
    clock.run(1.6)                                               # idle: starts the way back
    assert core.moving and core.target == ROBOT.neutral and core.move_source == "idle"
    clock.run(3.0)
    assert clock.pose == ROBOT.neutral
    r = core.request_named("nope", 0.5, clock.now)
    assert not r.ok and "known:" in r.message


def test_a_named_expression_says_which_entry_it_moved_to_and_from_where(tmp_path):
    saved = str(tmp_path / "expressions.yaml")
    core = BridgeCore(ROBOT, ExpressionLibrary(ROBOT, EXPRESSIONS, saved), now=0.0)
    clock = Clock(core)
    r = core.request_named("happiness", 0.5, 0.0)
    assert r.ok and r.message.startswith("happiness is prototype_happiness: the robot's named poses in %s; moving"
                                         % EXPRESSIONS)
    clock.run(2.0)
    best = ExpressionLibrary(ROBOT, EXPRESSIONS, saved)
    best.save("borfeo_happiness", pose_with(x32=60), run_dir="/runs/happiness_1", trial=12)
    r = core.request_named("happiness", 0.5, clock.now)          # the library is read again for each name
    assert r.ok and r.values == pose_with(x32=60)
    assert r.message.startswith("happiness is borfeo_happiness: a saved best in %s, from run /runs/happiness_1 "
                                "(trial 12); moving" % saved)


# ---- the property: whatever callers do, the face never jumps ------------------

def safe_poses():
    return st.lists(st.integers(-255, 255), min_size=SPACE.n_dims, max_size=SPACE.n_dims).map(
        lambda p: SPACE.to_values([min(max(v, lo), hi) for v, (lo, hi) in zip(p, SPACE.bounds)]))


EVENTS = st.one_of(
    st.tuples(st.just("command"), safe_poses(),
              st.sampled_from([0.0, 1e-4, 0.05, 0.3, 0.8, 2.0, float("inf"), float("nan"), -1.0])),
    st.tuples(st.just("wait"), st.floats(0.0, 0.3), st.just(None)),       # gaps between commands: any rate
    st.tuples(st.just("restart"), safe_poses(), st.just(None)),           # the controller restarts elsewhere
)


@settings(max_examples=60, deadline=None)
@given(st.lists(EVENTS, min_size=1, max_size=40))
def test_no_step_exceeds_the_speed_limit_and_no_antagonists_are_both_active(events):
    core = nikola_core()
    clock = Clock(core)
    checked = [0]

    def check():
        # Each step against where the actuators really were when it was sent.
        for (_, pose), before in zip(clock.sent[checked[0]:], clock.before[checked[0]:]):
            assert validate(ROBOT, pose) == []
            assert all(abs(a - b) <= m for a, b, m in zip(pose, before, MAX_STEP)), (pose, before)
        checked[0] = len(clock.sent)

    for kind, a, b in events:
        if kind == "command":
            core.request(a, b, clock.now, "property")
            clock.run(0.005)
        elif kind == "wait":
            clock.run(a)
        else:
            clock.feedback = False
            clock.run(1.0)                     # a restart takes the feedback away for a while
            clock.pose, clock.feedback = list(a), True
        check()
    clock.run(3.0)
    check()
    assert checked[0] == len(clock.sent)
