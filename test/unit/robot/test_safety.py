import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.safety import UnsafeCommand, require_safe, validate
from helpers import NIKOLA


@pytest.fixture(scope="module")
def robot():
    return load_robot(NIKOLA)


def kinds(problems):
    return sorted((p.kind, p.axes) for p in problems)


def test_neutral_is_safe(robot):
    assert validate(robot, robot.neutral) == []


def test_wrong_length(robot):
    assert kinds(validate(robot, [0] * 34)) == [("length", ())]


def test_every_problem_is_reported_with_its_axes(robot):
    v = robot.neutral
    v[3] = 300
    v[10] = -1
    v[20] = 2.5
    assert kinds(validate(robot, v)) == [("range", (4,)), ("range", (11,)), ("type", (21,))]


def test_antagonists_and_linear_limits(robot):
    v = robot.neutral
    v[7], v[8] = 10, 20          # x8, x9 both active
    v[17], v[18] = 255, 1        # x18, x19 both active
    v[0], v[5] = 200, 101        # x1 + x6 = 301
    got = kinds(validate(robot, v))
    assert got == [("antagonist", (8, 9)), ("antagonist", (18, 19)), ("linear_limit", (1, 6))]
    msg = "; ".join(p.message for p in validate(robot, v))
    assert "x8=10 and x9=20" in msg and "x1 + x6 <= 300" in msg


def test_limit_is_inclusive(robot):
    v = robot.neutral
    v[0], v[5] = 200, 100
    assert validate(robot, v) == []


def test_numpy_integers_are_accepted(robot):
    assert validate(robot, np.array(robot.neutral, dtype=np.uint8)) == []


def test_require_safe_raises_with_all_violations(robot):
    v = robot.neutral
    v[0] = 999
    v[1] = 999
    with pytest.raises(UnsafeCommand) as e:
        require_safe(robot, v)
    assert len(e.value.violations) == 2 and "x1" in str(e.value) and "x2" in str(e.value)
