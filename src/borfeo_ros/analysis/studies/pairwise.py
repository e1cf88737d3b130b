"""Pairwise choices and recognition in rating studies: Bradley-Terry scores and Wagner's unbiased hit rate.

* :func:`bradley_terry` -- a score per stimulus from "which of these two looks
  more <emotion>?" answers: ``P(i chosen over j) = 1 / (1 + exp(-(s_i - s_j)))``
  (Bradley & Terry 1952), fitted by Newton's method on the penalized log
  likelihood. A tie ("about the same") counts as half a win each way, the
  usual convention in Bradley-Terry fits (Davidson's tie model would add a
  parameter the small studies here cannot pin down). A small ridge
  (``ridge / 2 * sum(s^2)``, a N(0, 1/ridge) prior on each score) keeps a
  stimulus that always won finite, and centres the scores (they sum to 0). The
  scores are in logits: two stimuli a score of 1 apart are chosen 73:27.
  Intervals from the observed Fisher information (Wald) or by bootstrap over
  comparisons or over participants (a participant's answers hang together,
  so resampling participants is the honest choice once there are a dozen).
  :func:`against_likert` sets them beside the same stimuli's mean ratings.
* :func:`hit_rates` -- per emotion, from a confusion matrix of *counts*
  (rows: the emotion a stimulus was made to show, columns: the answer), the
  raw hit rate and Wagner's unbiased hit rate (Wagner 1993, J. Nonverbal
  Behavior 17:3-28) ``Hu = hits^2 / (row total * column total)``, the hit rate
  times the share of the answers naming that emotion that were right. A rater
  who answers "happiness" to everything has a raw happiness hit rate of 1 but
  a Hu of 1/7 with seven balanced emotions. Beside it the chance Hu
  ``(row total / N) * (column total / N)``, and both arcsine-square-root
  transformed, the scale on which Wagner tests Hu against chance
  (:func:`hu_against_chance`, a paired t-test over raters).
* :func:`pair_orders` -- a balanced design for a pairwise study: pairs within
  a group (e.g. the stimuli of one target emotion), chosen so that within a
  participant each stimulus appears equally often and no pair twice, the
  pairs spread evenly over participants and each stimulus is shown on either
  side about as often.
"""

import math
from dataclasses import dataclass, field
from typing import List

import numpy as np
import pandas as pd
from scipy import stats

from borfeo_ros.analysis.studies.study_design import participant_ids

TIE = "tie"
CHOICES = ("a", "b", TIE)
INTERVALS = ("fisher", "bootstrap")
RESAMPLE = ("comparisons", "participants")


# --------------------------------------------------------------------------
# Bradley-Terry
# --------------------------------------------------------------------------

@dataclass
class BradleyTerry:
    """A Bradley-Terry fit.

    ``scores``: one row per stimulus (stimulus, score, se, ci_low, ci_high,
    wins, losses, ties, n, win_share; a tie counts half in win_share).
    ``cov``: the (centred) scores' covariance from the observed Fisher information.
    """
    scores: pd.DataFrame
    cov: np.ndarray
    ridge: float
    interval: str
    level: float
    n_comparisons: int
    log_likelihood: float
    iterations: int
    notes: List[str] = field(default_factory=list)

    def score(self, stimulus):
        """The fitted score of one stimulus."""
        return float(self.scores.set_index("stimulus").loc[stimulus, "score"])

    def probability(self, a, b):
        """P(a chosen over b) under the fit (a tie left out, as in the fit)."""
        return float(1.0 / (1.0 + math.exp(-(self.score(a) - self.score(b)))))


def _comparison_frame(comparisons):
    """Columns stimulus_a, stimulus_b, choice ("a", "b" or "tie") and participant, checked."""
    if isinstance(comparisons, pd.DataFrame):
        df = comparisons.copy()
    else:
        rows = [tuple(r) for r in comparisons]
        if any(len(r) not in (3, 4) for r in rows):
            raise ValueError("each comparison is (stimulus_a, stimulus_b, choice[, participant])")
        df = pd.DataFrame([r + ("",) * (4 - len(r)) for r in rows],
                          columns=["stimulus_a", "stimulus_b", "choice", "participant"])
    missing = [c for c in ("stimulus_a", "stimulus_b", "choice") if c not in df.columns]
    if missing:
        raise ValueError("comparisons need the columns stimulus_a, stimulus_b, choice; missing %s"
                         % ", ".join(missing))
    if "participant" not in df.columns:
        df["participant"] = ""
    bad = ~df["choice"].isin(CHOICES)
    if bad.any():
        k = int(np.flatnonzero(bad.to_numpy())[0])
        raise ValueError("comparison %d: choice must be one of %s, got %r"
                         % (k, ", ".join(CHOICES), df["choice"].iloc[k]))
    same = (df["stimulus_a"] == df["stimulus_b"]).to_numpy()
    if same.any():
        k = int(np.flatnonzero(same)[0])
        raise ValueError("comparison %d compares %r with itself" % (k, df["stimulus_a"].iloc[k]))
    return df.reset_index(drop=True)


