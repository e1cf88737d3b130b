"""What the optimizer maximizes, from the seven emotion scores.

`target` is the paper's objective (the target emotion's probability).
Because raising one score can raise others too, two alternatives exist:
`normalized` (target / sum of all seven; equal to `target` for backends
whose scores are a softmax, useful for independent ratings such as human
1-7 ratings) and `margin` (target minus the strongest other emotion).
"""

import numpy as np

from ..emotions import EMOTIONS, emotion_index

OBJECTIVES = ("target", "normalized", "margin")
# Objectives scored by people's ratings (ratings_collector), by one of OBJECTIVES
# over the rated emotions (`human_objective`).
RATED_OBJECTIVES = ("human", "blend")


def objective_value(scores, emotion, kind="target", model=None):
    """The number the optimizer maximizes, from the seven scores; `human_model`
    needs the loaded `model`."""
    if kind in MODEL_OBJECTIVES:
        if model is None:
            raise ValueError("objective %s needs a model of people's ratings (~human_model:=FILE)" % kind)
        return model_objective_value(scores, emotion, model)
    scores = np.asarray(scores, dtype=float)
    if scores.shape != (len(EMOTIONS),):
        raise ValueError("expected %d scores, got shape %s" % (len(EMOTIONS), scores.shape))
    i = emotion_index(emotion)
    if kind == "target":
        return float(scores[i])
    if kind == "normalized":
        total = float(scores.sum())
        return float(scores[i] / total) if total > 0 else 0.0
    if kind == "margin":
        return float(scores[i] - np.delete(scores, i).max())
    raise ValueError("objective must be one of %s, got %r" % (", ".join(OBJECTIVES), kind))


def objective_range(kind="target", human_objective="target"):
    """(low, high) of an objective: every score, rating and model prediction is
    on 0..1, a margin on -1..1 (`human`/`blend` rate by `human_objective`)."""
    rated_by = human_objective if kind in RATED_OBJECTIVES else kind
    return (-1.0, 1.0) if rated_by == "margin" else (0.0, 1.0)


# Objectives that need a model of people's ratings (`~human_model:=FILE`,
# run.human_model.load_human_model), not only the scores.
MODEL_OBJECTIVES = ("human_model",)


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
