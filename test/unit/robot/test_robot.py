import copy

import pytest
import yaml

from borfeo_ros.robot.robot_file import RobotFileError, load_robot, robot_from_dict
from helpers import NIKOLA, TINY


@pytest.fixture(scope="module")
def nikola_dict():
    with open(NIKOLA) as f:
        return yaml.safe_load(f)


def test_nikola_file_describes_the_published_robot():
    r = load_robot(NIKOLA)
    assert r.n_axes == 35
    assert r.neutral == [86, 86, 128, 128, 128] + [0] * 27 + [128, 128, 122]
    assert r.spaces["symmetric"].axes == (1, 6, 8, 9, 10, 11, 16, 18, 19, 20, 28, 29, 30, 32)
    assert (8, 9) in r.antagonists and (22, 23) in r.antagonists
    assert r.search_range(6) == (0, 140) and r.search_range(32) == (0, 110)
    assert r.mirror_of(18) == 22 and r.mirror_of(22) is None
    assert len(r.sha256) == 64


def test_second_robot_file_loads():
    r = load_robot(TINY)
    assert r.n_axes == 7 and r.name == "tiny_face"
    assert r.controller.feedback is False and r.speed_limits[6] == 600 and r.speed_limits[1] == 1000


def test_nikola_moves_are_limited_and_measured():
    r = load_robot(NIKOLA)
    assert set(r.speed_limits.values()) == {510.0}          # a full swing in 0.5 s at the fastest
    assert r.controller.feedback and r.controller.return_topic == "rc/return"
    assert r.arrival_tolerance[10] == 10 and len(r.arrival_tolerance) == 35


def _broken(d, mutate):
    d = copy.deepcopy(d)
    mutate(d)
    return d


@pytest.mark.parametrize("mutate, key, problem", [
    (lambda d: d["mirrors"].append([1, 99]), "mirrors[13]", "unknown axis 99"),
    (lambda d: d["axes"][0].update(neutral=300), "axes[0]", "outside its bounds"),
    (lambda d: d["axes"][1].update(id=1), "axes[1].id", "duplicate or missing id"),
    (lambda d: d["axes"][2].update(name="upper_lid_L"), "axes[2].name", "duplicate axis name"),
    (lambda d: d["antagonists"].append([5, 5]), "antagonists[4]", "cannot pair with itself"),
    (lambda d: d["spaces"]["symmetric"]["axes"].append(3), "spaces.symmetric.axes", "x3 is fixed"),
    (lambda d: d["search_bounds"].update({6: [0, 400]}), "search_bounds.6", "not inside the axis range"),
    (lambda d: [d["axes"][i].update(neutral=250) for i in (5, 6)], "axes[*].neutral", "x1 + x6 <= 300"),
    (lambda d: d["axes"][0].update(side="X"), "axes[0].side", "expected one of"),
    (lambda d: d["linear_limits"].append({"axes": [1]}), "linear_limits[2]", "expected {axes"),
    (lambda d: d.pop("speed_limits"), "speed_limits", "missing"),
    (lambda d: d.update(speed_limits={32: 100}), "speed_limits", "needs a default"),
    (lambda d: d["speed_limits"].update({32: 0}), "speed_limits.32", "positive number"),
    (lambda d: d.update(arrival_tolerance={"default": -1}), "arrival_tolerance.default", ">= 0"),
    (lambda d: d["controller"].update(move_steps=20), "controller.move_steps", "unknown key"),
    (lambda d: d["controller"].update(return_topic=""), "controller.return_topic", "feedback: true needs"),
    (lambda d: d["controller"].update(protocol="can_bus"), "controller.protocol", "expected one of"),
    (lambda d: d.update(head_axes=33), "head_axes", "expected a list"),
    (lambda d: d.update(head_axes=[33, 99]), "head_axes", "unknown axis 99"),
    (lambda d: d["controller"].update(output_rate=float("inf")), "controller.output_rate", "positive number"),
    (lambda d: d["controller"].update(handover_threshold=-1), "controller.handover_threshold", ">= 0"),
    (lambda d: d["controller"].update(handover_threshold=2.5), "controller.handover_threshold", "an integer"),
    (lambda d: d["controller"].update(handover_timeout=0), "controller.handover_timeout", "positive number"),
])
def test_bad_robot_file_names_key_and_problem(nikola_dict, mutate, key, problem):
    with pytest.raises(RobotFileError) as e:
        robot_from_dict(_broken(nikola_dict, mutate))
    assert key in str(e.value) and problem in str(e.value)


@pytest.mark.parametrize("mutate, key, says", [
    # A lab's own robot must say what the bridge checks: nothing is assumed.
    (lambda d: d.pop("controller"), "robot file: controller: missing", "controller: {feedback: false, "),
    (lambda d: d.update(controller=None), "robot file: controller: missing", "controller: {feedback: true, "),
    (lambda d: d["controller"].pop("feedback"), "robot file: controller.feedback: missing", "feedback: false"),
    (lambda d: d.pop("arrival_tolerance"), "robot file: arrival_tolerance: missing",
     "arrival_tolerance: {default: 10}"),
])
def test_a_required_key_left_out_is_refused_with_what_to_write(nikola_dict, mutate, key, says):
    with pytest.raises(RobotFileError) as e:
        robot_from_dict(_broken(nikola_dict, mutate))
    assert str(e.value).startswith(key) and says in str(e.value), e.value


def test_open_loop_is_loaded_only_when_written_out(nikola_dict):
    d = _broken(nikola_dict, lambda d: d.update(controller={"feedback": False}))
    assert robot_from_dict(d).controller.feedback is False


def test_the_handover_keys_default_and_nikola_states_them(nikola_dict):
    ctl = load_robot(NIKOLA).controller
    assert (ctl.handover_threshold, ctl.handover_timeout) == (10, 2.0)
    assert {"handover_threshold", "handover_timeout"} <= set(nikola_dict["controller"])
    tiny = load_robot(TINY).controller                  # not written: the defaults
    assert (tiny.handover_threshold, tiny.handover_timeout) == (10, 2.0)
    d = _broken(nikola_dict, lambda d: d["controller"].update(handover_threshold=0, handover_timeout=0.5))
    ctl = robot_from_dict(d).controller
    assert (ctl.handover_threshold, ctl.handover_timeout) == (0, 0.5)


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(RobotFileError, match="no such file"):
        load_robot(str(tmp_path / "nope.yaml"))


def test_invalid_yaml_is_a_clear_error(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("axes: [unclosed\n")
    with pytest.raises(RobotFileError, match="not valid YAML"):
        load_robot(str(p))


def test_the_robot_file_names_its_expression_file():
    assert load_robot(NIKOLA).expression_file.endswith("config/expressions.yaml")
    assert load_robot(TINY).expression_file is None


def test_a_head_is_fixed_only_when_the_file_names_its_axes_and_all_are_fixed(nikola_dict):
    """face_lock auto locks the face box only for a head known not to move."""
    assert robot_from_dict(nikola_dict).head_fixed
    d = copy.deepcopy(nikola_dict)
    d["fixed"] = [3, 4, 5, 33, 34]                 # the head can turn about x35
    assert not robot_from_dict(d).head_fixed
    d.pop("head_axes")
    assert not robot_from_dict(d).head_fixed        # not said: not assumed
    d["head_axes"] = []
    assert robot_from_dict(d).head_fixed            # a face without a neck
