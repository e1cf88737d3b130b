"""The probability that a pose keeps the face visible to the detector.

A pose that hid the face (an open jaw, closed lids) has no score. Told as the
worst value seen, it bends the objective's GP with a value nobody measured;
left untold, GP-UCB proposes the same region again. This is the other way
(a constraint model, as Optuna's GP sampler and Gardner et al. 2014 handle
constraints): a GP classifier of visible/hidden over the poses tried, and the
optimizer keeps its proposals where the face is probably visible
(borfeo:hidden_face=model, searched.SearchedAcquisition). On the simulated face in
detector mode it lost 2-4 times more trials than telling the worst value on
three emotions of four, most of them after trial 30 (docs/benchmarks.md,
"Tried and rejected"), so the optimizer tells the worst value and this stays a benchmark variant.

The classifier's kernel is the objective GP's Matern with half its fitted
length scales, held fixed: with a handful of hidden poses there is too little
to fit a kernel of its own, and the objective's length scales already say
which actuators change the face. Its large amplitude lets one hidden pose
among many visible ones pull the probability below one half around it
(with amplitude 4 and the full scales, one hidden pose among 40 stays at
0.58: the region would be proposed again).
"""

import numpy as np
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import ConstantKernel, Matern

# A proposal with a lower probability of a visible face is replaced.
VISIBLE_AT_LEAST = 0.5
AMPLITUDE = 100.0          # the latent function's prior variance
SCALE_FACTOR = 0.5         # times the objective GP's length scales


def length_scales(kernel):
    """The Matern length scales inside a fitted skopt/sklearn GP kernel (None if none)."""
    for name, value in kernel.get_params().items():
        if name.endswith("length_scale"):
            return np.atleast_1d(np.asarray(value, dtype=float))
    return None


class FaceVisibility:
    """P(face visible) at points of the unit cube (skopt's transformed space)."""

    def __init__(self, visible, hidden, scales):
        visible, hidden = np.atleast_2d(visible), np.atleast_2d(hidden)
        if not len(visible) or not len(hidden):
            raise ValueError("a visibility model needs visible and hidden poses")
        X = np.vstack([visible, hidden])
        y = np.r_[np.ones(len(visible), dtype=int), np.zeros(len(hidden), dtype=int)]
        scales = SCALE_FACTOR * np.asarray(scales, dtype=float)
        kernel = ConstantKernel(AMPLITUDE, "fixed") * Matern(length_scale=scales, length_scale_bounds="fixed", nu=2.5)
        self._gpc = GaussianProcessClassifier(kernel=kernel, optimizer=None).fit(X, y)

    def probability(self, X):
        """P(visible) at each row of X."""
        return self._gpc.predict_proba(np.atleast_2d(X))[:, 1]
