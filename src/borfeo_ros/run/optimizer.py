"""The optimizer optimize.launch runs: GP-UCB over a parameter space, with scikit-optimize's ask/tell.

skopt minimizes, so the GP is told the objective negated (and warped,
objective_warp.py): GP-UCB on the objective is skopt's LCB on what it is told,
mu + kappa * sigma. A run proposes, in turn:

1. the seeds (the prototype, an earlier best), told by the run loop;
2. skopt's space-filling points (`InitialPoints`);
3. GP-UCB's maximum, every other proposal with the smaller exploiting kappa
   once enough is known (`GpUcb`), and on some exploring steps a Thompson
   draw of the same GP instead (`ThompsonDraws`, `_thompson`).

The GP is the dimension-scaled MAP GP for the first observations, then
skopt's own (`GpFit`, gp_prior.py). Points are the integers actually
commanded (after the space's antagonist and limit repair), so the model
learns from what the face really did. A pose that hid the face is told as the
worst value seen; trials of earlier runs can be told first, or a self-model
of them be the GP's prior mean (`warm_start`, prior_mean.py); the confirm
phase ranks poses by `posterior_mean`.

The settings (optimizer_settings.py) come from RunConfig.optimizer_options().
Variants that were measured and not kept live in benchmarks/proposers/, as
subclasses that override `_propose` (the point before the repair),
`_skopt_proposes` (whether skopt's own search is worth running in tell) and
`mark_face_hidden`.
"""

import contextlib
import warnings

import numpy as np
from skopt import Optimizer
from skopt.learning.gaussian_process.kernels import WhiteKernel
from skopt.space import Integer

from .gp_prior import MaxLikelihoodFit, make_map_gp
from .objective_warp import ObjectiveWarp
from .optimizer_settings import OptimizerSettings
from .prior_mean import with_prior_mean
from .prior_runs import subsample_indexes

# The most earlier trials the change test's GP is fitted on (prior_residuals; benchmarks/prior_cost.py).
PRIOR_CHECK_FIT = 150


