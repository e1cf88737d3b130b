"""The plant model of the pneumatic face (simface.plant) and the simulated controller's
faults around it (restart, echo, glitch, watchdog). No ROS."""

import math

import numpy as np
import pytest
import yaml

from borfeo_ros.robot import nikola_protocol as proto
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.simface.controller import WATCHDOG_STEP, WATCHDOG_TICK, SimulatedController, parse_glitch
from borfeo_ros.simface.plant import AxisPlant, PlantFileError, PlantSpec, PneumaticPlant, ideal_plant, load_plant
from helpers import NIKOLA, REPO

PLANTS = REPO + "/config/plants/"
NEUTRAL = [86, 86, 128, 128, 128] + [0] * 27 + [128, 128, 122]
JAW = 31     # index of x32


@pytest.fixture(scope="module")
def robot():
    return load_robot(NIKOLA)


def plant(n=1, start=0, seed=0, drift=(0.0, 90.0), **axis):
    """n identical axes under AxisPlant(**axis), all at `start`."""
    spec = PlantSpec(tuple(AxisPlant(**axis) for _ in range(n)), drift_amplitude=drift[0], drift_period=drift[1])
    return PneumaticPlant(spec, [start] * n, seed=seed)


def command(values):
    return proto.encode_move_all_axes(values)


def with_jaw(value, base=NEUTRAL):
    values = list(base)
    values[JAW] = value
    return values


def run(sim, t0, t1, dt=0.01):
    """Steps the controller from t0 to t1; the jaw's positions at each step."""
    jaw = []
    for k in range(1, int(round((t1 - t0) / dt)) + 1):
        sim.step(t0 + k * dt)
        jaw.append(sim.positions()[JAW])
    return jaw


def readings(sim):
    return proto.parse_return(sim.feedback(), 35).values


# ---- the ideal plant is the stub of earlier versions ---------------------------------------
def old_first_order_lag(start, target, tau, times):
    """The earlier SimulatedActuators, one exact decay per call of step(dt)."""
    position, last, out = float(start), 0.0, []
    for t in times:
        position += (1.0 - math.exp(-(t - last) / tau)) * (target - position)
        last = t
        out.append(position)
    return out


def test_the_ideal_plant_gives_the_old_step_response_and_noise(robot):
    spec = ideal_plant(robot)
    assert {(a.tau, a.noise, a.dead_time, a.deadband, a.hysteresis, a.gain, a.offset) for a in spec.axes} \
        == {(0.08, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0)}
    times = [0.003, 0.01, 0.047, 0.08, 0.2, 0.21, 0.5]          # uneven, like the node's loop
    face = PneumaticPlant(spec, robot.neutral, seed=3)
    face.set_target(with_jaw(200), 0.0)
    jaw = []
    for t in times:
        face.step(t)
        jaw.append(face.position[JAW])
    assert jaw == pytest.approx(old_first_order_lag(0, 200, 0.08, times), abs=1e-9)
    assert jaw[3] == pytest.approx(200 * (1 - math.exp(-1)), abs=1e-9)    # 63% after one tau
    # The readings: the pose plus the old generator's noise, draw for draw.
    rng = np.random.default_rng(3)
    for _ in range(3):
        expected = np.clip(np.rint(face.position + rng.normal(0.0, 1.0, 35)), 0, 255).astype(int).tolist()
        assert face.readings() == expected


def test_the_ideal_plant_file_is_the_ideal_plant(robot):
    from_file = load_plant(PLANTS + "ideal.yaml", robot)
    assert from_file.axes == ideal_plant(robot).axes
    assert (from_file.drift_amplitude, from_file.name) == (0.0, "ideal")
    assert from_file.source.endswith("config/plants/ideal.yaml")


def test_the_controller_without_a_plant_is_the_ideal_one():
    sim = SimulatedController(35, NEUTRAL, tau=0.1)
    sim.handle(command(with_jaw(200)), 0.0)
    run(sim, 0.0, 0.1)
    assert sim.plant.position[JAW] == pytest.approx(200 * (1 - math.exp(-1)), abs=1e-6)


