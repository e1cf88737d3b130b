"""The safety gate in front of a pneumatic face (the stub's realistic plant), on an
injected clock: it locates the face, rejects outliers, sees a restart, an echo and a
stuck sensor, latches the operator's stop, and hands antagonists over by measurement."""
import os
import random

import pytest

from borfeo_ros.robot.bridge_core import BridgeCore
from borfeo_ros.robot.commissioning import AxisCommissioning, Commissioning
from borfeo_ros.robot.motion import max_steps_per_tick
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.simface.plant import PneumaticPlant, ideal_plant, load_plant
from borfeo_ros.simface.plant_loop import PlantLoop
from helpers import NIKOLA, REPO

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
PLANT = load_plant(os.path.join(REPO, "config", "plants", "pneumatic.yaml"), ROBOT)
MAX_STEP = max(max_steps_per_tick(ROBOT, ROBOT.controller.output_rate))


def pose_with(**axes):
    pose = list(ROBOT.neutral)
    for name, v in axes.items():
        pose[int(name[1:]) - 1] = v
    return pose


def commissioning_of(spec, error=0.0):
    """What commissioning would measure on `spec`, its lag figures off by `error` (a share)."""
    axes = {}
    for i, a in enumerate(spec.axes, 1):
        axes[i] = AxisCommissioning(
            axis=i, name=ROBOT.axis(i).name, reading_gain=a.gain, reading_offset=a.offset,
            tau=a.tau * (1 + error), dead_time=a.dead_time * (1 + error), deadband=a.deadband,
            hysteresis=a.hysteresis, noise=a.noise / a.gain, reached=255)
    return Commissioning(robot=ROBOT.name, robot_sha256=ROBOT.sha256, date="2026-12-20T00:00:00Z",
                         source="the plant file's own figures", axes=axes)


class PlantFace(PlantLoop):
    """A BridgeCore driving the plant: steps at the bridge's ticks, readings at 20 Hz."""

    def __init__(self, start=None, spec=PLANT, commissioned=True, error=0.0, seed=0, **kw):
        super().__init__(BridgeCore(ROBOT, now=0.0, commissioning=commissioning_of(spec, error) if commissioned
                                    else None, **kw),
                         PneumaticPlant(spec, list(start or ROBOT.neutral), seed))


def step_against_the_face(sent):
    """How far a step sent is from where the face was when it went."""
    _, pose, face = sent
    return max(abs(a - b) for a, b in zip(pose, face))


def test_a_bridge_that_starts_finds_the_posed_face_and_ramps_it_to_neutral():
    posed = pose_with(x32=110, x10=200, x14=200)
    face = PlantFace(start=posed)
    status = face.run(4.0)
    assert status.arrival == "arrived" and status.move_source == "start"
    assert all(abs(a - b) <= 10 for a, b in zip(face.plant.pose(), ROBOT.neutral))
    assert step_against_the_face(face.sent[0]) <= MAX_STEP + 10     # from where it was, not from neutral


def test_on_start_hold_leaves_the_found_face_where_it_is():
    posed = pose_with(x32=110)
    face = PlantFace(start=posed, on_start="hold")
    status = face.run(2.0)
    assert face.sent == [] and abs(status.target[31] - 110) <= 10 and status.arrival == "arrived"


def test_nothing_moves_before_the_face_is_located():
    face = PlantFace()
    face.core.on_feedback(face.reading(), 0.0)       # one reading: it could be an outlier
    r = face.core.request(pose_with(x32=100), 0.0, 0.0, "test")
    assert not r.ok and r.reason == "no_feedback" and "not located" in r.message


def test_one_outlier_reading_just_before_a_move_moves_nothing():
    face = PlantFace()
    face.run(1.0)
    face.glitches = [(14, 250)]
    face.run(0.05)
    face.move(pose_with(x14=180, x10=180))
    face.run(2.0)
    assert step_against_the_face(face.sent[0]) <= MAX_STEP + 10
    assert face.core.fault == "" and face.core.status(face.now).arrival == "arrived"