def _bt_newton(n, i, j, y, ridge, max_iter=100, tol=1e-10):
    """Maximize sum(y log p + (1 - y) log(1 - p)) - ridge/2 |s|^2, p = sigmoid(s_i - s_j), sum(s) = 0.

    ``y`` is 1 (a chosen), 0 (b chosen) or 0.5 (a tie). Returns (s, log
    likelihood, minus the Hessian, iterations).
    """
    s = np.zeros(n)
    one = np.ones((n, n)) / n            # the direction the likelihood cannot see (a shift of all scores)

    def terms(s):
        d = s[i] - s[j]
        logp = -np.logaddexp(0.0, -d)         # log sigmoid(d)
        logq = -np.logaddexp(0.0, d)          # log sigmoid(-d)
        ll = float(np.sum(y * logp + (1 - y) * logq))
        p = np.exp(logp)
        g = np.zeros(n)
        np.add.at(g, i, y - p)
        np.add.at(g, j, p - y)
        w = p * (1 - p)
        H = np.zeros((n, n))
        np.add.at(H, (i, i), w)
        np.add.at(H, (j, j), w)
        np.add.at(H, (i, j), -w)
        np.add.at(H, (j, i), -w)
        return ll, g - ridge * s, H + ridge * np.eye(n)

    ll, g, H = terms(s)
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 (the count is reported after the loop)
        step = np.linalg.solve(H + one, g)
        step -= step.mean()
        obj = ll - 0.5 * ridge * s @ s
        a = 1.0
        while True:
            new = s + a * step
            ll_new, g_new, H_new = terms(new)
            if ll_new - 0.5 * ridge * new @ new >= obj - 1e-12 or a < 1e-10:
                break
            a *= 0.5
        s, ll, g, H = new, ll_new, g_new, H_new
        if np.max(np.abs(a * step)) < tol:
            break
    return s, ll, H, it


def _wins(df, stimuli):
    out = {s: dict(wins=0.0, losses=0.0, ties=0.0) for s in stimuli}
    for a, b, c in zip(df["stimulus_a"], df["stimulus_b"], df["choice"]):
        if c == TIE:
            out[a]["ties"] += 1
            out[b]["ties"] += 1
        else:
            w, l = (a, b) if c == "a" else (b, a)
            out[w]["wins"] += 1
            out[l]["losses"] += 1
    return out