# ---- each part of the plant ----------------------------------------------------------------
def test_dead_time_delays_the_response_by_that_time():
    delayed, prompt = plant(tau=0.1, dead_time=0.05), plant(tau=0.1)
    delayed.set_target([200], 0.0)
    prompt.set_target([200], 0.0)
    delayed.step(0.0499)
    assert delayed.position[0] == 0.0
    for t in (0.06, 0.1, 0.15, 0.3):
        delayed.step(t + 0.05)
        prompt.step(t)
        assert delayed.position[0] == pytest.approx(prompt.position[0], abs=1e-9)
    assert prompt.position[0] > 100


def test_the_deadband_holds_a_small_step_and_a_larger_one_slips_all_the_way():
    face = plant(tau=0.05, deadband=3.0)
    face.set_target([2], 0.0)
    face.step(1.0)
    assert face.position[0] == 0.0                         # 2 < 3: stiction holds it
    face.set_target([10], 1.0)
    face.step(2.0)
    assert face.position[0] == pytest.approx(10, abs=0.06)  # not 7: once it slips it slips to the target
    face.set_target([12], 2.0)
    face.step(3.0)
    assert face.position[0] == pytest.approx(10, abs=0.06)  # at rest again: +2 does not move it
    face.set_target([6], 3.0)
    face.step(4.0)
    assert face.position[0] == pytest.approx(6, abs=0.06)   # -4 does


def test_hysteresis_rests_apart_by_its_width_from_below_and_from_above():
    face = plant(tau=0.05, hysteresis=6.0)
    face.set_target([100], 0.0)
    face.step(1.0)
    from_below = face.position[0]
    face.set_target([200], 1.0)
    face.set_target([100], 2.0)
    face.step(3.0)
    from_above = face.position[0]
    assert from_below == pytest.approx(97, abs=0.05)
    assert from_above == pytest.approx(103, abs=0.05)


def test_readings_are_offset_plus_gain_times_the_pose():
    face = plant(tau=0.0, gain=0.9, offset=12.0)
    found = []
    for k, target in enumerate((0, 100, 200, 255)):
        face.set_target([target], float(k))
        face.step(k + 0.5)
        found.append((face.pose()[0], face.readings()[0]))
    assert found == [(0, 12), (100, 102), (200, 192), (255, 242)]


def test_a_reversed_potentiometer_reads_255_minus_the_position_before_gain_and_offset():
    face = plant(tau=0.0, reversed=True, gain=0.9, offset=12.0)
    face.set_target([205], 0.0)
    face.step(0.1)
    assert (face.pose()[0], face.readings()[0]) == (205, 57)     # 12 + 0.9 * 50


def test_a_stuck_actuator_does_not_move_and_a_stuck_sensor_keeps_its_first_reading():
    stuck = plant(tau=0.05, stuck=True, start=40)
    stuck.set_target([200], 0.0)
    stuck.step(1.0)
    assert (stuck.pose(), stuck.readings()) == ([40], [40])

    blind = plant(tau=0.05, sensor_stuck=True, noise=2.0)
    first = blind.readings()
    blind.set_target([200], 0.0)
    blind.step(1.0)
    assert blind.pose() == [200]
    assert [blind.readings() for _ in range(5)] == [first] * 5


def test_a_weak_axis_reaches_only_part_of_the_way_from_neutral():
    face = plant(tau=0.05, strength=0.5, neutral=86.0, start=86)
    face.set_target([255], 0.0)
    face.step(1.0)
    assert face.position[0] == pytest.approx(170.5, abs=0.01)
    face.set_target([0], 1.0)
    face.step(2.0)
    assert face.position[0] == pytest.approx(43.0, abs=0.01)


def test_a_leak_sags_a_held_axis_until_a_new_command_and_stops_at_the_minimum():
    face = plant(tau=0.05, leak=10.0)
    face.set_target([200], 0.0)
    face.step(2.0)
    assert face.position[0] == pytest.approx(180.5, abs=0.2)    # 10 units/s, lagging by tau
    face.set_target([201], 2.0)
    face.step(2.5)
    assert face.position[0] == pytest.approx(201 - 10 * 0.45, abs=0.2)   # refilled
    face.set_target([5], 2.5)
    face.step(4.0)
    assert face.pose() == [0]


