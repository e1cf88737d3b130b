"""The end of a run: re-film the few best candidates and keep the best re-filmed one.

The observed maximum of noisy frames is biased upwards: of 100 trials, the
one that scored highest is often a pose that got a lucky frame. The model's
posterior mean pools every trial near a pose, so its top few are better
candidates; each is filmed again (a normal trial, phase ``confirm``, counted
in the budget), and the one with the best re-filmed mean is the run's best.
"""

from __future__ import annotations

import math

RULE_CONFIRMED = "confirmed"     # best re-filmed mean among the posterior-mean top k
RULE_OBSERVED = "observed"       # best single observed trial (no confirmation ran)
RULE_PREFERENCE = "preference_incumbent"   # people's choices: the preference model's final incumbent
DEFAULT_CONFIRM_TOP = 3


def _ok(t):
    return t.get("status") == "ok" and t.get("objective") is not None


def confirm_candidates(trials, k, posterior_mean=None):
    """The params of up to k distinct trials to re-film, best first.

    ``trials``: trial records (dicts with params, objective, status).
    ``posterior_mean(points) -> list of means`` (the optimizer's), or None:
    then, or when it returns None (no model yet), candidates are ranked by
    their observed objective (the mean when a pose was filmed more than once).
    Ties keep the earlier trial first.
    """
    k = int(k)
    if k < 0:
        raise ValueError("the number of candidates to confirm must be >= 0, got %r" % (k,))
    order, observed = [], {}
    for t in trials:
        if not _ok(t):
            continue
        p = tuple(int(v) for v in t["params"])
        if p not in observed:
            order.append(p)
            observed[p] = []
        observed[p].append(float(t["objective"]))
    if k == 0 or not order:
        return []
    means = posterior_mean([list(p) for p in order]) if posterior_mean is not None else None
    if means is None:
        means = [sum(observed[p]) / len(observed[p]) for p in order]
    if len(means) != len(order):
        raise ValueError("posterior_mean returned %d values for %d points" % (len(means), len(order)))
    ranked = sorted(range(len(order)), key=lambda i: (-float(means[i]), i))
    return [list(order[i]) for i in ranked[:k]]


def choose_confirmed(confirm_trials):
    """(params, mean, n_frames) of the candidate with the best mean over its
    confirm-phase trials; None when none of them produced a value.

    ``confirm_trials``: the records of phase ``confirm`` (a candidate may have
    several); a failed re-film counts as no value, not as zero."""
    values = {}
    order = []
    for t in confirm_trials:
        p = tuple(int(v) for v in t["params"])
        if p not in values:
            values[p] = []
            order.append(p)
        if _ok(t):
            values[p].append(float(t["objective"]))
    best = None
    for p in order:
        if not values[p]:
            continue
        m = sum(values[p]) / len(values[p])
        if best is None or m > best[1]:
            best = (list(p), m, len(values[p]))
    return best


def best_rule_record(rule, k=0, refilmed_mean=None, n_frames=0, incumbent=None):
    """What best.yaml and the expression library record about how the best was chosen;
    RULE_PREFERENCE's `incumbent` is PreferenceProposer.incumbent() (its value refitted to every answer)."""
    if rule not in (RULE_CONFIRMED, RULE_OBSERVED, RULE_PREFERENCE):
        raise ValueError("unknown best rule %r" % (rule,))
    out = {"rule": rule}
    if rule == RULE_PREFERENCE:
        out.update(refitted_objective=float(incumbent["objective"]), utility=float(incumbent["utility"]),
                   n_comparisons=int(incumbent["n_comparisons"]),
                   trial_comparisons=int(incumbent["trial_comparisons"]))
    if rule == RULE_CONFIRMED:
        if refilmed_mean is None or not math.isfinite(float(refilmed_mean)):
            raise ValueError("a confirmed best needs its re-filmed mean")
        out.update(confirm_top=int(k), refilmed_mean=float(refilmed_mean), refilmed_trials=int(n_frames))
    return out
