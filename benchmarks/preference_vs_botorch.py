#!/usr/bin/env python3
"""borfeo's preference GP (run/preference.py) against BoTorch's PairwiseGP on the same comparisons.

A plain script, not a test: the two models on the same comparisons, where
BoTorch installs. BoTorch is a benchmark
extra, never a run-time dependency: it needs PyTorch and Python >= 3.10,
which the robot's Noetic machine does not have. Without it the script says
so, prints borfeo's side alone and exits 0.

Per seed: `--poses` random poses of Nikola's space, a known latent utility
over them (a smooth random function of the normalized pose), `--comparisons`
random pairs answered by simulated raters with the probit's noise `--noise`
(and ties when `--tie-margin` > 0; PairwiseGP has no ties, so they are left
out of its data and kept in borfeo's). Both models are fitted (borfeo with
its evidence grid, PairwiseGP with `fit_gpytorch_mll` on its Laplace
marginal likelihood) and compared on:

* Spearman's rho between the posterior mean utility and the truth, on the
  fitted poses and on `--fresh` poses neither saw;
* rho between the two models' means, and the mean |difference| of
  P(f(a) > f(b)) over 500 random pairs of fresh poses;
* the seconds per fit (one thread).

    .venv/bin/python benchmarks/preference_vs_botorch.py [--seeds 5] [--poses 100] [--comparisons 200]
    # BoTorch in a venv of its own (Python >= 3.10; the CPU torch wheel, not a CUDA download):
    /usr/bin/python3 -m venv --system-site-packages /tmp/btvenv
    /tmp/btvenv/bin/pip install "torch==2.13.0" "numpy<2" botorch
    /tmp/btvenv/bin/python benchmarks/preference_vs_botorch.py --seeds 10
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
from scipy.special import ndtr  # noqa: E402
from scipy.stats import spearmanr  # noqa: E402

from borfeo_ros.run.preference import PreferenceGP, simulate_answers  # noqa: E402


def botorch_or_none():
    """(torch, PairwiseGP, its Laplace MLL, fit_gpytorch_mll), or the reason they cannot be imported."""
    try:
        import torch
        from botorch.fit import fit_gpytorch_mll
        from botorch.models.pairwise_gp import PairwiseGP, PairwiseLaplaceMarginalLogLikelihood
    except ImportError as e:
        return None, str(e)
    return (torch, PairwiseGP, PairwiseLaplaceMarginalLogLikelihood, fit_gpytorch_mll), None


def problem(space, n_poses, n_fresh, seed):
    """Random poses of the space (fitted and fresh) and a smooth latent utility of them."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in space.bounds])
    hi = np.array([b[1] for b in space.bounds])
    X = rng.integers(lo, hi + 1, size=(n_poses + n_fresh, space.n_dims))
    x = (X - lo) / np.maximum(hi - lo, 1)
    w1, w2 = rng.normal(size=space.n_dims), rng.normal(size=space.n_dims)
    u = np.sin(2.0 * x @ w1 / math.sqrt(space.n_dims)) + 0.5 * np.cos(3.0 * x @ w2 / math.sqrt(space.n_dims))
    u = (u - u.mean()) / u.std()
    return X, x, u, rng


def fit_botorch(lib, x_fit, answers):
    """PairwiseGP on [0, 1]-normalized poses and the tie-free answers; (model, seconds)."""
    torch, PairwiseGP, Mll, fit_mll = lib
    rows = [(a.trial, a.other) if a.choice == "trial" else (a.other, a.trial) for a in answers if a.choice != "tie"]
    t0 = time.perf_counter()
    model = PairwiseGP(torch.tensor(x_fit, dtype=torch.float64), torch.tensor(rows, dtype=torch.long))
    try:
        mll = Mll(model.likelihood, model)
    except TypeError:              # older BoTorch: Mll(model)
        mll = Mll(model)
    fit_mll(mll)
    return model, time.perf_counter() - t0