def test_outliers_come_at_their_rate_and_anywhere_in_range():
    spec = PlantSpec((AxisPlant(outlier_rate=0.05), AxisPlant()))
    face = PneumaticPlant(spec, [100, 100], seed=1)
    draws = np.array([face.readings() for _ in range(20000)])
    spiky, clean = draws[:, 0], draws[:, 1]
    assert set(clean) == {100}
    odd = spiky[spiky != 100]
    assert 0.045 < len(odd) / len(spiky) < 0.055
    assert odd.min() < 20 and odd.max() > 235


def test_supply_drift_scales_the_travel_from_the_axis_minimum():
    axes = (AxisPlant(tau=0.01), AxisPlant(tau=0.01), AxisPlant(tau=0.01, minimum=50.0))
    face = PneumaticPlant(PlantSpec(axes, drift_amplitude=0.1, drift_period=4.0), [0, 0, 50])
    face.set_target([200, 0, 150], 0.0)
    found = []
    for t in (1.0, 2.0, 3.0):                                   # the supply at +10%, nominal, -10%
        face.step(t)
        found.append(face.position.copy())
    assert [f[0] for f in found] == pytest.approx([220, 200, 180], abs=1.0)
    assert [f[1] for f in found] == [0.0, 0.0, 0.0]             # no travel, nothing to scale
    assert [f[2] for f in found] == pytest.approx([160, 150, 140], abs=1.0)   # 100 of travel above 50


def test_the_plant_is_deterministic_for_a_seed():
    def trace(seed):
        face = plant(n=3, tau=0.1, noise=1.5, outlier_rate=0.01, seed=seed)
        face.set_target([100, 150, 200], 0.0)
        out = []
        for k in range(1, 50):
            face.step(0.02 * k)
            out.append(face.readings())
        return out
    assert trace(4) == trace(4)
    assert trace(4) != trace(5)


# ---- the plant files -----------------------------------------------------------------------
def test_the_pneumatic_default_is_realistic_and_healthy(robot):
    spec = load_plant(PLANTS + "pneumatic.yaml", robot)
    column = {k: [getattr(a, k) for a in spec.axes] for k in ("tau", "dead_time", "deadband", "hysteresis",
                                                              "gain", "offset", "noise", "outlier_rate")}
    assert 0.12 <= min(column["tau"]) and max(column["tau"]) <= 0.25 and len(set(column["tau"])) >= 8
    assert spec.axes[0].tau < spec.axes[JAW].tau                  # lids faster than the jaw
    assert 0.03 <= min(column["dead_time"]) and max(column["dead_time"]) <= 0.06
    assert 2.0 <= min(column["deadband"]) and max(column["deadband"]) <= 3.0
    assert 4.0 <= min(column["hysteresis"]) and max(column["hysteresis"]) <= 6.0
    assert 0.85 <= min(column["gain"]) and max(column["gain"]) <= 0.97 and len(set(column["gain"])) >= 8
    assert 6 <= min(column["offset"]) and max(column["offset"]) <= 20 and len(set(column["offset"])) >= 8
    assert all(a.offset + a.gain * 255 <= 255 for a in spec.axes)       # no reading saturates
    assert set(column["noise"]) == {1.5} and set(column["outlier_rate"]) == {0.002}
    assert (spec.drift_amplitude, spec.drift_period) == (0.02, 90.0)
    assert not any(a.stuck or a.sensor_stuck or a.reversed or a.leak or a.strength != 1.0 for a in spec.axes)
    assert [a.neutral for a in spec.axes] == robot.neutral


def test_the_pneumatic_face_arrives_after_a_published_move(robot):
    """20 steps 40 ms apart (the bridge's 0.8 s move): within the arrival tolerance of every
    axis well inside the arrival timeout after the last step."""
    spec = load_plant(PLANTS + "pneumatic.yaml", robot)
    face = PneumaticPlant(spec, robot.neutral)
    goal = np.array(robot.neutral, dtype=float)
    goal[[0, 1]] = 200
    goal[[5, 6, 15, 16, 31]] = [120, 120, 255, 255, 110]
    start = np.array(robot.neutral, dtype=float)
    for k in range(1, 21):
        face.set_target(np.rint(start + (goal - start) * k / 20), 0.04 * k)
    face.step(0.8 + 0.05)
    assert np.abs(face.position - goal).max() > 40                # a muscle lags the ramp
    face.step(0.8 + 1.0)
    assert np.abs(face.position - goal).max() < 10 - 1            # settled: within the tolerance (10)


