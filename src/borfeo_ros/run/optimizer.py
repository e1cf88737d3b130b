"""GP-UCB over a parameter space, with scikit-optimize's ask/tell.

skopt minimizes, so the objective is told negated. The acquisition is LCB
on the negated objective, i.e. UCB on the objective: mu + kappa * sigma.
Points are the integers actually commanded (after the space's antagonist
and limit repair), so the model learns from what the face really did.
As options, some exploring proposals are Thompson samples of the same GP
instead (thompson_from, ExpressionOptimizer._thompson; a run draws one in
three, RunConfig's thompson_every), the acquisition
is log expected improvement (acq_func LogEI), searched by this module
(_search) as Optuna's GP sampler searches its own, and a pose that hid the
face is kept out of by a visibility model instead of told as the worst
value (hidden_face, face_visibility.py).
"""

import warnings

import numpy as np
from skopt import Optimizer
from skopt.learning.gaussian_process.kernels import WhiteKernel
from skopt.space import Integer

from .config import ACQ_SEARCHES, GP_PRIORS
from .gp_prior import MaxLikelihoodFit, make_map_gp
from .acquisition import lcb, lcb_and_grad, log_ei, neg_log_ei_and_grad
from .face_visibility import VISIBLE_AT_LEAST, FaceVisibility, length_scales
from .objective_warp import ObjectiveWarp

INITIAL_POINT_GENERATORS = ("random", "sobol", "halton", "hammersly", "lhs", "grid")
# LCB on the negated objective = GP-UCB (the paper's); LogEI is searched by
# this module (_search), skopt's EI by skopt, LCB by either (acq_search).
ACQ_FUNCS = ("LCB", "EI", "LogEI")
HIDDEN_FACE_RULES = ("worst", "model")


class KappaSchedule:
    """GP-UCB's kappa by the number of observations: `kappa` up to `decay_from`,
    then linearly down to `final` at `decay_to`, and `final` after it.

    Early, a wide kappa explores; late, the variance it rewards is highest in
    the box's corners, where a long run would otherwise spend its last trials.
    Keyed on observations, not on the budget, so a resumed or extended run
    proposes with the kappa it would have had. `final` None: constant kappa.

    `exploit`, from `exploit_from` observations on (0: never): every other
    proposal takes this smaller kappa, the ones between keep the schedule's.
    One step refines the best region, the next still explores, so a run
    neither stalls late nor stops looking for another basin
    (docs/benchmarks.md, "fifth pass").
    """

    def __init__(self, kappa, final=None, decay_from=0, decay_to=0, exploit=None, exploit_from=0):
        self.kappa = float(kappa)
        self.final = self.kappa if final is None else float(final)
        self.decay_from, self.decay_to = int(decay_from), int(decay_to)
        self.exploit_from = int(exploit_from)
        self.exploit = None if exploit is None or not self.exploit_from else float(exploit)
        if self.kappa < 0 or self.final < 0 or (self.exploit or 0) < 0:
            raise ValueError("kappa, kappa_final and kappa_exploit must be >= 0, got %r, %r and %r"
                             % (kappa, final, exploit))
        if self.exploit_from < 0:
            raise ValueError("kappa_exploit_from must be >= 0, got %r" % (exploit_from,))
        if self.final != self.kappa and not 0 <= self.decay_from < self.decay_to:
            raise ValueError("a kappa schedule needs 0 <= kappa_decay_from < kappa_decay_to, got %r and %r"
                             % (decay_from, decay_to))

    def exploiting(self, n_observations):
        """True when the proposal after this many observations is an exploiting one."""
        return (self.exploit is not None and n_observations > self.exploit_from
                and (n_observations - self.exploit_from) % 2 == 0)

    def at(self, n_observations):
        if self.exploiting(n_observations):
            return self.exploit
        if self.final == self.kappa or n_observations <= self.decay_from:
            return self.kappa
        if n_observations >= self.decay_to:
            return self.final
        f = (n_observations - self.decay_from) / float(self.decay_to - self.decay_from)
        return self.kappa + f * (self.final - self.kappa)


