"""``fit_human_model``: from a finished rating study to a scorer adapted to people.

Per emotion a ridge regression predicts the mean human rating of a face for
that emotion from the scorer's seven scores of the face (the manifest's
``score_<emotion>`` columns, as ``export_stimuli`` writes them: a BORFEO
stimulus's are its trial's, what the optimizer saw).  Every stimulus of the
study is a training face for every emotion (a sad face's low "happy" rating
is information about happiness too).  The backends in borfeo give no action
units, so the seven scores are the features.

The fit is cross-validated by stimulus (k folds over the faces; the penalty
chosen inside each training fold): the held-out R² of the model is shown
next to the raw score's correlation with the ratings and the held-out R² of
the raw score rescaled linearly (the fairest "no adaptation" baseline).  An
emotion where the model does not beat the raw score is said so plainly.

A pairwise study ("which of these two looks more <emotion>?") fits the same
model form on its choices instead (:mod:`human_model_pairs`); ``--mode``
chooses, and by default the export's answers do (:func:`study_mode`).

    fit_human_model <export dir> [--mode auto|likert|pairwise] [--ratings FILE | --comparisons FILE]
                    [-o model.json] [--folds 5]

No ROS here.
"""

import argparse
import json
import os
import sys
from typing import Optional

import numpy as np
import pandas as pd
import yaml

from borfeo_ros.analysis.studies import human_model_pairs as pairs
from borfeo_ros.analysis.studies.human_model_cv import (
    ALPHAS,
    DEFAULT_FOLDS,
    HELPS_MARGIN,
    fitted_model,
    require_scores,
    stimulus_folds,
    verdict_lines,
)
from borfeo_ros.analysis.studies.ratings_io import RatingsFileError, load_manifest, load_ratings
from borfeo_ros.analysis.studies.scores import SCORE_COLUMNS
from borfeo_ros.analysis.studies.stimuli import file_sha256
from borfeo_ros.analysis.studies.tables import to_markdown
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.human_model import EmotionModel, HumanModelError, model_to_dict


def study_scorer(export_dir):
    """{backend, version} of the runs of an export (export.yaml); HumanModelError if absent or mixed."""
    path = os.path.join(export_dir, "export.yaml")
    if not os.path.isfile(path):
        raise HumanModelError("%s: no export.yaml; give the scorer with --scorer BACKEND:VERSION" % export_dir)
    with open(path) as f:
        info = yaml.safe_load(f) or {}
    scorers = {json.dumps(r.get("scorer"), sort_keys=True, default=str) for r in info.get("runs") or []}
    if len(scorers) != 1:
        raise HumanModelError("%s: the runs used %s scorers; a model is fitted for one scorer"
                              % (path, len(scorers) or "no"))
    s = json.loads(scorers.pop())
    if not isinstance(s, dict) or not s.get("backend"):
        raise HumanModelError("%s: the runs' scorer has no backend; give --scorer BACKEND:VERSION" % path)
    return {"backend": str(s["backend"]), "version": str(s.get("version", ""))}


def training_table(ratings, manifest):
    """One row per stimulus: the seven scores (features) and the seven mean ratings (rating_<emotion>)."""
    means = ratings.pivot_table(index="stimulus", columns="rated", values="rating", aggfunc="mean")
    require_scores(manifest)
    m = manifest.set_index("stimulus")
    t = pd.DataFrame({c: pd.to_numeric(m[c], errors="coerce") for c in SCORE_COLUMNS})
    for e in EMOTIONS:
        t["rating_%s" % e] = means[e].reindex(t.index)
    t["condition"], t["target"] = m["condition"], m["target"]
    return t.reset_index()


def _ridge_fit(x, y, alphas=ALPHAS):
    """Standardized ridge with the penalty chosen by (generalized) leave-one-out CV; (model, mean, scale)."""
    from sklearn.linear_model import RidgeCV
    mean = x.mean(axis=0)
    scale = x.std(axis=0)
    scale[scale <= 1e-12] = 1.0
    model = RidgeCV(alphas=alphas).fit((x - mean) / scale, y)
    return model, mean, scale


def _r2(y, pred):
    ss = float(((y - y.mean()) ** 2).sum())
    return 1.0 - float(((y - pred) ** 2).sum()) / ss if ss > 0 else float("nan")


def cross_validate(x, y, raw, folds):
    """(held-out predictions of the model, of the raw score rescaled linearly)."""
    pred = np.empty_like(y)
    pred_raw = np.empty_like(y)
    for test in folds:
        train = np.setdiff1d(np.arange(len(y)), test)
        model, mean, scale = _ridge_fit(x[train], y[train])
        pred[test] = model.predict((x[test] - mean) / scale)
        a = np.polyfit(raw[train], y[train], 1) if np.ptp(raw[train]) > 0 else np.array([0.0, y[train].mean()])
        pred_raw[test] = np.polyval(a, raw[test])
    return pred, pred_raw


