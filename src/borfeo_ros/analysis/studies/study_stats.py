"""What reviewers ask for beside the RM-ANOVA: recognition, a mixed model, reliability, attention, power.

* :func:`recognition` -- the emotion a rater *saw* in a face is the one they
  rated highest (a tie shares the vote equally); per target (and condition)
  the recognition rate, Wagner's unbiased hit rate Hu beside it, and the
  confusion matrix target x seen emotion.
* :func:`mixed_model` -- a linear mixed model with participants *and*
  stimuli as crossed random intercepts (statsmodels ``MixedLM``, REML,
  condition x emotion fixed effects in sum coding), so the condition effect
  generalises over photos as well as people; :func:`compare_with_anova`
  says where it and the RM-ANOVA disagree.
* :func:`rater_reliability` -- ICCs over the rated items (pingouin
  ``intraclass_corr``) and each rater's agreement with the others.
* :func:`load_attention` / :func:`attention_failures` -- the instructed-
  response checks the questionnaire wrote (``attention.csv``).
* :func:`power_analysis` -- power of the paired condition effect at the
  observed effect size, and the participants needed for 80% and 90%.

No ROS here.
"""

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Dict, List

import numpy as np
import pandas as pd

from borfeo_ros.analysis.studies.pairwise import confusion_counts, hit_rates, hu_against_chance
from borfeo_ros.analysis.studies.ratings_io import CONDITIONS, RATING_MAX, RATING_MIN, RatingsFileError
from borfeo_ros.analysis.studies.ratings_stats import (
    TooFewParticipants,
    _emotions_in,
    _wide,
    stimulus_scores,
    too_few_participants,
)
from borfeo_ros.emotions import EMOTIONS

ATTENTION_COLUMNS = ("participant", "check", "rated", "expected", "rating")
ICC_NAMES = {"ICC1": "ICC(1,1)", "ICC2": "ICC(A,1)", "ICC3": "ICC(C,1)",
             "ICC1k": "ICC(1,k)", "ICC2k": "ICC(A,k)", "ICC3k": "ICC(C,k)"}
ICC_DESCRIPTIONS = {"ICC(1,1)": "one rater, one-way random", "ICC(A,1)": "one rater, absolute agreement",
                    "ICC(C,1)": "one rater, consistency", "ICC(1,k)": "mean of k raters, one-way random",
                    "ICC(A,k)": "mean of k raters, absolute agreement", "ICC(C,k)": "mean of k raters, consistency"}
MIXED_METHODS = (["lbfgs"], ["powell"], ["nm"])
NO_CONFUSION = "none"   # recognition's most_confused where no answer named another emotion


# --------------------------------------------------------------------------
# Recognition and confusion
# --------------------------------------------------------------------------

def seen_emotions(ratings):
    """Per participant x stimulus x rated emotion: the vote (1, or 1/k for a k-way tie of the highest rating)."""
    r = ratings[["participant", "stimulus", "condition", "target", "rated", "rating"]].copy()
    top = r.groupby(["participant", "stimulus"])["rating"].transform("max")
    r["is_top"] = (r["rating"] == top).astype(float)
    r["vote"] = r["is_top"] / r.groupby(["participant", "stimulus"])["is_top"].transform("sum")
    return r


def confusion_matrix(ratings, condition=None):
    """Target (rows) x seen emotion (columns): the share of votes, rows summing to 1.

    ``condition``: "prototype", "borfeo" or None (both pooled).
    """
    v = seen_emotions(ratings)
    if condition is not None:
        v = v[v["condition"] == condition]
    targets = _emotions_in(v["target"])
    m = v.pivot_table(index="target", columns="rated", values="vote", aggfunc="sum", fill_value=0.0)
    m = m.reindex(index=targets, columns=list(EMOTIONS), fill_value=0.0)
    m = m.div(m.sum(axis=1), axis=0)
    m.index.name, m.columns.name = "target", "seen"
    return m