@pytest.mark.parametrize("gap", [0, 1])
def test_two_outliers_in_one_short_median_just_before_a_move_move_nothing(gap):
    """A wire glitch beside one of the plant's spikes, on one axis (seen in CI: x14 read 208,
    2, 246 at rest at 2): the short median reads the outlier. The move still starts from the
    last step sent, not from the outlier."""
    face = PlantFace()
    face.run(1.0)
    face.glitches = [(14, 208)]
    face.run(0.05 * (1 + gap))
    face.glitches = [(14, 246)]
    face.run(0.05)
    assert face.core.feedback.measured[13] > 150       # the case: the short median is off
    face.move(pose_with(x14=180, x10=180))
    face.run(2.0)
    assert step_against_the_face(face.sent[0]) <= MAX_STEP + 10
    assert face.core.fault == "" and face.core.status(face.now).arrival == "arrived"


@pytest.mark.parametrize("spikes, excursion", [(2, False), (3, True)])
def test_a_face_that_holds_is_judged_past_two_spikes_in_a_row(spikes, excursion):
    """Spikes one reading in 500 on 35 axes at 20 Hz: two in one short median happen
    every ten minutes or so of holding. Two in a row are not the face leaving its pose;
    three in a row are the reading the bridge must believe."""
    warned = []
    face = PlantFace(log_warn=warned.append)
    face.run(1.0)
    face.move(pose_with(x21=0))
    status = face.run(2.0)
    assert status.arrival == "arrived" and status.excursions == 0
    face.glitches = [(21, 225), (21, 148), (21, 200)][:spikes]
    seen = []
    for _ in range(10):
        seen.append(face.run(0.05))
    assert seen[-1].excursions == int(excursion)
    assert any(w.startswith("the face left the pose it had reached: x21 0->") for w in warned) == excursion
    if not excursion:
        assert all(s.arrival == "arrived" and s.measured[20] <= status.measured[20] + 5 for s in seen)


def test_a_command_as_a_ramp_ends_goes_on_from_the_last_step_sent():
    face = PlantFace()
    face.run(0.5)
    face.move(pose_with(x32=100), 0.4)
    face.run(0.45)                                  # the last step is sent; the jaw still lags
    assert not face.core.moving and face.plant.pose()[31] < 90
    n = len(face.sent)
    face.move(pose_with(x32=200), 0.4)
    face.run(0.1)
    assert face.sent[n][1][31] > 100                # onwards from 100, not back to the lagging reading
    assert face.run(2.0).arrival == "arrived" and face.core.fault == ""


@pytest.mark.parametrize("error", [0.0, 0.2, -0.2])
def test_ordinary_moves_on_the_pneumatic_face_never_trip_the_checks(error):
    """Commissioned exactly or 20% off on the lag: every move arrives, none is a fault."""
    face = PlantFace(error=error, seed=3)
    rng = random.Random(7)
    face.run(0.5)
    for _ in range(8):
        point = [rng.randint(lo, hi) for lo, hi in SPACE.bounds]
        n = len(face.sent)
        face.move(SPACE.to_values(point))
        status = face.run(3.0)      # the slowest, with hand-overs at tau +20%: 2.55 s
        assert face.core.fault == "", face.core.fault
        assert status.arrival == "arrived", (status.arrival, status.off_axes)
        assert step_against_the_face(face.sent[n]) <= MAX_STEP + 10


def test_a_fast_restart_is_a_fault_and_no_step_reaches_the_restarted_face():
    face = PlantFace()
    face.run(0.5)
    face.move(pose_with(x10=250, x14=250, x32=110), 1.0)
    face.run(0.5)
    face.plant.reset(ROBOT.neutral, face.now)       # the controller drops to neutral ...
    face.silent = True
    silent_from = len(face.sent)
    face.run(0.25)                                  # ... silent for less than feedback_timeout
    face.silent = False
    answering_from = len(face.sent)
    status = face.run(1.0)
    assert "restart" in status.fault and status.faults == 1 and not status.moving
    assert answering_from - silent_from <= 3        # the move holds once the readings stop
    assert face.sent[answering_from:] == []         # and sends nothing to the restarted face


