"""``fit_human_model`` from a pairwise study: the human model fitted on people's choices between two faces.

The model form is the Likert fit's (:mod:`borfeo_ros.run.human_model`): per
emotion, a predicted rating ``g(x) = intercept + coef . (x - mean) / scale``
on the scorer's seven scores ``x`` of a face, clipped to 1..7. Here it is
fitted on the answers of a pairwise study (``comparisons.csv``: "which looks
more <emotion>?", left, right or about the same) by a probit likelihood on
the difference of the two faces' values::

    P(a chosen over b) = Phi((g(a) - g(b)) / s)

with a tie counted as half a choice each way, as the Bradley-Terry analysis
of the same study does (:mod:`borfeo_ros.analysis.studies.pairwise`). A
choice says nothing of where on the 1..7 scale a face lies, nor of how wide
the scale is, so two constants fix them: ``s`` = ``PAIR_NOISE`` = 1 rating
point (a face one point higher is chosen 84:16) and the intercept =
``MIDPOINT`` = 4, the study's average face. The objective a run maximizes,
``(g - 1) / 6``, is then the fitted judgment on the file's usual scale.

An emotion's model is fitted on the comparisons asked about it (a pairwise
study asks within one target emotion), its features standardized over that
emotion's stimuli, with a ridge penalty (a Gaussian prior on the
coefficients) chosen by an inner cross-validation over the training
stimuli. The fit is cross-validated by stimulus, as the Likert fit is: the
model of each fold never saw a comparison of its held-out faces, and is
judged on every comparison that holds one. Beside it the raw score of the
emotion alone (the same probit on one feature): the held-out McFadden
pseudo-R² (``1 - log-likelihood / that of a coin flip``) of both, stored as
the file's ``cv_r2`` and ``raw_cv_r2``; ``raw_r`` is Pearson's r of the raw
score with the stimuli's Bradley-Terry scores.

No ROS here.
"""

import os

import numpy as np
import pandas as pd
from scipy.special import log_ndtr

from borfeo_ros.analysis.studies.human_model_cv import (
    ALPHAS,
    DEFAULT_FOLDS,
    HELPS_MARGIN,
    fitted_model,
    require_scores,
    stimulus_folds,
    verdict_lines,
)
from borfeo_ros.analysis.studies.pair_study import load_comparisons
from borfeo_ros.analysis.studies.pairwise import TIE, bradley_terry
from borfeo_ros.analysis.studies.scores import SCORE_COLUMNS
from borfeo_ros.analysis.studies.tables import to_markdown
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.human_model import EmotionModel, HumanModelError

PAIR_NOISE = 1.0        # s, in rating points
MIDPOINT = 4.0          # the predicted rating of the study's average face
MIN_STIMULI = 6         # an emotion with fewer compared stimuli is left out
_LOG_SQRT_2PI = 0.5 * np.log(2.0 * np.pi)


def _log_lik(d, y):
    """Per comparison: y log Phi(d) + (1 - y) log Phi(-d) (y = 1: a chosen, 0: b, 0.5: a tie)."""
    return y * log_ndtr(d) + (1.0 - y) * log_ndtr(-d)


def probit_fit(D, y, alpha, max_iter=50, tol=1e-9):
    """The weights w maximizing sum log-likelihood(D w, y) - alpha / 2 |w|^2 (Newton's method; it is concave)."""
    w = np.zeros(D.shape[1])
    for _ in range(max_iter):
        d = D @ w
        log_phi = -0.5 * d * d - _LOG_SQRT_2PI
        lam_a = np.exp(log_phi - log_ndtr(d))       # phi(d) / Phi(d)
        lam_b = np.exp(log_phi - log_ndtr(-d))
        grad = D.T @ (y * lam_a - (1.0 - y) * lam_b) - alpha * w
        h = y * lam_a * (d + lam_a) + (1.0 - y) * lam_b * (lam_b - d)
        step = np.linalg.solve(D.T @ (D * h[:, None]) + alpha * np.eye(len(w)), grad)
        w = w + step
        if np.max(np.abs(step)) < tol:
            break
    return w


class _Comparisons:
    """One emotion's comparisons as indices into its stimuli, with their answers (1, 0 or 0.5)."""

    def __init__(self, stimuli, x, i, j, y):
        self.stimuli, self.x, self.i, self.j, self.y = stimuli, x, i, j, y

    def within(self, keep):
        """The comparisons whose two stimuli are both in ``keep`` (a boolean mask over the stimuli)."""
        return keep[self.i] & keep[self.j]

    def touching(self, held):
        """The comparisons that hold at least one stimulus of ``held``."""
        return held[self.i] | held[self.j]

    def fit(self, train, cols, alpha):
        """(w, mean, scale) fitted on the comparisons within ``train`` on the feature columns ``cols``."""
        x = self.x[:, cols]
        mean, scale = x[train].mean(axis=0), x[train].std(axis=0)
        scale[scale <= 1e-12] = 1.0
        z = (x - mean) / scale
        rows = self.within(train)
        w = probit_fit(z[self.i[rows]] - z[self.j[rows]], self.y[rows], alpha)
        return w, mean, scale

    def log_lik(self, rows, cols, w, mean, scale):
        """The summed log-likelihood of the comparisons ``rows`` under (w, mean, scale)."""
        z = (self.x[:, cols] - mean) / scale
        return float(_log_lik((z[self.i[rows]] - z[self.j[rows]]) @ w, self.y[rows]).sum())

    def correct(self, rows, cols, w, mean, scale):
        """(right, asked): the non-tie comparisons among ``rows`` whose chosen face the model predicts."""
        z = (self.x[:, cols] - mean) / scale
        d = (z[self.i[rows]] - z[self.j[rows]]) @ w
        y = self.y[rows]
        decided = y != 0.5
        return int(((d > 0) == (y > 0.5))[decided].sum()), int(decided.sum())


