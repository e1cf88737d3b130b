"""Property tests: every vector a space can produce is a safe command."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.safety import validate
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA, TINY

ROBOTS = {"nikola": load_robot(NIKOLA), "tiny": load_robot(TINY)}
SPACES = [(r, s, enc) for r in ROBOTS for s in ("symmetric", "asymmetric") for enc in ("signed", "dominant")]


def vectors(space):
    return st.tuples(*[st.integers(lo, hi) for lo, hi in space.bounds]).map(list)


@pytest.mark.parametrize("robot_name, space_name, encoding", SPACES)
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_every_vector_is_safe_and_round_trips(robot_name, space_name, encoding, data):
    robot = ROBOTS[robot_name]
    space = ParameterSpace(robot, space_name, encoding)
    p = data.draw(vectors(space))
    values = space.to_values(p)
    assert validate(robot, values) == []
    # What was commanded maps back to itself exactly.
    q = space.from_values(values)
    assert space.to_values(q) == values
    assert space.contains(values)
    # Axes outside the space stay at neutral.
    driven = {a for d in space.dimensions for a in d.axes + d.neg_axes}
    for axis in robot.axes:
        if axis.id not in driven:
            assert values[axis.id - 1] == axis.neutral


@pytest.mark.parametrize("robot_name", ROBOTS)
@settings(max_examples=100, deadline=None)
@given(data=st.data())
def test_mirrors_hold_in_symmetric_space(robot_name, data):
    robot = ROBOTS[robot_name]
    space = ParameterSpace(robot, "symmetric")
    values = space.to_values(data.draw(vectors(space)))
    for left, right in robot.mirrors:
        if any(left in d.axes + d.neg_axes for d in space.dimensions):
            assert values[left - 1] == values[right - 1]


def test_nikola_symmetric_space_is_the_papers():
    space = ParameterSpace(ROBOTS["nikola"], "symmetric", "dominant")
    assert [d.name for d in space.dimensions] == [
        "x%d" % a for a in (1, 6, 8, 9, 10, 11, 16, 18, 19, 20, 28, 29, 30, 32)]
    signed = ParameterSpace(ROBOTS["nikola"], "symmetric", "signed")
    assert signed.n_dims == 12
    pair = [d for d in signed.dimensions if d.name == "x8|x9"][0]
    assert (pair.low, pair.high) == (-255, 255) and pair.axes == (8, 12) and pair.neg_axes == (9, 13)


def test_signed_pair_drives_one_side_only():
    space = ParameterSpace(ROBOTS["nikola"], "symmetric")
    names = [d.name for d in space.dimensions]
    p = [0] * space.n_dims
    p[names.index("x8|x9")] = -200
    v = space.to_values(p)
    assert (v[7], v[8], v[11], v[12]) == (0, 200, 0, 200)


def test_dominant_encoding_zeroes_the_weaker_antagonist():
    space = ParameterSpace(ROBOTS["nikola"], "symmetric", "dominant")
    names = [d.name for d in space.dimensions]
    p = [0] * space.n_dims
    p[names.index("x18")], p[names.index("x19")] = 50, 120
    v = space.to_values(p)
    assert (v[17], v[18], v[21], v[22]) == (0, 120, 0, 120)


def test_linear_limit_is_met_by_shrinking_both_axes():
    space = ParameterSpace(ROBOTS["nikola"], "symmetric")
    p = [0] * space.n_dims
    p[0], p[1] = 255, 140                      # x1 + x6 = 395 > 300
    v = space.to_values(p)
    assert v[0] + v[5] <= 300 and v[0] < 255 and v[5] < 140
    assert v[0] + v[5] >= 298                  # shrinks no more than needed


def test_out_of_bounds_and_wrong_length_are_refused():
    space = ParameterSpace(ROBOTS["nikola"], "symmetric")
    with pytest.raises(ValueError, match="outside"):
        space.to_values([0, 141] + [0] * 10)
    with pytest.raises(ValueError, match="12 dimensions"):
        space.to_values([0] * 14)
    with pytest.raises(ValueError, match="not an integer"):
        space.to_values([0.5] + [0] * 11)


def test_unknown_space_lists_known_ones():
    with pytest.raises(ValueError, match="asymmetric, symmetric"):
        ParameterSpace(ROBOTS["nikola"], "diagonal")