def write(tmp_path, data):
    path = tmp_path / "plant.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_a_plant_file_sets_a_faulty_axis_over_the_default(tmp_path, robot):
    spec = load_plant(write(tmp_path, {"description": "x14 stuck", "default": {"tau": 0.2},
                                       "axes": {14: {"stuck": True, "gain": 0.8}, 32: {"strength": 0.5}},
                                       "drift": {"amplitude": 0.01, "period": 30}}), robot)
    assert spec.axes[13].stuck and spec.axes[13].gain == 0.8 and spec.axes[13].tau == 0.2
    assert spec.axes[31].strength == 0.5 and not spec.axes[12].stuck and spec.axes[12].gain == 1.0
    assert (spec.drift_amplitude, spec.drift_period, spec.name) == (0.01, 30.0, "plant")
    assert "x14 stuck" in spec.describe() and "x32 strength 0.5" in spec.describe()


@pytest.mark.parametrize("data, key", [
    ({"dirft": {}}, "dirft"),
    ({"default": {"taux": 0.1}}, "default.taux"),
    ({"default": {"outlier_rate": 2}}, "default.outlier_rate"),
    ({"default": {"gain": 0}}, "default.gain"),
    ({"axes": {14: {"tau": -1}}}, "axes.14.tau"),
    ({"axes": {14: {"stuck": "yes"}}}, "axes.14.stuck"),
    ({"axes": {14: {"noise": "1.5"}}}, "axes.14.noise"),
    ({"axes": {36: {"tau": 0.1}}}, "axes.36"),
    ({"axes": {"x14": {"tau": 0.1}}}, "axes.x14"),
    ({"axes": {14: {"neutral": 10}}}, "axes.14.neutral"),        # the robot file's, not the plant's
    ({"drift": {"period": 0}}, "drift.period"),
    ({"drift": {"amplitude": 0.02, "phase": 1}}, "drift.phase"),
])
def test_a_bad_plant_file_is_refused_naming_the_key(tmp_path, robot, data, key):
    with pytest.raises(PlantFileError) as refused:
        load_plant(write(tmp_path, data), robot)
    assert str(refused.value).startswith("plant file: %s: " % key)


def test_a_missing_or_broken_plant_file_is_refused(tmp_path, robot):
    with pytest.raises(PlantFileError, match="no such file"):
        load_plant(str(tmp_path / "none.yaml"), robot)
    broken = tmp_path / "broken.yaml"
    broken.write_text("default: {tau: [\n")
    with pytest.raises(PlantFileError, match="not valid YAML"):
        load_plant(str(broken), robot)


# ---- the controller's faults ---------------------------------------------------------------
def test_the_controller_reports_the_plants_readings_and_shows_its_pose(robot):
    sim = SimulatedController(35, NEUTRAL, plant=load_plant(PLANTS + "pneumatic.yaml", robot))
    run(sim, 0.0, 0.1)
    jaw = sim.plant.spec.axes[JAW]
    assert sim.positions() == NEUTRAL
    assert abs(readings(sim)[JAW] - jaw.offset) <= 6                  # its own scale: 20 at position 0
    assert readings(sim)[0] == pytest.approx(sim.plant.spec.axes[0].offset + 86 * sim.plant.spec.axes[0].gain, abs=6)


def test_a_fast_restart_drops_to_neutral_loses_pending_commands_and_is_silent_for_its_time():
    sim = SimulatedController(35, NEUTRAL, tau=0.05, latency=0.3)
    sim.handle(command(with_jaw(200)), 0.0)
    run(sim, 0.0, 1.0)
    assert sim.positions()[JAW] == 200
    sim.handle(command(with_jaw(150)), 1.0)        # would reach the plant at 1.3
    sim.restart(0.25, 1.05)
    assert sim.positions() == NEUTRAL and sim.silent and sim.feedback() is None
    assert sim.handle(command(with_jaw(100)), 1.1) == (None, None) and sim.received == 2
    run(sim, 1.05, 1.29)
    assert sim.feedback() is None
    run(sim, 1.29, 2.0)
    assert not sim.silent and readings(sim) == NEUTRAL and sim.positions() == NEUTRAL
    values, _ = sim.handle(command(with_jaw(100)), 2.0)
    assert values == with_jaw(100) and sim.received == 3
    run(sim, 2.0, 3.0)
    assert sim.positions()[JAW] == 100


