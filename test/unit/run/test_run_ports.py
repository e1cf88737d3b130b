"""The run loop's ports (run.ports) and what implements them: the stand-in robot, the
in-process rig, the scorer that waits for people's ratings and the ROS clients take the
calls the loop makes, with the arguments it passes."""

import inspect

import pytest

from borfeo_ros.run import ports
from borfeo_ros.run.ratings_collector import RatedScorer
from borfeo_ros.run.stand_in import InstantRobot
from borfeo_ros.simface.rig import InProcessRig
from helpers import NIKOLA


def port_methods(port):
    """{name: function} a port asks for, its bases' included (the call operator counts)."""
    methods = {}
    for cls in reversed(port.__mro__):
        if cls in (object, ports.Protocol) or not issubclass(cls, ports.Protocol):
            continue
        methods.update({name: f for name, f in vars(cls).items()
                        if inspect.isfunction(f) and (not name.startswith("_") or name == "__call__")})
    return methods


def mismatches(cls, port):
    """Why `cls` does not take a call the loop makes through `port` (positional, as the loop calls)."""
    problems = []
    for name, want in port_methods(port).items():
        have = getattr(cls, name, None)
        if not callable(have):
            problems.append("%s has no %s" % (cls.__name__, name))
            continue
        args = list(inspect.signature(want).parameters)[1:]
        try:
            inspect.signature(have).bind(None, *args)
        except TypeError as e:
            problems.append("%s.%s%s: %s" % (cls.__name__, name, inspect.signature(have), e))
    return problems


def test_the_ports_ask_for_what_the_loop_calls():
    assert set(port_methods(ports.Robot)) == {"move", "start_move", "wait_idle", "verify"}
    assert set(port_methods(ports.PausingRobot)) == {"move", "start_move", "wait_idle", "verify",
                                                      "wait_fault_cleared"}
    assert set(port_methods(ports.Scorer)) == {"__call__"}


def test_the_check_finds_a_missing_method_and_a_call_a_method_cannot_take():
    class Forgetful(InstantRobot):
        verify = None

        def move(self):
            pass

    assert sorted(mismatches(Forgetful, ports.Robot)) == [
        "Forgetful has no verify", "Forgetful.move(self): too many positional arguments"]


@pytest.mark.parametrize("cls, port", [
    (InstantRobot, ports.Robot),
    (InProcessRig, ports.Robot),
    (RatedScorer, ports.Scorer),
])
def test_the_core_s_implementations_take_the_loop_s_calls(cls, port):
    assert mismatches(cls, port) == []


def test_the_in_process_rig_scores_as_a_scorer_and_is_the_stand_in_robot():
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.robot.safety import UnsafeCommand
    assert issubclass(InProcessRig, InstantRobot)
    params = list(inspect.signature(InProcessRig.score).parameters)
    assert params[:2] == ["self", "not_before"]
    rig = InProcessRig(load_robot(NIKOLA), render=None, backend=None)
    with pytest.raises(UnsafeCommand):
        rig.move([255] * len(rig.pose))        # the robot file's safety rules, as robot_bridge's
    assert rig.moves == []


def test_the_ros_clients_take_the_loop_s_calls():
    pytest.importorskip("rospy")
    pytest.importorskip("borfeo.msg", reason="the workspace's messages (source tools/env.sh)")
    from borfeo_wiring.clients import BridgeClient, ScorerClient
    assert mismatches(BridgeClient, ports.PausingRobot) == []
    assert mismatches(ScorerClient, ports.Scorer) == []
    assert list(inspect.signature(ScorerClient.face_at_neutral).parameters) == ["self", "not_before"]
