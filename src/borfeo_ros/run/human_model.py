"""A scorer adapted to people: the mean human rating of a face predicted from the scorer's seven outputs.

``fit_human_model`` (:mod:`borfeo_ros.analysis.studies.human_model_fit`, offline) fits, per emotion, a
ridge regression of a finished study's mean ratings on the scorer's seven
scores of the same faces, and writes a model file (JSON).  This module is
the run-time side, light enough for the optimizer (numpy and json only, no
pandas, no scikit-learn), and so it lives with the run:

* :func:`load_human_model` reads and checks a model file;
* :meth:`HumanModel.check_scorer` refuses a model made for another scorer
  (backend or version): the scores of another network mean other things;
* :meth:`HumanModel.predict` is the predicted mean rating (1..7) of one
  face for one emotion; :meth:`HumanModel.objective` the same on 0..1
  (``(rating - 1) / 6``), what ``objective:=human_model`` maximizes.

The file records the study it was fitted on (folder, ratings file and its
sha256, numbers of participants and stimuli), the scorer (backend,
version), the features and per emotion the coefficients, the penalty and the
cross-validated R².  No ROS here.
"""

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from ..emotions import EMOTIONS

FORMAT = "borfeo-human-model"
FORMAT_VERSION = 1
RATING_MIN, RATING_MAX = 1, 7


class HumanModelError(ValueError):
    """A model file is unusable, or made for another scorer; the message says which key or which scorer."""


@dataclass
class EmotionModel:
    """One emotion's ridge regression: coefficients, standardization, penalty, and its cross-validated
    R² beside the raw score's (`helps`: the model beats the raw score)."""
    intercept: float
    coef: List[float]           # one per feature
    mean: List[float]           # feature standardization
    scale: List[float]
    alpha: float
    cv_r2: float
    raw_cv_r2: float
    raw_r: float
    helps: bool


@dataclass
class HumanModel:
    """A loaded model file: the scorer it was made for, the study it was fitted on, the features
    and a model per emotion."""
    path: str
    scorer: Dict[str, str]
    study: dict
    features: List[str]
    emotions: Dict[str, EmotionModel]
    created: str = ""

    def check_scorer(self, backend, version=None):
        """Raise :class:`HumanModelError` unless this model was made for ``backend`` (and ``version``)."""
        want_b, want_v = str(self.scorer.get("backend")), str(self.scorer.get("version"))
        if str(backend) != want_b or (version is not None and str(version) != want_v):
            raise HumanModelError(
                "%s was fitted for the scorer %s %s, this run uses %s %s: a model of one scorer's outputs does "
                "not transfer to another's (fit one on a study scored with this scorer)"
                % (self.path, want_b, want_v, backend, "" if version is None else version))

    def predict(self, scores, emotion):
        """The predicted mean human rating (1..7) of a face with these seven scores, for ``emotion``."""
        if emotion not in self.emotions:
            raise HumanModelError("%s has no model for %r (it has %s)" % (self.path, emotion,
                                                                        ", ".join(self.emotions)))
        x = np.asarray(scores, dtype=float).ravel()
        if x.shape != (len(EMOTIONS),):
            raise HumanModelError("expected %d scores, got shape %s" % (len(EMOTIONS), np.shape(scores)))
        m = self.emotions[emotion]
        z = (x - np.asarray(m.mean)) / np.asarray(m.scale)
        y = float(m.intercept + np.dot(np.asarray(m.coef), z))
        return min(max(y, RATING_MIN), RATING_MAX)

    def objective(self, scores, emotion):
        """:meth:`predict` on 0..1: (rating - 1) / 6."""
        return (self.predict(scores, emotion) - RATING_MIN) / float(RATING_MAX - RATING_MIN)


def _finite_list(v, n, where):
    if not isinstance(v, list) or len(v) != n:
        raise HumanModelError("%s: expected a list of %d numbers, got %r" % (where, n, v))
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise HumanModelError("%s: %r is not a finite number" % (where, x))
        out.append(float(x))
    return out


