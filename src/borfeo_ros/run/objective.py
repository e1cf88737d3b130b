"""What the optimizer maximizes, from the seven emotion scores.

`target` is the paper's objective (the target emotion's probability).
Because raising one score can raise others too, two alternatives exist:
`normalized` (target / sum of all seven; equal to `target` for backends
whose scores are a softmax, useful for independent ratings such as human
1-7 ratings) and `margin` (target minus the strongest other emotion).

Two more targets are computed from the same seven scores, each with a
seven-number target vector (RunConfig.objective_vector): `mix`, a weighted
blend of several emotions (``mix:=happiness:0.6,surprise:0.4``, the weights
scaled to sum to 1, so the objective is on 0..1), and `imitate`, the
similarity of the face's scores to a seven-score profile (a person's photo
as the scorer sees it): 1 minus the total variation distance of the two,
each scaled to sum to 1, on 0..1. (`blend` was taken: people's ratings
mixed with the machine score, RATED_OBJECTIVES.) People's choices between
two faces are PREFERENCE_OBJECTIVES: their value is a preference model's,
not a function of the scores (preference_optimizer).
"""

import numpy as np

from ..emotions import EMOTIONS, emotion_index

OBJECTIVES = ("target", "normalized", "margin")
# Objectives of a target vector over the seven emotions (RunConfig.objective_vector).
VECTOR_OBJECTIVES = ("mix", "imitate")
# Objectives scored by people's ratings (ratings_collector), by one of OBJECTIVES
# over the rated emotions (`human_objective`).
RATED_OBJECTIVES = ("human", "blend")
# Objectives of people's choices between two faces (comparisons_collector, preference_optimizer):
# the posterior utility of a preference model, alone or blended with the machine score.
PREFERENCE = "preference"
PREFERENCE_BLEND = "preference_blend"
PREFERENCE_OBJECTIVES = (PREFERENCE, PREFERENCE_BLEND)


def objective_value(scores, emotion, kind="target", model=None, vector=None):
    """The number the optimizer maximizes, from the seven scores; `human_model`
    needs the loaded `model`, `mix` and `imitate` their seven-number `vector`
    (the weights, the profile: parse_mix, parse_profile)."""
    if kind in MODEL_OBJECTIVES:
        if model is None:
            raise ValueError("objective %s needs a model of people's ratings (~human_model:=FILE)" % kind)
        return model_objective_value(scores, emotion, model)
    scores = np.asarray(scores, dtype=float)
    if scores.shape != (len(EMOTIONS),):
        raise ValueError("expected %d scores, got shape %s" % (len(EMOTIONS), scores.shape))
    if kind in VECTOR_OBJECTIVES:
        return vector_objective_value(scores, kind, vector)
    i = emotion_index(emotion)
    if kind == "target":
        return float(scores[i])
    if kind == "normalized":
        total = float(scores.sum())
        return float(scores[i] / total) if total > 0 else 0.0
    if kind == "margin":
        return float(scores[i] - np.delete(scores, i).max())
    raise ValueError("objective must be one of %s, got %r" % (", ".join(OBJECTIVES + VECTOR_OBJECTIVES), kind))


def vector_objective_value(scores, kind, vector):
    """`mix`: the weighted sum of the scores (`vector`: weights summing to 1);
    `imitate`: 1 - total variation distance between the scores and the
    profile `vector`, each scaled to sum to 1 (0 when the scores are all 0)."""
    scores = np.asarray(scores, dtype=float)
    if vector is None:
        raise ValueError("objective %s needs its seven-number target (mix:=EMOTION:WEIGHT,... or profile:=...)"
                         % kind)
    v = np.asarray(vector, dtype=float)
    if v.shape != (len(EMOTIONS),):
        raise ValueError("objective %s: expected %d numbers, got shape %s" % (kind, len(EMOTIONS), v.shape))
    if kind == "mix":
        return float(np.dot(scores, v / v.sum()))
    total = float(scores.sum())
    if total <= 0:
        return 0.0
    return float(1.0 - 0.5 * np.abs(scores / total - v / v.sum()).sum())


