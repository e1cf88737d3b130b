"""Commissioning (borfeo_ros.robot.commissioning): the procedure recovers a simulated
plant with known figures, in virtual time; the file round-trips and is refused when it
does not fit the robot; the shipped commissioning of the simulated face is current."""

import math
import os

import numpy as np
import pytest
import yaml

from borfeo_ros.robot.commissioning import (
    AxisCommissioning,
    Commissioning,
    CommissioningAborted,
    CommissioningError,
    commission,
    fit_step,
    lag_response,
    load_commissioning,
    safe_range,
    save_commissioning,
)
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.safety import validate
from borfeo_ros.simface.commission_port import PlantPort
from borfeo_ros.simface.plant import load_plant

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
ROBOT_FILE = os.path.join(REPO, "config", "nikola.yaml")
SHIPPED = os.path.join(REPO, "config", "commissioning", "sim_nikola.yaml")
REGENERATE = ("scripts/commission --plant config/plants/pneumatic.yaml --axes all "
              "--out config/commissioning/sim_nikola.yaml")

# Known figures, distinct per axis; x18 weak (it travels 45% of what it is told), x20
# reversed (its potentiometer reads 255 - position), x32 dead (its actuator is stuck).
# x6's top is reduced by the linear limit x1 + x6 <= 300 with x1 at neutral (86).
PLANT = {
    "description": "test plant: known per-axis figures, one weak, one reversed, one dead axis",
    "default": {"tau": 0.1, "noise": 1.0, "outlier_rate": 0.002},
    "axes": {
        1: {"tau": 0.10, "dead_time": 0.03, "deadband": 2.0, "hysteresis": 4.0, "gain": 0.90, "offset": 12},
        6: {"tau": 0.14, "dead_time": 0.05, "deadband": 3.0, "hysteresis": 6.0, "gain": 1.10, "offset": -3},
        16: {"tau": 0.25, "dead_time": 0.06, "deadband": 1.0, "hysteresis": 2.0, "gain": 0.80, "offset": 20},
        18: {"tau": 0.12, "dead_time": 0.04, "deadband": 2.0, "hysteresis": 3.0, "gain": 1.00, "offset": 5,
             "strength": 0.45},
        20: {"tau": 0.09, "dead_time": 0.08, "deadband": 2.0, "hysteresis": 4.0, "gain": 0.95, "offset": 8,
             "reversed": True},
        32: {"tau": 0.20, "dead_time": 0.05, "gain": 1.0, "offset": 10, "stuck": True},
    },
}
FAULTY = {18: ["weak"], 20: ["reversed"], 32: ["dead"]}
HEALTHY = [1, 6, 16]


def true_map(axis_id):
    """(gain, offset) of reading = offset + gain * command for a test-plant axis."""
    p = PLANT["axes"][axis_id]
    gain = p["gain"] * p.get("strength", 1.0)
    if p.get("reversed"):
        return -gain, p["offset"] + 255 * p["gain"]
    return gain, p["offset"]


@pytest.fixture(scope="module")
def robot():
    return load_robot(ROBOT_FILE)


@pytest.fixture(scope="module")
def plant_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("plant") / "test_plant.yaml"
    path.write_text(yaml.safe_dump(PLANT))
    return str(path)


@pytest.fixture(scope="module")
def commissioned(robot, plant_file):
    port = PlantPort(robot, load_plant(plant_file, robot), seed=3)
    return commission(port, robot, list(PLANT["axes"]), log=lambda m: None, source="test plant"), port


