"""ExpressionOptimizer's settings, one small dataclass per concern.

* `InitialPoints`: the space-filling points before the GP guides;
* `GpUcb`: GP-UCB's kappa, its exploiting steps, and skopt's search of it;
* `ThompsonDraws`: which exploring proposals are a Thompson draw of the GP instead;
* `GpFit`: the GP itself (the dimension-scaled prior, its handover to maximum
  likelihood, the kernel fit and when it is redone);
* `ObjectiveScale`: the scale the GP models the objective on (objective_warp.py).

`OptimizerSettings` holds one of each. Every setting has one name across the
groups, so `OptimizerSettings.with_options(kappa=1.0, gp_prior="none")` can
route a flat keyword to its group: that is how RunConfig.optimizer_options(),
the tests and the benchmarks' `borfeo:option=value` variants pass them. The
defaults are the paper's loop (GP-UCB, kappa 1.96, 10 initial points, skopt's
GP); optimize.launch's own are RunConfig's.
"""

import dataclasses
from dataclasses import dataclass, field
from typing import Optional, Tuple

from .objective_warp import WARPS

INITIAL_POINT_GENERATORS = ("random", "sobol", "halton", "hammersly", "lhs", "grid")
GP_PRIORS = ("none", "dim_scaled")


class _Settings:
    """Coerces each field to its declared type (a YAML or JSON value may be an int
    where a float is meant), then lets the group check itself."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            kind = f.type
            if kind is Optional[float]:
                kind = None if value is None else float
            if kind in (int, float, str):
                object.__setattr__(self, f.name, kind(value))
        self._check()

    def _check(self):
        """Raise ValueError naming a bad setting."""


@dataclass(frozen=True)
class InitialPoints(_Settings):
    """How many space-filling points skopt proposes after the seeds, and how they are drawn."""
    n_initial: int = 10
    initial_point_generator: str = "lhs"

    def _check(self):
        if self.initial_point_generator not in INITIAL_POINT_GENERATORS:
            raise ValueError("initial_point_generator must be one of %s" % ", ".join(INITIAL_POINT_GENERATORS))


@dataclass(frozen=True)
class GpUcb(_Settings):
    """GP-UCB: mu + kappa * sigma, searched by skopt (LCB on the negated objective).

    From `kappa_exploit_from` observations on (0: never) every other proposal takes
    the smaller `kappa_exploit`: one step refines the best region, the next still
    explores, so a run neither stalls late nor stops looking for another basin
    (docs/benchmarks.md, "Tried and rejected"). Keyed on observations, not on the budget,
    so a resumed or extended run proposes with the kappa it would have had.

    skopt's search: `acq_points` random candidates, then (acq_optimizer lbfgs or
    auto) L-BFGS from the `n_restarts_optimizer` best of them. Another count of
    candidates is another random stream with the same settings: how
    docs/benchmarks.md ("Set-up", random streams) measures that noise.
    """
    kappa: float = 1.96
    kappa_exploit: Optional[float] = None
    kappa_exploit_from: int = 0
    acq_points: int = 2000
    acq_optimizer: str = "auto"
    n_restarts_optimizer: int = 2

    def _check(self):
        if self.kappa < 0 or (self.kappa_exploit or 0) < 0:
            raise ValueError("kappa and kappa_exploit must be >= 0, got %r and %r" % (self.kappa, self.kappa_exploit))
        if self.kappa_exploit_from < 0:
            raise ValueError("kappa_exploit_from must be >= 0, got %r" % (self.kappa_exploit_from,))
        if self.acq_points < 1:
            raise ValueError("acq_points must be >= 1, got %r" % (self.acq_points,))

    def exploiting(self, n_observations):
        """True when the proposal after this many observations is an exploiting one."""
        return (self.kappa_exploit is not None and self.kappa_exploit_from > 0
                and n_observations > self.kappa_exploit_from
                and (n_observations - self.kappa_exploit_from) % 2 == 0)

    def kappa_at(self, n_observations):
        """The kappa of the proposal after this many observations."""
        return self.kappa_exploit if self.exploiting(n_observations) else self.kappa


@dataclass(frozen=True)
class ThompsonDraws(_Settings):
    """Some exploring proposals are a Thompson draw of the GP instead of GP-UCB's maximum.

    Every `thompson_every`-th proposal from `thompson_from` observations on (0: never),
    counted from the first model proposal if that comes later; GP-UCB's exploiting
    steps stay GP-UCB. A draw ranks `thompson_candidates` uniform points and
    `thompson_local` copies of the `thompson_top` best points seen, each with
    1..`thompson_redraw` coordinates drawn anew (docs/benchmarks.md, "What
    the launch runs").
    """
    thompson_from: int = 0
    thompson_every: int = 1
    thompson_candidates: int = 1000
    thompson_local: int = 500
    thompson_top: int = 5
    thompson_redraw: int = 3

    def _check(self):
        if min(self.thompson_from, self.thompson_candidates, self.thompson_local) < 0 or \
                min(self.thompson_every, self.thompson_top, self.thompson_redraw) < 1:
            raise ValueError("thompson_from, thompson_candidates and thompson_local must be >= 0, and "
                             "thompson_every, thompson_top and thompson_redraw >= 1")
        if self.thompson_from and self.thompson_candidates + self.thompson_local < 1:
            raise ValueError("Thompson sampling needs thompson_candidates + thompson_local >= 1")

    def draws_at(self, n_observations, first_model_step):
        """True when the proposal after this many observations is a draw (before the
        exploiting steps are left out), the first model proposal coming after
        `first_model_step` observations."""
        start = max(self.thompson_from, first_model_step)
        return bool(self.thompson_from and n_observations >= start
                    and (n_observations - start) % self.thompson_every == 0)


@dataclass(frozen=True)
class GpFit(_Settings):
    """The GP and its fit.

    `gp_prior` dim_scaled: a MAP fit with length-scale and noise priors (gp_prior.py,
    `gp_noise_loc` the noise prior's centre), one start, warm-started from the
    previous fit; from `gp_prior_until` observations on (0: never) skopt's own GP
    by maximum likelihood takes over, since the prior steadies a fit to few points
    but holds the length scales long once there are many. `gp_prior` none: skopt's
    GP throughout.

    A maximum-likelihood fit starts `gp_restarts` extra times (0: one start instead
    of skopt's three, with no measurable loss, docs/benchmarks.md) and stops at the
    looser tolerance `gp_fit_ftol` (None: sklearn's own). Beyond `gp_refit_from`
    observations (0: never) the kernel is refit only once the data grew by
    `gp_refit_growth`.
    """
    gp_prior: str = "none"
    gp_noise_loc: float = -4.0
    gp_prior_until: int = 0
    gp_restarts: int = 0
    gp_fit_ftol: Optional[float] = 1e-6
    gp_refit_from: int = 100
    gp_refit_growth: float = 0.05

    def __post_init__(self):
        if self.gp_prior in (None, ""):
            object.__setattr__(self, "gp_prior", "none")
        super().__post_init__()

    def _check(self):
        if self.gp_prior not in GP_PRIORS:
            raise ValueError("gp_prior must be one of %s, got %r" % (", ".join(GP_PRIORS), self.gp_prior))
        if self.gp_prior_until < 0:
            raise ValueError("gp_prior_until must be >= 0, got %r" % (self.gp_prior_until,))
        if self.gp_refit_from < 0 or not self.gp_refit_growth >= 0:
            raise ValueError("gp_refit_from and gp_refit_growth must be >= 0, got %r and %r"
                             % (self.gp_refit_from, self.gp_refit_growth))


@dataclass(frozen=True)
class ObjectiveScale(_Settings):
    """The GP is told objective_warp(objective) on the objective's range; everything
    else (logs, reports, the best) keeps the objective itself."""
    objective_warp: str = "none"
    objective_range: Tuple[float, float] = (0.0, 1.0)

    def __post_init__(self):
        object.__setattr__(self, "objective_range", tuple(float(v) for v in self.objective_range))
        super().__post_init__()

    def _check(self):
        if self.objective_warp not in WARPS:
            raise ValueError("objective_warp must be one of %s, got %r" % (", ".join(WARPS), self.objective_warp))


@dataclass(frozen=True)
class OptimizerSettings:
    """One settings object per concern of ExpressionOptimizer."""
    initial: InitialPoints = field(default_factory=InitialPoints)
    ucb: GpUcb = field(default_factory=GpUcb)
    thompson: ThompsonDraws = field(default_factory=ThompsonDraws)
    gp: GpFit = field(default_factory=GpFit)
    scale: ObjectiveScale = field(default_factory=ObjectiveScale)

    @classmethod
    def option_groups(cls):
        """{option name: the group (attribute) that holds it}."""
        return {f.name: group.name for group in dataclasses.fields(cls)
                for f in dataclasses.fields(group.default_factory)}

    def with_options(self, **options):
        """A copy with flat options (`kappa=1.0`) set in their groups; an unknown name is a TypeError
        naming it and the known ones."""
        where = self.option_groups()
        unknown = sorted(set(options) - set(where))
        if unknown:
            raise TypeError("unknown optimizer option%s %s; the options are %s"
                            % ("s" if len(unknown) > 1 else "", ", ".join(unknown), ", ".join(sorted(where))))
        changed = {}
        for group in set(where[name] for name in options):
            mine = {name: value for name, value in options.items() if where[name] == group}
            changed[group] = dataclasses.replace(getattr(self, group), **mine)
        return dataclasses.replace(self, **changed)

    def options(self):
        """The flat options (the inverse of with_options)."""
        return {name: getattr(getattr(self, group), name) for name, group in self.option_groups().items()}