def model_from_dict(d, path="<model>"):
    """A :class:`HumanModel` from the parsed JSON of a model file (checked key by key)."""
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise HumanModelError("%s: not a borfeo human model (key 'format' must be %r)" % (path, FORMAT))
    if d.get("format_version") != FORMAT_VERSION:
        raise HumanModelError("%s: key 'format_version': %r; this borfeo reads version %d"
                              % (path, d.get("format_version"), FORMAT_VERSION))
    scorer = d.get("scorer")
    if not isinstance(scorer, dict) or not scorer.get("backend"):
        raise HumanModelError("%s: key 'scorer' must name the backend and version the model was fitted for" % path)
    features = d.get("features")
    if features != ["score_%s" % e for e in EMOTIONS]:
        raise HumanModelError("%s: key 'features': expected the seven scores score_anger..score_neutral, got %r"
                              % (path, features))
    emotions = d.get("emotions")
    if not isinstance(emotions, dict) or not emotions:
        raise HumanModelError("%s: key 'emotions' must map emotions to their models" % path)
    out = {}
    n = len(features)
    for e, m in emotions.items():
        where = "%s: emotions.%s" % (path, e)
        if e not in EMOTIONS:
            raise HumanModelError("%s: unknown emotion" % where)
        if not isinstance(m, dict):
            raise HumanModelError("%s: expected a mapping" % where)
        try:
            scale = _finite_list(m.get("scale"), n, where + ".scale")
            if any(s <= 0 for s in scale):
                raise HumanModelError("%s.scale: every scale must be > 0" % where)
            out[e] = EmotionModel(intercept=_finite_list([m.get("intercept")], 1, where + ".intercept")[0],
                                  coef=_finite_list(m.get("coef"), n, where + ".coef"),
                                  mean=_finite_list(m.get("mean"), n, where + ".mean"), scale=scale,
                                  alpha=float(m.get("alpha", float("nan"))), cv_r2=float(m.get("cv_r2", float("nan"))),
                                  raw_cv_r2=float(m.get("raw_cv_r2", float("nan"))),
                                  raw_r=float(m.get("raw_r", float("nan"))), helps=bool(m.get("helps", False)))
        except (TypeError, ValueError) as exc:
            if isinstance(exc, HumanModelError):
                raise
            raise HumanModelError("%s: %s" % (where, exc)) from None
    return HumanModel(path=path, scorer={k: str(v) for k, v in scorer.items()}, study=dict(d.get("study") or {}),
                      features=list(features), emotions=out, created=str(d.get("created", "")))


def load_human_model(path, backend=None, version=None):
    """Read a model file; with ``backend`` (and ``version``) also refuse one made for another scorer."""
    try:
        with open(path) as f:
            d = json.load(f)
    except FileNotFoundError:
        raise HumanModelError("%s: no such model file" % path) from None
    except json.JSONDecodeError as e:
        raise HumanModelError("%s: not JSON (%s)" % (path, e)) from None
    model = model_from_dict(d, str(path))
    if backend is not None:
        model.check_scorer(backend, version)
    return model


def model_to_dict(model: HumanModel) -> dict:
    """The JSON-ready form of a model (what :func:`model_from_dict` reads)."""
    return dict(format=FORMAT, format_version=FORMAT_VERSION, created=model.created, scorer=dict(model.scorer),
                study=model.study, features=list(model.features),
                emotions={e: dict(intercept=m.intercept, coef=list(m.coef), mean=list(m.mean), scale=list(m.scale),
                                  alpha=m.alpha, cv_r2=m.cv_r2, raw_cv_r2=m.raw_cv_r2, raw_r=m.raw_r,
                                  helps=m.helps)
                          for e, m in model.emotions.items()})


def predicted_ratings(model: HumanModel, scores, emotions: Optional[List[str]] = None):
    """{emotion: predicted rating} for one face (all the model's emotions by default)."""
    return {e: model.predict(scores, e) for e in (emotions or list(model.emotions))}


def run_record(model: HumanModel) -> dict:
    """What a run writes about its model into run.yaml: file and sha256, scorer, study, when it was fitted."""
    with open(model.path, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    study = {k: model.study[k] for k in ("export_dir", "ratings", "ratings_sha256", "n_stimuli", "n_participants")
             if k in model.study}
    return dict(file=str(model.path), sha256=digest, scorer=dict(model.scorer), study=study, created=model.created,
                helps={e: m.helps for e, m in model.emotions.items()})