def test_the_procedure_recovers_the_plant(commissioned):
    c, _ = commissioned
    assert sorted(c.axes) == sorted(PLANT["axes"])
    for axis_id, p in PLANT["axes"].items():
        if "dead" in FAULTY.get(axis_id, []):
            continue
        a = c.axes[axis_id]
        gain, offset = true_map(axis_id)
        strength = p.get("strength", 1.0)
        where = "x%d: %s" % (axis_id, a)
        assert a.reading_gain == pytest.approx(gain, rel=0.05), where
        assert a.reading_offset == pytest.approx(offset, abs=3.0), where
        assert a.tau == pytest.approx(p["tau"], rel=0.2), where
        assert a.dead_time == pytest.approx(p["dead_time"], abs=0.02), where
        # In command units: a weak axis sticks and lags for longer commands.
        assert a.hysteresis == pytest.approx(p["hysteresis"] / strength, abs=2.5), where
        if axis_id in HEALTHY:
            assert a.deadband == pytest.approx(p["deadband"], abs=1.5), where
        # The readings' std (rounded to integers) in command units.
        assert a.noise == pytest.approx(math.hypot(1.0, 12 ** -0.5) / abs(gain), rel=0.35), where


def test_exactly_the_faulty_axes_are_flagged(commissioned):
    c, _ = commissioned
    assert c.faulty() == FAULTY
    dead = c.axes[32]
    assert dead.tau is None and dead.dead_time is None and math.isnan(dead.to_command(100))


def test_no_pose_it_moved_to_breaks_the_safety_rules(robot, commissioned):
    c, port = commissioned
    sent = port.commanded()
    assert len(sent) > 200 and len(c.poses) > 50
    assert [p for p in c.poses + sent if validate(robot, p)] == []
    # x6's top is what the linear limit leaves with x1 at neutral, and the static map stops there.
    assert max(p[5] for p in sent) == 300 - robot.axis(1).neutral == safe_range(robot, 6)[1]
    assert c.axes[6].reached == 214 and c.axes[6].static_map.levels[-1] == 214
    assert sent[-1] == robot.neutral


def test_to_command_units_inverts_the_map(robot, commissioned):
    c, _ = commissioned
    commands = np.arange(0, 256, 17)
    for axis_id in HEALTHY + [18, 20]:
        a = c.axes[axis_id]
        readings = [robot.neutral[:] for _ in commands]
        for row, v in zip(readings, commands):
            row[axis_id - 1] = a.reading_offset + a.reading_gain * v
        back = [c.to_command_units(r)[axis_id - 1] for r in readings]
        assert back == pytest.approx(list(commands), abs=1e-9)
        # And against the plant's own potentiometer: within a couple of units over the range.
        gain, offset = true_map(axis_id)
        measured = [c.to_command_units([offset + gain * v] * robot.n_axes)[axis_id - 1] for v in commands]
        assert np.max(np.abs(np.array(measured) - commands)) < 3.0, axis_id
    # Axes not commissioned are taken as they read.
    assert c.to_command_units(list(range(35)))[1] == 1.0


def small_commissioning(**axes):
    def axis(i, tau, dead_time, deadband, hysteresis, noise):
        return AxisCommissioning(i, "x%d" % i, 0.9, 10.0, tau, dead_time, deadband, hysteresis, noise, 255)
    return Commissioning("nikola", "0" * 64, "2026-12-01T00:00:00Z", "test",
                         {int(k[1:]): axis(int(k[1:]), *v) for k, v in axes.items()})


def test_settle_time_and_tolerance():
    c = small_commissioning(x1=(0.10, 0.03, 2.0, 4.0, 1.0), x2=(0.25, 0.06, 0.5, 1.0, 0.2),
                            x3=(None, None, 0.0, 0.0, 0.5))
    assert c.settle_time() == pytest.approx(0.06 + 3 * 0.25)
    assert c.tolerance(1, 8) == 8                   # 2 + 2 + 3 = 7 < 8
    assert c.tolerance(1, 5) == 7
    assert c.tolerance(2, 1) == 2                   # 0.5 + 0.5 + 0.6 = 1.6, rounded up
    assert c.tolerance(9, 10) == 10                 # not commissioned: the robot file's
    assert small_commissioning().settle_time() == 0.0
    assert c.age_days(c.epoch() + 86400 * 3.5) == pytest.approx(3.5)