def test_readings_that_echo_the_commands_are_a_fault():
    face = PlantFace()
    face.run(0.5)
    face.echo = True                                # the face is frozen; the readings echo the commands
    face.move(pose_with(x10=250, x14=250))
    status = face.run(2.0)
    assert "does not follow" in status.fault and status.arrival != "arrived"


def test_a_stuck_potentiometer_is_a_fault():
    face = PlantFace(spec=plant_with(32, sensor_stuck=True))
    face.run(0.5)
    face.move(pose_with(x32=110))
    status = face.run(2.0)
    assert "x32 reads" in status.fault and status.arrival != "arrived"
    assert status.following_share > 1.0          # /diagnostics reads it: beyond the band


@pytest.mark.parametrize("commissioned, spec, lag", [
    (True, PLANT, 5),                                   # the pneumatic face, its model commissioned
    (False, ideal_plant(ROBOT, tau=0.03), 30),          # a fast face, the loose uncommissioned model
])
def test_the_following_share_of_a_normal_move_stays_inside_the_band(commissioned, spec, lag):
    """Mid-move the readings are off the model by up to many tolerances (an uncommissioned
    model is a guess); as a share of the band the model allows they stay below /diagnostics'
    WARN (0.8)."""
    face = PlantFace(spec=spec, commissioned=commissioned, seed=2)
    face.run(0.5)
    face.move(pose_with(x32=200, x10=220, x14=180))
    shares, errors = [], []
    for _ in range(60):
        status = face.run(0.05)
        shares.append(status.following_share)
        errors.append(status.following_error)
    assert face.core.fault == "" and status.arrival == "arrived"
    assert max(errors) > lag and max(shares) < 0.8, (max(errors), max(shares))


def test_the_emergency_stop_latches_until_the_operator_clears_it():
    face = PlantFace()
    face.run(0.5)
    ok, _, token = face.core.take_face("run sadness", 5.0, face.now)
    face.move(pose_with(x32=110), lease=token)
    face.run(0.3)
    face.core.emergency_neutral(face.now)
    status = face.run(2.5)
    assert status.emergency_stop and status.move_source == "emergency_neutral"
    assert all(abs(a - b) <= 10 for a, b in zip(face.plant.pose(), ROBOT.neutral))
    for lease in (token, ""):                      # the run's next pose, or anyone's
        r = face.core.request(pose_with(x32=100), 0.0, face.now, "test", lease)
        assert not r.ok and r.reason == "emergency" and "clear_fault" in r.message
    assert face.core.clear_fault(face.now)[0]
    face.run(0.3)
    r = face.core.request(pose_with(x32=100), 0.0, face.now, "run", token)
    assert not r.ok and r.reason == "lease" and "taken back by the operator" in r.message
    assert face.core.request(pose_with(x32=100), 0.0, face.now, "cli").ok


def test_an_antagonist_hand_over_waits_until_the_outgoing_muscle_measures_released():
    face = PlantFace(start=pose_with(x8=255, x12=255), on_start="hold")
    face.run(1.0)
    face.move(pose_with(x9=255, x13=255), 0.3)
    face.run(3.0)
    both = [min(p[7], p[8]) for _, p in face.face] + [min(p[11], p[12]) for _, p in face.face]
    assert max(both) <= ROBOT.controller.handover_threshold + 3
    assert face.plant.pose()[8] > 240 and face.core.fault == ""