def bradley_terry(comparisons, stimuli=None, ridge=0.1, interval="fisher", level=0.95,
                  resample="comparisons", n_boot=1000, seed=0):
    """Bradley-Terry scores per stimulus, with intervals (see the module's docstring).

    ``comparisons``: a DataFrame with stimulus_a, stimulus_b, choice ("a",
    "b" or "tie") and optionally participant, or tuples in that order.
    ``stimuli``: all stimuli to score (a stimulus never compared gets 0 and the
    prior's interval); default those compared. ``ridge`` 0 is the plain
    maximum-likelihood fit, refused when a stimulus won or lost every one of
    its comparisons (its score would be infinite). ``interval``: "fisher"
    (Wald, from the observed information) or "bootstrap" (percentile, ``n_boot``
    refits resampling ``resample``: "comparisons" or "participants").
    """
    if interval not in INTERVALS:
        raise ValueError("interval must be one of %s, got %r" % (", ".join(INTERVALS), interval))
    if resample not in RESAMPLE:
        raise ValueError("resample must be one of %s, got %r" % (", ".join(RESAMPLE), resample))
    if not (ridge >= 0 and math.isfinite(ridge)):
        raise ValueError("ridge must be >= 0, got %r" % (ridge,))
    if not 0 < level < 1:
        raise ValueError("level must be in (0, 1), got %r" % (level,))
    df = _comparison_frame(comparisons)
    if len(df) == 0:
        raise ValueError("no comparisons")
    seen = list(pd.unique(pd.concat([df["stimulus_a"], df["stimulus_b"]])))
    if stimuli is None:
        stimuli = seen
    else:
        stimuli = list(stimuli)
        unknown = sorted(set(seen) - set(stimuli), key=str)
        if unknown:
            raise ValueError("comparisons name stimuli not in stimuli: %s" % ", ".join(map(str, unknown)))
    index = {s: k for k, s in enumerate(stimuli)}
    counts = _wins(df, stimuli)
    notes = []
    if ridge == 0:
        for s in seen:
            c = counts[s]
            if c["losses"] + c["ties"] == 0 or c["wins"] + c["ties"] == 0:
                raise ValueError("%r %s every comparison, so its maximum-likelihood score is infinite; "
                                 "use ridge > 0" % (s, "won" if c["losses"] + c["ties"] == 0 else "lost"))
        if len(seen) < len(stimuli):
            raise ValueError("with ridge 0, every stimulus must be compared (%d are not)"
                             % (len(stimuli) - len(seen)))
    i = df["stimulus_a"].map(index).to_numpy()
    j = df["stimulus_b"].map(index).to_numpy()
    y = df["choice"].map({"a": 1.0, "b": 0.0, TIE: 0.5}).to_numpy()
    n = len(stimuli)
    s, ll, H, it = _bt_newton(n, i, j, y, ridge)
    # The scores are centred (they sum to 0): their covariance is the inverse information on that
    # subspace. The ridge alone decides a shift of all scores, which no comparison can tell.
    P = np.eye(n) - np.ones((n, n)) / n
    cov = P @ (np.linalg.inv(H) if ridge > 0 else np.linalg.pinv(H)) @ P
    z = stats.norm.ppf(0.5 + level / 2)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if interval == "fisher":
        lo, hi = s - z * se, s + z * se
    else:
        rng = np.random.default_rng(seed)
        groups = ([np.arange(len(df))] if resample == "comparisons" else
                  [np.flatnonzero((df["participant"] == p).to_numpy()) for p in pd.unique(df["participant"])])
        if resample == "participants" and len(groups) < 5:
            notes.append("only %d participants to resample" % len(groups))
        draws = np.empty((int(n_boot), n))
        for b in range(int(n_boot)):
            if resample == "comparisons":
                rows = rng.integers(0, len(df), len(df))
            else:
                rows = np.concatenate([groups[k] for k in rng.integers(0, len(groups), len(groups))])
            draws[b] = _bt_newton(n, i[rows], j[rows], y[rows], max(ridge, 1e-6))[0]
        if ridge == 0:
            notes.append("bootstrap refits use ridge 1e-6 (a resample can leave a stimulus unbeaten)")
        lo, hi = np.quantile(draws, [0.5 - level / 2, 0.5 + level / 2], axis=0)
    rows = []
    for k, st in enumerate(stimuli):
        c = counts[st]
        m = c["wins"] + c["losses"] + c["ties"]
        rows.append(dict(stimulus=st, score=float(s[k]), se=float(se[k]), ci_low=float(lo[k]), ci_high=float(hi[k]),
                         wins=int(c["wins"]), losses=int(c["losses"]), ties=int(c["ties"]), n=int(m),
                         win_share=(c["wins"] + 0.5 * c["ties"]) / m if m else float("nan")))
    return BradleyTerry(pd.DataFrame(rows), cov, float(ridge), interval, float(level), len(df), ll, it, notes)


def against_likert(fit, likert, level=0.95):
    """How the Bradley-Terry scores agree with the same stimuli's Likert results.

    ``likert``: stimulus -> its mean rating (a Series or mapping), e.g. the
    target-emotion rating averaged over participants. Returns (table, summary):
    the table has stimulus, score, likert for the stimuli in both; the summary
    n, Spearman's rho and Pearson's r, each with its p and a Fisher-z interval
    at ``level`` (NaN with fewer than 4 stimuli).
    """
    likert = pd.Series(likert, dtype=float)
    t = fit.scores[["stimulus", "score"]].merge(likert.rename("likert").rename_axis("stimulus").reset_index(),
                                                on="stimulus", how="inner").dropna()
    n = len(t)
    out = dict(n=n)
    for name, func in (("spearman", stats.spearmanr), ("pearson", stats.pearsonr)):
        r = p = lo = hi = float("nan")
        if n >= 3 and t["score"].nunique() > 1 and t["likert"].nunique() > 1:
            res = func(t["score"], t["likert"])
            r, p = float(res[0]), float(res[1])
            if n >= 4:
                z = math.atanh(max(min(r, 1 - 1e-12), -1 + 1e-12))
                half = stats.norm.ppf(0.5 + level / 2) / math.sqrt(n - 3)
                lo, hi = math.tanh(z - half), math.tanh(z + half)
        out.update({name: r, name + "_p": p, name + "_ci_low": lo, name + "_ci_high": hi})
    return t, out