def recognition(ratings):
    """Recognition rate per condition x target: the share of votes for the target emotion, and Wagner's Hu.

    Columns: condition, target, n_votes (participant x stimulus pairs),
    rate (the raw hit rate), ``most_confused`` (the other emotion seen most)
    with its share; ``most_confused`` is "none" (share 0) where no vote went
    to another emotion. Then Wagner's unbiased hit rate ``hu`` (hits^2 /
    (votes for stimuli of the target x votes naming the target), over the
    condition's stimuli; :func:`pairwise.hit_rates`), ``hu_chance`` (the Hu
    a rater answering at random with the same answer shares would get), and
    ``hu_t``, ``hu_p``: a paired t-test over raters of arcsin(sqrt(Hu)) against
    arcsin(sqrt(chance)) (Wagner 1993). The raw rate rewards a rater who
    answers one emotion for everything; Hu does not (it is then 1/k of the raw
    rate with k balanced targets).
    """
    votes = seen_emotions(ratings)
    rows = []
    for cond in CONDITIONS:
        m = confusion_matrix(ratings, cond)
        sub = ratings[ratings["condition"] == cond]
        n = sub.groupby("target")[["participant", "stimulus"]].apply(lambda g: len(g.drop_duplicates()))
        v = votes[votes["condition"] == cond]
        hu = hit_rates(confusion_counts(v, categories=EMOTIONS)).set_index("category") if len(v) else None
        test = (hu_against_chance({p: confusion_counts(g, categories=EMOTIONS) for p, g in v.groupby("participant")})
                .set_index("category") if len(v) else None)
        for t in m.index:
            others = m.loc[t].drop(t)
            # idxmax of all zeros would name the first emotion (anger) as if it were confused.
            confused = str(others.idxmax()) if others.max() > 0 else NO_CONFUSION
            nan = float("nan")
            rows.append(dict(condition=cond, target=t, n_votes=int(n.get(t, 0)), rate=float(m.loc[t, t]),
                             most_confused=confused, confused_share=float(others.max()),
                             hu=float(hu.loc[t, "hu"]) if hu is not None else nan,
                             hu_chance=float(hu.loc[t, "chance"]) if hu is not None else nan,
                             hu_t=float(test.loc[t, "t"]) if test is not None else nan,
                             hu_p=float(test.loc[t, "p"]) if test is not None else nan))
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# Linear mixed model: participants and stimuli as crossed random effects
# --------------------------------------------------------------------------

@dataclass
class MixedResult:
    """The mixed model of one measure.

    ``fixed``: term, coef, se, z, p (statsmodels names, sum coding: the
    condition coefficient is half the borfeo - prototype difference averaged
    over emotions).  ``variances``: participant, stimulus, residual.
    ``condition``: the borfeo - prototype difference (2 x the coefficient),
    its SE, z and p.  ``interaction``: Wald chi2, df, p of all condition x
    emotion terms together.
    """
    measure: str
    n_obs: int
    fixed: pd.DataFrame
    variances: Dict[str, float]
    condition: Dict[str, float]
    interaction: Dict[str, float]
    converged: bool
    method: str
    notes: List[str] = field(default_factory=list)


def _mixed_data(ratings, measure):
    s = stimulus_scores(ratings)
    col = {"target": "target_rating", "normalized": "normalized"}[measure]
    d = s[["participant", "stimulus", "condition", "target"]].copy()
    d["value"] = s[col].astype(float)
    d["one"] = 1
    return d