def fit_human_model(ratings, manifest, scorer, folds=DEFAULT_FOLDS, seed=0, study=None, emotions=None):
    """(HumanModel, per-emotion report table, notes) from validated ratings and the manifest."""
    t = training_table(ratings, manifest)
    ok = np.isfinite(t[SCORE_COLUMNS].to_numpy(float)).all(axis=1)
    notes = []
    if (~ok).any():
        notes.append("%d stimuli without machine scores (e.g. a prototype without a face) left out: %s"
                     % (int((~ok).sum()), ", ".join(t.loc[~ok, "stimulus"])))
    t = t[ok].reset_index(drop=True)
    if len(t) < 6:
        raise HumanModelError("only %d stimuli with machine scores; a cross-validated fit needs at least 6" % len(t))
    x = t[SCORE_COLUMNS].to_numpy(float)
    fold_idx = stimulus_folds(len(t), folds, seed)
    rows, models = [], {}
    for e in emotions or EMOTIONS:
        y = t["rating_%s" % e].to_numpy(float)
        raw = t["score_%s" % e].to_numpy(float)
        pred, pred_raw = cross_validate(x, y, raw, fold_idx)
        r_raw = float(np.corrcoef(raw, y)[0, 1]) if np.ptp(raw) > 0 and np.ptp(y) > 0 else float("nan")
        cv_r2, raw_cv_r2 = _r2(y, pred), _r2(y, pred_raw)
        helps = bool(np.isfinite(cv_r2) and cv_r2 > 0 and cv_r2 > raw_cv_r2 + HELPS_MARGIN)
        model, mean, scale = _ridge_fit(x, y)
        models[e] = EmotionModel(intercept=float(model.intercept_), coef=[float(c) for c in model.coef_],
                                 mean=[float(v) for v in mean], scale=[float(v) for v in scale],
                                 alpha=float(model.alpha_), cv_r2=cv_r2, raw_cv_r2=raw_cv_r2, raw_r=r_raw, helps=helps)
        rows.append(dict(emotion=e, n_stimuli=len(y), raw_r=r_raw, raw_heldout_r2=raw_cv_r2, model_heldout_r2=cv_r2,
                         model_heldout_r=float(np.corrcoef(pred, y)[0, 1]) if np.ptp(pred) > 0 else float("nan"),
                         alpha=float(model.alpha_), verdict="helps" if helps else "does not help"))
    hm = fitted_model(scorer, study, models)
    hm.study.update(answers="likert", n_stimuli=int(len(t)), n_participants=int(ratings["participant"].nunique()),
                    folds=len(fold_idx), cv_seed=int(seed))
    return hm, pd.DataFrame(rows), notes


def report_markdown(table, model, notes=()):
    """The plain-words report of a fit."""
    out = ["# Human model: mean ratings predicted from the scorer's seven outputs", "",
           "- scorer: %s %s" % (model.scorer.get("backend"), model.scorer.get("version", "")),
           "- study: %s (%d stimuli, %d participants), %d-fold cross-validation by stimulus"
           % (model.study.get("export_dir", "?"), model.study["n_stimuli"], model.study["n_participants"],
              model.study["folds"]), "",
           "raw_r: Pearson r of the raw score of the emotion with the mean rating of that emotion; "
           "raw_heldout_r2: the raw score rescaled linearly, held out; model_heldout_r2: the ridge model on all "
           "seven scores, held out. 'helps' = the model's held-out R² beats the raw score's by more than %g."
           % HELPS_MARGIN, "", to_markdown(table)]
    out += verdict_lines(table)
    neg = table[table["raw_r"] < 0]["emotion"].tolist()
    if neg:
        out.append("The raw score correlates negatively with people's ratings for: %s." % ", ".join(neg))
    if notes:
        out += ["", "Notes:", ""] + ["- %s" % n for n in notes]
    return "\n".join(out) + "\n"


MODES = ("auto", "likert", "pairwise")


def study_mode(export_dir, mode="auto", ratings_path=None, comparisons_path=None):
    """"likert" or "pairwise": ``mode`` itself, or with "auto" the answers the export holds.

    A file given on the command line decides; else the Likert ratings
    (``responses/ratings.csv``) when the export has them, else its pairwise
    comparisons (``responses/comparisons.csv``); HumanModelError with neither.
    """
    if mode not in MODES:
        raise HumanModelError("mode must be one of %s, got %r" % (", ".join(MODES), mode))
    if mode != "auto":
        return mode
    if ratings_path or comparisons_path:
        return "likert" if ratings_path else "pairwise"
    if os.path.isfile(os.path.join(export_dir, "responses", "ratings.csv")):
        return "likert"
    if os.path.isfile(os.path.join(export_dir, "responses", "comparisons.csv")):
        return "pairwise"
    raise HumanModelError("%s: no answers to fit: neither responses/ratings.csv (a Likert study) nor "
                          "responses/comparisons.csv (a pairwise study); give --ratings or --comparisons"
                          % export_dir)


