"""The statistics of a rating study: cells, the two-way RM-ANOVA, simple effects, machine vs human.

Every function takes validated ratings (``ratings_io.load_ratings``) or the
participant x condition x emotion cells made from them.  No ROS here.
"""

import math
import warnings
from dataclasses import dataclass, field
from typing import Dict

import numpy as np
import pandas as pd

from borfeo_ros.analysis.studies.ratings_io import (
    AGREEMENT_TOL,
    CONDITIONS,
    MEASURES,
    PADJUST_METHODS,
    AnalysisError,
    load_manifest,
)
from borfeo_ros.emotions import EMOTIONS

MIN_ERROR_DF = 2         # a test over participants with fewer error degrees of freedom is refused
FEW_PARTICIPANTS = 10    # below this many, p-values are reported with a warning in words
ZERO_VARIANCE = 1e-10    # error sum of squares below this share of the total counts as none


class TooFewParticipants(AnalysisError):
    """The sample cannot carry a test at all; the message is the sentence that says why."""


def too_few_participants(n, test):
    """The sentence refusing ``test`` over ``n`` participants, or None when they leave enough error df.

    Every test over participants here (the RM-ANOVA's effects, the paired
    t-tests) has at least n - 1 degrees of freedom of error.
    """
    df = n - 1
    if df >= MIN_ERROR_DF:
        return None
    df = max(df, 0)
    return ("%s is not computed: %d %s %d degree%s of freedom of error (n - 1), and the test needs at least %d; "
            "with so few its p-values mean nothing. It needs at least %d participants, and %d or more to mean much."
            % (test, n, "participant leaves" if n == 1 else "participants leave", df, "" if df == 1 else "s",
               MIN_ERROR_DF, MIN_ERROR_DF + 1, FEW_PARTICIPANTS))


def small_sample_warning(n):
    """The words to put beside p-values of a test over ``n`` participants; "" when there are enough."""
    if n >= FEW_PARTICIPANTS:
        return ""
    return "n = %d: too few participants for this test to mean much" % n


# --------------------------------------------------------------------------
# Cells
# --------------------------------------------------------------------------

def _emotions_in(values):
    present = set(values)
    return [e for e in EMOTIONS if e in present]


def stimulus_scores(ratings):
    """Per participant x stimulus: condition, target, target_rating, rating_sum, normalized."""
    r = ratings
    tgt = r[r["rated"] == r["target"]].set_index(["participant", "stimulus"])["rating"]
    info = r.groupby(["participant", "stimulus"], sort=False).agg(
        condition=("condition", "first"), target=("target", "first"),
        rating_sum=("rating", "sum"), n_rated=("rating", "size"))
    out = info.join(tgt.rename("target_rating"), how="left").reset_index()
    out["target_rating"] = out["target_rating"].astype(float)
    out["rating_sum"] = out["rating_sum"].astype(float)
    out["normalized"] = out["target_rating"] / out["rating_sum"]
    return out[["participant", "stimulus", "condition", "target", "target_rating", "rating_sum", "normalized"]]


def _cells(scores, column):
    cells = (scores.groupby(["participant", "condition", "target"], sort=False)[column]
             .mean().reset_index().rename(columns={"target": "emotion", column: "value"}))
    cells["value"] = cells["value"].astype(float)
    emo = _emotions_in(cells["emotion"])
    order = {e: i for i, e in enumerate(emo)}
    cond = {c: i for i, c in enumerate(CONDITIONS)}
    cells = cells.assign(_c=cells["condition"].map(cond), _e=cells["emotion"].map(order))
    cells = cells.sort_values(["participant", "_c", "_e"], kind="stable").drop(columns=["_c", "_e"])
    return cells.reset_index(drop=True)


def target_cells(ratings):
    """participant, condition, emotion, value: mean target rating over the cell's photos."""
    return _cells(stimulus_scores(ratings), "target_rating")


def normalized_cells(ratings):
    """participant, condition, emotion, value: mean normalized rating over the cell's photos."""
    return _cells(stimulus_scores(ratings), "normalized")


def measure_cells(ratings, measure):
    """Per participant x condition x emotion, the mean of `measure` (target or normalized ratings)."""
    if measure == "target":
        return target_cells(ratings)
    if measure == "normalized":
        return normalized_cells(ratings)
    raise ValueError("measure must be one of %s, not %r" % (", ".join(MEASURES), measure))