def test_two_outliers_that_read_the_outgoing_muscle_released_do_not_start_the_incoming_one():
    face = PlantFace(start=pose_with(x8=255), on_start="hold")
    face.run(1.0)
    face.move(pose_with(x9=255), 0.3)
    while not face.core.player.gate:               # x8 ramped down; x9 waits for its release
        face.run(0.05)
    assert face.plant.pose()[7] > 3 * ROBOT.controller.handover_threshold      # still well up
    face.glitches = [(8, 0), (8, 0)]
    face.run(3.0)
    first = next((face_then for _, sent, face_then in face.sent if sent[8] > 0))
    assert first[7] <= ROBOT.controller.handover_threshold + 5      # x9's first step: x8 released
    assert face.plant.pose()[8] > 240 and face.core.fault == ""


def plant_with(axis, **changes):
    """The default plant with one axis changed."""
    a = PLANT.axes[axis - 1]
    changed = a.__class__(**dict(a.__dict__, **changes))
    return PLANT.__class__(axes=PLANT.axes[:axis - 1] + (changed,) + PLANT.axes[axis:], name="x%d changed" % axis)


@pytest.mark.parametrize("changes, fault", [
    ({"stuck": True}, "x8 reads"),                  # stuck up: the face does not follow
    ({"hysteresis": 50.0}, "hand-over: x8 at"),     # rests 25 up, within the model's band: the gate times out
])
def test_a_hand_over_whose_outgoing_muscle_does_not_release_is_a_fault(changes, fault):
    face = PlantFace(start=pose_with(x8=255, x12=255), spec=plant_with(8, **changes), on_start="hold")
    face.run(1.0)
    face.move(pose_with(x9=255, x13=255), 0.3)
    status = face.run(4.0)
    assert fault in status.fault
    assert max(p[8] for _, p in face.face) == 0      # the incoming muscle never started


def test_only_the_controller_may_publish_readings():
    core = BridgeCore(ROBOT, now=0.0)
    core.set_feedback_publishers(["/sim_nikola"], 0.0)
    assert core.fault == ""
    core.set_feedback_publishers(["/sim_nikola", "/play_1234"], 0.1)
    assert "/play_1234" in core.fault and "not believed" in core.fault
    assert not core.clear_fault(0.2)[0]
    core.set_feedback_publishers(["/sim_nikola"], 0.3)
    assert core.clear_fault(0.4)[0]
    core.set_feedback_publishers(["/play_1234"], 0.5, controller="/sim_nikola")
    assert "/play_1234" in core.fault


def test_keepalive_repeats_the_held_pose_at_rest_and_stops_under_a_fault():
    face = PlantFace(keepalive=0.5)
    face.run(0.5)
    face.move(pose_with(x32=80))
    face.run(2.0)
    n = len(face.sent)
    face.run(2.0)
    repeats = face.sent[n:]
    assert len(repeats) in (3, 4, 5) and all(p == face.core.player.current for _, p, _ in repeats)
    face.core.controller_error("valve 3", face.now)
    n = len(face.sent)
    face.run(2.0)
    assert face.sent[n:] == []                      # a controller watchdog may take the face now


def test_after_a_lapse_a_face_still_finishing_its_command_is_located_once_it_rests():
    """A controller that froze mid-move and answers again finishes the command it had: the
    bridge waits for steady readings instead of taking the moving face to be at rest."""
    face = PlantFace()
    face.run(0.5)
    face.move(pose_with(x10=250, x14=250), 0.8)
    face.run(0.4)
    face.frozen = True
    status = face.run(1.0)
    assert status.arrival == "no_feedback" and status.move_source == "bridge: feedback lost"
    face.frozen = False
    status = face.run(0.2)
    assert status.arrival == "no_feedback" and "not located" in status.feedback_problem
    status = face.run(2.0)
    assert face.core.fault == "" and status.arrival == "interrupted" and status.feedback_problem == ""
    face.move(pose_with(x10=250, x14=250), 0.8)      # the run's retry goes on from where the face is
    assert face.run(2.5).arrival == "arrived" and face.core.fault == ""


