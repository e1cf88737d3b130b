"""What the model learned: the GP rebuilt from run.yaml and trials.jsonl, drawn as partial dependence."""

import os
import sys
import warnings

import numpy as np
from matplotlib.figure import Figure

from borfeo_ros.analysis.reports.report_run import ReportError
from borfeo_ros.run.trial_record import finite_number, is_ok

# Partial dependence: each of the pair panels has n_points^2 grid points,
# each averaging the GP over n_samples points.
DEFAULT_PD_POINTS = 12
DEFAULT_PD_SAMPLES = 60
# Dimensions drawn: all 12 of the symmetric space made 66 pair panels too small to read;
# the few whose partial dependence moves the objective most carry what the model learned.
DEFAULT_PD_DIMS = 5
# A dimension whose effect is below this fraction of the largest one is flat to the model: not drawn.
MIN_RELATIVE_EFFECT = 0.05


# --------------------------------------------------------------------------
# The model: rebuilt GP, partial dependence
# --------------------------------------------------------------------------

def resolve_robot_file(meta, run_dir, override=None):
    """(path or None, note or None): the run's robot file, else config/<robot name>.yaml."""
    if override:
        return (override, None) if os.path.isfile(override) else (None, "robot file %s not found" % override)
    robot = meta.get("robot") or {}
    if not isinstance(robot, dict):
        robot = {"name": str(robot)}
    try:
        from borfeo_ros.robot.robot_file import package_dir
        pkg = package_dir()
    except RuntimeError:
        pkg = None
    f = robot.get("file")
    by_file = []
    if f:
        f = os.path.expanduser(str(f))
        by_file = [f] if os.path.isabs(f) else (
            [os.path.join(run_dir, f), os.path.abspath(f)] + ([os.path.join(pkg, f)] if pkg else []))
    for c in by_file:
        if os.path.isfile(c):
            return c, None
    name = robot.get("name")
    if name and pkg:
        c = os.path.join(pkg, "config", "%s.yaml" % name)
        if os.path.isfile(c):
            return c, ("robot file %s not found; used %s (by robot name)" % (f, c)) if f else None
    return None, ("no robot file: run.yaml names %s, not found (pass --robot)"
                  % (f or ("robot %r" % name if name else "no robot")))


def run_space(run, robot_file=None):
    """(ParameterSpace of the run, notes): its robot file (run.yaml's, or `robot_file`), space and
    antagonist encoding; ReportError with a readable reason when it cannot be built."""
    from borfeo_ros.robot.robot_file import RobotFileError, load_robot
    from borfeo_ros.robot.space import ParameterSpace

    notes = []
    path, note = resolve_robot_file(run.meta, run.path, robot_file)
    if note:
        notes.append(note)
    if path is None:
        raise ReportError(note)
    try:
        robot = load_robot(path)
    except RobotFileError as e:
        raise ReportError(str(e)) from None
    want = (run.meta.get("robot") or {}).get("sha256") if isinstance(run.meta.get("robot"), dict) else None
    if want and robot.sha256 != want:
        notes.append("robot file %s differs from the run's (sha256 %s..., run %s...): axis names and bounds "
                     "may not match" % (path, robot.sha256[:10], str(want)[:10]))
    try:
        space = ParameterSpace(robot, run.meta.get("space", "symmetric"), run.meta.get("antagonists", "signed"))
    except ValueError as e:
        raise ReportError("parameter space: %s" % e) from None
    return space, notes


def rebuild_optimizer(run, robot_file=None):
    """(ExpressionOptimizer fitted to the run's ok trials, space, notes).

    Uses the run's space, antagonist encoding, kappa and seed. ``n_initial``
    is set to 0 so the GP is fitted however few trials there are (the model
    does not depend on it; only the choice of the next point does) and the
    acquisition is optimized by sampling (its next point is not needed).
    Raises ReportError with a readable reason when it cannot be rebuilt.
    """
    from borfeo_ros.run.config import REMOVED_SETTINGS, RunConfig, RunConfigError
    from borfeo_ros.run.optimizer import ExpressionOptimizer

    space, notes = run_space(run, robot_file)
    xs, ys = [], []
    for t in run.trials:
        if not is_ok(t):
            continue
        p = t.get("params")
        if p is None and t.get("values") is not None:
            p = space.from_values(t["values"])
        if p is None or len(p) != space.n_dims:
            raise ReportError("trial %s: params %r do not fit the %d-dimension space %r"
                              % (t["index"], p, space.n_dims, space.name))
        xs.append([int(round(float(v))) for v in p])
        ys.append(float(t["objective"]))
    if len(xs) < 2:
        raise ReportError("fewer than 2 successful trials: nothing to model")
    kappa = run.meta.get("kappa", 1.96)
    seed = run.meta.get("seed", 0)
    try:   # the run's own GP (a run.yaml from before the GP settings: maximum likelihood); a removed
        # setting chose how the run proposed, not its GP, so a run of a removed variant keeps its GP here
        cfg = RunConfig.from_stored({k: v for k, v in run.meta.items() if k not in REMOVED_SETTINGS})
        options = cfg.optimizer_options()
        gp = {k: options[k] for k in ("gp_prior", "gp_noise_loc", "gp_prior_until", "objective_warp",
                                      "objective_range")}
    except RunConfigError as e:
        notes.append("the run's GP settings are unreadable (%s): a maximum-likelihood GP is shown" % e)
        gp = {}
    opt = ExpressionOptimizer(space, n_initial=0, kappa=float(kappa) if finite_number(kappa) else 1.96,
                              initial_point_generator="random", seed=int(seed) if finite_number(seed) else 0,
                              acq_optimizer="sampling", **gp)
    try:
        opt.tell_many(xs, ys)
    except ValueError as e:
        raise ReportError("the optimizer refused the trials: %s" % e) from None
    return opt, space, notes