def _wide(cells):
    """Participants x (condition, emotion), complete; AnalysisError otherwise."""
    wide = cells.pivot_table(index="participant", columns=["condition", "emotion"], values="value",
                             aggfunc="mean")
    emo = _emotions_in(cells["emotion"])
    need = pd.MultiIndex.from_product([list(CONDITIONS), emo], names=["condition", "emotion"])
    missing = [c for c in need if c not in wide.columns]
    if missing:
        raise AnalysisError("no data for cell(s) %s" % ", ".join("%s/%s" % c for c in missing))
    wide = wide[need]
    incomplete = wide.index[wide.isna().any(axis=1)].tolist()
    if incomplete:
        raise AnalysisError("participant(s) %s lack cells; the RM-ANOVA needs complete data"
                            % ", ".join(map(str, incomplete)))
    return wide


def cell_summary(cells, confidence=0.95):
    """Per condition x emotion: n, mean, sd, sem and the t-based CI of the mean."""
    from scipy import stats
    rows = []
    for cond in CONDITIONS:
        for emo in _emotions_in(cells["emotion"]):
            v = cells.loc[(cells["condition"] == cond) & (cells["emotion"] == emo), "value"].to_numpy(float)
            n = len(v)
            mean = float(np.mean(v)) if n else float("nan")
            sd = float(np.std(v, ddof=1)) if n > 1 else float("nan")
            sem = float(stats.sem(v)) if n > 1 else float("nan")
            if n > 1 and sem > 0:
                lo, hi = stats.t.interval(confidence, n - 1, loc=mean, scale=sem)
            else:
                lo = hi = mean if n > 1 else float("nan")
            rows.append(dict(condition=cond, emotion=emo, n=n, mean=mean, sd=sd, sem=sem,
                             ci95_low=float(lo), ci95_high=float(hi)))
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------
# Two-way repeated-measures ANOVA
# --------------------------------------------------------------------------

_PG_RENAME = {"p-unc": "p_unc", "p-GG-corr": "p_GG_corr", "p-spher": "p_spher"}
ANOVA_COLUMNS = ["Source", "SS", "ddof1", "ddof2", "MS", "F", "p_unc", "p_GG_corr", "eps", "np2"]
SOURCES = ("condition", "emotion", "condition * emotion")


@dataclass
class AnovaResult:
    """Two-way RM-ANOVA condition x emotion.

    ``table``: pingouin's, columns Source, SS, ddof1 (NDF), ddof2 (DDF),
    MS, F, p_unc, p_GG_corr (Greenhouse-Geisser corrected p), eps, np2
    (partial eta squared).  ``statsmodels``: AnovaRM's Source, F, ddof1,
    ddof2, p_unc.  ``agreement``: both side by side with absolute
    differences; construction fails if they differ by more than ``tol``.
    ``untested``: {source: why} for the sources without error variance,
    whose F, p and np2 are NaN in ``table``.
    """
    measure: str
    n_participants: int
    table: pd.DataFrame
    statsmodels: pd.DataFrame
    agreement: pd.DataFrame
    tol: float = AGREEMENT_TOL
    untested: Dict[str, str] = field(default_factory=dict)

    def row(self, source):
        """The table's row for one source (a factor, their interaction, or the error)."""
        return self.table.set_index("Source").loc[source]


def pingouin_rm_anova(cells):
    """pingouin's detailed two-way RM-ANOVA table of complete cells."""
    import pingouin as pg
    data = cells[["participant", "condition", "emotion", "value"]].copy()
    for c in ("participant", "condition", "emotion"):
        data[c] = data[c].astype(str)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", category=FutureWarning)
        warnings.simplefilter("ignore", category=RuntimeWarning)  # 0/0 with no error variance
        aov = pg.rm_anova(data=data, dv="value", within=["condition", "emotion"], subject="participant",
                          detailed=True, effsize="np2")
    aov = aov.rename(columns=_PG_RENAME)
    cols = [c for c in ANOVA_COLUMNS if c in aov.columns]
    aov = aov[cols].copy()
    aov["Source"] = aov["Source"].astype(str).str.replace(":", " * ", regex=False)
    for c in cols[1:]:
        aov[c] = pd.to_numeric(aov[c], errors="coerce").astype(float)
    return aov.reset_index(drop=True)


