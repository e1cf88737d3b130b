"""Every argument a launch file declares is documented for `roslaunch --ros-args`.

roslaunch lists an argument without `doc=` as "undocumented", and one whose
default is empty (or absent) under "Required Arguments" (arg_dump tests
`if not default`), so both are caught here, by parsing the XML itself.
"""

import glob
import os
import xml.etree.ElementTree as ET

import pytest

LAUNCH_DIR = os.path.join(os.path.dirname(__file__), "..", "..", "launch")
LAUNCH_FILES = sorted(glob.glob(os.path.join(LAUNCH_DIR, "*.launch")))


def declared_args(root):
    """The <arg> elements a user can set: not inside an <include> (those pass
    values on) and without value= (a constant)."""
    found = []

    def walk(element):
        for child in element:
            if child.tag == "include":
                continue
            if child.tag == "arg" and "value" not in child.attrib:
                found.append(child)
            walk(child)

    walk(root)
    return found


def problems(path):
    out = []
    for arg in declared_args(ET.parse(path).getroot()):
        name = arg.get("name")
        if not (arg.get("doc") or "").strip():
            out.append("%s: no doc=" % name)
        if not arg.get("default"):
            out.append("%s: empty or no default (roslaunch --ros-args shows it as required)" % name)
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
                   '  <arg name="empty" default="" doc="shown as required"/>\n'
                   '  <arg name="constant" value="2"/>\n'
                   '  <group if="true"><arg name="nested" default="3" doc=" "/></group>\n'
                   '  <include file="x.launch"><arg name="passed" value="$(arg good)"/></include>\n'
                   '</launch>\n')
    assert problems(str(bad)) == [
        "bare: no doc=",
        "empty: empty or no default (roslaunch --ros-args shows it as required)",
        "nested: no doc=",
    ]
