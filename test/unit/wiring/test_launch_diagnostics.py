"""Every launch with a bridge has one health_monitor: bridge.launch starts it, the files
that include bridge.launch (sim, robot, optimize) start no other, and it knows whether
the launch has a camera (a bridge alone has none: no frames is not an error there)."""

import os

import pytest
from roslaunch.config import load_config_default

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


@pytest.fixture(autouse=True)
def borfeo_on_the_package_path(monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO)  # $(find borfeo) in the files: found by package.xml


def monitors(name, *args):
    """The health_monitor nodes a launch file starts with these arguments, and each one's ~camera."""
    config = load_config_default([(os.path.join(REPO, "launch", name), list(args))], None)
    nodes = [n for n in config.nodes if n.type == "health_monitor"]
    return [config.params[n.namespace + n.name + "/camera"].value for n in nodes]


@pytest.mark.parametrize("name, args, cameras", [
    ("bridge.launch", (), [False]),
    ("bridge.launch", ("diagnostics:=false",), []),
    ("sim.launch", (), [True]),
    ("sim.launch", ("camera:=false",), [False]),
    ("robot.launch", (), [True]),
    ("optimize.launch", (), [True]),
    ("optimize.launch", ("sim:=false",), [True]),
    ("optimize.launch", ("diagnostics:=false",), []),
])
def test_one_health_monitor_per_bridge(name, args, cameras):
    assert monitors(name, *args) == cameras
