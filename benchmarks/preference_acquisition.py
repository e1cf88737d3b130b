#!/usr/bin/env python3
"""Which acquisition a preference loop should use: run/preference.py's choices on a known utility.

A plain script, not a test, and not yet the proof of a preference loop (that needs the
simulated face and a simulated rater panel answering both Likert and
pairwise questions): here the "face" is a known smooth utility over Nikola's
12-dimension space (a Gaussian bump at a random centre, width `--width` of each
dimension's span) and one simulated rater answers each comparison with the
probit's noise `--noise` on the utility difference (no ties). A loop starts
from two random poses and, for each new trial, proposes the next pose among
`candidate_poses` (uniform, and about the incumbent) by `next_pose` and
compares it with the earlier trial `choose_partner` picks, refitting the
model after every answer. After `--comparisons` answers the loop's incumbent
(highest posterior mean) is scored by the true utility. Baselines: random
poses each compared with the model's incumbent ("random"), and the best true
utility among as many random poses ("random oracle": an upper bound for any
random search, which would also have to find its best by comparisons).

    .venv/bin/python benchmarks/preference_acquisition.py [--seeds 20] [--comparisons 30,60]
"""

import argparse
import math
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.single_thread()

import numpy as np  # noqa: E402

from borfeo_ros.run.preference import Comparison, PreferenceGP, candidate_poses  # noqa: E402

# (name, next_pose method, kappa, choose_partner method)
METHODS = {
    "eubo/eubo": ("eubo", 0.0, "eubo"),
    "eubo/incumbent": ("eubo", 0.0, "incumbent"),
    "ucb0.5/incumbent": ("ucb", 0.5, "incumbent"),
    "ucb1/eubo": ("ucb", 1.0, "eubo"),
    "ucb2/incumbent": ("ucb", 2.0, "incumbent"),
    "thompson/incumbent": ("thompson", 0.0, "incumbent"),
    "random": (None, 0.0, "incumbent"),
}


def utility(space, seed, width):
    """A bump of height 1 at a random centre of the normalized space."""
    lo = np.array([b[0] for b in space.bounds], dtype=float)
    hi = np.array([b[1] for b in space.bounds], dtype=float)
    centre = np.random.default_rng(seed + 10000).uniform(0.2, 0.8, space.n_dims)

    def u(p):
        x = (np.asarray(p, dtype=float) - lo) / (hi - lo)
        return float(np.exp(-np.sum((x - centre) ** 2) / (2 * width ** 2)))
    return u, lo.astype(int), hi.astype(int)


def run(space, method, n, seed, width, noise):
    """The true utility of the loop's incumbent after n comparisons, and the mean seconds per fit."""
    rng = np.random.default_rng(seed)
    u, lo, hi = utility(space, seed, width)
    next_method, kappa, partner = METHODS[method]
    poses = [space.repaired(list(rng.integers(lo, hi + 1))) for _ in range(2)]
    answers = []

    def ask(i, j):
        d = u(poses[i]) - u(poses[j]) + math.sqrt(2.0) * noise * rng.standard_normal()
        answers.append(Comparison(i, j, "trial" if d > 0 else "other"))

    ask(1, 0)
    model = PreferenceGP(space).fit(poses, answers)
    seconds = []
    while len(answers) < n:
        if next_method is None:
            pose = space.repaired(list(rng.integers(lo, hi + 1)))
        else:
            cands = candidate_poses(space, rng, 300, [poses[model.incumbent()]], 300, exclude=poses)
            pose = list(cands[model.next_pose(cands, next_method, kappa=kappa, rng=rng)])
        poses.append(pose)
        ask(len(poses) - 1, model.choose_partner(pose, partner, among=range(len(poses) - 1)))
        t0 = time.perf_counter()
        model = PreferenceGP(space).fit(poses, answers)
        seconds.append(time.perf_counter() - t0)
    return u(poses[model.incumbent()]), statistics.mean(seconds)


def oracle(space, n, seed, width):
    rng = np.random.default_rng(seed + 20000)
    u, lo, hi = utility(space, seed, width)
    return max(u(space.repaired(list(rng.integers(lo, hi + 1)))) for _ in range(n))


def interval(values):
    """Mean and a 95% t-interval half-width."""
    m = statistics.mean(values)
    if len(values) < 2:
        return m, float("nan")
    from scipy import stats
    return m, stats.t.ppf(0.975, len(values) - 1) * statistics.stdev(values) / math.sqrt(len(values))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--comparisons", default="30,60")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--width", type=float, default=0.6)
    ap.add_argument("--noise", type=float, default=0.05)
    args = ap.parse_args(argv)
    _, space = common.robot_and_space()
    budgets = [int(b) for b in args.comparisons.split(",")]
    print("Nikola's %r space (%d dimensions), bump width %.2f, rater noise %.3f, %d seeds; "
          "true utility of the incumbent, mean +- 95%% interval"
          % (space.name, space.n_dims, args.width, args.noise, args.seeds))
    print("| method | " + " | ".join("%d comparisons" % b for b in budgets) + " | s per fit (at the largest) |")
    print("|---|" + "---|" * (len(budgets) + 1))
    for method in args.methods.split(","):
        cells, secs = [], []
        for b in budgets:
            res = [run(space, method, b, s, args.width, args.noise) for s in range(args.seeds)]
            cells.append("%.3f +- %.3f" % interval([r[0] for r in res]))
            secs = [r[1] for r in res]
        print("| %s | %s | %.3f |" % (method, " | ".join(cells), statistics.mean(secs)))
    cells = ["%.3f +- %.3f" % interval([oracle(space, b, s, args.width) for s in range(args.seeds)]) for b in budgets]
    print("| random oracle | %s | - |" % " | ".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