# --------------------------------------------------------------------------
# Wagner's unbiased hit rate
# --------------------------------------------------------------------------

def _counts(confusion):
    if isinstance(confusion, pd.DataFrame):
        m = confusion.astype(float)
    else:
        a = np.asarray(confusion, dtype=float)
        if a.ndim != 2 or a.shape[0] != a.shape[1]:
            raise ValueError("a confusion matrix without labels must be square, got shape %s" % (a.shape,))
        m = pd.DataFrame(a, index=range(len(a)), columns=range(len(a)))
    if not np.all(np.isfinite(m.to_numpy())) or (m.to_numpy() < 0).any():
        raise ValueError("a confusion matrix holds counts (finite, >= 0)")
    missing = [t for t in m.index if t not in m.columns]
    if missing:
        raise ValueError("rows %s have no answer column of their own" % ", ".join(map(str, missing)))
    return m


def hit_rates(confusion):
    """Per category (row): raw hit rate, Wagner's Hu, the chance Hu, and their arcsine-square-root transforms.

    ``confusion``: counts, rows the category a stimulus was made to show,
    columns the answer (a DataFrame whose columns include every row label,
    e.g. targets x the seven emotions; or a square array). Fractional counts
    (a k-way tie as 1/k of a vote each) are fine. Not row shares: Hu needs
    each answer's column total over stimuli as they were shown.
    Columns: category, n_stimuli (row total), n_answers (column total), hits,
    hit_rate, hu, chance (``row/N * column/N``), hu_arcsine, chance_arcsine.
    Hu is 0 for a category never answered and NaN for one never shown.
    """
    m = _counts(confusion)
    N = float(m.to_numpy().sum())
    rows = []
    for t in m.index:
        row, col, hits = float(m.loc[t].sum()), float(m[t].sum()), float(m.loc[t, t])
        if row == 0:
            hu = rate = chance = float("nan")
        else:
            rate = hits / row
            hu = hits * hits / (row * col) if col > 0 else 0.0
            chance = (row / N) * (col / N)
        rows.append(dict(category=t, n_stimuli=row, n_answers=col, hits=hits, hit_rate=rate, hu=hu, chance=chance,
                         hu_arcsine=_arcsine(hu), chance_arcsine=_arcsine(chance)))
    return pd.DataFrame(rows)


def _arcsine(p):
    return float("nan") if not math.isfinite(p) else math.asin(math.sqrt(min(max(p, 0.0), 1.0)))


def confusion_counts(votes, target="target", answer="rated", weight="vote", categories=None):
    """A target x answer matrix of counts from one row per answer (``weight``: its share of a vote, or None for 1).

    The study's :func:`study_stats.seen_emotions` rows fit as they are
    (target, rated, vote). ``categories``: the answer columns (default those
    present and every target).
    """
    w = votes[weight] if weight is not None else pd.Series(1.0, index=votes.index)
    m = pd.crosstab(votes[target], votes[answer], values=w, aggfunc="sum").fillna(0.0)
    cols = list(categories) if categories is not None else list(dict.fromkeys(list(m.columns) + list(m.index)))
    return m.reindex(columns=cols, fill_value=0.0).astype(float)


def hu_against_chance(confusions):
    """Per category, a paired t-test over raters of arcsin(sqrt(Hu)) against arcsin(sqrt(chance)) (Wagner 1993).

    ``confusions``: rater -> confusion matrix of counts (as for
    :func:`hit_rates`). Columns: category, n_raters, hu_mean, chance_mean,
    t, df, p (two-sided; NaN with fewer than 2 raters or no spread).
    """
    per = []
    for rater, conf in confusions.items():
        h = hit_rates(conf)
        h["rater"] = rater
        per.append(h)
    if not per:
        raise ValueError("no raters")
    allh = pd.concat(per, ignore_index=True)
    out = []
    for cat, g in allh.groupby("category", sort=False):
        g = g.dropna(subset=["hu_arcsine", "chance_arcsine"])
        t = p = float("nan")
        diff = g["hu_arcsine"] - g["chance_arcsine"]
        if len(g) >= 2 and diff.std(ddof=1) > 0:
            res = stats.ttest_rel(g["hu_arcsine"], g["chance_arcsine"])
            t, p = float(res.statistic), float(res.pvalue)
        out.append(dict(category=cat, n_raters=int(len(g)), hu_mean=float(g["hu"].mean()),
                        chance_mean=float(g["chance"].mean()), t=t, df=int(len(g) - 1), p=p))
    return pd.DataFrame(out)


