#!/usr/bin/env python3
"""Render speed of the simulated face: p50/p95 per 640x480 frame, one core.

    .venv/bin/python benchmarks/render_speed.py [--frames 200] [--noise 3 ...]

Poses: the expression library's prototypes and random safe-ish vectors
(each facial axis uniform in its search range), so the warp works on real
displacements; a neutral frame is much cheaper (nothing moves).
"""
import argparse
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "src"))
# One core, as on the target machine; set before numpy/OpenCV start threads.
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from borfeo_ros.robot.expressions import ExpressionLibrary  # noqa: E402
from borfeo_ros.robot.robot_file import load_robot  # noqa: E402
from borfeo_ros.simface import FaceRenderer  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--noise", type=float, default=3.0)
    p.add_argument("--lighting-jitter", type=float, default=1.0)
    p.add_argument("--head-motion", type=float, default=1.0)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    args = p.parse_args(argv)
    cv2.setNumThreads(1)
    robot = load_robot(os.path.join(ROOT, "config", "nikola.yaml"))
    lib = ExpressionLibrary(robot, os.path.join(ROOT, "config", "expressions.yaml"))
    t0 = time.perf_counter()
    face = FaceRenderer(robot, width=args.width, height=args.height, noise=args.noise,
                        lighting_jitter=args.lighting_jitter, head_motion=args.head_motion)
    t_init = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    poses = [lib.get(n) for n in lib.names() if n.startswith("prototype_")]
    facial = [a.id for a in robot.axes if a.au]
    while len(poses) < 40:
        v = list(robot.neutral)
        for axis_id in facial:
            lo, hi = robot.search_range(axis_id)
            v[axis_id - 1] = int(rng.integers(lo, hi + 1))
        poses.append(v)
    for v in poses[:5]:
        face.render(v, seed=0)   # warm-up
    times = []
    for i in range(args.frames):
        v = poses[i % len(poses)]
        t = time.perf_counter()
        face.render(v, seed=i)
        times.append(time.perf_counter() - t)
    ms = np.array(times) * 1000.0
    t = time.perf_counter()
    for _ in range(20):
        face.render(robot.neutral, seed=0)
    neutral = (time.perf_counter() - t) / 20 * 1000.0
    print("simulated face %dx%d, noise %.1f, lighting jitter %.1f, head motion %.1f, OpenCV threads %d"
          % (args.width, args.height, args.noise, args.lighting_jitter, args.head_motion, cv2.getNumThreads()))
    print("init %.2f s; %d frames: p50 %.1f ms, p95 %.1f ms, max %.1f ms; neutral frame %.1f ms"
          % (t_init, args.frames, np.percentile(ms, 50), np.percentile(ms, 95), ms.max(), neutral))
    return 0


if __name__ == "__main__":
    sys.exit(main())