def statsmodels_rm_anova(cells):
    """statsmodels AnovaRM table (Source, F, ddof1, ddof2, p_unc) of complete cells."""
    from statsmodels.stats.anova import AnovaRM
    data = cells[["participant", "condition", "emotion", "value"]].copy()
    for c in ("participant", "condition", "emotion"):
        data[c] = data[c].astype(str)
    data["value"] = data["value"].astype(float)
    res = AnovaRM(data, depvar="value", subject="participant", within=["condition", "emotion"]).fit()
    t = res.anova_table
    out = pd.DataFrame({
        "Source": [str(s).replace(":", " * ") for s in t.index],
        "F": t["F Value"].to_numpy(float),
        "ddof1": t["Num DF"].to_numpy(float),
        "ddof2": t["Den DF"].to_numpy(float),
        "p_unc": t["Pr > F"].to_numpy(float),
    })
    return out


def _interaction_ss(y):
    """Sum of squares of a participants x levels table left after the participant and level means."""
    r = y - y.mean(axis=1, keepdims=True) - y.mean(axis=0, keepdims=True) + y.mean()
    return float((r ** 2).sum())


def zero_error_sources(wide):
    """{source: why} for the RM-ANOVA sources whose error variance is zero.

    Each source's error term is its interaction with the participants; when
    that is zero (every participant shows the effect alike, or the ratings
    do not vary at all) F is infinite or 0/0, and pingouin and statsmodels
    return different meaningless numbers (inf against -3e14).
    """
    y = wide.to_numpy(float).reshape(len(wide), len(CONDITIONS), -1)
    total = float(((y - y.mean()) ** 2).sum())
    diff = y[:, CONDITIONS.index("borfeo")] - y[:, CONDITIONS.index("prototype")]
    per_diff = diff.mean(axis=1)
    error = {
        "condition": (float(((per_diff - per_diff.mean()) ** 2).sum()),
                      "every participant's borfeo - prototype difference is the same"),
        "emotion": (_interaction_ss(y.mean(axis=1)),
                    "every participant's ratings differ between the emotions in the same way"),
        "condition * emotion": (_interaction_ss(diff),
                                "every participant's borfeo - prototype differences change over the emotions in "
                                "the same way"),
    }
    return {src: why for src, (ss, why) in error.items() if not ss > ZERO_VARIANCE * total}