def test_an_uncommissioned_bridge_lets_a_weak_axis_be_measured_and_still_sees_a_restart():
    """A first commissioning runs on a bridge that knows nothing of the face: a muscle that
    reaches 60% of its travel is not_reached, not a fault; a face dropped to neutral is."""
    face = PlantFace(spec=plant_with(14, strength=0.6), commissioned=False)
    face.run(0.5)
    face.move(pose_with(x14=250))
    status = face.run(3.0)
    assert face.core.fault == "" and status.arrival == "not_reached" and status.off_axes != []
    face.move(pose_with(x10=250))
    face.run(2.0)
    face.plant.reset(ROBOT.neutral, face.now)       # a fast restart, readings never stop
    status = face.run(1.0)
    assert "x10 reads" in status.fault


def test_a_cleared_fault_takes_the_next_command_at_once():
    face = PlantFace()
    face.run(0.5)
    face.core.controller_error("valve 3", face.now)
    face.run(0.3)
    assert face.core.clear_fault(face.now)[0]
    face.move(pose_with(x32=80))                    # no wait for the face to be located anew
    assert face.run(2.0).arrival == "arrived" and face.core.fault == ""


def test_an_outlier_at_the_clear_costs_a_locating_not_a_jump_and_the_reply_says_so():
    face = PlantFace()
    face.run(0.5)
    face.core.emergency_neutral(face.now)
    face.run(1.0)
    face.glitches = [(14, 250)]                     # the reading the clear judges the face on
    face.run(0.05)
    ok, said = face.core.clear_fault(face.now)
    assert ok and "located anew from steady readings" in said
    assert not face.core.request(pose_with(x32=80), 0.0, face.now, "test").ok
    assert face.run(0.5).feedback_problem == ""     # a face at rest is located again at once
    before = len(face.sent)
    face.move(pose_with(x32=80))
    assert face.run(2.0).arrival == "arrived" and face.core.fault == ""
    assert step_against_the_face(face.sent[before]) <= MAX_STEP + 10      # planned from where the face is


def test_a_fault_cleared_while_the_face_finishes_the_last_step_takes_the_next_command_at_once():
    """A fault stops the steps mid-move; the face goes on to the last step sent, as the lag
    model says: cleared then, the face is still located, and the next move goes on from there."""
    face = PlantFace()
    face.run(0.5)
    face.move(pose_with(x10=250, x14=250), 0.3)
    face.run(0.25)
    face.core.controller_error("valve 3", face.now)
    face.run(0.05)
    assert face.core.clear_fault(face.now)[0]
    face.move(pose_with(x32=80))
    assert face.run(2.5).arrival == "arrived" and face.core.fault == ""


def test_a_face_that_froze_and_moves_on_after_the_clear_is_located_once_it_rests():
    """Echoed readings over a frozen face fault the bridge mid-move; when the echo stops, the
    face moves on to the last step it was sent. Cleared at once, the bridge waits for it to
    rest (refusing commands meanwhile) instead of locating it on the way and then taking
    its travel for a face that does not follow."""
    face = PlantFace()
    face.run(0.5)
    face.move(pose_with(x10=250, x14=250))
    face.run(0.15)
    face.echo = True                                # the face freezes on the way, 100 units short
    assert "does not follow" in face.run(1.0).fault
    face.echo = False
    face.run(0.05)
    assert face.core.clear_fault(face.now)[0]
    status = face.run(0.05)
    assert status.arrival == "no_feedback" and "not located" in status.feedback_problem
    r = face.core.request(pose_with(x32=80), 0.0, face.now, "test")
    assert not r.ok and r.reason == "no_feedback" and "not located" in r.message
    status = face.run(2.0)
    assert face.core.fault == "" and status.feedback_problem == ""
    face.move(pose_with(x32=80))
    assert face.run(2.5).arrival == "arrived" and face.core.fault == ""
