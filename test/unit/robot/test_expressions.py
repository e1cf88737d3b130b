import pytest
import yaml

from borfeo_ros.robot.expressions import ExpressionError, ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.safety import validate
from helpers import EXPRESSIONS, NIKOLA


@pytest.fixture()
def robot():
    return load_robot(NIKOLA)


def test_library_has_prototypes_variants_and_single_aus(robot):
    lib = ExpressionLibrary(robot, EXPRESSIONS)
    names = lib.names()
    for n in ("neutral", "prototype_sadness", "prototype_surprise_open", "AU12", "AU43", "sadness"):
        assert n in names
    sad = lib.get("sadness")
    assert [sad[i - 1] for i in (10, 11, 14, 15, 19, 23)] == [255] * 6
    surprise_open = lib.get("prototype_surprise_open")
    assert surprise_open[9] == 255 and surprise_open[31] == 255
    for n in names:
        assert validate(robot, lib.get(n)) == [], n


def test_unknown_name_lists_known_names(robot):
    lib = ExpressionLibrary(robot, EXPRESSIONS)
    with pytest.raises(KeyError) as e:
        lib.get("joy")
    assert "prototype_happiness" in str(e.value)


def test_saved_best_shadows_the_prototype(robot, tmp_path):
    saved = str(tmp_path / "lib" / "expressions.yaml")
    lib = ExpressionLibrary(robot, EXPRESSIONS, saved)
    best = robot.neutral
    best[18] = 200
    lib.save("borfeo_sadness", best, objective=0.9)
    assert lib.get("sadness") == best
    assert lib.get("prototype_sadness") != best
    again = ExpressionLibrary(robot, EXPRESSIONS, saved)
    assert again.get("borfeo_sadness") == best


def test_unsafe_pose_in_a_file_is_refused(robot, tmp_path):
    p = tmp_path / "e.yaml"
    p.write_text(yaml.safe_dump({"prototypes": {"anger": {8: 100, 9: 100}}}))
    with pytest.raises(ExpressionError, match="antagonists"):
        ExpressionLibrary(robot, str(p))


def test_saving_an_unsafe_pose_is_refused(robot, tmp_path):
    lib = ExpressionLibrary(robot, EXPRESSIONS, str(tmp_path / "x.yaml"))
    bad = robot.neutral
    bad[0] = 256
    with pytest.raises(ExpressionError, match="outside"):
        lib.save("borfeo_anger", bad)
