"""A GP for skopt fitted by MAP, with dimension-scaled priors (Hvarfner et al. 2024).

"Vanilla Bayesian Optimization Performs Great in High Dimensions" (Hvarfner,
Hellsten, Nardi; ICML 2024): with a log-normal prior on each length scale
whose centre grows with sqrt(d), targets standardized and a prior on the
noise, a plain GP does well in a dozen dimensions and more, where a maximum
likelihood fit to 10-30 points is unsteady. The priors are BoTorch's
(``get_covar_module_with_dim_scaled_prior`` and its noise prior):

    length scale l_i ~ LogNormal(sqrt(2) + log(d) / 2, sqrt(3))   (inputs in [0, 1])
    noise variance   ~ LogNormal(-4, 1)                            (targets standardized)

and no output scale (the standardized targets have variance 1). As in
gpytorch, the log density is that of the parameter itself, so with sklearn's
log-parameters theta = log(l) the MAP objective per length scale is
``-(theta - mu)^2 / (2 sigma^2) - theta``.

``MapGaussianProcess`` is scikit-optimize's GaussianProcessRegressor (so skopt
still normalizes the space and uses the predictive gradients for its L-BFGS
acquisition search) with sklearn's ``optimizer=`` callable doing the MAP fit;
``theta0`` warm-starts the fit from the previous trial's hyperparameters.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import fmin_l_bfgs_b, minimize
from skopt.learning import GaussianProcessRegressor
from skopt.learning.gaussian_process.kernels import RBF, ConstantKernel, Matern, WhiteKernel

SQRT2 = math.sqrt(2.0)
SQRT3 = math.sqrt(3.0)
NOISE_LOC, NOISE_SCALE = -4.0, 1.0
LENGTH_SCALE_BOUNDS = (0.025, 100.0)   # gpytorch's GreaterThan(2.5e-2) below
NOISE_BOUNDS = (1e-6, 10.0)
KERNELS = ("matern52", "rbf")


def length_scale_prior(n_dims):
    """(loc, scale) of the log-normal prior on each length scale in d dimensions."""
    if int(n_dims) < 1:
        raise ValueError("n_dims must be >= 1, got %r" % (n_dims,))
    return SQRT2 + 0.5 * math.log(int(n_dims)), SQRT3


def log_prior(theta, loc, scale):
    """Sum of log-normal log densities at exp(theta), and its gradient in theta.

    ``loc``/``scale`` are arrays like theta; entries with a NaN loc have no
    prior (flat)."""
    theta = np.asarray(theta, dtype=float)
    has = ~np.isnan(loc)
    z = (theta[has] - loc[has]) / scale[has]
    value = float(np.sum(-0.5 * z * z - theta[has] - np.log(scale[has] * math.sqrt(2.0 * math.pi))))
    grad = np.zeros_like(theta)
    grad[has] = -z / scale[has] - 1.0
    return value, grad


class MapFit:
    """sklearn's ``optimizer=`` callable: minimize -(log marginal likelihood +
    log prior) by L-BFGS-B from the initial theta (one start)."""

    def __init__(self, loc, scale, maxiter=200):
        self.loc = np.asarray(loc, dtype=float)
        self.scale = np.asarray(scale, dtype=float)
        self.maxiter = int(maxiter)

    def __call__(self, obj_func, initial_theta, bounds):
        """(theta, value) at the MAP: the fitted log-hyperparameters and -(log marginal likelihood + log prior)."""
        if len(initial_theta) != len(self.loc):
            raise ValueError("the kernel has %d hyperparameters, the prior %d"
                             % (len(initial_theta), len(self.loc)))

        def f(theta):
            nll, grad = obj_func(theta, eval_gradient=True)
            lp, glp = log_prior(theta, self.loc, self.scale)
            return nll - lp, grad - glp

        b = np.asarray(bounds, dtype=float)
        x0 = np.clip(np.asarray(initial_theta, dtype=float), b[:, 0], b[:, 1])
        theta, fmin, _ = fmin_l_bfgs_b(f, x0, bounds=b, maxiter=self.maxiter)
        return theta, fmin


class MaxLikelihoodFit:
    """sklearn's ``optimizer=`` callable: its own maximum-likelihood fit
    (L-BFGS-B from the initial theta), stopped once an iteration changes the
    negative log marginal likelihood by less than ``ftol`` relatively.

    sklearn stops at 2.2e-9. With 200 observations a fit then takes about 30
    evaluations of the likelihood, the last ones moving it by less than 1e-4
    (of ~180): 1e-6 ends there and saves about a quarter of the fit.
    """

    def __init__(self, ftol=1e-6):
        self.ftol = float(ftol)

    def __call__(self, obj_func, initial_theta, bounds):
        """(theta, value): the fitted log-hyperparameters and their negative log marginal likelihood."""
        res = minimize(obj_func, initial_theta, method="L-BFGS-B", jac=True, bounds=bounds,
                       options={"ftol": self.ftol})
        return res.x, res.fun


class MapGaussianProcess(GaussianProcessRegressor):
    """skopt's GP regressor, fitted by MAP, optionally from ``theta0``.

    After ``fit``, ``theta_map_`` holds the fitted log-hyperparameters
    (noise included, which skopt zeroes in ``kernel_`` for prediction)."""

    def __init__(self, kernel=None, alpha=1e-10, optimizer="fmin_l_bfgs_b", n_restarts_optimizer=0,
                 normalize_y=False, copy_X_train=True, random_state=None, noise=None, theta0=None):
        super().__init__(kernel=kernel, alpha=alpha, optimizer=optimizer,
                         n_restarts_optimizer=n_restarts_optimizer, normalize_y=normalize_y,
                         copy_X_train=copy_X_train, random_state=random_state, noise=noise)
        self.theta0 = theta0

    def fit(self, X, y):
        """Fit on (X, y), starting from ``theta0`` when it fits the kernel; returns self."""
        if self.theta0 is not None and self.kernel is not None:
            th = np.asarray(self.theta0, dtype=float)
            if th.shape == self.kernel.theta.shape and np.all(np.isfinite(th)):
                b = self.kernel.bounds
                self.kernel = self.kernel.clone_with_theta(np.clip(th, b[:, 0], b[:, 1]))
        super().fit(X, y)
        with np.errstate(divide="ignore"):     # skopt zeroed the noise level in kernel_
            theta = np.array(self.kernel_.theta, dtype=float)
        if self.noise_ is not None:
            theta[-1] = math.log(max(float(self.noise_), 1e-300))   # the WhiteKernel is last
        self.theta_map_ = theta
        return self


def make_map_gp(n_dims, kernel="matern52", seed=None, noise_loc=NOISE_LOC, noise_scale=NOISE_SCALE):
    """The dimension-scaled MAP GP for a d-dimensional space (skopt normalizes
    it to [0, 1]^d). Hyperparameters: d length scales and the noise level, in
    that order; their initial values are the priors' modes. ``noise_loc``:
    BoTorch's -4 suits near noise-free benchmarks; a camera frame's score is
    noisy (docs/benchmarks.md), see the measured choice in optimizer.py."""
    if not float(noise_scale) > 0:
        raise ValueError("noise_scale must be > 0, got %r" % (noise_scale,))
    if kernel not in KERNELS:
        raise ValueError("gp kernel must be one of %s, got %r" % (", ".join(KERNELS), kernel))
    d = int(n_dims)
    loc, scale = length_scale_prior(d)
    ls0 = float(np.clip(math.exp(loc - scale ** 2), *LENGTH_SCALE_BOUNDS))
    noise0 = float(np.clip(math.exp(noise_loc - noise_scale ** 2), *NOISE_BOUNDS))
    if kernel == "rbf":
        k = RBF(length_scale=np.full(d, ls0), length_scale_bounds=[LENGTH_SCALE_BOUNDS] * d)
    else:
        k = Matern(length_scale=np.full(d, ls0), length_scale_bounds=[LENGTH_SCALE_BOUNDS] * d, nu=2.5)
    full = ConstantKernel(1.0, constant_value_bounds="fixed") * k + \
        WhiteKernel(noise_level=noise0, noise_level_bounds=NOISE_BOUNDS)
    locs = np.array([loc] * d + [float(noise_loc)])
    scales = np.array([scale] * d + [float(noise_scale)])
    return MapGaussianProcess(kernel=full, normalize_y=True, noise="gaussian", n_restarts_optimizer=0,
                              optimizer=MapFit(locs, scales), random_state=seed)