def mixed_model(ratings, measure="target"):
    """REML fit of value ~ condition * emotion + (1 | participant) + (1 | stimulus).

    ``value`` is the participant's target (or normalized) rating of one
    stimulus.  statsmodels ``MixedLM`` with one group and two variance
    components; L-BFGS first (statsmodels' default BFGS often stops early on
    this crossed design), then Powell and Nelder-Mead if it does not
    converge.  Returns a :class:`MixedResult`; raises
    :class:`TooFewParticipants` when the participants are too few to
    estimate their variance (the rule of the RM-ANOVA).
    """
    import statsmodels.formula.api as smf
    d = _mixed_data(ratings, measure)
    refusal = too_few_participants(d["participant"].nunique(), "The linear mixed model of the %s ratings" % measure)
    if refusal:
        raise TooFewParticipants(refusal)
    emotions = _emotions_in(d["target"])
    formula = "value ~ C(condition, Sum) * C(target, Sum)" if len(emotions) > 1 else "value ~ C(condition, Sum)"
    model = smf.mixedlm(formula, d, groups="one", re_formula="0",
                        vc_formula={"participant": "0 + C(participant)", "stimulus": "0 + C(stimulus)"})
    fit, used, notes = None, None, []
    for method in MIXED_METHODS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                f = model.fit(reml=True, method=method, maxiter=2000)
            except (np.linalg.LinAlgError, ValueError) as e:
                notes.append("MixedLM with %s failed: %s" % (method[0], e))
                continue
        if fit is None or (f.converged and not fit.converged):
            fit, used = f, method[0]
        if f.converged:
            break
        notes.append("MixedLM with %s did not converge" % method[0])
    if fit is None:
        raise RuntimeError("; ".join(notes))
    names = list(fit.model.exog_names)
    fe = np.asarray(fit.fe_params, float)
    cov = np.asarray(fit.cov_params(), float)[:len(fe), :len(fe)]
    se = np.sqrt(np.diag(cov))
    from scipy import stats
    z = fe / se
    fixed = pd.DataFrame(dict(term=names, coef=fe, se=se, z=z, p=2 * stats.norm.sf(np.abs(z))))
    ci = [i for i, n in enumerate(names) if n.startswith("C(condition, Sum)") and ":" not in n]
    k = ci[0]
    # Sum coding: levels sorted (borfeo, prototype); the coefficient is borfeo's deviation from the mean.
    sign = 1.0 if "[S.borfeo]" in names[k] else -1.0
    diff, diff_se = 2 * sign * fe[k], 2 * se[k]
    condition = dict(estimate=float(diff), se=float(diff_se), z=float(diff / diff_se),
                     p=float(2 * stats.norm.sf(abs(diff / diff_se))))
    inter = [i for i, n in enumerate(names) if ":" in n]
    interaction = dict(chi2=float("nan"), df=0, p=float("nan"))
    if inter:
        b = fe[inter]
        c = cov[np.ix_(inter, inter)]
        chi2 = float(b @ np.linalg.solve(c, b))
        interaction = dict(chi2=chi2, df=len(inter), p=float(stats.chi2.sf(chi2, len(inter))))
    vc = np.asarray(fit.vcomp, float)
    variances = dict(participant=float(vc[0]), stimulus=float(vc[1]), residual=float(fit.scale))
    return MixedResult(measure=measure, n_obs=len(d), fixed=fixed, variances=variances, condition=condition,
                       interaction=interaction, converged=bool(fit.converged), method=used, notes=notes)


def compare_with_anova(mixed, anova_table, alpha=0.05):
    """Rows condition and condition x emotion: the RM-ANOVA's p, the mixed model's p, and whether they agree.

    They agree when both are below ``alpha`` or both are not.  The mixed
    model treats the photos as a sample too, so with few photos per cell a
    condition effect the RM-ANOVA finds can vanish in it: that is the case
    the report points out.
    """
    t = anova_table.set_index("Source")
    rows = []
    for src, mp, what in (("condition", mixed.condition["p"], "z test of borfeo - prototype"),
                          ("condition * emotion", mixed.interaction["p"],
                           "Wald chi2(%d) of the interaction terms" % mixed.interaction["df"])):
        if src not in t.index:
            continue
        corrected = ("p_GG_corr" in t.columns and src != "condition" and np.isfinite(t.loc[src, "p_GG_corr"]))
        ap = float(t.loc[src, "p_GG_corr"]) if corrected else float(t.loc[src, "p_unc"])
        agree = (ap < alpha) == (mp < alpha) if np.isfinite(ap) and np.isfinite(mp) else None
        rows.append(dict(effect=src, p_rm_anova=ap, p_mixed=float(mp), mixed_test=what, agree=agree))
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# Rater reliability
# --------------------------------------------------------------------------

