#!/usr/bin/env python3
"""Trials the bridge throws away for a face that held still: excursions and misses.

A plain script, not a test. The bridge's core in front of the simulated pneumatic
face (config/plants/pneumatic.yaml, measured with the shipped commissioning
config/commissioning/sim_nikola.yaml) in virtual time: per seed, random poses of
the symmetric space, each moved to, waited on until it arrives (or 5 s), then
held. It counts the poses that never arrived and the excursions counted while a
pose was held: each is a trial the optimizer would log as failed for the robot.
The face never leaves a pose here, so every excursion is the readings' doing.

`--rest-median 3` judges a face at rest on the short median (what moves use),
for comparison with the bridge's own (5).

    .venv/bin/python benchmarks/bridge_hold.py --seeds 16 --poses 100 --hold 1
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

import common  # noqa: E402  (puts src/ on the path)
from borfeo_ros.robot.bridge_core import BridgeCore  # noqa: E402
from borfeo_ros.robot.commissioning import load_commissioning  # noqa: E402
from borfeo_ros.robot.feedback import FeedbackMonitor  # noqa: E402
from borfeo_ros.robot.robot_file import load_robot  # noqa: E402
from borfeo_ros.robot.space import ParameterSpace  # noqa: E402
from borfeo_ros.simface.plant import PneumaticPlant, load_plant  # noqa: E402
from borfeo_ros.simface.plant_loop import PlantLoop  # noqa: E402

ARRIVAL_WAIT = 5.0     # s: a pose not arrived by then counts as missed


def hold_poses(robot, space, plant_spec, commissioning, seed, n_poses, hold, rest_median=None):
    """(poses missed, excursions while held, seconds held) on one seed."""
    core = BridgeCore(robot, now=0.0, commissioning=commissioning)
    if rest_median is not None:
        core.feedback = FeedbackMonitor(core.feedback.timeout, hold_filter_length=rest_median)
    loop = PlantLoop(core, PneumaticPlant(plant_spec, list(robot.neutral), seed))
    loop.run(3.0)                                   # located and ramped to neutral
    rng = np.random.default_rng(seed)
    missed = excursions = 0
    for _ in range(n_poses):
        loop.move(space.to_values([int(rng.integers(lo, hi + 1)) for lo, hi in space.bounds]), 0.3)
        started = loop.now
        status = loop.run(0.05)
        while status.arrival != "arrived" and loop.now - started < ARRIVAL_WAIT:
            status = loop.run(0.05)
        if status.arrival != "arrived":
            missed += 1
            continue
        excursions += loop.run(hold).excursions - status.excursions
    return missed, excursions, n_poses * hold


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=16)
    p.add_argument("--first-seed", type=int, default=30)
    p.add_argument("--poses", type=int, default=100, help="poses per seed")
    p.add_argument("--hold", type=float, default=1.0, help="s each arrived pose is held")
    p.add_argument("--rest-median", type=int, default=None,
                   help="readings in the median a face at rest is judged on (the bridge's own: 5)")
    args = p.parse_args(argv)
    robot = load_robot(os.path.join(common.ROOT, "config", "nikola.yaml"))
    space = ParameterSpace(robot, "symmetric")
    plant_spec = load_plant(os.path.join(common.ROOT, "config", "plants", "pneumatic.yaml"), robot)
    commissioning = load_commissioning(os.path.join(common.ROOT, "config", "commissioning", "sim_nikola.yaml"), robot)
    totals = np.zeros(3)
    print("seed  missed  excursions  held (s)")
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        row = hold_poses(robot, space, plant_spec, commissioning, seed, args.poses, args.hold, args.rest_median)
        totals += row
        print("%4d  %6d  %10d  %8.0f" % ((seed,) + row))
    print("all   %6d  %10d  %8.0f  (%d poses; rest median %s)"
          % (totals[0], totals[1], totals[2], args.seeds * args.poses, args.rest_median or "5, the bridge's"))


if __name__ == "__main__":
    main()