class ExpressionOptimizer:
    def __init__(self, space, n_initial=10, kappa=1.96, initial_point_generator="lhs",
                 seed=0, n_seeds=0, acq_optimizer="auto", n_restarts_optimizer=2, gp_restarts=0,
                 gp_prior="none", gp_kernel="matern52", acq_func="LCB", xi=0.01,
                 gp_noise_loc=-4.0, local_starts=0, gp_prior_until=0, gp_warm_start=False,
                 kappa_final=None, kappa_decay_from=0, kappa_decay_to=0, gp_fit_ftol=1e-6,
                 objective_warp="none", objective_range=(0.0, 1.0), gp_refit_from=100, gp_refit_growth=0.05,
                 kappa_exploit=None, kappa_exploit_from=0, thompson_from=0, thompson_every=1,
                 thompson_candidates=1000, thompson_local=500, thompson_top=5, thompson_redraw=3,
                 thompson_scale=1.0, acq_points=2000, acq_bound_points=2000,
                 acq_search="skopt", hidden_face="worst"):
        if initial_point_generator not in INITIAL_POINT_GENERATORS:
            raise ValueError("initial_point_generator must be one of %s"
                             % ", ".join(INITIAL_POINT_GENERATORS))
        gp_prior = "none" if gp_prior in (None, "") else str(gp_prior)
        if gp_prior not in GP_PRIORS:
            raise ValueError("gp_prior must be one of %s, got %r" % (", ".join(GP_PRIORS), gp_prior))
        self.gp_prior = gp_prior
        if acq_func not in ACQ_FUNCS:
            raise ValueError("acq_func must be one of %s, got %r" % (", ".join(ACQ_FUNCS), acq_func))
        acq_kwargs = {"kappa": float(kappa)} if acq_func == "LCB" else {"xi": float(xi)}
        self.acq_func, self.xi = acq_func, float(xi)
        if acq_search not in ACQ_SEARCHES:
            raise ValueError("acq_search must be one of %s, got %r" % (", ".join(ACQ_SEARCHES), acq_search))
        self.acq_search = acq_search
        # LogEI's search: this many more candidates with each coordinate on one of its bounds
        # with probability 0.5 (random candidates in 12 dimensions almost never are)
        self.acq_bound_points = int(acq_bound_points)
        if self.acq_bound_points < 0:
            raise ValueError("acq_bound_points must be >= 0, got %r" % (acq_bound_points,))
        # The GP is told warp(objective) (objective_warp.py); everything else keeps the objective.
        self.warp = ObjectiveWarp(objective_warp, *objective_range)
        self.kappa_schedule = KappaSchedule(kappa, kappa_final, kappa_decay_from, kappa_decay_to,
                                            kappa_exploit, kappa_exploit_from)
        self.space = space
        # Random candidates of skopt's acquisition search (its L-BFGS starts from
        # the best of them). Another count is another random stream with the same
        # settings: how docs/benchmarks.md ("ninth pass") measures that noise.
        if int(acq_points) < 1:
            raise ValueError("acq_points must be >= 1, got %r" % (acq_points,))
        self.dimensions = [Integer(lo, hi, name=d.name) for d, (lo, hi)
                           in zip(space.dimensions, space.bounds)]
        # Seeds are told first and count against skopt's initial points, so
        # add them to keep n_initial space-filling points after the seeds.
        self.n_initial_points = max(1, int(n_initial) + int(n_seeds))
        if gp_prior == "dim_scaled":
            # MAP fit with length-scale and noise priors (gp_prior.py), one start,
            # warm-started from the previous fit's hyperparameters (see tell).
            estimator = make_map_gp(len(self.dimensions), kernel=gp_kernel, seed=seed,
                                    noise_loc=float(gp_noise_loc))
        else:
            estimator = "GP"
        self._opt = Optimizer(
            self.dimensions, base_estimator=estimator, acq_func="EI" if acq_func == "LogEI" else acq_func,
            acq_func_kwargs=acq_kwargs, acq_optimizer=acq_optimizer,
            acq_optimizer_kwargs={"n_restarts_optimizer": n_restarts_optimizer, "n_points": int(acq_points)},
            n_initial_points=self.n_initial_points,
            initial_point_generator=initial_point_generator, random_state=seed)
        # One start for the GP's kernel fit instead of skopt's three: at 100
        # observations tell() drops from ~0.5 s to ~0.15 s, with no measurable
        # loss on the sample-efficiency benchmark (docs/benchmarks.md). skopt
        # clones this estimator at every fit, so the setting holds throughout.
        self._gp_restarts, self._gp_fit_ftol = int(gp_restarts), gp_fit_ftol
        if gp_prior == "none":
            self._set_ml_fit(self._opt.base_estimator_)
        # The prior steadies a fit to few points; with many, it holds the
        # length scales long and the search stops refining: from this many
        # observations on, skopt's own GP (maximum likelihood) takes over (0: never).
        self.gp_prior_until = int(gp_prior_until)
        if self.gp_prior_until < 0:
            raise ValueError("gp_prior_until must be >= 0, got %r" % (gp_prior_until,))
        self._seed = seed
        self.gp_refit_from, self.gp_refit_growth = int(gp_refit_from), float(gp_refit_growth)
        if self.gp_refit_from < 0 or not self.gp_refit_growth >= 0:
            raise ValueError("gp_refit_from and gp_refit_growth must be >= 0, got %r and %r"
                             % (gp_refit_from, gp_refit_growth))
        self._refit_at = 0          # observations at the last fit of the kernel's hyperparameters
        self._before_hold = None    # (kernel, optimizer) of the fit, while a held kernel stands in
        # Maximum-likelihood fits start from the previous fit's kernel instead of
        # skopt's initial one (one L-BFGS start either way): cheaper with many points.
        self.gp_warm_start = bool(gp_warm_start)
        self.local_starts = int(local_starts)
        if self.local_starts < 0:
            raise ValueError("local_starts must be >= 0, got %r" % (local_starts,))
        # Thompson sampling on the exploring proposals (thompson_from observations
        # on, every thompson_every-th; 0: never), see _thompson.
        self.thompson_from, self.thompson_every = int(thompson_from), int(thompson_every)
        self.thompson_candidates, self.thompson_local = int(thompson_candidates), int(thompson_local)
        self.thompson_top, self.thompson_redraw = int(thompson_top), int(thompson_redraw)
        # < 1: a tempered draw (its spread around the posterior mean scaled down), greedier
        self.thompson_scale = float(thompson_scale)
        if min(self.thompson_from, self.thompson_candidates, self.thompson_local) < 0 or \
                min(self.thompson_every, self.thompson_top, self.thompson_redraw) < 1 or \
                not self.thompson_scale >= 0:
            raise ValueError("thompson_from, thompson_candidates, thompson_local and thompson_scale must be "
                             ">= 0, and thompson_every, thompson_top and thompson_redraw >= 1")
        if self.thompson_from and self.thompson_candidates + self.thompson_local < 1:
            raise ValueError("Thompson sampling needs thompson_candidates + thompson_local >= 1")
        self._rng = np.random.default_rng(seed)
        self._seen = {}          # repaired point -> objective
        self._avoid = set()      # points whose evaluation failed
        self._hidden_pending = []  # face-hiding points awaiting a first real value
        # A pose that hid the face: told as the worst value seen (worst), or, once the
        # model guides, not told and kept out of by a visibility model (face_visibility.py)
        if hidden_face not in HIDDEN_FACE_RULES:
            raise ValueError("hidden_face must be one of %s, got %r" % (", ".join(HIDDEN_FACE_RULES), hidden_face))
        self.hidden_face = hidden_face
        self._hidden = []          # hidden_face model: the untold face-hiding points
        self._visibility = None    # (points seen, FaceVisibility) of the last fit

    @property
    def n_told(self):
        return len(self._opt.yi)

    @property
    def in_initial_phase(self):
        # skopt proposes space-filling points until it has been told this many
        # (its own count is private); every tell adds one observation.
        return len(self._opt.yi) < self.n_initial_points

    def _random_point(self):
        return [int(self._rng.integers(lo, hi + 1)) for lo, hi in self.space.bounds]

    def ask(self, max_tries=200):
        """The next point to evaluate (already repaired), and its phase.

        Late in a run GP-UCB often proposes a point it has already seen (the
        integers and the space's repair map nearby proposals onto it). Instead
        of paying a trial for it, or refitting to ask again, the nearest unseen
        neighbours are tried, in a slowly widening box around the proposal.
        """
        phase = "initial" if self.in_initial_phase else "model"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")   # skopt warns on repeated points
            x = [int(v) for v in self._opt.ask()]
            if self.local_starts and self.model is not None:
                x = self._refine(x)
            if self.model is not None and self._thompson_at(len(self._opt.yi)):
                x = self._thompson()
            elif self.model is not None and self._own_search_at(len(self._opt.yi)):
                x = self._search(len(self._opt.yi))
            if self._hidden and not self._face_visible([x])[0]:
                x = self._search(len(self._opt.yi), visible_only=True)
        point = tuple(self.space.repaired(x))
        if self._unseen(point):
            return list(point), phase
        spans = np.array([hi - lo for lo, hi in self.space.bounds], dtype=float)
        for k in range(max_tries):
            radius = np.maximum(1, np.rint(spans * 0.01 * (1 + k // 10))).astype(int)
            candidate = [int(np.clip(v + self._rng.integers(-r, r + 1), lo, hi))
                         for v, r, (lo, hi) in zip(x, radius, self.space.bounds)]
            point = tuple(self.space.repaired(candidate))
            if self._unseen(point):
                return list(point), phase
        for _ in range(1000):
            point = tuple(self.space.repaired(self._random_point()))
            if self._unseen(point):
                return list(point), "initial"
        raise RuntimeError("the space has no unseen points left")

    def _refine(self, x):
        """Local refinement: the acquisition also searched by L-BFGS from the
        best points seen (skopt starts only from its random candidates); the
        better of skopt's proposal and theirs is kept."""
        from scipy.optimize import fmin_l_bfgs_b
        from skopt.acquisition import gaussian_acquisition_1D
        sk, model = self._opt, self.model
        y_opt = float(np.min(sk.yi))
        args = (model, y_opt, sk.acq_func, sk.acq_func_kwargs)
        best = sk.space.transform([x])[0]
        best_acq = float(np.ravel(gaussian_acquisition_1D(best, *args)[0])[0])
        bounds = np.array(sk.space.transformed_bounds, dtype=float)
        for i in np.argsort(sk.yi)[:self.local_starts]:
            x0 = sk.space.transform([sk.Xi[i]])[0]
            xr, acq, _ = fmin_l_bfgs_b(gaussian_acquisition_1D, x0, args=args, bounds=bounds,
                                       approx_grad=False, maxiter=20)
            if float(np.ravel(acq)[0]) < best_acq:
                best, best_acq = np.clip(xr, bounds[:, 0], bounds[:, 1]), float(np.ravel(acq)[0])
        return [int(v) for v in sk.space.inverse_transform(best.reshape(1, -1))[0]]

    def _thompson_at(self, n):
        """True when the proposal after n observations is drawn by Thompson sampling:
        every thompson_every-th from thompson_from on, counted from the first model
        proposal if that comes later (so thompson_from=1 means from the first one,
        whatever n_initial is), the exploiting steps left to GP-UCB."""
        start = max(self.thompson_from, self.n_initial_points)
        return bool(self.thompson_from and n >= start
                    and not self.kappa_schedule.exploiting(n)
                    and (n - start) % self.thompson_every == 0)

    def _candidates_around_best(self, n):
        """n copies of the thompson_top best points seen, each with 1..thompson_redraw
        of its coordinates drawn anew (uniformly in the box): moves of one to a few
        actuators at once, which random candidates in 12 dimensions almost never are."""
        sk = self._opt
        lo, hi = np.array(self.space.bounds, dtype=int).T
        d = len(lo)
        top = np.argsort(sk.yi)[:self.thompson_top]
        out = np.array(sk.Xi, dtype=int)[self._rng.choice(top, size=n)]
        k = self._rng.integers(1, self.thompson_redraw + 1, size=n)
        redraw = np.argsort(self._rng.random((n, d)), axis=1) < k[:, None]
        fresh = self._rng.integers(lo, hi + 1, size=(n, d))
        return np.where(redraw, fresh, out)

    def _random_and_near_best(self, n):
        """The candidates Thompson sampling and _search share: n uniform points
        in the box, then thompson_local copies of the best points seen
        (_candidates_around_best)."""
        lo, hi = np.array(self.space.bounds, dtype=int).T
        return np.vstack([self._rng.integers(lo, hi + 1, size=(n, len(lo))),
                          self._candidates_around_best(self.thompson_local)])

    def _thompson(self):
        """Thompson sampling: one joint draw of the posterior over
        thompson_candidates random points and thompson_local copies of the best
        points; the draw's best is proposed (ask repairs it).

        GP-UCB's bonus is largest in the box's corners, so its exploring
        proposals put nearly every axis on a bound. A draw is high wherever the
        model finds a better face plausible, inside the box too: on sadness
        that finds the better faces with the upper lip raiser mid-range
        (docs/benchmarks.md, "sixth pass")."""
        sk, model = self._opt, self.model
        cands = self._random_and_near_best(self.thompson_candidates)
        X = sk.space.transform(cands.tolist())
        mu, cov = model.predict(X, return_cov=True)
        cov = 0.5 * (cov + cov.T)
        var = max(float(np.mean(np.diag(cov))), 1e-12)     # the candidates' mean variance
        # Far-apart candidates have near-zero covariances whose factorization
        # runs into denormal numbers (a 1000-point Cholesky: 0.9 s instead of 0.02 s).
        cov[np.abs(cov) < 1e-12 * var] = 0.0
        jitter = 1e-8 * var
        for _ in range(6):
            try:
                root = np.linalg.cholesky(cov + jitter * np.eye(len(cov)))
                break
            except np.linalg.LinAlgError:
                jitter *= 10
        else:   # not positive definite even with jitter: the slower eigendecomposition
            w, v = np.linalg.eigh(cov)
            root = v * np.sqrt(np.clip(w, 0.0, None))
        f = mu + self.thompson_scale * (root @ self._rng.standard_normal(len(cov)))
        return [int(c) for c in cands[int(np.argmin(f))]]

    def _own_search_at(self, n):
        """True when this module, not skopt, searches the proposal after n observations."""
        return self.acq_func == "LogEI" or (self.acq_search == "local" and self.acq_func == "LCB"
                                            and not self._thompson_at(n))

    def _search(self, n, visible_only=False):
        """The acquisition's optimum (LogEI, or the LCB with the kappa for n
        observations), searched much as Optuna's GP sampler does. Three sets
        of candidates are ranked: random points (acq_points), copies of the
        best points seen with a few coordinates drawn anew (thompson_local),
        and points with each coordinate on a bound with probability 0.5
        (acq_bound_points; without them LogEI is behind at 30 trials on
        surprise, whose faces sit on the bounds). L-BFGS-B climbs from the
        n_restarts_optimizer best of them and from the best point seen.
        LogEI is finite and smooth where EI is a flat zero (acquisition.py),
        so the climb has a gradient to follow (docs/benchmarks.md, tenth pass).
        visible_only: only where the visibility model expects the face to stay
        visible (hidden_face model); if no candidate is, the likeliest one."""
        from scipy.optimize import fmin_l_bfgs_b
        sk, model = self._opt, self.model
        lo, hi = np.array(self.space.bounds, dtype=int).T
        n_b = self.acq_bound_points
        on_bound = np.where(self._rng.random((n_b, len(lo))) < 0.5, lo, hi)
        bound = np.where(self._rng.random((n_b, len(lo))) < 0.5, on_bound,
                         self._rng.integers(lo, hi + 1, size=(n_b, len(lo))))
        cands = np.vstack([self._random_and_near_best(self._opt.n_points), bound])
        X = np.asarray(sk.space.transform(cands.tolist()), dtype=float)
        mu, std = model.predict(X, return_std=True)
        if self.acq_func == "LogEI":
            y_best = float(np.min(sk.yi))
            values, point, args = -log_ei(mu, std, y_best, self.xi), neg_log_ei_and_grad, (model, y_best, self.xi)
        else:
            kappa = self.kappa_schedule.at(n)
            values, point, args = lcb(mu, std, kappa), lcb_and_grad, (model, kappa)
        if visible_only:
            p_visible = self._visible_probability(X)
            if not np.any(p_visible >= VISIBLE_AT_LEAST):
                return [int(c) for c in cands[int(np.argmax(p_visible))]]
            values = np.where(p_visible >= VISIBLE_AT_LEAST, values, np.inf)
        order = np.argsort(values)[:max(1, sk.n_restarts_optimizer)]
        starts = list(X[order]) + [np.asarray(sk.space.transform([sk.Xi[int(np.argmin(sk.yi))]])[0], dtype=float)]
        bounds = np.array(sk.space.transformed_bounds, dtype=float)
        best, best_value = X[order[0]], float(values[order[0]])
        for x0 in starts:
            xr, value, _ = fmin_l_bfgs_b(point, x0, args=args, bounds=bounds, maxiter=50)
            xr = np.clip(xr, bounds[:, 0], bounds[:, 1])
            if float(value) < best_value and (not visible_only
                                              or self._visible_probability(xr[None, :])[0] >= VISIBLE_AT_LEAST):
                best, best_value = xr, float(value)
        return [int(v) for v in sk.space.inverse_transform(best.reshape(1, -1))[0]]

    def _visible_probability(self, X):
        """P(face visible) at each row of X (skopt's transformed space), None while
        no untold pose has hidden the face; the visibility model is refitted to the
        poses seen when they changed."""
        if not self._hidden:
            return None
        sk = self._opt
        key = (len(sk.Xi), len(self._hidden))
        if self._visibility is None or self._visibility[0] != key:
            scales = length_scales(self.model.kernel_)
            if scales is None:
                scales = np.ones(len(sk.space.dimensions))
            fitted = FaceVisibility(sk.space.transform([list(p) for p in self._seen]),
                                    sk.space.transform([list(p) for p in self._hidden]), scales)
            self._visibility = (key, fitted)
        return self._visibility[1].probability(X)

    def _face_visible(self, points):
        """Whether the face is expected to stay visible at each (integer) point."""
        p_visible = self._visible_probability(self._opt.space.transform([[int(v) for v in p] for p in points]))
        return np.ones(len(points), dtype=bool) if p_visible is None else p_visible >= VISIBLE_AT_LEAST

    def _unseen(self, point):
        return point not in self._seen and point not in self._avoid

    def tell(self, x, objective):
        """Record an evaluation (fits the GP and prepares the next proposal)."""
        self.tell_many([x], [objective])

    def tell_many(self, xs, objectives):
        """Record evaluations in one fit (several when resuming a run)."""
        if not xs:
            return
        pts = [[int(v) for v in x] for x in xs]
        ys = [float(y) for y in objectives]
        for p, y in zip(pts, ys):
            self._seen[tuple(p)] = y
        if self._hidden_pending:
            worst = min(self._seen.values())
            pts += [list(p) for p in self._hidden_pending]
            ys += [worst] * len(self._hidden_pending)
            self._hidden_pending = []
        self._tell_skopt(pts, ys)

    def warm_start(self, xs, objectives, hidden=()):
        """Tell trials of earlier runs (prior_runs.load_prior_trials) before the
        first new one, in one fit. They count against the initial points, so
        with n_initial of them or more the model guides from the first trial;
        their face-hiding poses are told as the worst value, as in a run."""
        if len(xs) != len(objectives):
            raise ValueError("%d points but %d objectives" % (len(xs), len(objectives)))
        self.tell_many(list(xs), list(objectives))
        for p in hidden:
            self.mark_face_hidden(p)

    @property
    def map_phase(self):
        """True while the GP is the MAP one (gp_prior dim_scaled, before gp_prior_until)."""
        return hasattr(self._opt.base_estimator_, "theta0")

    def _tell_skopt(self, pts, ys):
        n_after = len(self._opt.yi) + len(pts)
        if self.map_phase and self.gp_prior_until and n_after >= self.gp_prior_until:
            self._opt.base_estimator_ = self._skopt_gp()
        if "kappa" in self._opt.acq_func_kwargs:
            # skopt computes the next proposal inside tell(), with the kappa set now
            self._opt.acq_func_kwargs["kappa"] = self.kappa_schedule.at(n_after)
        self._hold_or_refit(n_after)
        saved = (self._opt.n_points, self._opt.acq_optimizer)
        if self._thompson_at(n_after) or self._own_search_at(n_after):
            # skopt's own acquisition search would be thrown away: make it trivial
            self._opt.n_points, self._opt.acq_optimizer = 1, "sampling"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._opt.tell(pts, [-self.warp(y) for y in ys])
        finally:
            self._opt.n_points, self._opt.acq_optimizer = saved
        model = self.model
        if model is None:
            return
        # skopt clones the base estimator for every fit: start the next fit
        # from this one's hyperparameters.
        if getattr(model, "theta_map_", None) is not None:
            self._opt.base_estimator_.set_params(theta0=model.theta_map_)
        elif self.gp_warm_start and not self.kernel_held and hasattr(model.kernel_, "k1"):
            self._opt.base_estimator_.set_params(kernel=model.kernel_.k1)   # without the noise term

    def _hold_or_refit(self, n_after):
        """Beyond gp_refit_from observations (maximum-likelihood phase) the kernel's
        hyperparameters are refit only once the data grew by gp_refit_growth since
        their last fit; in between, that fit's kernel (noise included) is kept and
        only the posterior takes the new points. A fit costs ~n^3 per likelihood
        step while its estimate barely moves from one trial to the next: at 200
        observations this is every 10th trial. Up to gp_refit_from (the paper's
        budget is 100 trials) every tell refits."""
        est, model = self._opt.base_estimator_, self.model
        hold = (not self.map_phase and self.gp_refit_from and n_after > self.gp_refit_from
                and n_after < self._refit_at * (1.0 + self.gp_refit_growth)
                and model is not None and getattr(model, "noise_", None) is not None
                and hasattr(model.kernel_, "k1"))
        if hold:
            if self._before_hold is None:
                self._before_hold = (est.kernel, est.optimizer)
            est.set_params(kernel=model.kernel_.k1 + WhiteKernel(noise_level=model.noise_,
                                                                 noise_level_bounds="fixed"),
                           optimizer=None)
            return
        if self._before_hold is not None:
            kernel, optimizer = self._before_hold
            est.set_params(kernel=kernel, optimizer=optimizer)
            self._before_hold = None
        self._refit_at = n_after

    @property
    def kernel_held(self):
        """True when the last tell kept the previous fit's hyperparameters."""
        return self._before_hold is not None

    def _skopt_gp(self):
        """skopt's default GP for this space (what gp_prior none uses), one fit start."""
        from skopt.utils import cook_estimator
        est = cook_estimator("GP", space=self._opt.space, random_state=self._seed, noise="gaussian")
        return self._set_ml_fit(est)

    def _set_ml_fit(self, est):
        """skopt's GP fits its kernel from this many starts, with this tolerance
        (None: sklearn's own L-BFGS-B and its tolerance)."""
        est.set_params(n_restarts_optimizer=self._gp_restarts)
        if self._gp_fit_ftol is not None:
            est.set_params(optimizer=MaxLikelihoodFit(self._gp_fit_ftol))
        return est

    @property
    def model(self):
        """The GP fitted at the last tell (None in the initial phase)."""
        return self._opt.models[-1] if self._opt.models else None

    def posterior_mean(self, points):
        """The model's mean objective at each point (integers, already repaired),
        in the objective's units (the mean of a warped model mapped back: its
        median); None before the model exists."""
        model = self.model
        if model is None:
            return None
        X = self._opt.space.transform([[int(v) for v in p] for p in points])
        return [float(self.warp.inverse(-float(m))) for m in model.predict(X)]

    def mark_failed(self, x):
        """A point whose evaluation failed for a reason outside the face (scorer
        gone, camera off): never told as a score, not proposed again."""
        self._avoid.add(tuple(int(v) for v in x))

    def mark_face_hidden(self, x):
        """A pose at which the detector lost a face it finds at neutral.

        The pose itself is the cause (an extreme mouth or lids), so it is told
        as the worst objective seen so far: left untold, the model would not
        change and would keep proposing the same region, trial after trial.
        Before any real value exists it waits for the first one. With
        hidden_face "model", once the model guides, it is not told: a
        visibility model of the poses tried keeps the proposals away instead.
        """
        p = tuple(int(v) for v in x)
        self._avoid.add(p)
        if self.hidden_face == "model" and self.model is not None:
            # Untold: the visibility model keeps the next proposals away (_face_visible).
            # Before the model (the initial points) skopt moves on only when told.
            self._hidden.append(p)
        elif self._seen:
            self._tell_skopt([list(p)], [min(self._seen.values())])
        else:
            self._hidden_pending.append(p)

    @property
    def skopt_optimizer(self):
        return self._opt

    def result(self):
        """skopt's OptimizeResult (for skopt.plots); None before any tell."""
        if not self._opt.yi:
            return None
        return self._opt.get_result()