def test_echo_reports_the_last_command_over_a_face_that_stands_still():
    sim = SimulatedController(35, NEUTRAL, tau=0.05, noise=1.0)
    sim.feedback_fault = "echo"
    assert readings(sim) == NEUTRAL                # nothing received yet: what it was told last
    sim.handle(command(with_jaw(200)), 0.0)
    jaw = run(sim, 0.0, 1.0)
    assert set(jaw) == {0}
    assert readings(sim) == with_jaw(200) and readings(sim) == with_jaw(200)   # exact, no noise
    sim.feedback_fault = ""
    jaw = run(sim, 1.0, 2.0)
    assert jaw[0] < 100 and jaw[-1] == 200         # moves on from where it stood, no jump


def test_a_glitch_puts_one_value_in_the_next_feedback_only():
    sim = SimulatedController(35, NEUTRAL)
    sim.glitch(*parse_glitch("14:240", 35))
    assert readings(sim) == NEUTRAL[:13] + [240] + NEUTRAL[14:]
    assert readings(sim) == NEUTRAL


@pytest.mark.parametrize("text, problem", [("14", "AXIS:VALUE"), ("a:1", "AXIS:VALUE"), ("36:1", "axis 36"),
                                           ("14:300", "value 300")])
def test_a_bad_glitch_is_refused_naming_the_problem(text, problem):
    with pytest.raises(ValueError, match=problem):
        parse_glitch(text, 35)


def test_the_watchdog_ramps_to_neutral_at_the_speed_limit_after_its_time_without_commands():
    told = []
    sim = SimulatedController(35, NEUTRAL, tau=0.0, watchdog=1.0, log=told.append)
    sim.handle(command(with_jaw(200)), 0.0)
    jaw = run(sim, 0.0, 2.0)                       # a step each 10 ms
    assert set(jaw[:100]) == {200}                 # untouched to 1 s (jaw[k]: at 10 ms * (k + 1))
    assert jaw[100] == 200 - WATCHDOG_STEP         # the first step, set at 1.00 s, shown at 1.01 s
    ticks = int(round(WATCHDOG_TICK / 0.01))
    drops = [a - b for a, b in zip(jaw[99:], jaw[99 + ticks:])]
    assert max(drops) == WATCHDOG_STEP             # never faster than the speed limit
    assert jaw.index(0) == 100 + 9 * ticks         # 200 -> 0 in 10 steps, 40 ms apart
    assert sim.positions() == NEUTRAL and len(told) == 2 and "watchdog" in told[0]


def test_a_command_stops_the_watchdogs_ramp_and_no_watchdog_leaves_the_face_where_it_is():
    sim = SimulatedController(35, NEUTRAL, tau=0.0, watchdog=0.5)
    sim.handle(command(with_jaw(200)), 0.0)
    run(sim, 0.0, 0.6)
    assert sim.positions()[JAW] < 200
    sim.handle(command(with_jaw(150)), 0.6)
    jaw = run(sim, 0.6, 1.0)
    assert set(jaw) == {150}

    idle = SimulatedController(35, NEUTRAL, tau=0.0)
    idle.handle(command(with_jaw(200)), 0.0)
    assert set(run(idle, 0.0, 5.0, dt=0.1)) == {200}


def test_the_watchdog_waits_out_a_freeze_and_then_ramps_at_the_speed_limit():
    sim = SimulatedController(35, NEUTRAL, tau=0.0, watchdog=0.5)
    sim.handle(command(with_jaw(200)), 0.0)
    sim.feedback_fault = "echo"
    jaw = run(sim, 0.0, 2.0)
    assert set(jaw) == {0}                         # an echoing controller: the face stood still
    sim.feedback_fault = ""
    jaw = run(sim, 2.0, 3.0)
    assert jaw[:2] == [200, 200 - WATCHDOG_STEP]   # took the command, then ramps from it
    ticks = int(round(WATCHDOG_TICK / 0.01))
    assert max(a - b for a, b in zip(jaw, jaw[ticks:])) == WATCHDOG_STEP
    assert jaw[-1] == 0