def two_way_rm_anova(cells, measure="target", tol=AGREEMENT_TOL):
    """RM-ANOVA condition x emotion on cells (participant, condition, emotion, value).

    Computed with pingouin ``rm_anova`` and with statsmodels ``AnovaRM``;
    raises :class:`AnalysisError` when their F or p differ by more than
    ``tol`` (F relative to max(1, |F|)), and :class:`TooFewParticipants`
    when the participants leave fewer than MIN_ERROR_DF degrees of freedom
    of error.  A source without error variance is not tested
    (``untested``) rather than compared.
    """
    wide = _wide(cells)
    n = len(wide)
    n_emo = len(_emotions_in(cells["emotion"]))
    refusal = too_few_participants(n, "The RM-ANOVA of the %s ratings" % measure)
    if refusal:
        raise TooFewParticipants(refusal)
    if n_emo < 2:
        raise AnalysisError("the two-way RM-ANOVA needs at least 2 target emotions, got %d" % n_emo)
    untested = {src: "not tested: its error variance is zero (%s), so F is infinite or undefined and a p-value "
                     "would mean nothing" % why for src, why in zero_error_sources(wide).items()}
    pg_t = pingouin_rm_anova(cells)
    blanked = [c for c in ("F", "p_unc", "p_GG_corr", "np2") if c in pg_t.columns]
    pg_t.loc[pg_t["Source"].isin(list(untested)), blanked] = np.nan
    sm_t = statsmodels_rm_anova(cells)
    a = pg_t[["Source", "F", "p_unc", "ddof1", "ddof2"]].merge(
        sm_t, on="Source", how="outer", suffixes=("_pingouin", "_statsmodels"))
    a["abs_diff_F"] = (a["F_pingouin"] - a["F_statsmodels"]).abs()
    a["abs_diff_p"] = (a["p_unc_pingouin"] - a["p_unc_statsmodels"]).abs()
    bad = []
    for r in a.itertuples():
        if r.Source in untested:
            continue
        both_nan_F = math.isnan(r.F_pingouin) and math.isnan(r.F_statsmodels)
        both_nan_p = math.isnan(r.p_unc_pingouin) and math.isnan(r.p_unc_statsmodels)
        # zero error variance: pingouin says inf, statsmodels ~1e15; both mean "infinite"
        both_inf_F = all(not math.isfinite(f) or abs(f) > 1e10 for f in (r.F_pingouin, r.F_statsmodels)) \
            and not (math.isnan(r.F_pingouin) or math.isnan(r.F_statsmodels))
        okF = both_nan_F or both_inf_F or r.abs_diff_F <= tol * max(1.0, abs(r.F_statsmodels))
        okp = both_nan_p or r.abs_diff_p <= tol
        okdf = r.ddof1_pingouin == r.ddof1_statsmodels and r.ddof2_pingouin == r.ddof2_statsmodels
        if not (okF and okp and okdf):
            bad.append(r.Source)
    if bad:
        raise AnalysisError("pingouin and statsmodels disagree on %s:\n%s" % (", ".join(bad), a.to_string()))
    a = a[["Source", "ddof1_pingouin", "ddof2_pingouin", "F_pingouin", "F_statsmodels", "abs_diff_F",
           "p_unc_pingouin", "p_unc_statsmodels", "abs_diff_p"]].rename(
        columns={"ddof1_pingouin": "ddof1", "ddof2_pingouin": "ddof2"})
    order = {s: i for i, s in enumerate(SOURCES)}
    a = a.sort_values("Source", key=lambda s: s.map(order)).reset_index(drop=True)
    return AnovaResult(measure=measure, n_participants=n, table=pg_t, statsmodels=sm_t, agreement=a, tol=tol,
                       untested=untested)


# --------------------------------------------------------------------------
# Simple main effects, correlation
# --------------------------------------------------------------------------