class ExpressionOptimizer:
    """GP-UCB with exploiting steps and Thompson draws, over `space`'s integer vectors.

    `settings` (an OptimizerSettings) and/or flat options on top of it
    (`ExpressionOptimizer(space, kappa=1.0, gp_prior="dim_scaled")`, any name of
    optimizer_settings.py's groups). `n_seeds`: the seed trials the run loop tells
    before the first ask; they count against skopt's initial points, so they are
    added to keep `n_initial` space-filling points after them.
    """

    def __init__(self, space, seed=0, n_seeds=0, settings=None, **options):
        self.settings = (settings or OptimizerSettings()).with_options(**options)
        s = self.settings
        self.space = space
        self.warp = ObjectiveWarp(s.scale.objective_warp, *s.scale.objective_range)
        self.dimensions = [Integer(lo, hi, name=d.name) for d, (lo, hi) in zip(space.dimensions, space.bounds)]
        # a cold start's: the seeds and n_initial space-filling points (drop_prior returns to it)
        self._cold_initial_points = max(1, s.initial.n_initial + int(n_seeds))
        self.n_initial_points = self._cold_initial_points
        self._seed = seed
        self._prior_mean = None     # warm_start's prior mean of the GP (None: zero)
        self._opt = self._new_skopt()
        self._refit_at = 0          # observations at the last fit of the kernel's hyperparameters
        self._before_hold = None    # (kernel, optimizer) of the fit, while a held kernel stands in
        self._rng = np.random.default_rng(seed)
        self._seen = {}             # repaired point -> objective
        self._avoid = set()         # points whose evaluation failed
        self._hidden_pending = []   # face-hiding points awaiting a first real value
        self._n_prior = 0           # observations warm_start told (the first ones)
        self._untold_prior = None   # (points, told values) of the earlier trials beside a prior mean
        self.prior_model = None     # the GP fitted on the earlier trials alone (prior_residuals)

    def _new_skopt(self):
        """skopt's Optimizer for these settings, nothing told yet."""
        s = self.settings
        if s.gp.gp_prior == "dim_scaled":
            # one start, warm-started from the previous fit's hyperparameters (see _tell_skopt)
            estimator = make_map_gp(len(self.dimensions), seed=self._seed, noise_loc=s.gp.gp_noise_loc)
        else:
            estimator = "GP"
        opt = Optimizer(
            self.dimensions, base_estimator=estimator, acq_func="LCB", acq_func_kwargs={"kappa": s.ucb.kappa},
            acq_optimizer=s.ucb.acq_optimizer,
            acq_optimizer_kwargs={"n_restarts_optimizer": s.ucb.n_restarts_optimizer, "n_points": s.ucb.acq_points},
            n_initial_points=self.n_initial_points,
            initial_point_generator=s.initial.initial_point_generator, random_state=self._seed)
        if s.gp.gp_prior == "none":
            # skopt clones this estimator at every fit, so the setting holds throughout
            self._set_ml_fit(opt.base_estimator_)
        if self._prior_mean is not None:
            opt.base_estimator_ = with_prior_mean(opt.base_estimator_, self._prior_mean)
        return opt

    @property
    def n_told(self):
        """Observations told to the model (values, and hidden faces as the worst)."""
        return len(self._opt.yi)

    @property
    def in_initial_phase(self):
        """True while skopt proposes space-filling points (its own count is private)."""
        return len(self._opt.yi) < self.n_initial_points

    # ---- proposing --------------------------------------------------------------------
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
            x = self._propose()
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

    def _propose(self):
        """The next proposal before the repair: a Thompson draw where one is due,
        else skopt's (a space-filling point, or GP-UCB's maximum found in the last tell)."""
        if self.model is not None and self._thompson_at(self.n_told):
            return self._thompson()
        return [int(v) for v in self._opt.ask()]

    def _skopt_proposes(self, n):
        """True when skopt's own search makes the proposal after n observations."""
        return not self._thompson_at(n)

    def _thompson_at(self, n):
        """True when the proposal after n observations is a Thompson draw: the
        ThompsonDraws schedule, counted from the first model proposal, the
        exploiting steps left to GP-UCB."""
        return (self.settings.thompson.draws_at(n, self.n_initial_points)
                and not self.settings.ucb.exploiting(n))

    def _random_point(self):
        return [int(self._rng.integers(lo, hi + 1)) for lo, hi in self.space.bounds]

    def _candidates_around_best(self, n):
        """n copies of the thompson_top best points seen, each with 1..thompson_redraw
        of its coordinates drawn anew (uniformly in the box): moves of one to a few
        actuators at once, which random candidates in 12 dimensions almost never are."""
        sk, t = self._opt, self.settings.thompson
        lo, hi = np.array(self.space.bounds, dtype=int).T
        d = len(lo)
        top = np.argsort(sk.yi)[:t.thompson_top]
        out = np.array(sk.Xi, dtype=int)[self._rng.choice(top, size=n)]
        k = self._rng.integers(1, t.thompson_redraw + 1, size=n)
        redraw = np.argsort(self._rng.random((n, d)), axis=1) < k[:, None]
        fresh = self._rng.integers(lo, hi + 1, size=(n, d))
        return np.where(redraw, fresh, out)

    def _random_and_near_best(self, n):
        """n uniform points in the box, then thompson_local copies of the best points
        seen (_candidates_around_best)."""
        lo, hi = np.array(self.space.bounds, dtype=int).T
        return np.vstack([self._rng.integers(lo, hi + 1, size=(n, len(lo))),
                          self._candidates_around_best(self.settings.thompson.thompson_local)])

    def _thompson(self):
        """Thompson sampling: one joint draw of the posterior over
        thompson_candidates random points and thompson_local copies of the best
        points; the draw's best is proposed (ask repairs it).

        GP-UCB's bonus is largest in the box's corners, so its exploring
        proposals put nearly every axis on a bound. A draw is high wherever the
        model finds a better face plausible, inside the box too: on sadness
        that finds the better faces with the upper lip raiser mid-range
        (docs/benchmarks.md, "What the launch runs" and "Tried and rejected")."""
        sk, model = self._opt, self.model
        cands = self._random_and_near_best(self.settings.thompson.thompson_candidates)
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
        f = mu + root @ self._rng.standard_normal(len(cov))
        return [int(c) for c in cands[int(np.argmin(f))]]

    def _unseen(self, point):
        return point not in self._seen and point not in self._avoid

    # ---- telling ----------------------------------------------------------------------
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

    def warm_start(self, xs, objectives, hidden=(), prior_mean=None):
        """Start from trials of earlier runs (prior_runs.load_prior_trials), before the first new one.

        Without `prior_mean` they are told, in one fit. They count against the initial
        points, so with n_initial of them or more the model guides from the first trial;
        their face-hiding poses are told as the worst value, as in a run.

        With `prior_mean` (prior_mean.self_model_prior of a self-model of them) it is the
        GP's prior mean and they are not told: the GP models the residuals of the run's
        own trials and guides from the first one (no space-filling points); the face-hiding
        poses are not proposed. `xs` and `objectives` are kept for prior_residuals."""
        if len(xs) != len(objectives):
            raise ValueError("%d points but %d objectives" % (len(xs), len(objectives)))
        if prior_mean is None:
            self.tell_many(list(xs), list(objectives))
            for p in hidden:
                self.mark_face_hidden(p)
            self._n_prior = len(self._opt.yi)
        else:
            if self.n_told:
                raise ValueError("a prior mean is set before the run's first trial, %d are told" % self.n_told)
            self._prior_mean = prior_mean
            self._untold_prior = ([[int(v) for v in x] for x in xs], [-self.warp(float(y)) for y in objectives])
            self._avoid.update(tuple(int(v) for v in p) for p in hidden)
            self.n_initial_points = 1
            self._opt = self._new_skopt()
        self.prior_model = None

    @property
    def n_prior(self):
        """Earlier trials the model starts from (told, or under the prior mean) that drop_prior has not dropped."""
        return len(self._untold_prior[0]) if self._prior_mean is not None else self._n_prior

    @property
    def prior_mean(self):
        """The GP's prior mean warm_start set (normalized poses -> the told scale); None: zero."""
        return self._prior_mean

    def _earlier(self):
        """(points, told values) of the earlier trials the model starts from."""
        if self._prior_mean is not None:
            return self._untold_prior
        n = self._n_prior
        return self._opt.Xi[:n], self._opt.yi[:n]

    def prior_residuals(self, xs, objectives):
        """How far this run's observations lie from what the earlier trials alone predicted:
        (observed - predicted mean) / predictive sd (the noise included) on the scale the GP
        is told, one per point; None without a warm start.

        The prediction is the dimension-scaled MAP GP's, fitted once on the earlier
        trials (`prior_model`): the run's maximum-likelihood GP fits them with almost no
        noise and, on the simulated face unchanged, put the run's first proposals 3-5 of
        its sds above what was then filmed."""
        if not self.n_prior or not len(xs):
            return None
        if self.prior_model is None:
            # its fit grows with the cube of its data: on PRIOR_CHECK_FIT of them at most (the best
            # half, where the run goes first, and the rest spread out)
            px, py = self._earlier()
            keep = subsample_indexes(px, [-y for y in py], PRIOR_CHECK_FIT, self.space.bounds, self._seed)
            self.prior_model = make_map_gp(len(self.dimensions), seed=self._seed,
                                           noise_loc=self.settings.gp.gp_noise_loc)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.prior_model.fit(self._opt.space.transform([list(px[i]) for i in keep]), [py[i] for i in keep])
        model = self.prior_model
        X = self._opt.space.transform([[int(v) for v in p] for p in xs])
        mean, sd = model.predict(X, return_std=True)
        noise = float(getattr(model, "noise_", None) or 0.0) * float(getattr(model, "y_train_std_", 1.0)) ** 2
        told = np.array([-self.warp(y) for y in objectives])
        return (told - mean) / np.sqrt(sd ** 2 + noise)

    def drop_prior(self):
        """Forget the earlier trials warm_start started from (the face changed since): the
        GP, told or with the prior mean, is refit on this run's own observations alone with
        a zero mean, as a cold start would have them, so its space-filling points resume
        while it has fewer than n_initial. Returns how many were dropped."""
        dropped = self.n_prior
        if not dropped:
            return 0
        n = self._n_prior
        own_x, own_y = list(self._opt.Xi[n:]), list(self._opt.yi[n:])
        own = {tuple(int(v) for v in x) for x in own_x}
        for x in self._opt.Xi[:n]:
            p = tuple(int(v) for v in x)
            if p not in own:
                self._seen.pop(p, None)
        if self._prior_mean is not None:
            self._prior_mean, self._untold_prior = None, None
            self.n_initial_points = self._cold_initial_points
        self._opt = self._new_skopt()
        self._refit_at, self._before_hold, self._n_prior, self.prior_model = 0, None, 0, None
        if own_x:
            # told as they were: the objectives back from the warped, negated values
            self._tell_skopt(own_x, [float(self.warp.inverse(-y)) for y in own_y])
        return dropped

    def mark_failed(self, x):
        """A point whose evaluation failed for a reason outside the face (scorer
        gone, camera off): never told as a score, not proposed again."""
        self._avoid.add(tuple(int(v) for v in x))

    def mark_face_hidden(self, x):
        """A pose at which the detector lost a face it finds at neutral.

        The pose itself is the cause (an extreme mouth or lids), so it is told
        as the worst objective seen so far: left untold, the model would not
        change and would keep proposing the same region, trial after trial.
        Before any real value exists it waits for the first one.
        """
        p = tuple(int(v) for v in x)
        self._avoid.add(p)
        if self._seen:
            self._tell_skopt([list(p)], [min(self._seen.values())])
        else:
            self._hidden_pending.append(p)

    def _tell_skopt(self, pts, ys):
        n_after = len(self._opt.yi) + len(pts)
        if self.map_phase and self.settings.gp.gp_prior_until and n_after >= self.settings.gp.gp_prior_until:
            self._opt.base_estimator_ = self._skopt_gp()
        # skopt computes the next proposal inside tell(), with the kappa set now
        self._opt.acq_func_kwargs["kappa"] = self.settings.ucb.kappa_at(n_after)
        self._hold_or_refit(n_after)
        with warnings.catch_warnings(), self._skopt_search(full=self._skopt_proposes(n_after)):
            warnings.simplefilter("ignore")
            self._opt.tell(pts, [-self.warp(y) for y in ys])
        model = self.model
        # skopt clones the base estimator for every fit: the MAP fit starts from this one's hyperparameters
        if model is not None and getattr(model, "theta_map_", None) is not None:
            self._opt.base_estimator_.set_params(theta0=model.theta_map_)

    @contextlib.contextmanager
    def _skopt_search(self, full):
        """skopt always searches for its next point inside tell(). When that point
        will not be proposed (a Thompson draw is due) the search is one random
        candidate: nothing is spent on it, and its one draw from skopt's random
        state is part of the random stream the launch's proposals follow."""
        saved = (self._opt.n_points, self._opt.acq_optimizer)
        if not full:
            self._opt.n_points, self._opt.acq_optimizer = 1, "sampling"
        try:
            yield
        finally:
            self._opt.n_points, self._opt.acq_optimizer = saved

    # ---- the GP -----------------------------------------------------------------------
    def _hold_or_refit(self, n_after):
        """Beyond gp_refit_from observations (maximum-likelihood phase) the kernel's
        hyperparameters are refit only once the data grew by gp_refit_growth since
        their last fit; in between, that fit's kernel (noise included) is kept and
        only the posterior takes the new points. A fit costs ~n^3 per likelihood
        step while its estimate barely moves from one trial to the next: at 200
        observations this is every 10th trial. Up to gp_refit_from (the paper's
        budget is 100 trials) every tell refits."""
        gp = self.settings.gp
        est, model = self._opt.base_estimator_, self.model
        hold = (not self.map_phase and gp.gp_refit_from and n_after > gp.gp_refit_from
                and n_after < self._refit_at * (1.0 + gp.gp_refit_growth)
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
    def map_phase(self):
        """True while the GP is the MAP one (gp_prior dim_scaled, before gp_prior_until)."""
        return hasattr(self._opt.base_estimator_, "theta0")

    @property
    def kernel_held(self):
        """True when the last tell kept the previous fit's hyperparameters."""
        return self._before_hold is not None

    def _skopt_gp(self):
        """skopt's default GP for this space (what gp_prior none uses), one fit start."""
        from skopt.utils import cook_estimator
        est = self._set_ml_fit(cook_estimator("GP", space=self._opt.space, random_state=self._seed,
                                              noise="gaussian"))
        return est if self._prior_mean is None else with_prior_mean(est, self._prior_mean)

    def _set_ml_fit(self, est):
        """skopt's GP fits its kernel from gp_restarts extra starts, with the
        gp_fit_ftol tolerance (None: sklearn's own L-BFGS-B and its tolerance)."""
        gp = self.settings.gp
        est.set_params(n_restarts_optimizer=gp.gp_restarts)
        if gp.gp_fit_ftol is not None:
            est.set_params(optimizer=MaxLikelihoodFit(gp.gp_fit_ftol))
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

    @property
    def skopt_optimizer(self):
        """The scikit-optimize Optimizer underneath (its Xi, yi, models, space)."""
        return self._opt

    def result(self):
        """skopt's OptimizeResult (for skopt.plots); None before any tell."""
        if not self._opt.yi:
            return None
        return self._opt.get_result()
