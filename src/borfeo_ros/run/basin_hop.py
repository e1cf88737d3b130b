"""Leaving a basin the search has exhausted: after `after` model-guided trials
without a better observation, the next up to `trials` proposals maximize the
acquisition only at least `radius` (unit box) from the incumbent; a hop that
finds a better value ends the hop at once and the search goes on from there."""

import numpy as np


class BasinHop:
    def __init__(self, after=0, radius=0.5, trials=5, min_gain=0.01):
        self.after, self.radius, self.trials, self.min_gain = int(after), float(radius), int(trials), float(min_gain)
        if self.after < 0 or self.trials < 1 or not self.radius > 0:
            raise ValueError("basin hop: after >= 0, trials >= 1 and radius > 0, got %r, %r, %r"
                             % (after, trials, radius))
        self.best = None
        self.stalled = 0      # model-guided trials since the best last improved by min_gain
        self.left = 0         # hop proposals still to make
        self.hops = 0

    @property
    def active(self):
        return self.left > 0

    def observed(self, y, guided):
        """One told objective; `guided`: it came from the model (not the initial design)."""
        improved = self.best is None or y > self.best + self.min_gain
        if self.best is None or y > self.best:
            self.best = y
        if improved:
            self.stalled, self.left = 0, 0
            return
        if not guided or not self.after:
            return
        if self.left:
            self.left -= 1
            return
        self.stalled += 1
        if self.stalled >= self.after:
            self.stalled, self.left = 0, self.trials
            self.hops += 1

    def propose(self, acquisition, incumbent, rng, n_points=2000, n_starts=3, bounds=None, refine=None):
        """The candidate (unit box) with the best acquisition at least `radius`
        from `incumbent`; `acquisition(X)` is minimized; `refine(x0)` (optional)
        returns a locally optimized point, kept only if it stays outside."""
        d = len(incumbent)
        X = rng.random((n_points, d))
        far = np.linalg.norm(X - np.asarray(incumbent)[None, :], axis=1) >= self.radius
        X = X[far]
        values = np.ravel(acquisition(X))
        order = np.argsort(values)[:n_starts]
        best, best_value = X[order[0]], float(values[order[0]])
        if refine is not None:
            for i in order:
                x = refine(X[i])
                if np.linalg.norm(x - incumbent) >= self.radius:
                    v = float(np.ravel(acquisition(x.reshape(1, -1)))[0])
                    if v < best_value:
                        best, best_value = x, v
        return best
