"""Every argument of every launch file is documented for `roslaunch --ros-args`.

The arguments are read by roslaunch's own arg_dump.get_args, the function
behind --ros-args: an argument without `doc=` is listed there as
"undocumented", and one without a non-empty default under "Required Arguments" (arg_dump tests
`if not default`). Both are failures here. (A constant, `value=`, is not
listed unless its value is empty.)
"""

import glob
import os

import pytest
from roslaunch.arg_dump import get_args

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
LAUNCH_FILES = sorted(glob.glob(os.path.join(REPO, "launch", "*.launch")))


@pytest.fixture(autouse=True)
def borfeo_on_the_package_path(monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO)  # $(find borfeo) in the files: found by package.xml


def problems(path):
    out = []
    for name, (doc, default) in sorted(get_args([path]).items()):
        if not (doc or "").strip():
            out.append("%s: no doc=" % name)
        if not default:
            out.append("%s: no default, or an empty one (roslaunch --ros-args lists it as required)" % name)
    return out


def test_the_launch_files_are_found():
    names = {os.path.basename(p) for p in LAUNCH_FILES}
    assert {"optimize.launch", "scorer.launch", "robot.launch", "sim.launch", "bridge.launch"} <= names


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=os.path.basename)
def test_every_argument_is_documented(path):
    assert problems(path) == []


def test_an_undocumented_or_empty_argument_is_reported(tmp_path):
    bad = tmp_path / "bad.launch"
    bad.write_text('<launch>\n'
                   '  <arg name="good" default="1" doc="fine"/>\n'
                   '  <arg name="bare" default="1"/>\n'
                   '  <arg name="empty" default="" doc="listed as required"/>\n'
                   '  <arg name="blank" default="1" doc="  "/>\n'
                   '  <arg name="constant" value="2"/>\n'
                   '  <arg name="empty_constant" value="$(arg empty)" doc="listed as required too"/>\n'
                   '</launch>\n')
    required = "no default, or an empty one (roslaunch --ros-args lists it as required)"
    assert problems(str(bad)) == [
        "bare: no doc=",
        "blank: no doc=",
        "empty: " + required,
        "empty_constant: " + required,
    ]


def test_move_duration_defaults_to_the_robot_files_in_every_launch_file():
    """0 lets robot_bridge take controller.move_duration from the robot file (one home)."""
    found = {}
    for path in LAUNCH_FILES:
        args = get_args([path])
        if "move_duration" in args:
            found[os.path.basename(path)] = args["move_duration"][1]
    assert {"optimize.launch", "sim.launch", "robot.launch", "bridge.launch"} <= set(found)
    assert set(found.values()) == {"0"}, found
