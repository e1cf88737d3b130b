from borfeo_ros.robot import nikola_protocol as proto
from borfeo_ros.simface.controller import SimulatedController

NEUTRAL = [86, 86, 128, 128, 128] + [0] * 27 + [128, 128, 122]


def command(values):
    return proto.encode_move_all_axes(values)


def run(sim, t0, t1, dt=0.01):
    t = t0
    while t < t1:
        t += dt
        sim.step(t, dt)


def test_actuators_lag_towards_the_target():
    sim = SimulatedController(35, NEUTRAL, tau=0.1)
    target = list(NEUTRAL)
    target[31] = 200
    values, error = sim.handle(command(target), 0.0)
    assert error is None and values == target
    run(sim, 0.0, 0.1)
    mid = sim.positions()[31]
    assert 100 < mid < 160                  # ~63% after one time constant
    run(sim, 0.1, 1.0)
    assert sim.positions()[31] == 200
    assert proto.parse_return(sim.feedback(), 35).values[31] == 200


def test_bad_commands_are_counted_and_reported():
    sim = SimulatedController(35, NEUTRAL)
    values, error = sim.handle('{"Command": "MoveAllAxes", "Vals": "1,2"}', 0.0)
    assert values is None and "expected 35 values" in error
    assert sim.refused == 1 and sim.received == 0


def test_faults_drop_latency_freeze_exit():
    sim = SimulatedController(35, NEUTRAL, drop_fraction=1.0)
    assert sim.handle(command(NEUTRAL), 0.0) == (None, None) and sim.dropped == 1

    sim = SimulatedController(35, NEUTRAL, tau=0.0, latency=0.5)
    target = list(NEUTRAL)
    target[31] = 50
    sim.handle(command(target), 0.0)
    sim.step(0.4, 0.4)
    assert sim.positions()[31] == 0
    sim.step(0.6, 0.2)
    assert sim.positions()[31] == 50

    sim = SimulatedController(35, NEUTRAL, freeze_after=1, exit_after=1)
    sim.handle(command(target), 0.0)
    assert sim.frozen and sim.feedback() is None and sim.should_exit
    assert sim.handle(command(NEUTRAL), 1.0) == (None, None)
