"""Proposals searched by borfeo's own code instead of skopt's, and a visibility model
for poses that hid the face: variants of the launch's optimizer that were measured
and not kept (docs/benchmarks.md), for the benchmarks to run again.

* `acq_func=LogEI`: log expected improvement (acquisition.py, Ament et al. 2023),
  searched as Optuna's GP sampler searches its own (`xi` its margin);
* `acq_search=local`: GP-UCB, with the launch's kappas, by the same search;
* `acq_bound_points=N`: that search's candidates on the bounds (0: none);
* `hidden_face=model`: once the model guides, a pose that hid the face is not told
  as the worst value; proposals stay where face_visibility.py expects a face
  (measured in detector mode).

Everything else (the GP, the warp, the seeds, the exploiting steps, the Thompson
draws where one is due) is the launch's ExpressionOptimizer.
"""

import numpy as np
from scipy.optimize import fmin_l_bfgs_b

from borfeo_ros.run.optimizer import ExpressionOptimizer

from .acquisition import lcb, lcb_and_grad, log_ei, neg_log_ei_and_grad
from .face_visibility import VISIBLE_AT_LEAST, FaceVisibility, length_scales

ACQ_FUNCS = ("LCB", "LogEI")
ACQ_SEARCHES = ("local", "skopt")
HIDDEN_FACE_RULES = ("worst", "model")
# The options this class adds to ExpressionOptimizer's.
OPTIONS = ("acq_func", "acq_search", "xi", "acq_bound_points", "hidden_face")


class SearchedAcquisition(ExpressionOptimizer):
    """ExpressionOptimizer whose model proposals are searched here (LogEI, or GP-UCB
    with acq_search local) and/or kept where the face stays visible (hidden_face model)."""

    def __init__(self, space, acq_func="LCB", acq_search="skopt", xi=0.01, acq_bound_points=2000,
                 hidden_face="worst", **options):
        if acq_func not in ACQ_FUNCS:
            raise ValueError("acq_func must be one of %s, got %r" % (", ".join(ACQ_FUNCS), acq_func))
        if acq_search not in ACQ_SEARCHES:
            raise ValueError("acq_search must be one of %s, got %r" % (", ".join(ACQ_SEARCHES), acq_search))
        if int(acq_bound_points) < 0:
            raise ValueError("acq_bound_points must be >= 0, got %r" % (acq_bound_points,))
        if hidden_face not in HIDDEN_FACE_RULES:
            raise ValueError("hidden_face must be one of %s, got %r" % (", ".join(HIDDEN_FACE_RULES), hidden_face))
        super().__init__(space, **options)
        self.acq_func, self.acq_search, self.xi = acq_func, acq_search, float(xi)
        self.acq_bound_points = int(acq_bound_points)
        self.hidden_face = hidden_face
        self._hidden = []          # hidden_face model: the untold face-hiding points
        self._visibility = None    # (points seen, FaceVisibility) of the last fit

    def _own_search_at(self, n):
        """True when this class, not skopt, searches the proposal after n observations."""
        return self.acq_func == "LogEI" or (self.acq_search == "local" and not self._thompson_at(n))

    def _skopt_proposes(self, n):
        return super()._skopt_proposes(n) and not self._own_search_at(n)

    def _propose(self):
        n = self.n_told
        if self.model is not None and not self._thompson_at(n) and self._own_search_at(n):
            x = self._search(n)
        else:
            x = super()._propose()
        if self._hidden and not self._face_visible([x])[0]:
            x = self._search(n, visible_only=True)
        return x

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
        so the climb has a gradient to follow (docs/benchmarks.md, "Tried and rejected").
        visible_only: only where the visibility model expects the face to stay
        visible (hidden_face model); if no candidate is, the likeliest one."""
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
            kappa = self.settings.ucb.kappa_at(n)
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

    def mark_face_hidden(self, x):
        """hidden_face model, once the model guides: the pose is not told, the visibility
        model keeps the next proposals away (before the model, skopt moves on only when
        told, so the launch's rule applies)."""
        if self.hidden_face == "model" and self.model is not None:
            p = tuple(int(v) for v in x)
            self._avoid.add(p)
            self._hidden.append(p)
        else:
            super().mark_face_hidden(x)