def botorch_posterior(lib, model, x):
    """Posterior mean and covariance of PairwiseGP at x (normalized)."""
    torch = lib[0]
    with torch.no_grad():
        post = model.posterior(torch.tensor(x, dtype=torch.float64))
        return post.mean.squeeze(-1).numpy(), post.covariance_matrix.squeeze(0).numpy()


def prob_better(mean, cov, pairs):
    """P(f(a) > f(b)) for index pairs under a Gaussian (mean, cov)."""
    a, b = pairs[:, 0], pairs[:, 1]
    var = np.maximum(cov[a, a] + cov[b, b] - 2 * cov[a, b], 1e-12)
    return ndtr((mean[a] - mean[b]) / np.sqrt(var))


def one_seed(space, args, seed, lib):
    X, x, u, rng = problem(space, args.poses, args.fresh, seed)
    n = args.poses
    pairs = [tuple(int(v) for v in rng.choice(n, 2, replace=False)) for _ in range(args.comparisons)]
    answers = simulate_answers(u[:n], pairs, noise=args.noise, tie_margin=args.tie_margin,
                               raters=("r1", "r2", "r3"), rng=seed + 1000)
    t0 = time.perf_counter()
    ours = PreferenceGP(space).fit(X[:n], answers)
    row = dict(seed=seed, ties=sum(a.choice == "tie" for a in answers), ours_s=time.perf_counter() - t0)
    mean_fit = ours.utility_
    mean_fresh, cov_fresh = ours.predict(X[n:], return_cov=True)
    row["ours_rho_fit"] = spearmanr(mean_fit, u[:n])[0]
    row["ours_rho_fresh"] = spearmanr(mean_fresh, u[n:])[0]
    if lib is not None:
        model, row["botorch_s"] = fit_botorch(lib, x[:n], answers)
        b_fit, _ = botorch_posterior(lib, model, x[:n])
        b_fresh, b_cov = botorch_posterior(lib, model, x[n:])
        row["botorch_rho_fit"] = spearmanr(b_fit, u[:n])[0]
        row["botorch_rho_fresh"] = spearmanr(b_fresh, u[n:])[0]
        row["rho_between"] = spearmanr(np.r_[mean_fit, mean_fresh], np.r_[b_fit, b_fresh])[0]
        pp = np.array([rng.choice(args.fresh, 2, replace=False) for _ in range(500)])
        row["p_better_gap"] = float(np.mean(np.abs(prob_better(mean_fresh, cov_fresh, pp)
                                                   - prob_better(b_fresh, b_cov, pp))))
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--poses", type=int, default=100)
    ap.add_argument("--fresh", type=int, default=50)
    ap.add_argument("--comparisons", type=int, default=200)
    ap.add_argument("--noise", type=float, default=0.3, help="the simulated raters' probit sigma")
    ap.add_argument("--tie-margin", type=float, default=0.0)
    args = ap.parse_args(argv)
    lib, why = botorch_or_none()
    if lib is None:
        print("BoTorch is not installed here (%s), so there is no comparison: it needs PyTorch and "
              "Python >= 3.10 (`pip install botorch` into a spare venv). borfeo's side alone follows." % why)
    _, space = common.robot_and_space()
    print("Nikola's %r space (%d dimensions), %d poses + %d fresh, %d comparisons, noise %.2f, tie margin %.2f"
          % (space.name, space.n_dims, args.poses, args.fresh, args.comparisons, args.noise, args.tie_margin))
    rows = [one_seed(space, args, s, lib) for s in range(args.seeds)]
    keys = [k for k in rows[0] if k != "seed"]
    print("seed  " + "  ".join("%14s" % k for k in keys))
    for r in rows:
        print("%4d  " % r["seed"] + "  ".join("%14.3f" % r[k] for k in keys))
    print("mean  " + "  ".join("%14.3f" % statistics.mean(r[k] for r in rows) for k in keys))
    return 0


if __name__ == "__main__":
    sys.exit(main())