def test_save_and_load_round_trip(robot, commissioned, tmp_path):
    c, _ = commissioned
    c.robot_sha256 = robot.sha256
    path = str(tmp_path / "c.yaml")
    save_commissioning(path, c)
    text = open(path).read()
    assert text.startswith("# borfeo commissioning of robot nikola") and "~commissioning parameter" in text
    loaded = load_commissioning(path, robot)
    assert (loaded.robot, loaded.date, loaded.source) == (c.robot, c.date, c.source)
    assert loaded.path == path and sorted(loaded.axes) == sorted(c.axes)
    for i, a in c.axes.items():
        b = loaded.axes[i]
        assert b.reading_gain == pytest.approx(a.reading_gain, abs=1e-4)
        assert b.reading_offset == pytest.approx(a.reading_offset, abs=0.01)
        assert (b.tau is None) == (a.tau is None) and b.flags == a.flags and b.reached == a.reached
        assert b.static_map.levels == a.static_map.levels
    assert loaded.settle_time() == pytest.approx(c.settle_time(), abs=1e-3)
    assert loaded.faulty() == c.faulty()


def _write(tmp_path, data):
    path = tmp_path / "c.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return str(path)


@pytest.fixture
def saved(robot, tmp_path):
    c = small_commissioning(x1=(0.1, 0.03, 2.0, 4.0, 1.0))
    c.robot_sha256 = robot.sha256
    path = str(tmp_path / "good.yaml")
    save_commissioning(path, c)
    with open(path) as f:
        return yaml.safe_load(f)


@pytest.mark.parametrize("change, problem", [
    (lambda d: d["axes"].update({36: d["axes"][1]}), "axes.36: no such axis on robot nikola (axes are 1..35)"),
    (lambda d: d["axes"][1].pop("reading_gain"), "axes.1: missing reading_gain"),
    (lambda d: d["axes"][1].update(tau="slow"), "axes.1.tau: expected a number, got 'slow'"),
    (lambda d: d["axes"][1].update(reading_gain=0.0), "axes.1.reading_gain: 0 on an axis not flagged dead"),
    (lambda d: d.pop("robot_sha256"), "missing robot_sha256"),
    (lambda d: d.update(robot="tiny_face"), "made for robot 'tiny_face', not 'nikola'"),
    (lambda d: d.update(date="yesterday"), "date: expected YYYY-MM-DDTHH:MM:SSZ"),
])
def test_a_malformed_file_is_refused_naming_the_problem(robot, saved, tmp_path, change, problem):
    change(saved)
    path = _write(tmp_path, saved)
    with pytest.raises(CommissioningError) as e:
        load_commissioning(path, robot)
    assert str(e.value).startswith("commissioning file %s: " % path) and problem in str(e.value)


def test_another_robot_file_is_refused_with_both_hashes(robot, saved, tmp_path):
    saved["robot_sha256"] = "ab" * 32
    path = _write(tmp_path, saved)
    with pytest.raises(CommissioningError) as e:
        load_commissioning(path, robot)
    message = str(e.value)
    assert "ab" * 32 in message and robot.sha256 in message
    assert "the robot file changed since commissioning" in message and "rosrun borfeo commission" in message


@pytest.mark.parametrize("text, problem", [
    (None, "no such file"),
    ("axes: [1, 2\n", "not valid YAML"),
    ("- a list\n", "expected a mapping, got list"),
])
def test_a_missing_or_unreadable_file_is_refused(robot, tmp_path, text, problem):
    path = str(tmp_path / "absent.yaml") if text is None else _write(tmp_path, text)
    with pytest.raises(CommissioningError, match=problem) as e:
        load_commissioning(path, robot)
    assert path in str(e.value)


