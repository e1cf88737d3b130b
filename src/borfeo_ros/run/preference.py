"""A preference model over the optimized space: which of two faces people choose.

People judge "which looks more afraid?" more steadily than they rate a face
on 1..7 (each rater uses a scale differently and drifts). This is Chu &
Ghahramani's probit preference GP (ICML 2005), the model behind BoTorch's
``PairwiseGP``, in numpy/scipy (the robot's Noetic machine has Python 3.8 and
no PyTorch):

* a latent utility ``f`` over the space's integer vectors, normalized to
  [0, 1] per dimension with the space's bounds, with a GP prior (Matern 5/2 or
  RBF, amplitude 1, so utilities are in units of the prior's spread);
* a rater sees ``f(trial) - f(other)`` plus noise ``N(0, 2 sigma_r^2)``
  (each face's impression ``N(0, sigma_r^2)``, Thurstone's case V) and answers
  "trial" when that exceeds the tie margin ``t``, "other" below ``-t``, and
  "tie" ("about the same") in between. Without ties (``t = 0``) this is
  exactly Chu & Ghahramani's likelihood ``Phi((f_w - f_l) / (sqrt(2) sigma))``.

**Ties.** A tie is an answer of its own (a ternary ordinal probit, Glenn &
David 1960), not half a win each way. It is a proper likelihood, so the model
predicts how often an answer is "about the same" and a simulated rater can be
drawn from it; it stays log-concave in ``f`` (an interval of a log-concave
density), so the Newton iterations below keep a unique optimum; and a tie
says what it means, "these two are within ``t`` of each other", where half a
win each way says only "equal, weakly" and cannot be predicted. The margin is
chosen by the evidence when the answers hold ties (it is 0 when none do).

**Several raters.** Their comparisons pool into one likelihood; with
``per_rater_noise=True`` each rater with at least ``min_rater_comparisons``
answers gets a multiple of the shared noise (chosen by the evidence), so a
careless rater counts for less.

**Fit.** The Laplace approximation: Newton iterations for the MAP utility,
in whitened coordinates ``f = L v`` (``K = L L^T``) where the Hessian
``I + L^T W L`` has eigenvalues >= 1, so its Cholesky factor is stable even
when ``K`` is nearly singular; then the posterior covariance
``L (I + L^T W L)^-1 L^T``. The length scale, the noise and the tie margin
are chosen on small grids by the Laplace evidence (coordinate ascent, warm
started), with the dimension-scaled log-normal prior on the length scale that
the loop's GP uses (gp_prior.py, Hvarfner et al. 2024). Identical poses share
one latent value.

**Choosing.** :meth:`PreferenceGP.incumbent` is the compared pose of highest
posterior mean; :meth:`PreferenceGP.choose_partner` picks the earlier trial
a new one is compared with (the incumbent, or the one maximizing EUBO, the
expected utility of the better of the two, Astudillo et al. 2023);
:meth:`PreferenceGP.next_pose` picks the next pose among candidates by UCB on
the utility, a Thompson draw or EUBO against the incumbent, as the loop's
optimizer does on scores. EUBO is the default for both: on a known utility
over Nikola's 12 dimensions (benchmarks/preference_acquisition.py, 12 seeds)
the incumbent after 60 comparisons had a true utility of 0.68 +- 0.07 with
EUBO/EUBO, 0.50 with Thompson draws, 0.25-0.48 with UCB (kappa 0.5-2), 0.45
with random poses, and 0.52 for the best of 60 random poses known exactly.

No ROS here; numpy and scipy only.
"""

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve, cholesky, solve_triangular
from scipy.special import log_ndtr, ndtr

CHOICES = ("trial", "other", "tie")
KERNELS = ("matern52", "rbf")
PARTNER_METHODS = ("incumbent", "eubo")
NEXT_METHODS = ("ucb", "thompson", "eubo")

# gp_prior.py's dimension-scaled prior on a length scale (inputs in [0, 1]):
# LogNormal(sqrt(2) + log(d) / 2, sqrt(3)); repeated here so this module needs no skopt.
_LS_LOC0, _LS_SCALE = math.sqrt(2.0), math.sqrt(3.0)
# Grids of the hyperparameters chosen by the evidence: length scale / sqrt(d); the probit's
# sigma (utility units; the prior's amplitude is 1); tie margin / (sqrt(2) sigma).
LENGTHSCALE_GRID = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0)
NOISE_GRID = (0.1, 0.2, 0.4, 0.8, 1.6)
TIE_GRID = (0.1, 0.25, 0.5, 1.0, 2.0)
RATER_NOISE_GRID = (0.5, 1.0, 2.0, 4.0)
JITTER = 1e-6
_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


