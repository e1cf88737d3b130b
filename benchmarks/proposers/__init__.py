"""The optimizer variants the benchmarks still run, off the product's run-time path.

`make_optimizer(space, **options)` is what a `borfeo:option=value` method string
builds (common.make_borfeo puts the launch's settings under it): the launch's
ExpressionOptimizer, or, when an option of a measured-and-not-kept variant is
given, that variant (searched.SearchedAcquisition: `acq_func`, `acq_search`, `xi`,
`acq_bound_points`, `hidden_face`). An option whose code was deleted is refused,
with where the figures that decided it are (DELETED), unless it asks for what the
optimizer runs anyway (`local_starts=0`); the code is in git before the commit
that removed it.

Needs `borfeo_ros` importable (common.py puts <repo>/src on sys.path).
"""

from borfeo_ros.run.optimizer import ExpressionOptimizer

from .searched import OPTIONS as SEARCHED_OPTIONS
from .searched import SearchedAcquisition

# option -> (the value the optimizer runs, where docs/benchmarks.md records what the others did)
DELETED = {
    "kappa_final": (None, "the falling kappa: fifth pass ('What else was tried for the late search': kappa falls "
                          "to 1.0 between 30 and 70, 40 and 90, 20 and 60), third and ninth passes"),
    "kappa_decay_from": (0, "the falling kappa (see kappa_final)"),
    "kappa_decay_to": (0, "the falling kappa (see kappa_final)"),
    "gp_warm_start": (False, "skopt's maximum-likelihood fit started from the previous kernel: second pass, "
                             "'Pilots on the locked face' (0.355 on happiness @100)"),
    "thompson_scale": (1.0, "a tempered Thompson draw: sixth pass (thompson_scale 0.5)"),
    "local_starts": (0, "local refinement from the best points seen: second pass pilots, fourth pass ('No local "
                        "refinement'), ninth pass"),
    "gp_kernel": ("matern52", "the MAP GP's kernel is Matern 5/2; rbf was never measured"),
}
DELETED_VALUES = {
    ("acq_func", "EI"): "skopt's EI: second pass pilots ('MAP GP for 40, EI', 'skopt's GP, EI'), sixth, seventh "
                        "and eighth passes (EI early, xi 0.3 and 1.0)",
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
        raise ValueError("removed from the optimizer, recorded in docs/benchmarks.md: %s" % "; ".join(gone))
    if any(name in options for name in SEARCHED_OPTIONS):
        return SearchedAcquisition(space, **options)
    return ExpressionOptimizer(space, **options)
