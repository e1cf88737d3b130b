"""The seven basic emotions, in the one order used everywhere in borfeo."""

EMOTIONS = ("anger", "disgust", "fear", "happiness", "sadness", "surprise", "neutral")


def emotion_index(name):
    """Index of an emotion label; a clear error for anything else."""
    try:
        return EMOTIONS.index(name)
    except ValueError:
        raise ValueError("unknown emotion %r; expected one of %s" % (name, ", ".join(EMOTIONS))) from None