@dataclass(frozen=True)
class Comparison:
    """One answer: which of two poses (indices into the fitted poses) looked more <emotion> to `rater`.

    ``choice`` is "trial" (the first won), "other" (the second won) or "tie"
    ("about the same"), the words of the console's ``POST /api/comparisons``.
    """
    trial: int
    other: int
    choice: str
    rater: str = ""


def in_unit_box(poses, bounds):
    """Poses of a space with these (lo, hi) bounds mapped onto [0, 1] per dimension (a fixed
    dimension onto 0), the scale the preference model's kernels work on."""
    b = np.asarray(bounds, dtype=float)
    return (np.asarray(poses, dtype=float) - b[:, 0]) / np.maximum(b[:, 1] - b[:, 0], 1.0)


def as_comparison(item, index=None):
    """A Comparison from a Comparison, a mapping with trial/other/choice[/rater] or a tuple in that order."""
    where = "comparison" if index is None else "comparison %d" % index
    if isinstance(item, Comparison):
        c = item
    elif isinstance(item, dict):
        missing = [k for k in ("trial", "other", "choice") if k not in item]
        if missing:
            raise ValueError("%s: missing %s (it needs trial, other, choice and optionally rater)"
                             % (where, ", ".join(missing)))
        c = Comparison(item["trial"], item["other"], item["choice"], item.get("rater", ""))
    elif isinstance(item, (tuple, list)) and len(item) in (3, 4):
        c = Comparison(*item)
    else:
        raise ValueError("%s: expected a Comparison, a mapping or a (trial, other, choice[, rater]) tuple, got %r"
                         % (where, item))
    if not isinstance(c.choice, str) or c.choice not in CHOICES:
        raise ValueError("%s: choice must be one of %s, got %r" % (where, ", ".join(CHOICES), c.choice))
    return c


def _ordinal_terms(d, lo, hi, s):
    """Log likelihood, first and minus second derivative in d of P(lo < d + N(0, s^2) < hi), per answer.

    ``lo``/``hi`` may be -inf/inf. All in log space, so a far-off difference
    neither underflows nor divides by zero.
    """
    za = (lo - d) / s
    zb = (hi - d) / s
    logp = np.empty_like(d)
    up = np.isinf(hi)               # P = Phi(-za): "trial" wins
    down = np.isinf(lo)             # P = Phi(zb): "other" wins
    mid = ~(up | down)
    logp[up] = log_ndtr(-za[up])
    logp[down] = log_ndtr(zb[down])
    if np.any(mid):
        a, b = za[mid], zb[mid]
        right = a > 0               # both in the upper tail: use the mirrored difference
        big = np.where(right, log_ndtr(-a), log_ndtr(b))
        small = np.where(right, log_ndtr(-b), log_ndtr(a))
        logp[mid] = big + np.log(-np.expm1(np.minimum(small - big, -1e-300)))
    with np.errstate(over="ignore", invalid="ignore"):
        ra = np.where(np.isinf(za), 0.0, np.exp(-0.5 * za * za - _LOG_SQRT_2PI - logp))  # phi(za) / p
        rb = np.where(np.isinf(zb), 0.0, np.exp(-0.5 * zb * zb - _LOG_SQRT_2PI - logp))  # phi(zb) / p
        za_ra = np.where(np.isinf(za), 0.0, za * ra)
        zb_rb = np.where(np.isinf(zb), 0.0, zb * rb)
    g = (ra - rb) / s
    h = (za_ra - zb_rb) / (s * s) - g * g          # d^2 log p / dd^2 <= 0 (log-concave)
    return logp, g, np.maximum(-h, 0.0)


def _kernel(x1, x2, lengthscale, kind):
    """The GP's prior covariance (amplitude 1) between rows of x1 and x2 (normalized inputs)."""
    sq = (np.sum(x1 * x1, 1)[:, None] + np.sum(x2 * x2, 1)[None, :] - 2.0 * x1 @ x2.T)
    r = np.sqrt(np.maximum(sq, 0.0)) / lengthscale
    if kind == "rbf":
        return np.exp(-0.5 * r * r)
    s5 = math.sqrt(5.0) * r
    return (1.0 + s5 + s5 * s5 / 3.0) * np.exp(-s5)