def write_model(model, report, out_path, report_path=None):
    """Write the model file and its report (default beside it, .md); sets ``model.path``."""
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    with open(out_path, "w") as f:
        json.dump(model_to_dict(model), f, indent=1)
    model.path = out_path
    with open(report_path or os.path.splitext(out_path)[0] + ".md", "w") as f:
        f.write(report)


def run(export_dir, out_path, ratings_path=None, folds=DEFAULT_FOLDS, seed=0, scorer=None,
        on_incomplete="error", report_path: Optional[str] = None, mode="likert", comparisons_path=None):
    """Fit (``mode`` "likert", "pairwise" or "auto": :func:`study_mode`), write the model file and its report;
    returns (model, table, notes)."""
    mode = study_mode(export_dir, mode, ratings_path, comparisons_path)
    manifest = load_manifest(os.path.join(export_dir, "manifest.csv"))
    scorer = scorer or study_scorer(export_dir)
    if mode == "pairwise":
        comparisons, path = pairs.load_pairwise_study(export_dir, manifest, comparisons_path)
        study = dict(export_dir=os.path.abspath(export_dir), ratings=os.path.abspath(path),
                     ratings_sha256=file_sha256(path))
        model, table, notes = pairs.fit_pairwise_model(comparisons, manifest, scorer, folds=folds, seed=seed,
                                                       study=study)
        report = pairs.pairwise_report_markdown(table, model, notes)
    else:
        ratings_path = ratings_path or os.path.join(export_dir, "responses", "ratings.csv")
        ratings = load_ratings(ratings_path, manifest=manifest, on_incomplete=on_incomplete)
        study = dict(export_dir=os.path.abspath(export_dir), ratings=os.path.abspath(ratings_path),
                     ratings_sha256=file_sha256(ratings_path))
        model, table, notes = fit_human_model(ratings, manifest, scorer, folds=folds, seed=seed, study=study)
        report = report_markdown(table, model, notes)
    write_model(model, report, out_path, report_path)
    return model, table, notes


def build_parser():
    """`rosrun borfeo fit_human_model`'s command line."""
    p = argparse.ArgumentParser(prog="fit_human_model", description=__doc__.split("\n\n")[0])
    p.add_argument("export", help="the study's export folder (manifest.csv with score_* columns, export.yaml)")
    p.add_argument("--mode", choices=MODES, default="auto",
                   help="likert: fit the mean 1..7 ratings (responses/ratings.csv); pairwise: fit the choices of a "
                        "pairwise study (responses/comparisons.csv) with a probit on the two faces' difference; "
                        "auto (default): the file given (--ratings or --comparisons), else ratings.csv when the "
                        "export has it, else comparisons.csv")
    p.add_argument("--ratings", help="ratings CSV (default <export>/responses/ratings.csv)")
    p.add_argument("--comparisons", help="pairwise answers CSV (default <export>/responses/comparisons.csv)")
    p.add_argument("-o", "--out", help="model file (default <export>/human_model.json); the report goes "
                                       "beside it (.md)")
    p.add_argument("--folds", type=int, default=DEFAULT_FOLDS, help="cross-validation folds over the stimuli")
    p.add_argument("--seed", type=int, default=0, help="seed of the fold split")
    p.add_argument("--scorer", help="BACKEND:VERSION the scores came from (default: the runs', from export.yaml)")
    p.add_argument("--on-incomplete", choices=("error", "drop"), default="error")
    return p


def main(argv=None):
    """``fit_human_model`` command line; returns the exit status (2: unusable input)."""
    args = build_parser().parse_args(argv)
    scorer = None
    if args.scorer:
        b, _, v = args.scorer.partition(":")
        scorer = {"backend": b, "version": v}
    out = args.out or os.path.join(args.export, "human_model.json")
    try:
        model, table, notes = run(args.export, out, args.ratings, folds=args.folds, seed=args.seed, scorer=scorer,
                                  on_incomplete=args.on_incomplete, mode=args.mode,
                                  comparisons_path=args.comparisons)
    except (HumanModelError, RatingsFileError, OSError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    answers = model.study.get("answers", "likert")
    held = (["raw_heldout_r2", "model_heldout_r2"] if answers == "likert" else
            ["raw_heldout_pseudo_r2", "model_heldout_pseudo_r2", "model_heldout_correct"])
    print("fitted on a %s study:" % answers)
    print(to_markdown(table[["emotion", "raw_r"] + held + ["verdict"]]), end="")
    for n in notes:
        print("note: %s" % n, file=sys.stderr)
    print("model -> %s (report %s)" % (out, os.path.splitext(out)[0] + ".md"))
    return 0
