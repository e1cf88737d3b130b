"""What a warm start's earlier trials cost a run: fit and ask times at 200 to 1,000 of them.

Scores N_POOL poses on the simulated Nikola (rendered face, camera noise, minixception, face
box locked; uniform over the symmetric space), values them for one emotion and, for each
number of earlier trials told, builds the launch's optimizer, tells them (warm_start, one
fit) and spends a few trials on the same face: each trial's ask and tell (the fit) timed.
Then the same for the subsample of --cap of the 1,000 (prior_runs.subsample, its own time
printed) and the change test's one-off fit (ExpressionOptimizer.prior_residuals).

    .venv/bin/python benchmarks/prior_cost.py [--sizes 200,500,1000] [--cap 300] [--trials 3]

Prints one line per size: warm start s, median ask s, median tell s per trial. One BLAS
thread (common.single_thread).
"""

import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.single_thread()

import numpy as np  # noqa: E402

from borfeo_ros.run.config import RunConfig  # noqa: E402
from borfeo_ros.run.optimizer import ExpressionOptimizer  # noqa: E402
from borfeo_ros.run.prior_runs import PriorTrials, subsample  # noqa: E402


def scored_pool(box, emotion, n, seed=0):
    """n uniform poses of box's space and their objective for `emotion` (0 where no face was found)."""
    space = box.space
    rng = np.random.default_rng(seed)
    lo, hi = np.array(space.bounds).T
    xs = [list(space.repaired(rng.integers(lo, hi + 1).tolist())) for _ in range(n)]
    ys = []
    for i, x in enumerate(xs):
        y, found = box.objective(space.to_values(x), emotion, seed=10_000 + i)
        ys.append(y if found else 0.0)
    return xs, ys


def measure(box, emotion, xs, ys, n_trials, seed=0):
    """(warm start s, [ask s], [tell s], change test s) of a run told xs, ys first."""
    cfg = RunConfig(emotion=emotion, seed=seed)
    opt = ExpressionOptimizer(box.space, seed=seed, **cfg.optimizer_options())
    t0 = time.perf_counter()
    opt.warm_start(xs, ys)
    warm = time.perf_counter() - t0
    asks, tells, own = [], [], []
    for k in range(n_trials):
        t0 = time.perf_counter()
        x, _ = opt.ask()
        asks.append(time.perf_counter() - t0)
        y, found = box.objective(box.space.to_values(x), emotion, seed=20_000 + k)
        t0 = time.perf_counter()
        opt.tell(x, y if found else 0.0)
        tells.append(time.perf_counter() - t0)
        own.append((x, y if found else 0.0))
    t0 = time.perf_counter()
    opt.prior_residuals([x for x, _ in own], [y for _, y in own])
    return warm, asks, tells, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="200,500,1000", help="numbers of earlier trials told")
    ap.add_argument("--cap", type=int, default=RunConfig().prior_max_trials, help="the subsample's size")
    ap.add_argument("--trials", type=int, default=3, help="the run's own trials timed per size")
    ap.add_argument("--emotion", default="sadness")
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    box = common.BlackBox(lock_face_box=True)
    t0 = time.perf_counter()
    xs, ys = scored_pool(box, args.emotion, max(sizes))
    print("%s; %d poses scored for %s in %.0f s (%s)" % (common.machine(), len(xs), args.emotion,
                                                         time.perf_counter() - t0, box.backend_name))
    print("load average %.1f %.1f %.1f" % os.getloadavg())
    print("%-22s %10s %10s %10s %12s" % ("earlier trials told", "warm start", "ask", "tell", "change test"))
    rows = [("%d" % n, xs[:n], ys[:n]) for n in sizes]
    prior = PriorTrials()
    prior.xs, prior.ys = list(xs), list(ys)
    prior.scores, prior.dirs = [None] * len(xs), ["pool"] * len(xs)
    t0 = time.perf_counter()
    taken = subsample(prior, args.cap, box.space)
    took = time.perf_counter() - t0
    rows.append(("%d of %d (subsample)" % (len(taken), len(xs)), taken.xs, taken.ys))
    for label, pxs, pys in rows:
        warm, asks, tells, test = measure(box, args.emotion, pxs, pys, args.trials)
        print("%-22s %9.2fs %9.2fs %9.2fs %11.2fs" % (label, warm, statistics.median(asks),
                                                     statistics.median(tells), test))
    print("subsample %d of %d: %.3f s" % (len(taken), len(xs), took))


if __name__ == "__main__":
    main()