@dataclass
class _Laplace:
    """One Laplace fit: whitened MAP ``v``, the Cholesky factors of K and of the Hessian, the evidence."""
    L: np.ndarray
    v: np.ndarray
    cA: np.ndarray
    log_evidence: float
    iterations: int


class PreferenceGP:
    """Chu & Ghahramani's probit preference GP with ties and several raters, fitted by Laplace.

    `space` is a ParameterSpace (its bounds and dimension names) or a list of
    (low, high) bounds. ``lengthscale`` (normalized inputs), ``noise`` (the
    probit's sigma, utility units) and ``tie_margin`` (utility units) are
    chosen by the evidence when None, fixed otherwise.
    """

    def __init__(self, space, kernel="matern52", lengthscale=None, noise=None, tie_margin=None,
                 per_rater_noise=False, min_rater_comparisons=10, max_newton=60):
        bounds = getattr(space, "bounds", space)
        try:
            b = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("space must be a ParameterSpace or a list of (low, high) bounds, got %r" % (space,))
        if b.ndim != 2 or b.shape[1] != 2 or len(b) < 1 or not np.all(np.isfinite(b)) or np.any(b[:, 1] < b[:, 0]):
            raise ValueError("bounds must be (low, high) pairs with low <= high, got %r" % (bounds,))
        if kernel not in KERNELS:
            raise ValueError("kernel must be one of %s, got %r" % (", ".join(KERNELS), kernel))
        for name, value in (("lengthscale", lengthscale), ("noise", noise)):
            if value is not None and not (math.isfinite(float(value)) and float(value) > 0):
                raise ValueError("%s must be > 0, got %r" % (name, value))
        if tie_margin is not None and not (math.isfinite(float(tie_margin)) and float(tie_margin) >= 0):
            raise ValueError("tie_margin must be >= 0, got %r" % (tie_margin,))
        self.bounds = b
        dims = getattr(space, "dimensions", None)
        self.dim_names = [d.name for d in dims] if dims else ["dimension %d" % (i + 1) for i in range(len(b))]
        self.kernel = kernel
        self.fixed = dict(lengthscale=lengthscale, noise=noise, tie_margin=tie_margin)
        self.per_rater_noise = bool(per_rater_noise)
        self.min_rater_comparisons = int(min_rater_comparisons)
        self.max_newton = int(max_newton)
        self._fit = None

    @property
    def n_dims(self):
        """How many dimensions a pose has."""
        return len(self.bounds)

    # ---- inputs -----------------------------------------------------------------------
    def check_pose(self, pose, what="pose"):
        """The pose as a float vector, or a ValueError naming what is wrong (length, integer, bounds)."""
        try:
            p = np.asarray(pose, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ValueError("%s: %r is not a vector of numbers" % (what, pose))
        if len(p) != self.n_dims:
            raise ValueError("%s has %d values, the space has %d dimensions" % (what, len(p), self.n_dims))
        for name, v, (lo, hi) in zip(self.dim_names, p, self.bounds):
            if not math.isfinite(v) or v != round(v):
                raise ValueError("%s: %s = %r is not an integer" % (what, name, v))
            if not lo <= v <= hi:
                raise ValueError("%s is outside the space: %s = %d, its range is %d..%d"
                                 % (what, name, v, lo, hi))
        return p

    def _normalized(self, poses, what="pose"):
        rows = [self.check_pose(p, "%s %d" % (what, i)) for i, p in enumerate(poses)]
        if not rows:
            return np.zeros((0, self.n_dims))
        return in_unit_box(rows, self.bounds)

    def _check_comparisons(self, comparisons, n_poses):
        out = []
        for k, item in enumerate(comparisons):
            c = as_comparison(item, k)
            for role in ("trial", "other"):
                i = getattr(c, role)
                if isinstance(i, bool) or not isinstance(i, (int, np.integer)):
                    raise ValueError("comparison %d: %s must be an index into the %d poses, got %r"
                                     % (k, role, n_poses, i))
                if not 0 <= i < n_poses:
                    raise ValueError("comparison %d: %s %d is not a known pose (there are %d: 0..%d)"
                                     % (k, role, i, n_poses, n_poses - 1))
            if c.trial == c.other:
                raise ValueError("comparison %d compares pose %d with itself" % (k, c.trial))
            out.append(Comparison(int(c.trial), int(c.other), c.choice, str(c.rater)))
        return out

    # ---- fitting ----------------------------------------------------------------------
    def fit(self, poses, comparisons):
        """Fit to `comparisons` (Comparisons, mappings or tuples whose trial/other index `poses`); returns self.

        With ``poses=None`` the comparisons' trial and other are the pose
        vectors themselves.
        """
        t0 = time.perf_counter()
        comparisons = list(comparisons)
        if poses is None:
            poses, index = [], {}
            fixed = []
            for k, item in enumerate(comparisons):
                c = as_comparison(item, k)
                ij = []
                for role in ("trial", "other"):
                    key = tuple(self.check_pose(getattr(c, role), "comparison %d's %s" % (k, role)))
                    if key not in index:
                        index[key] = len(poses)
                        poses.append(key)
                    ij.append(index[key])
                fixed.append(Comparison(ij[0], ij[1], c.choice, c.rater))
            comparisons = fixed
        x = self._normalized(list(poses))
        comps = self._check_comparisons(comparisons, len(x))
        # identical poses share one latent value
        unique, latent = np.unique(np.round(x, 12), axis=0, return_inverse=True)
        latent = np.asarray(latent).reshape(-1)
        i = latent[[c.trial for c in comps]].astype(int)
        j = latent[[c.other for c in comps]].astype(int)
        keep = i != j           # a pose against its own copy says nothing about f
        choice = np.array([c.choice for c in comps], dtype=object)
        raters = [c.rater for c in comps]
        self.poses_ = np.array([np.asarray(p, dtype=float) for p in poses]).reshape(len(x), self.n_dims)
        self.comparisons_ = comps
        self._x, self._latent = unique, latent
        self._i, self._j, self._choice = i[keep], j[keep], choice[keep]
        self._raters = [r for r, k in zip(raters, keep) if k]
        self.raters_ = sorted(set(raters))
        self.has_ties_ = bool(np.any(self._choice == "tie"))
        self._search()
        self.fit_seconds_ = time.perf_counter() - t0
        return self

    def _ls_log_prior(self, ls):
        loc = _LS_LOC0 + 0.5 * math.log(self.n_dims)
        z = (math.log(ls) - loc) / _LS_SCALE
        return -0.5 * z * z - math.log(ls)

    def _laplace(self, L, s, t, v0):
        """Newton's iterations for the MAP of log p(answers | L v) - v.v / 2, then the evidence."""
        m, n = len(self._i), L.shape[0]
        M = L[self._i] - L[self._j]                     # d = M v
        lo = np.where(self._choice == "trial", t, np.where(self._choice == "tie", -t, -np.inf))
        hi = np.where(self._choice == "other", -t, np.where(self._choice == "tie", t, np.inf))
        v = np.zeros(n) if v0 is None or len(v0) != n else v0.copy()

        def psi(v):
            return float(np.sum(_ordinal_terms(M @ v, lo, hi, s)[0]) - 0.5 * v @ v)

        value = psi(v)
        iterations = 0
        for iterations in range(1, self.max_newton + 1):  # noqa: B007 (reported after the loop)
            logp, g, w = _ordinal_terms(M @ v, lo, hi, s)
            grad = M.T @ g - v
            A = np.eye(n) + (M.T * w) @ M if m else np.eye(n)
            cA = cholesky(A, lower=True)
            step = cho_solve((cA, True), grad)
            decrement = float(grad @ step)
            if decrement < 1e-12:
                break
            a = 1.0
            while True:
                new = psi(v + a * step)
                if new >= value - 1e-12 or a < 1e-8:
                    break
                a *= 0.5
            v, value = v + a * step, new
            if decrement < 1e-9:
                break
        _, _, w = _ordinal_terms(M @ v, lo, hi, s)
        A = np.eye(n) + (M.T * w) @ M if m else np.eye(n)
        cA = cholesky(A, lower=True)
        log_evidence = value - float(np.sum(np.log(np.diag(cA))))
        return _Laplace(L, v, cA, log_evidence, iterations)

    def _factor(self, ls):
        K = _kernel(self._x, self._x, ls, self.kernel)
        K[np.diag_indices_from(K)] += JITTER
        return cholesky(K, lower=True)

    def _scales(self, noise, rater_scale):
        """Per answer, the sd of the noise on the utility difference: sqrt(2) sigma (times the rater's factor)."""
        f = np.array([rater_scale.get(r, 1.0) for r in self._raters], dtype=float)
        return math.sqrt(2.0) * noise * f

    def _search(self):
        """Choose the free hyperparameters by the evidence (coordinate ascent over the grids), then fit."""
        sq = math.sqrt(self.n_dims)
        grids = {
            "lengthscale": [self.fixed["lengthscale"]] if self.fixed["lengthscale"] else
            [sq * g for g in LENGTHSCALE_GRID],
            "noise": [self.fixed["noise"]] if self.fixed["noise"] else list(NOISE_GRID),
            # tie margin as a multiple of sqrt(2) sigma while searching
            "tie": [None] if self.fixed["tie_margin"] is not None else
            (list(TIE_GRID) if self.has_ties_ else [0.0]),
        }
        if self.fixed["tie_margin"] == 0 and self.has_ties_:
            raise ValueError("the answers hold ties, so tie_margin must be > 0 (or None to choose it)")
        if len(self._i) == 0:       # nothing to choose from: the prior, at the grids' middles
            grids = {k: [g[len(g) // 2]] for k, g in grids.items()}
        rater_scale = {}
        cache, factors = {}, {}
        best = {"v": None}

        def score(ls, noise, tie, rater_scale):
            key = (ls, noise, tie, tuple(sorted(rater_scale.items())))
            if key not in cache:
                if ls not in factors:
                    factors[ls] = self._factor(ls)
                s = self._scales(noise, rater_scale)
                t = self.fixed["tie_margin"] if tie is None else tie * math.sqrt(2.0) * noise
                fit = self._laplace(factors[ls], s, t, best["v"])
                cache[key] = (fit.log_evidence + self._ls_log_prior(ls), fit, t)
                best["v"] = fit.v
            return cache[key]

        current = {k: g[len(g) // 2] for k, g in grids.items()}
        for _ in range(3):
            before = dict(current)
            for name in ("lengthscale", "noise", "tie"):
                if len(grids[name]) > 1:
                    trial = [dict(current, **{name: g}) for g in grids[name]]
                    vals = [score(c["lengthscale"], c["noise"], c["tie"], rater_scale)[0] for c in trial]
                    current = trial[int(np.argmax(vals))]
            if current == before:
                break
        if self.per_rater_noise and len(self._i):
            counts = {r: self._raters.count(r) for r in set(self._raters)}
            for r in sorted(counts):
                if counts[r] < self.min_rater_comparisons:
                    continue
                vals = []
                for g in RATER_NOISE_GRID:
                    scale = dict(rater_scale, **{r: g})
                    vals.append(score(current["lengthscale"], current["noise"], current["tie"], scale)[0])
                rater_scale[r] = RATER_NOISE_GRID[int(np.argmax(vals))]
        objective, fit, t = score(current["lengthscale"], current["noise"], current["tie"], rater_scale)
        self._fit = fit
        self.lengthscale_ = current["lengthscale"]
        self.noise_ = current["noise"]
        self.tie_margin_ = float(t)
        self.rater_noise_ = {r: self.noise_ * rater_scale.get(r, 1.0) for r in self.raters_}
        self.log_evidence_ = fit.log_evidence
        self.newton_iterations_ = fit.iterations
        self.n_evaluations_ = len(cache)

    # ---- the posterior ------------------------------------------------------------------
    def _require_fit(self):
        if self._fit is None:
            raise RuntimeError("the preference model is not fitted yet (call fit)")

    def _whitened(self, poses):
        """(L^-1 k*, cA^-1 L^-1 k*) and the normalized poses."""
        self._require_fit()
        x = self._normalized(list(np.atleast_2d(np.asarray(poses, dtype=float))))
        k = _kernel(self._x, x, self.lengthscale_, self.kernel)
        u = solve_triangular(self._fit.L, k, lower=True)
        c = solve_triangular(self._fit.cA, u, lower=True)
        return u, c, x

    def predict(self, poses, return_cov=False):
        """Posterior mean and std (or covariance, with return_cov) of the utility at each pose."""
        u, c, x = self._whitened(poses)
        mean = u.T @ self._fit.v
        if return_cov:
            cov = _kernel(x, x, self.lengthscale_, self.kernel) - u.T @ u + c.T @ c
            return mean, 0.5 * (cov + cov.T)
        var = 1.0 - np.sum(u * u, 0) + np.sum(c * c, 0)
        return mean, np.sqrt(np.maximum(var, 0.0))

    @property
    def utility_(self):
        """The posterior mean utility of each fitted pose (in the order given to fit)."""
        self._require_fit()
        return self.predict(self.poses_)[0] if len(self.poses_) else np.zeros(0)

    def _pair(self, a, b):
        mean, cov = self.predict([a, b], return_cov=True)
        return mean[0] - mean[1], max(cov[0, 0] + cov[1, 1] - 2.0 * cov[0, 1], 0.0)

    def _rater_sigma(self, rater):
        self._require_fit()
        return self.rater_noise_.get(rater, self.noise_) if rater is not None else self.noise_

    def answer_probs(self, a, b, rater=None):
        """(P(a chosen), P(tie), P(b chosen)) for a rater (the shared noise when None or unknown).

        The probit integrated over the Laplace posterior of f(a) - f(b), which is exact for a Gaussian.
        """
        mu, var = self._pair(a, b)
        scale = math.sqrt(2.0 * self._rater_sigma(rater) ** 2 + var)
        t = self.tie_margin_
        pa = float(ndtr((mu - t) / scale))
        pb = float(ndtr((-mu - t) / scale))
        return pa, max(0.0, 1.0 - pa - pb), pb

    def prob_beats(self, a, b, rater=None):
        """P(a rater chooses pose a over pose b), ties left out (see answer_probs)."""
        return self.answer_probs(a, b, rater)[0]

    def prob_better(self, a, b):
        """P(f(a) > f(b)) under the posterior: which is better, without a rater's noise."""
        mu, var = self._pair(a, b)
        if var <= 0:
            return 0.5 if mu == 0 else float(mu > 0)
        return float(ndtr(mu / math.sqrt(var)))

    # ---- choosing -----------------------------------------------------------------------
    def incumbent(self):
        """Index (into the fitted poses) of the compared pose with the highest posterior mean."""
        self._require_fit()
        compared = sorted({c.trial for c in self.comparisons_} | {c.other for c in self.comparisons_})
        if not compared:
            raise ValueError("no comparison yet, so there is no incumbent")
        u = self.utility_
        return max(compared, key=lambda k: (u[k], -k))

    def eubo(self, a, candidates):
        """E[max(f(a), f(c))] for each candidate c: the expected utility of the better of the pair (Clark 1961)."""
        cand = list(np.atleast_2d(np.asarray(candidates, dtype=float)))
        mean, cov = self.predict([a] + cand, return_cov=True)
        mu_a, mu_c = mean[0], mean[1:]
        theta = np.sqrt(np.maximum(cov[0, 0] + np.diag(cov)[1:] - 2.0 * cov[0, 1:], 1e-18))
        alpha = (mu_a - mu_c) / theta
        pdf = np.exp(-0.5 * alpha * alpha) / math.sqrt(2.0 * math.pi)
        return mu_a * ndtr(alpha) + mu_c * ndtr(-alpha) + theta * pdf

    def choose_partner(self, new_pose, method="eubo", among=None):
        """Index of the fitted pose a new pose should be compared with.

        "incumbent": the best so far (falls back to EUBO before any comparison);
        "eubo": the pose maximizing the expected utility of the better of the
        two. `among`: indices of the fitted poses to choose from (default all);
        poses identical to `new_pose` are left out.
        """
        if method not in PARTNER_METHODS:
            raise ValueError("method must be one of %s, got %r" % (", ".join(PARTNER_METHODS), method))
        self._require_fit()
        p = self.check_pose(new_pose, "the new pose")
        among = list(range(len(self.poses_))) if among is None else [int(k) for k in among]
        for k in among:
            if not 0 <= k < len(self.poses_):
                raise ValueError("among: %d is not a known pose (there are %d)" % (k, len(self.poses_)))
        among = [k for k in among if not np.array_equal(self.poses_[k], p)]
        if not among:
            raise ValueError("no other pose to compare the new pose with")
        if method == "incumbent" and self.comparisons_:
            best = self.incumbent()
            if best in among:
                return best
        values = self.eubo(p, self.poses_[among])
        return among[int(np.argmax(values))]

    def next_pose(self, candidates, method="eubo", kappa=2.0, rng=None):
        """Index of the candidate pose to try next: max of mu + kappa sd ("ucb"), of a joint
        posterior draw ("thompson"), or of EUBO against the incumbent ("eubo")."""
        if method not in NEXT_METHODS:
            raise ValueError("method must be one of %s, got %r" % (", ".join(NEXT_METHODS), method))
        cand = np.atleast_2d(np.asarray(candidates, dtype=float))
        if len(cand) == 0:
            raise ValueError("no candidate poses")
        if method == "ucb":
            mean, sd = self.predict(cand)
            return int(np.argmax(mean + float(kappa) * sd))
        if method == "thompson":
            rng = np.random.default_rng(rng)
            mean, cov = self.predict(cand, return_cov=True)
            w, V = np.linalg.eigh(cov)
            draw = mean + V @ (np.sqrt(np.maximum(w, 0.0)) * rng.standard_normal(len(mean)))
            return int(np.argmax(draw))
        if not self.comparisons_:
            mean, sd = self.predict(cand)
            return int(np.argmax(sd))
        return int(np.argmax(self.eubo(self.poses_[self.incumbent()], cand)))

    def summary(self):
        """The fitted hyperparameters and sizes, for a log or report."""
        self._require_fit()
        return dict(kernel=self.kernel, lengthscale=float(self.lengthscale_), noise=float(self.noise_),
                    tie_margin=float(self.tie_margin_), rater_noise={r: float(v) for r, v in self.rater_noise_.items()},
                    log_evidence=float(self.log_evidence_), n_poses=int(len(self.poses_)),
                    n_comparisons=int(len(self.comparisons_)), fit_seconds=float(self.fit_seconds_))


def candidate_poses(space, rng=None, n_random=400, around=(), n_local=400, width=0.05, exclude=()):
    """Integer poses for :meth:`PreferenceGP.next_pose` to choose among, as an (n, d) array.

    ``n_random`` uniform over the space's box, and ``n_local`` Gaussian steps
    (sd ``width`` of each dimension's span) about the poses in ``around``
    (e.g. the incumbent), rounded and clipped to the bounds; with a
    ParameterSpace, repaired (its antagonist and limit rules), as the loop's
    optimizer does, so each candidate is a pose the face can take. Duplicates and
    the poses in ``exclude`` (those already tried) are left out.
    """
    rng = np.random.default_rng(rng)
    b = np.asarray(getattr(space, "bounds", space), dtype=float)
    lo, hi = b[:, 0].astype(int), b[:, 1].astype(int)
    rows = [rng.integers(lo, hi + 1, size=(int(n_random), len(b)))]
    around = [np.asarray(a, dtype=float) for a in around]
    if around and n_local > 0:
        centres = np.array(around)[rng.integers(0, len(around), int(n_local))]
        steps = rng.standard_normal(centres.shape) * width * np.maximum(hi - lo, 1)
        rows.append(np.clip(np.rint(centres + steps), lo, hi).astype(int))
    repair = getattr(space, "repaired", None)
    seen = {tuple(int(v) for v in p) for p in exclude}
    out = []
    for p in np.concatenate(rows):
        p = tuple(int(v) for v in (repair(list(p)) if repair else p))
        if p not in seen:
            seen.add(p)
            out.append(p)
    return np.array(out, dtype=int).reshape(len(out), len(b))


def simulate_answers(utility, pairs, noise=0.3, tie_margin=0.0, raters=("",), rng=None):
    """Answers of simulated raters whose latent judgment is `utility` (one value per pose).

    Each pair (trial, other) is answered by the next rater in turn, with the
    model's own likelihood: "tie" when |u_trial - u_other + noise| <= tie_margin.
    `noise` is sigma (a number, or a dict rater -> sigma). For tests and benchmarks.
    """
    rng = np.random.default_rng(rng)
    u = np.asarray(utility, dtype=float)
    out = []
    for k, (a, b) in enumerate(pairs):
        r = raters[k % len(raters)]
        sigma = noise.get(r, 0.0) if isinstance(noise, dict) else float(noise)
        d = u[a] - u[b] + math.sqrt(2.0) * sigma * rng.standard_normal()
        choice = "trial" if d > tie_margin else ("other" if d < -tie_margin else "tie")
        out.append(Comparison(int(a), int(b), choice, r))
    return out


__all__ = ["CHOICES", "Comparison", "PreferenceGP", "as_comparison", "candidate_poses", "simulate_answers"]
