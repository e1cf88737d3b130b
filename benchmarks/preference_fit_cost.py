#!/usr/bin/env python3
"""What fitting the preference GP (run/preference.py) costs: seconds per fit for a few
sizes of a study (poses / comparisons, ties and three raters), best of three, one thread.

    .venv/bin/python benchmarks/preference_fit_cost.py
"""
import math
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402

import common  # noqa: E402,F401  (inserts <repo>/src into sys.path)
from borfeo_ros.run.preference import PreferenceGP, simulate_answers  # noqa: E402

SIZES = ((60, 100), (100, 200), (200, 200), (300, 300))


def fit_seconds(n_poses, n_comparisons, d=12, repeats=3):
    """Best of `repeats` fits on a smooth random utility over a 12-dimension space."""
    rng = np.random.default_rng(7)
    X = rng.integers(0, 201, size=(n_poses, d))
    u = np.sin(3 * (X / 200.0) @ rng.normal(size=d) / math.sqrt(d))
    pairs = [tuple(int(v) for v in rng.choice(n_poses, 2, replace=False)) for _ in range(n_comparisons)]
    answers = simulate_answers(u, pairs, noise=0.3, tie_margin=0.2, raters=("a", "b", "c"), rng=8)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        PreferenceGP([(0, 200)] * d).fit(X, answers)
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    print("poses  comparisons  fit (s, best of 3)")
    for n_poses, n_comparisons in SIZES:
        print("%5d  %11d  %.3f" % (n_poses, n_comparisons, fit_seconds(n_poses, n_comparisons)))


if __name__ == "__main__":
    main()
