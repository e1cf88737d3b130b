import copy

import pytest
import yaml

from borfeo_ros.robot import RobotFileError, load_robot, robot_from_dict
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
])
def test_bad_robot_file_names_key_and_problem(nikola_dict, mutate, key, problem):
    with pytest.raises(RobotFileError) as e:
        robot_from_dict(_broken(nikola_dict, mutate))
    assert key in str(e.value) and problem in str(e.value)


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
