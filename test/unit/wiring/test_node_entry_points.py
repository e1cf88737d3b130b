"""Nodes are modules: each nodes/<name> is a short entry point into borfeo_wiring.<name>.

The body of a node is importable (pytest can reach its logic without a
roscore); the file under nodes/ only sets the thread limits before numpy is
imported, imports ``main`` and calls it.
"""
import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
NODES = os.path.join(REPO, "nodes")
WIRING = os.path.join(REPO, "src", "borfeo_wiring")
NOT_YET = set()          # every node is an entry point
MAX_LINES = 12


def entry_points():
    return sorted(n for n in os.listdir(NODES) if n not in NOT_YET and not n.startswith("."))


def test_there_are_entry_points():
    assert {"robot_bridge", "camera_node", "sim_nikola", "run_recorder", "optimizer_node"} <= set(entry_points())


@pytest.mark.parametrize("name", entry_points())
def test_a_node_file_is_a_short_entry_point_into_its_module(name):
    with open(os.path.join(NODES, name)) as f:
        text = f.read()
    assert text.startswith("#!/usr/bin/env python3\n")
    assert len(text.splitlines()) <= MAX_LINES, "%s: the body belongs in borfeo_wiring/%s.py" % (name, name)
    assert "from borfeo_wiring.%s import main" % name in text and text.rstrip().endswith("main()")
    assert os.path.isfile(os.path.join(WIRING, name + ".py"))
    assert os.access(os.path.join(NODES, name), os.X_OK)


@pytest.mark.parametrize("name", entry_points())
def test_a_node_module_imports_without_a_roscore_and_has_main(name):
    pytest.importorskip("rospy")
    pytest.importorskip("borfeo.msg", reason="the workspace's messages (source tools/env.sh)")
    code = "import borfeo_wiring.%s as m, sys; assert callable(m.main)" % name
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.path.join(REPO, "src")] + sys.path))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]


def test_robot_bridge_state_message_carries_every_core_field():
    pytest.importorskip("rospy")
    pytest.importorskip("borfeo.msg", reason="the workspace's messages (source tools/env.sh)")
    import dataclasses

    from borfeo_ros.robot.bridge_core import BridgeStatus
    from borfeo_wiring.robot_bridge import state_msg
    fields = {f.name for f in dataclasses.fields(BridgeStatus)}
    values = {}
    for f in dataclasses.fields(BridgeStatus):
        if f.name in ("target", "measured", "off_axes"):
            values[f.name] = [1, 2, 3]
        elif f.type in ("bool", bool):
            values[f.name] = True
        elif f.type in ("str", str):
            values[f.name] = "x"
        elif f.type in ("float", float):
            values[f.name] = 0.5
        elif f.type in ("int", int):
            values[f.name] = 7
        else:
            values[f.name] = None
    msg = state_msg(BridgeStatus(**values))
    assert bytes(msg.target) == bytes([1, 2, 3]) and msg.refused == values["refused"]
    assert {n for n in fields if hasattr(msg, n)} >= fields - {"last_error_stamp"}