def icc_table(data, targets, raters, ratings):
    """pingouin's six ICCs with the type names of pingouin >= 0.6 (ICC(1,1), ICC(A,1), ..., ICC(C,k))."""
    import pingouin as pg
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = pg.intraclass_corr(data=data, targets=targets, raters=raters, ratings=ratings)
    t = t.copy()
    t["Type"] = t["Type"].map(lambda s: ICC_NAMES.get(s, s))
    ci = t["CI95%"] if "CI95%" in t.columns else t["CI95"]
    t["ci95_low"] = [float(c[0]) for c in ci]
    t["ci95_high"] = [float(c[1]) for c in ci]
    t["Description"] = t["Type"].map(ICC_DESCRIPTIONS)
    return t[["Type", "Description", "ICC", "F", "df1", "df2", "pval", "ci95_low", "ci95_high"]].reset_index(
        drop=True)


def rater_reliability(ratings):
    """(ICC table over stimulus x rated-emotion items, per-rater agreement).

    The items are every stimulus x rated emotion (so a rater who rates all
    faces alike but in a different order than the others lowers it); the
    raters are the participants.  ICC(A,1) is the reliability of one rater,
    ICC(A,k) that of the mean of all k.  Per rater: the Pearson r of their
    ratings with the mean of the other raters (low r: a careless or
    confused rater).
    """
    d = ratings.assign(item=ratings["stimulus"] + "|" + ratings["rated"])
    icc = icc_table(d, "item", "participant", "rating")
    wide = d.pivot_table(index="item", columns="participant", values="rating", aggfunc="mean")
    rows = []
    for p in wide.columns:
        others = wide.drop(columns=p).mean(axis=1)
        x = wide[p].to_numpy(float)
        r = float(np.corrcoef(x, others.to_numpy(float))[0, 1]) if np.ptp(x) > 0 else float("nan")
        rows.append(dict(participant=p, r_with_others=r, mean_rating=float(np.mean(x))))
    per = pd.DataFrame(rows).sort_values("r_with_others", na_position="first").reset_index(drop=True)
    return icc, per


# --------------------------------------------------------------------------
# Attention checks
# --------------------------------------------------------------------------

def load_attention(path):
    """Read ``attention.csv`` (participant, check, rated, expected, rating; more columns kept).

    One row per instructed-response check answered ("set the <rated>
    scale of this face to <expected>").  Raises :class:`RatingsFileError`
    naming line and column.
    """
    try:
        d = pd.read_csv(path, dtype=str, keep_default_na=False)
    except FileNotFoundError:
        raise RatingsFileError("%s: no such file" % path, path=str(path)) from None
    missing = [c for c in ATTENTION_COLUMNS if c not in d.columns]
    if missing:
        raise RatingsFileError("%s: line 1 (header): missing column(s) %s" % (path, ", ".join(missing)),
                               path=str(path), line=1, column=missing[0])
    out = d.copy()
    for col in ("expected", "rating"):
        vals = []
        for i, v in enumerate(d[col]):
            try:
                x = int(float(v))
            except ValueError:
                raise RatingsFileError("%s: line %d, column '%s': %r is not a rating" % (path, i + 2, col, v),
                                       path=str(path), line=i + 2, column=col) from None
            if not RATING_MIN <= x <= RATING_MAX:
                raise RatingsFileError("%s: line %d, column '%s': %r is outside %d..%d"
                                       % (path, i + 2, col, v, RATING_MIN, RATING_MAX),
                                       path=str(path), line=i + 2, column=col)
            vals.append(x)
        out[col] = vals
    out["passed"] = out["rating"] == out["expected"]
    return out