def _float(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def simple_effects(cells, padjust="holm", alpha=0.05, measure="target"):
    """Simple main effect of condition within each emotion: paired t-tests.

    One row per emotion: n, mean_prototype, mean_borfeo, mean_diff
    (borfeo - prototype), T, dof, p_unc, p_corr (``padjust`` over the
    emotions: "holm" (default) or "bonferroni"), significant (p_corr <
    alpha), cohen_d, ci95_low/ci95_high (of the mean difference), BF10,
    note (why an emotion is not tested: its differences do not vary).
    Raises :class:`TooFewParticipants` below MIN_ERROR_DF degrees of freedom
    (its sentence names ``measure``).
    """
    import pingouin as pg
    if padjust not in PADJUST_METHODS:
        raise ValueError("padjust must be one of %s, not %r" % (", ".join(PADJUST_METHODS), padjust))
    wide = _wide(cells)
    refusal = too_few_participants(len(wide), "The paired t-test of condition within each emotion (%s "
                                   "ratings)" % measure)
    if refusal:
        raise TooFewParticipants(refusal)
    rows = []
    for emo in _emotions_in(cells["emotion"]):
        x = wide[("borfeo", emo)].to_numpy(float)
        y = wide[("prototype", emo)].to_numpy(float)
        row = dict(emotion=emo, n=len(x), mean_prototype=float(y.mean()), mean_borfeo=float(x.mean()),
                   mean_diff=float((x - y).mean()), note="")
        if not np.ptp(x - y) > 0:
            # pingouin answers T = inf, p = 0 here: "significant" for a difference nobody measured the spread of.
            row.update(T=np.nan, dof=float(len(x) - 1), p_unc=np.nan, cohen_d=np.nan, ci95_low=np.nan,
                       ci95_high=np.nan, BF10=np.nan,
                       note="not tested: every participant's borfeo - prototype difference is the same")
            rows.append(row)
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = pg.ttest(x, y, paired=True).rename(columns={"p-val": "p_val", "CI95%": "CI95"}).iloc[0]
        ci = t.get("CI95")
        ci = list(ci) if ci is not None and np.ndim(ci) == 1 and len(ci) == 2 else [float("nan")] * 2
        row.update(T=_float(t["T"]), dof=_float(t["dof"]), p_unc=_float(t["p_val"]),
                   cohen_d=_float(t.get("cohen_d", t.get("cohen-d"))), ci95_low=_float(ci[0]),
                   ci95_high=_float(ci[1]), BF10=_float(t.get("BF10")))
        rows.append(row)
    out = pd.DataFrame(rows)
    p = out["p_unc"].to_numpy(float)
    corr = np.full(len(p), np.nan)
    ok = np.isfinite(p)
    if ok.any():
        _, corr[ok] = pg.multicomp(p[ok], alpha=alpha, method={"holm": "holm", "bonferroni": "bonf"}[padjust])
    out["p_corr"] = corr
    out["padjust"] = padjust
    out["significant"] = out["p_corr"] < alpha
    return out[["emotion", "n", "mean_prototype", "mean_borfeo", "mean_diff", "T", "dof", "p_unc", "p_corr",
                "padjust", "significant", "cohen_d", "ci95_low", "ci95_high", "BF10", "note"]]


def stimulus_means(ratings, manifest=None):
    """Per stimulus: condition, target, n, mean/sd of target and normalized ratings, machine_score."""
    s = stimulus_scores(ratings)
    g = s.groupby("stimulus", sort=False)
    out = g.agg(condition=("condition", "first"), target=("target", "first"),
                n=("participant", "size"), mean_target=("target_rating", "mean"),
                sd_target=("target_rating", "std"), mean_normalized=("normalized", "mean"),
                sd_normalized=("normalized", "std")).reset_index()
    out["machine_score"] = np.nan
    if manifest is not None:
        if not isinstance(manifest, pd.DataFrame) or "line" not in manifest.columns:
            manifest = load_manifest(manifest)
        scores = manifest.set_index("stimulus")["machine_score"]
        out["machine_score"] = out["stimulus"].map(scores).astype(float)
    order = {e: i for i, e in enumerate(EMOTIONS)}
    cond = {c: i for i, c in enumerate(CONDITIONS)}
    out = out.assign(_e=out["target"].map(order), _c=out["condition"].map(cond))
    return out.sort_values(["_e", "_c", "stimulus"]).drop(columns=["_e", "_c"]).reset_index(drop=True)


def machine_human_correlation(stim_means, measure="target"):
    """Pearson r of machine score vs mean human rating over stimuli, per target emotion.

    ``stim_means`` from :func:`stimulus_means`; stimuli without a machine
    score are left out.  A last row "all" pools every emotion.  Columns:
    emotion, n, r, ci95_low, ci95_high, p_val, slope, intercept (of the
    least-squares line human = intercept + slope * machine).  With fewer than
    3 points (or no variation) r and p are NaN; the CI needs 4 points.
    """
    import pingouin as pg
    from scipy import stats
    col = {"target": "mean_target", "normalized": "mean_normalized"}[measure]
    d = stim_means[np.isfinite(stim_means["machine_score"].to_numpy(float))]
    groups = [(e, d[d["target"] == e]) for e in _emotions_in(stim_means["target"])] + [("all", d)]
    rows = []
    for emo, g in groups:
        x = g["machine_score"].to_numpy(float)
        y = g[col].to_numpy(float)
        row = dict(emotion=emo, n=len(x), r=np.nan, ci95_low=np.nan, ci95_high=np.nan, p_val=np.nan,
                   slope=np.nan, intercept=np.nan)
        if len(x) >= 3 and np.ptp(x) > 0 and np.ptp(y) > 0:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                c = pg.corr(x, y, method="pearson").rename(columns={"p-val": "p_val", "CI95%": "CI95"}).iloc[0]
                lr = stats.linregress(x, y)
            row.update(r=_float(c["r"]), p_val=_float(c["p_val"]), slope=float(lr.slope),
                       intercept=float(lr.intercept))
            if len(x) >= 4:
                ci = c.get("CI95")
                if ci is not None and np.ndim(ci) == 1 and len(ci) == 2:
                    row.update(ci95_low=_float(ci[0]), ci95_high=_float(ci[1]))
        rows.append(row)
    return pd.DataFrame(rows)