def test_fit_step_recovers_a_known_lag():
    """The fit alone: a speed-limited ramp, readings at 20 Hz on their own scale, with noise."""
    command_t = np.arange(12) * 0.04
    command_v = np.minimum(20 * (np.arange(12) + 1), 230)
    reading_t = np.arange(-0.3, 2.0, 0.05) + 0.013
    position = lag_response(command_t, command_v, 0.0, 0.17, 0.045, reading_t)
    readings = np.rint(7 + 0.9 * position + np.random.default_rng(0).normal(0, 1.0, len(reading_t)))
    tau, dead_time, offset, gain, _ = fit_step(command_t, command_v, 0.0, reading_t, readings)
    assert tau == pytest.approx(0.17, rel=0.1) and dead_time == pytest.approx(0.045, abs=0.01)
    assert gain == pytest.approx(0.9, rel=0.02) and offset == pytest.approx(7, abs=1.5)


class CoupledPort(PlantPort):
    """x8's actuator also pulls x10's potentiometer (a third of its travel)."""

    def _record(self, t, commanded, readings):
        if readings is not None:
            readings = list(readings)
            readings[9] = int(min(255, readings[9] + self.plant.position[7] / 3.0))
        super()._record(t, commanded, readings)


def test_a_coupled_axis_is_flagged(robot, plant_file):
    port = CoupledPort(robot, load_plant(plant_file, robot), seed=1)
    c = commission(port, robot, [8], log=lambda m: None)
    assert c.faulty() == {8: ["coupled:x10"]}


class SilentPort:
    """A controller that takes moves and never answers."""

    def __init__(self):
        self.t = 0.0

    def move(self, values, duration=0.0):
        pass

    def now(self):
        return self.t

    def sleep(self, seconds):
        self.t += seconds

    def samples(self, since):
        return []


def test_no_feedback_aborts_with_a_reason(robot):
    with pytest.raises(CommissioningAborted, match="no readings from the controller"):
        commission(SilentPort(), robot, [8], log=lambda m: None)


def test_the_shipped_commissioning_is_for_the_robot_file_as_it_is(robot):
    """config/commissioning/sim_nikola.yaml: made on the default plant for config/nikola.yaml."""
    try:
        c = load_commissioning(SHIPPED, robot)
    except CommissioningError as e:
        pytest.fail("%s\nRegenerate it (about a minute): %s" % (e, REGENERATE))
    assert c.source.startswith("`%s`" % REGENERATE), c.source
    assert sorted(c.axes) == [a.id for a in robot.axes] and c.faulty() == {}


def test_the_command_line_on_a_plant_file(robot, plant_file, tmp_path, capsys):
    from borfeo_wiring.commission import main
    out = str(tmp_path / "c" / "nikola.yaml")
    assert main(["--plant", plant_file, "--axes", "1,20", "--out", out], prog="scripts/commission") == 0
    printed = capsys.readouterr().out
    assert "x20  lip_stretcher_L" in printed and "faulty axes: x20 (lip_stretcher_L) reversed" in printed
    c = load_commissioning(out, robot)
    assert sorted(c.axes) == [1, 20]
    assert c.source.startswith("`scripts/commission --plant %s --axes 1,20 --out %s`" % (plant_file, out))
    with open(os.path.join(os.path.dirname(out), "nikola.report.html")) as f:
        page = f.read()
    assert page.count("src=\"data:image/png;base64,") == 2 and "reversed: its reading falls" in page


@pytest.mark.parametrize("args, status, message", [
    (["--axes", "0,99"], 2, "--axes: no such axis on nikola: 0, 99 (axes are 1..35)"),
    (["--axes", "one"], 2, "--axes: expected ids like 1,6,8 or all"),
    (["--plant", "/nonexistent/plant.yaml"], 1, "plant file: /nonexistent/plant.yaml: no such file"),
])
def test_the_command_line_fails_in_one_line(tmp_path, capsys, args, status, message):
    from borfeo_wiring.commission import main
    plant = [] if "--plant" in args else ["--plant", os.path.join(REPO, "config", "plants", "ideal.yaml")]
    assert main(args + plant + ["--out", str(tmp_path / "x.yaml")]) == status
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not os.path.exists(str(tmp_path / "x.yaml"))
