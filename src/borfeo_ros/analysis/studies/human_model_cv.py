"""What the two fits of the human model (from ratings, from comparisons) share: the penalties tried,
the folds over stimuli, and the margin by which a model must beat the raw score to be said to help."""

import datetime

import numpy as np

from borfeo_ros.analysis.studies.scores import SCORE_COLUMNS
from borfeo_ros.run.human_model import HumanModel, HumanModelError

ALPHAS = tuple(float(a) for a in np.logspace(-3, 3, 13))
DEFAULT_FOLDS = 5
HELPS_MARGIN = 0.02


def stimulus_folds(n, k, seed):
    """``k`` (2..n) folds of the indices 0..n-1, a seeded permutation dealt round-robin."""
    k = int(max(2, min(k, n)))
    perm = np.random.default_rng(seed).permutation(n)
    return [perm[i::k] for i in range(k)]


def require_scores(manifest):
    """HumanModelError unless the manifest has the seven score columns (the features)."""
    missing = [c for c in SCORE_COLUMNS if c not in manifest.columns]
    if missing:
        raise HumanModelError("the manifest has no %s: export the study with this borfeo (export_stimuli "
                              "writes the seven scores of every stimulus)" % ", ".join(missing))


def fitted_model(scorer, study, models):
    """The :class:`HumanModel` of a fit: its per-emotion models, the scorer and the study, stamped now (UTC)."""
    return HumanModel(path="", scorer=dict(scorer), study=dict(study or {}), features=list(SCORE_COLUMNS),
                      emotions=models,
                      created=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))


def verdict_lines(table, predicts="people", answers="ratings"):
    """The report's plain words on where the model helps (table's ``verdict``) and where it does not."""
    good = table[table["verdict"] == "helps"]["emotion"].tolist()
    bad = table[table["verdict"] != "helps"]["emotion"].tolist()
    out = []
    if good:
        out.append("The model predicts %s better than the raw score for: %s." % (predicts, ", ".join(good)))
    if bad:
        out.append("It does **not** help for: %s (there the raw score is as good, or neither predicts the "
                   "%s); optimizing the model for these is no better than optimizing the score."
                   % (", ".join(bad), answers))
    return out