def parse_mix(text):
    """'happiness:0.6,surprise:0.4' -> seven weights in EMOTIONS order, summing to 1;
    ValueError naming what is wrong (an unknown emotion, a weight that is not a
    positive number, an emotion named twice, an item without ':')."""
    weights = np.zeros(len(EMOTIONS))
    items = [item.strip() for item in str(text or "").split(",") if item.strip()]
    if not items:
        raise ValueError("mix is empty: give EMOTION:WEIGHT,... (e.g. happiness:0.6,surprise:0.4)")
    seen = set()
    for item in items:
        name, sep, weight = item.partition(":")
        name = name.strip().lower()
        if not sep:
            raise ValueError("mix item %r is not EMOTION:WEIGHT (e.g. happiness:0.6)" % item)
        if name not in EMOTIONS:
            raise ValueError("mix item %r: %r is not one of %s" % (item, name, ", ".join(EMOTIONS)))
        if name in seen:
            raise ValueError("mix item %r: %s is named twice" % (item, name))
        seen.add(name)
        try:
            w = float(weight)
        except ValueError:
            raise ValueError("mix item %r: weight %r is not a number" % (item, weight.strip())) from None
        if not np.isfinite(w) or w <= 0:
            raise ValueError("mix item %r: weight must be a positive number, got %r" % (item, weight.strip()))
        weights[emotion_index(name)] = w
    return weights / weights.sum()


def parse_profile(text):
    """'a,b,c,d,e,f,g' (the seven scores in EMOTIONS order) -> the profile;
    ValueError when it is not seven finite numbers >= 0 with a positive sum."""
    items = [item.strip() for item in str(text or "").split(",")]
    if len(items) != len(EMOTIONS):
        raise ValueError("profile needs %d scores (%s), got %d: %r"
                         % (len(EMOTIONS), ",".join(EMOTIONS), len([i for i in items if i]), text))
    try:
        values = np.array([float(i) for i in items])
    except ValueError:
        raise ValueError("profile %r: every score must be a number" % (text,)) from None
    if not np.all(np.isfinite(values)) or np.any(values < 0) or values.sum() <= 0:
        raise ValueError("profile %r: scores must be finite, 0 or more, and not all 0" % (text,))
    return values


def vector_emotion(vector):
    """A mix's or a profile's emotion (the run directory's name, its prototype seed):
    the highest-weighted one, the first in EMOTIONS order on a tie."""
    return EMOTIONS[int(np.argmax(np.asarray(vector, dtype=float)))]


def objective_range(kind="target", human_objective="target"):
    """(low, high) of an objective: every score, rating and model prediction is
    on 0..1, a margin on -1..1 (`human`/`blend` rate by `human_objective`)."""
    rated_by = human_objective if kind in RATED_OBJECTIVES else kind
    return (-1.0, 1.0) if rated_by == "margin" else (0.0, 1.0)


# Objectives that need a model of people's ratings (`~human_model:=FILE`,
# run.human_model.load_human_model), not only the scores.
MODEL_OBJECTIVES = ("human_model",)
# Objectives computed from the seven scores (human_model with its model, mix and imitate with their vector).
RECOMPUTABLE = OBJECTIVES + VECTOR_OBJECTIVES + MODEL_OBJECTIVES


def model_objective_value(scores, emotion, model):
    """`human_model`: the mean human rating `model` predicts from the seven scores, on 0..1.

    `model` is a loaded HumanModel (checked against the run's scorer with
    `model.check_scorer(backend, version)` when the run starts).
    """
    scores = np.asarray(scores, dtype=float)
    if scores.shape != (len(EMOTIONS),):
        raise ValueError("expected %d scores, got shape %s" % (len(EMOTIONS), scores.shape))
    emotion_index(emotion)
    return float(model.objective(scores, emotion))