def attention_failures(attention, max_failed=0):
    """Per participant: checks, failed, and ``fails`` (more than ``max_failed`` checks failed)."""
    g = attention.groupby("participant")
    t = pd.DataFrame(dict(checks=g.size(), failed=g["passed"].apply(lambda s: int((~s).sum()))))
    t["fails"] = t["failed"] > int(max_failed)
    return t.reset_index()


def drop_participants(ratings, participants, reason):
    """``ratings`` without ``participants``; ``attrs["dropped"]`` gains them with ``reason``."""
    participants = set(participants)
    out = ratings[~ratings["participant"].isin(participants)].copy()
    out.attrs = dict(ratings.attrs)
    dropped = dict(ratings.attrs.get("dropped", {}))
    dropped.update({p: reason for p in sorted(participants)})
    out.attrs["dropped"] = dropped
    return out


# --------------------------------------------------------------------------
# Power
# --------------------------------------------------------------------------

def _paired_power(dz, n, alpha):
    import pingouin as pg
    if not np.isfinite(dz) or dz == 0 or n < 2:
        return float("nan")
    return float(pg.power_ttest(d=abs(dz), n=n, alpha=alpha, contrast="paired"))


def _paired_n(dz, power, alpha):
    import pingouin as pg
    if not np.isfinite(dz) or abs(dz) < 1e-3:
        return float("nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        n = pg.power_ttest(d=abs(dz), power=power, alpha=alpha, contrast="paired")
    return float(math.ceil(n)) if n is not None and np.isfinite(n) else float("nan")


def power_analysis(cells, alpha=0.05, n_emotions_corrected=True):
    """Power of the condition effect at the observed effect size, and the n for 80% / 90%.

    From the participant x condition x emotion cells: for the main effect
    the paired difference borfeo - prototype averaged over emotions
    (Cohen's dz = mean / sd of the participants' differences; a
    two-level within factor's RM-ANOVA F equals this t squared); per emotion
    the same within that emotion, at alpha / n_emotions (Bonferroni, a
    conservative stand-in for Holm) when ``n_emotions_corrected``.  The
    observed effect size is itself an estimate: the n is a planning figure,
    not a promise.
    """
    wide = _wide(cells)
    emotions = _emotions_in(cells["emotion"])
    n = len(wide)
    rows = []

    def row(label, diff, a):
        sd = float(np.std(diff, ddof=1)) if len(diff) > 1 else float("nan")
        dz = float(np.mean(diff) / sd) if sd > 0 else float("nan")
        rows.append(dict(effect=label, n=n, mean_diff=float(np.mean(diff)), dz=dz, alpha=a,
                         power_now=_paired_power(dz, n, a), n_for_80=_paired_n(dz, 0.8, a),
                         n_for_90=_paired_n(dz, 0.9, a)))

    b = np.mean([wide[("borfeo", e)].to_numpy(float) for e in emotions], axis=0)
    p = np.mean([wide[("prototype", e)].to_numpy(float) for e in emotions], axis=0)
    row("condition (all emotions)", b - p, alpha)
    a_e = alpha / len(emotions) if n_emotions_corrected else alpha
    for e in emotions:
        row(e, wide[("borfeo", e)].to_numpy(float) - wide[("prototype", e)].to_numpy(float), a_e)
    return pd.DataFrame(rows)


def attention_path_beside(ratings_path):
    """``attention.csv`` in the folder of ``ratings_path`` if there is one (the questionnaire writes both)."""
    p = os.path.join(os.path.dirname(os.path.abspath(ratings_path)), "attention.csv")
    return p if os.path.isfile(p) else None