class _ObjectiveModel:
    """skopt minimizes -warp(objective); the plots show the objective itself."""

    def __init__(self, model, warp):
        self.model, self.warp = model, warp

    def predict(self, X, **kwargs):
        """The model's prediction mapped back to the objective's units."""
        return np.asarray(self.warp.inverse(-np.asarray(self.model.predict(X, **kwargs))))


def dimension_label(d, sep="\n"):
    """A dimension by its axis names; a signed antagonist pair as +first, sep, \u2212second."""
    if d.signed and " | " in d.label:
        pos, neg = d.label.split(" | ", 1)
        return "+%s%s\u2212%s" % (pos, sep, neg)
    return d.label


def _skopt_plots():
    import matplotlib
    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")        # skopt.plots imports pyplot; never open a window
    import skopt.plots
    return skopt.plots


def _objective_result(opt):
    """The optimizer's result with its last GP predicting the objective itself (see _ObjectiveModel)."""
    res = opt.result()
    if res is None or not res.models:
        raise ReportError("the optimizer has no fitted model")
    res = type(res)(dict(res))
    res.models = [_ObjectiveModel(res.models[-1], opt.warp)]
    return res


def length_scales(opt):
    """The fitted kernel's length scale per dimension (inputs scaled to 0..1), or None if it has none."""
    try:
        res = opt.result()
        params, n_dims = res.models[-1].kernel_.get_params(), res.space.n_dims
    except (AttributeError, IndexError, TypeError):
        return None
    for key, value in params.items():
        if key.endswith("length_scale") and np.ndim(value) == 1 and len(value) == n_dims:
            return [float(v) for v in value]
    return None


def dimension_effects(opt, n_points=DEFAULT_PD_POINTS, n_samples=DEFAULT_PD_SAMPLES, seed=0):
    """[(dimension index, effect, length scale or None)], the largest effect first: the effect is the range
    (max - min, objective units) of the dimension's partial dependence, over the same kind of random
    settings of the others as the plot averages."""
    res = _objective_result(opt)
    partial_dependence_1D = _skopt_plots().partial_dependence_1D
    samples = res.space.transform(res.space.rvs(n_samples=n_samples, random_state=seed))
    scales = length_scales(opt)
    effects = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for i in range(res.space.n_dims):
            _, yi = partial_dependence_1D(res.space, res.models[-1], i, samples, n_points=n_points)
            effects.append((i, float(np.max(yi) - np.min(yi)), scales[i] if scales else None))
    return sorted(effects, key=lambda e: (-e[1], e[0]))


def drawn_dimensions(effects, k=DEFAULT_PD_DIMS):
    """The indices of at most ``k`` dimensions to draw from ``dimension_effects``: the largest effects,
    leaving out those the model finds flat (under MIN_RELATIVE_EFFECT of the largest); at least one."""
    top = effects[:max(1, int(k))]
    largest = top[0][1] if top else 0.0
    kept = [i for i, effect, _ in top if effect >= MIN_RELATIVE_EFFECT * largest and effect > 0]
    return kept or [i for i, _, _ in top[:1]]


def plot_partial_dependence(opt, space, n_points=DEFAULT_PD_POINTS, n_samples=DEFAULT_PD_SAMPLES, seed=0,
                            size=2.2, dims=None):
    """skopt.plots.plot_objective of the rebuilt GP, in objective units (higher is better), over the
    dimensions ``dims`` (indices, in the order drawn; default all)."""
    plot_objective = _skopt_plots().plot_objective
    res = _objective_result(opt)
    dims = list(range(space.n_dims)) if dims is None else [int(i) for i in dims]
    labels = [dimension_label(space.dimensions[i]) for i in dims]
    n = len(labels)
    fig = Figure(figsize=(size * n + 0.9, size * n + 0.7))
    ax = fig.add_subplot(111)
    state = np.random.get_state()            # space.rvs draws from the global RNG
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plot_objective(res, n_points=n_points, n_samples=n_samples, dimensions=labels, ax=ax,
                           cmap="viridis", levels=8, plot_dims=dims)
    finally:
        np.random.set_state(state)
    for a in fig.axes:
        a.tick_params(labelsize=8)
        a.xaxis.label.set_fontsize(9)
        a.yaxis.label.set_fontsize(9)
    fig.suptitle("partial dependence of the GP's predicted objective (higher is better); "
                 "black dots: trials, red star: best trial", fontsize=10)
    fig.subplots_adjust(left=0.1, bottom=0.1, right=0.91, top=0.91)
    return fig


def model_description(opt):
    """The GP's fitted kernel (length scales per dimension) as text."""
    res = opt.result()
    try:
        return str(res.models[-1].kernel_)
    except (AttributeError, IndexError, TypeError):
        return ""
