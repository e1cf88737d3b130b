import pytest
from hypothesis import given, settings, strategies as st

from borfeo_ros.bridge_core import BridgeCore
from borfeo_ros.expressions import ExpressionLibrary
from borfeo_ros.motion import MotionPlayer, plan_move
from borfeo_ros.robot import load_robot
from borfeo_ros.safety import validate
from borfeo_ros.space import ParameterSpace
from helpers import EXPRESSIONS, NIKOLA

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "asymmetric")


def test_linear_move_has_the_steps_and_ends_on_target():
    target = list(ROBOT.neutral)
    target[31] = 100
    poses = plan_move(ROBOT, ROBOT.neutral, target, 20)
    assert len(poses) == 20 and poses[-1] == target
    assert [p[31] for p in poses] == [5 * k for k in range(1, 21)]


def test_smooth_move_starts_and_ends_slowly():
    target = list(ROBOT.neutral)
    target[31] = 100
    jaw = [p[31] for p in plan_move(ROBOT, ROBOT.neutral, target, 20, "smooth")]
    assert jaw[0] < 5 and jaw[10] - jaw[9] > 5 and jaw[-1] == 100


def test_switching_antagonists_never_has_both_active():
    a, b = list(ROBOT.neutral), list(ROBOT.neutral)
    a[7] = a[11] = 255      # outer brows up
    b[8] = b[12] = 255      # cheeks up (their antagonists)
    for pose in plan_move(ROBOT, a, b, 20):
        assert validate(ROBOT, pose) == []


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_every_step_between_safe_poses_is_safe(data):
    p, q = ([data.draw(st.integers(lo, hi)) for lo, hi in SPACE.bounds] for _ in range(2))
    steps = data.draw(st.integers(1, 25))
    easing = data.draw(st.sampled_from(["linear", "smooth"]))
    for pose in plan_move(ROBOT, SPACE.to_values(p), SPACE.to_values(q), steps, easing):
        assert validate(ROBOT, pose) == []


def test_player_times_steps_and_restarts_from_where_the_face_is():
    player = MotionPlayer(ROBOT, ROBOT.neutral, 1.0, 10)
    target = list(ROBOT.neutral)
    target[31] = 100
    player.start(target, 0.0, now=0.0)
    assert player.poll(0.05) is None
    assert player.poll(0.1)[31] == 10
    assert player.poll(0.55)[31] == 50       # overdue steps are skipped, not queued
    player.start(ROBOT.neutral, 0.5, now=0.55)
    first = player.poll(0.60)
    assert first[31] == 45                   # from 50 towards 0, not from 100
    assert player.poll(2.0) == ROBOT.neutral and not player.moving


def test_bridge_refuses_unsafe_commands_whole():
    core = BridgeCore(ROBOT, now=0.0)
    bad = list(ROBOT.neutral)
    bad[17] = bad[18] = 10
    ok, message, _ = core.request(bad, 0.0, 0.0, "test")
    assert not ok and "x18=10 and x19=10" in message and "test" in core.last_error
    assert not core.moving and core.poll(5.0) is None


def test_bridge_speed_limit():
    robot = load_robot(NIKOLA)
    robot.speed_limits = {32: 100.0}
    core = BridgeCore(robot, now=0.0)
    fast = list(robot.neutral)
    fast[31] = 110
    ok, message, _ = core.request(fast, 0.5, 0.0)
    assert not ok and "x32" in message
    assert core.request(fast, 2.0, 0.0)[0]


def test_bridge_named_expression_and_idle_return():
    core = BridgeCore(ROBOT, ExpressionLibrary(ROBOT, EXPRESSIONS), idle_timeout=3.0, now=0.0)
    ok, _, values = core.request_named("surprise", 0.5, 0.0)
    assert ok and values == ExpressionLibrary(ROBOT, EXPRESSIONS).get("prototype_surprise")
    core.poll(1.0)
    assert core.player.current == values
    assert core.poll(2.0) is None            # holding the pose
    core.poll(3.5)                           # idle: starts the way back
    assert core.moving and core.target == ROBOT.neutral
    core.poll(10.0)
    assert core.player.current == ROBOT.neutral
    ok, message, _ = core.request_named("nope", 0.5, 11.0)
    assert not ok and "known:" in message