def _best_alpha(c, train, cols, folds, seed):
    """The penalty of highest held-out log-likelihood over an inner split of the training stimuli."""
    idx = np.flatnonzero(train)
    if len(idx) < 4:
        return ALPHAS[len(ALPHAS) // 2]
    inner = stimulus_folds(len(idx), folds, seed + 1)
    totals = np.zeros(len(ALPHAS))
    for fold in inner:
        held = np.zeros(len(train), bool)
        held[idx[fold]] = True
        rows = c.touching(held) & c.within(train)
        if not rows.any():
            continue
        for k, a in enumerate(ALPHAS):
            totals[k] += c.log_lik(rows, cols, *c.fit(train & ~held, cols, a))
    return float(ALPHAS[int(np.argmax(totals))])


def emotion_comparisons(comparisons, manifest, emotion, notes=None):
    """The :class:`_Comparisons` asked about ``emotion`` among stimuli with machine scores, or None if none;
    the stimuli left out for want of scores are said in ``notes``."""
    g = comparisons[comparisons["target"] == emotion]
    if g.empty:
        return None
    m = manifest.set_index("stimulus")
    stimuli = sorted(set(g["stimulus_a"]) | set(g["stimulus_b"]))
    x = np.array([[pd.to_numeric(m.at[s, c], errors="coerce") for c in SCORE_COLUMNS] for s in stimuli], float)
    ok = np.isfinite(x).all(axis=1)
    if notes is not None and (~ok).any():
        notes.append("%s: %d stimuli without machine scores left out with their comparisons: %s"
                     % (emotion, int((~ok).sum()), ", ".join(s for s, k in zip(stimuli, ok) if not k)))
    stimuli = [s for s, k in zip(stimuli, ok) if k]
    index = {s: k for k, s in enumerate(stimuli)}
    g = g[g["stimulus_a"].isin(index) & g["stimulus_b"].isin(index)]
    y = g["choice"].map({"a": 1.0, "b": 0.0, TIE: 0.5}).to_numpy(float)
    return _Comparisons(stimuli, x[ok], g["stimulus_a"].map(index).to_numpy(), g["stimulus_b"].map(index).to_numpy(),
                        y)


def _cross_validate(c, cols, folds, seed):
    """(held-out log-likelihood, held-out right, asked) over stimulus folds, each comparison counted once."""
    n = len(c.stimuli)
    ll, right, asked = 0.0, 0, 0
    scored = np.zeros(len(c.y), bool)
    for fold in stimulus_folds(n, folds, seed):
        held = np.zeros(n, bool)
        held[fold] = True
        rows = c.touching(held) & ~scored
        scored |= rows
        alpha = _best_alpha(c, ~held, cols, folds, seed)
        fit = c.fit(~held, cols, alpha)
        ll += c.log_lik(rows, cols, *fit)
        r, a = c.correct(rows, cols, *fit)
        right, asked = right + r, asked + a
    return ll, right, asked


def fit_pairwise_model(comparisons, manifest, scorer, folds=DEFAULT_FOLDS, seed=0, study=None, emotions=None):
    """(HumanModel, per-emotion report table, notes) from checked comparisons and the manifest."""
    require_scores(manifest)
    rows, models, notes = [], {}, []
    all_cols = list(range(len(SCORE_COLUMNS)))
    for e in emotions or EMOTIONS:
        c = emotion_comparisons(comparisons, manifest, e, notes)
        if c is None:
            continue
        if len(c.stimuli) < MIN_STIMULI or len(c.y) == 0:
            notes.append("%s: %d compared stimuli with machine scores; a cross-validated fit needs at least %d, "
                         "left out" % (e, len(c.stimuli), MIN_STIMULI))
            continue
        raw_col = [EMOTIONS.index(e)]
        null = len(c.y) * np.log(0.5)
        ll, right, asked = _cross_validate(c, all_cols, folds, seed)
        raw_ll, raw_right, _ = _cross_validate(c, raw_col, folds, seed)
        cv_r2, raw_cv_r2 = 1.0 - ll / null, 1.0 - raw_ll / null
        helps = bool(cv_r2 > 0 and cv_r2 > raw_cv_r2 + HELPS_MARGIN)
        everyone = np.ones(len(c.stimuli), bool)
        alpha = _best_alpha(c, everyone, all_cols, folds, seed)
        w, mean, scale = c.fit(everyone, all_cols, alpha)
        bt = bradley_terry(pd.DataFrame(dict(stimulus_a=np.array(c.stimuli)[c.i], stimulus_b=np.array(c.stimuli)[c.j],
                                             choice=pd.Series(c.y).map({1.0: "a", 0.0: "b", 0.5: TIE}))),
                           stimuli=c.stimuli)
        raw = c.x[:, raw_col[0]]
        bts = bt.scores.set_index("stimulus").loc[c.stimuli, "score"].to_numpy(float)
        raw_r = float(np.corrcoef(raw, bts)[0, 1]) if np.ptp(raw) > 0 and np.ptp(bts) > 0 else float("nan")
        models[e] = EmotionModel(intercept=MIDPOINT, coef=[float(v) * PAIR_NOISE for v in w],
                                 mean=[float(v) for v in mean], scale=[float(v) for v in scale], alpha=alpha,
                                 cv_r2=float(cv_r2), raw_cv_r2=float(raw_cv_r2), raw_r=raw_r, helps=helps)
        rows.append(dict(emotion=e, n_stimuli=len(c.stimuli), n_comparisons=len(c.y),
                         ties=int((c.y == 0.5).sum()), raw_r=raw_r, raw_heldout_pseudo_r2=float(raw_cv_r2),
                         model_heldout_pseudo_r2=float(cv_r2),
                         raw_heldout_correct=raw_right / asked if asked else float("nan"),
                         model_heldout_correct=right / asked if asked else float("nan"), alpha=alpha,
                         verdict="helps" if helps else "does not help"))
    if not models:
        raise HumanModelError("no emotion has comparisons of at least %d stimuli with machine scores%s"
                              % (MIN_STIMULI, "" if not notes else " (%s)" % "; ".join(notes)))
    hm = fitted_model(scorer, study, models)
    hm.study.update(answers="pairwise", n_stimuli=int(sum(r["n_stimuli"] for r in rows)),
                    n_participants=int(comparisons["participant"].nunique()),
                    n_comparisons=int(sum(r["n_comparisons"] for r in rows)),
                    folds=int(max(2, min(folds, min(r["n_stimuli"] for r in rows)))), cv_seed=int(seed),
                    pair_noise=PAIR_NOISE, midpoint=MIDPOINT)
    return hm, pd.DataFrame(rows), notes


def pairwise_report_markdown(table, model, notes=()):
    """The plain-words report of a fit on comparisons."""
    out = ["# Human model from a pairwise study: people's choices predicted from the scorer's seven outputs", "",
           "- scorer: %s %s" % (model.scorer.get("backend"), model.scorer.get("version", "")),
           "- study: %s (%d comparisons of %d stimuli, %d participants), %d-fold cross-validation by stimulus"
           % (model.study.get("export_dir", "?"), model.study["n_comparisons"], model.study["n_stimuli"],
              model.study["n_participants"], model.study["folds"]), "",
           "Per emotion P(a looks more <emotion> than b) = Phi(g(a) - g(b)), g the predicted rating (a tie half a "
           "choice each way); choices fix neither the scale's midpoint nor its width, so g is %g at the study's "
           "average face and one point of g is one probit unit (84:16). raw_r: Pearson r of the raw score with "
           "the stimuli's Bradley-Terry scores; *_heldout_pseudo_r2: 1 - held-out log-likelihood / a coin flip's, "
           "the raw score alone and the model on all seven scores; *_heldout_correct: the share of held-out "
           "non-tie choices predicted. 'helps' = the model's beats the raw score's by more than %g."
           % (MIDPOINT, HELPS_MARGIN), "", to_markdown(table)]
    out += verdict_lines(table, "people's choices", "choices")
    if notes:
        out += ["", "Notes:", ""] + ["- %s" % n for n in notes]
    return "\n".join(out) + "\n"


def comparisons_file(export_dir, path=None):
    """The comparisons file of an export (default <export>/responses/comparisons.csv), refused if absent."""
    path = path or os.path.join(export_dir, "responses", "comparisons.csv")
    if not os.path.isfile(path):
        raise HumanModelError("%s: no comparisons (a pairwise study's answers: rating_study --mode pairwise "
                              "writes them)" % path)
    return path


def load_pairwise_study(export_dir, manifest, comparisons_path=None):
    """(comparisons, path): the export's checked comparisons (:func:`pair_study.load_comparisons`)."""
    path = comparisons_file(export_dir, comparisons_path)
    return load_comparisons(path, manifest=manifest), path


__all__ = ["MIDPOINT", "PAIR_NOISE", "comparisons_file", "emotion_comparisons", "fit_pairwise_model",
           "load_pairwise_study", "pairwise_report_markdown", "probit_fit"]
