"""The acquisitions the benchmarks' own search ranks (searched.SearchedAcquisition._search), for
a minimized objective, each with its gradient in the model's input space:
log expected improvement (LogEI, Ament et al., NeurIPS 2023) and the lower
confidence bound (GP-UCB on the negated objective, as skopt's LCB).

EI = sigma * h(z), h(z) = phi(z) + z * Phi(z), z = (y_best - xi - mu) / sigma.
Computed directly, h(z) underflows to exactly 0 for z below about -38 and
loses all precision well before that, so a search over random candidates
sees a flat zero with a zero gradient wherever the model is confident the
point is worse. log h(z) stays finite and smooth there: for z <= -1 it is
written with the scaled complementary error function (erfcx), as in the
paper's eq. 9, and for very negative z by its asymptote.
"""

import numpy as np
from scipy.special import erfcx, log_ndtr, ndtr

_C1 = 0.5 * np.log(2 * np.pi)
_C2 = 0.5 * np.log(np.pi / 2)
_ASYMPTOTE = -1.0 / np.sqrt(np.finfo(float).eps)   # below it 1 - exp(...) is 1 in float64


def _log1mexp(x):
    """log(1 - exp(x)) for x < 0, accurate at both ends."""
    x = np.asarray(x, dtype=float)
    return np.where(x > -np.log(2.0), np.log(-np.expm1(np.minimum(x, -1e-300))),
                    np.log1p(-np.exp(np.minimum(x, 0.0))))


def log_h(z):
    """log(phi(z) + z * Phi(z)), elementwise, finite for every finite z."""
    z = np.asarray(z, dtype=float)
    out = np.empty_like(z)
    direct = z > -1.0
    zd = z[direct]
    out[direct] = np.log(np.exp(-0.5 * zd ** 2 - _C1) + zd * ndtr(zd))
    mid = ~direct & (z > _ASYMPTOTE)
    zm = z[mid]
    out[mid] = -0.5 * zm ** 2 - _C1 + _log1mexp(np.log(erfcx(-zm / np.sqrt(2)) * np.abs(zm)) + _C2)
    far = ~direct & ~mid
    out[far] = -0.5 * z[far] ** 2 - _C1 - 2.0 * np.log(np.abs(z[far]))
    return out


def dlog_h(z):
    """d/dz log h(z) = Phi(z) / h(z) (h' = Phi), through logs so that it stays
    finite where both underflow; below z = -100 the two logs are too large
    to subtract, and the asymptote's derivative, -z - 2/z, is used."""
    z = np.asarray(z, dtype=float)
    near = np.maximum(z, -100.0)
    return np.where(z >= -100.0, np.exp(log_ndtr(near) - log_h(near)), -z - 2.0 / np.minimum(z, -100.0))


def log_ei(mu, std, y_best, xi=0.0):
    """LogEI of a minimized objective at points with posterior mean mu and sd std."""
    std = np.maximum(np.asarray(std, dtype=float), 1e-12)
    z = (y_best - xi - np.asarray(mu, dtype=float)) / std
    return log_h(z) + np.log(std)


def _predict_with_grad(x, model):
    mu, std, mu_grad, std_grad = model.predict(np.atleast_2d(x), return_std=True,
                                               return_mean_grad=True, return_std_grad=True)
    return float(np.ravel(mu)[0]), max(float(np.ravel(std)[0]), 1e-12), np.ravel(mu_grad), np.ravel(std_grad)


def lcb(mu, std, kappa):
    """The lower confidence bound mu - kappa * std of a minimized objective, elementwise."""
    return np.asarray(mu, dtype=float) - kappa * np.asarray(std, dtype=float)


def lcb_and_grad(x, model, kappa):
    """The LCB at one point x and its gradient, the form L-BFGS-B minimizes."""
    mu, std, mu_grad, std_grad = _predict_with_grad(x, model)
    return mu - kappa * std, mu_grad - kappa * std_grad


def neg_log_ei_and_grad(x, model, y_best, xi=0.0):
    """-LogEI at one point x (the model's transformed space) and its gradient,
    the form L-BFGS-B minimizes. model: a skopt GaussianProcessRegressor."""
    mu, std, mu_grad, std_grad = _predict_with_grad(x, model)
    z = (y_best - xi - mu) / std
    z_grad = (-mu_grad - z * std_grad) / std
    value = float(log_h(np.array([z]))[0]) + np.log(std)
    grad = float(dlog_h(np.array([z]))[0]) * z_grad + std_grad / std
    return -value, -grad
