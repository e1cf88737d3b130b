"""The optimizer variants the benchmarks still run, off the product's run-time path.

`make_optimizer(space, **options)` is what a `borfeo:option=value` method string
builds (common.make_borfeo puts the launch's settings under it): the launch's
ExpressionOptimizer, or, when an option of a measured-and-not-kept variant is
given, that variant (searched.SearchedAcquisition: `acq_func`, `acq_search`, `xi`,
`acq_bound_points`, `hidden_face`). An option whose code was deleted is refused,
with where the figures that decided it are (DELETED), unless it asks for what the
optimizer runs anyway (`local_starts=0`); the code is in git before the commit
that removed it. `gain_turns.GainTurnsBabble` is a babble run's variant, not an
optimizer's (self_model_warm_start.py --babble-turns gain).

Needs `borfeo_ros` importable (common.py puts <repo>/src on sys.path).
"""

from borfeo_ros.run.optimizer import ExpressionOptimizer

from .searched import OPTIONS as SEARCHED_OPTIONS
from .searched import SearchedAcquisition

# option -> (the value the optimizer runs, the row of docs/benchmarks.md's "Tried and rejected" that
# records what the others did)
DELETED = {
    "kappa_final": (None, "the falling kappa: 1.96 to 1.0 between 30 and 70 observations, within noise of the "
                          "launch on every emotion"),
    "kappa_decay_from": (0, "the falling kappa (see kappa_final)"),
    "kappa_decay_to": (0, "the falling kappa (see kappa_final)"),
    "gp_warm_start": (False, "the maximum-likelihood fit warm-started from the last kernel: happiness @100 "
                             "0.355 against 0.521 started cold"),
    "thompson_scale": (1.0, "a tempered Thompson draw (thompson_scale 0.5): behind at both budgets on every "
                            "emotion but sadness at 100 trials"),
    "local_starts": (0, "local refinement from the best points seen: sadness @100 0.873 against 0.912 "
                        "without it"),
    "gp_kernel": ("matern52", "the MAP GP's kernel is Matern 5/2; an RBF kernel's 3-seed pilot was no different"),
}
DELETED_VALUES = {
    ("acq_func", "EI"): "skopt's EI, throughout or in trials 11-30: behind GP-UCB at 100 trials on fear, "
                        "happiness and surprise",
}


def make_optimizer(space, **options):
    """The optimizer a benchmark method runs: ExpressionOptimizer with `options`, or the
    variant that takes the variant options among them; a deleted option at another value
    than the optimizer's is a ValueError naming it and where its figures are."""
    options = dict(options)
    gone = []
    for name in sorted(set(options) & set(DELETED)):
        runs, why = DELETED[name]
        if options.pop(name) != runs:
            gone.append("%s (%s)" % (name, why))
    gone += ["%s=%s (%s)" % (name, value, why) for (name, value), why in DELETED_VALUES.items()
             if options.get(name) == value]
    if gone:
        raise ValueError("removed from the optimizer, recorded in docs/benchmarks.md ('Tried and rejected'): %s"
                         % "; ".join(gone))
    if any(name in options for name in SEARCHED_OPTIONS):
        return SearchedAcquisition(space, **options)
    return ExpressionOptimizer(space, **options)