# --------------------------------------------------------------------------
# A balanced pairwise design
# --------------------------------------------------------------------------

ATTEMPTS = 30       # greedy draws per participant and group; the most balanced is kept


def _greedy_pairs(members, pairs, want, asked, rng):
    """`want` of `pairs`, each the one whose stimuli were seen least so far (the larger count, then
    the sum), then the least asked over earlier participants, then a draw; and the spread of the counts."""
    seen = dict.fromkeys(members, 0)
    todo = list(pairs)
    chosen = []
    for _ in range(want):
        noise = rng.random(len(todo))
        k = min(range(len(todo)), key=lambda n: (max(seen[todo[n][0]], seen[todo[n][1]]),
                                                 seen[todo[n][0]] + seen[todo[n][1]],
                                                 asked.get(todo[n], 0), noise[n]))
        a, b = todo.pop(k)
        seen[a] += 1
        seen[b] += 1
        chosen.append((a, b))
    return chosen, max(seen.values()) - min(seen.values())


def pair_orders(stimuli, n_participants, seed, groups=None, pairs_per_group=None):
    """pairs.csv rows for a pairwise study: participant, position, group, stimulus_a (left), stimulus_b (right).

    ``groups``: stimulus -> group (e.g. its target emotion; pairs are only
    drawn within a group), default one group. ``pairs_per_group``: how many
    pairs each participant judges per group (default: every pair of the group
    once). Participants are served in turn; each of their pairs is the one,
    among the pairs they have not had, whose stimuli they have seen least
    (the larger count, then the sum), then the one asked least over the
    participants before them, then a draw with their own seed; of ATTEMPTS
    such greedy draws the most balanced is kept. So within a participant no
    pair comes twice and each stimulus of a group appears equally often to
    one (in every design of 2..12 stimuli tried), and the pairs spread over
    participants (asked counts differ by one, at most two). The side of a pair
    is the one its left stimulus has had less often (the participant's own
    draw on a tie), and the order is their own seeded permutation (seed, 2, i),
    as presentation_orders does. Participant i's pairs depend on the
    participants before them, not on how many come after.
    """
    stimuli = sorted(stimuli)
    if len(set(stimuli)) != len(stimuli):
        raise ValueError("stimuli must be unique")
    groups = {s: "" for s in stimuli} if groups is None else dict(groups)
    missing = [s for s in stimuli if s not in groups]
    if missing:
        raise ValueError("no group for %s" % ", ".join(map(str, missing)))
    by_group = {}
    for s in stimuli:
        by_group.setdefault(groups[s], []).append(s)
    plan = []
    for g, members in sorted(by_group.items(), key=lambda kv: str(kv[0])):
        if len(members) < 2:
            raise ValueError("group %r has %d stimulus; a pair needs two" % (g, len(members)))
        pairs = [(a, b) for k, a in enumerate(members) for b in members[k + 1:]]
        want = len(pairs) if pairs_per_group is None else int(pairs_per_group)
        if not 1 <= want <= len(pairs):
            raise ValueError("pairs_per_group must be 1..%d for group %r (its pairs), got %r"
                             % (len(pairs), g, pairs_per_group))
        plan.append((g, pairs, want))
    asked = {}          # pair -> how many participants had it
    left = {}           # stimulus -> how often it was on the left
    rows = []
    for i, pid in enumerate(participant_ids(n_participants)):
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 2, i]))
        mine = []
        for g, pairs, want in plan:
            floor = sum(sorted(asked.get(p, 0) for p in pairs)[:want])   # the least-asked pairs' total
            best = None
            for _ in range(ATTEMPTS):
                chosen, spread = _greedy_pairs(by_group[g], pairs, want, asked, rng)
                cost = (spread, sum(asked.get(p, 0) for p in chosen))
                if best is None or cost < best[0]:
                    best = (cost, chosen)
                if cost <= (1, floor):
                    break
            for a, b in best[1]:
                asked[(a, b)] = asked.get((a, b), 0) + 1
                la, lb = left.get(a, 0), left.get(b, 0)
                if lb < la or (lb == la and rng.random() < 0.5):
                    a, b = b, a
                left[a] = left.get(a, 0) + 1
                mine.append((g, a, b))
        perm = rng.permutation(len(mine))
        rows.extend((pid, pos + 1) + mine[j] for pos, j in enumerate(perm))
    return pd.DataFrame(rows, columns=["participant", "position", "group", "stimulus_a", "stimulus_b"])


__all__ = ["BradleyTerry", "against_likert", "bradley_terry", "confusion_counts", "hit_rates", "hu_against_chance",
           "pair_orders"]
