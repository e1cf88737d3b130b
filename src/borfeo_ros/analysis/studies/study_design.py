"""The rating study's design: participants, their seeded presentation orders, the questionnaire items.

Shared by the stimulus export, the browser questionnaire and the jsPsych export. No ROS here.
"""


import numpy as np
import pandas as pd

from borfeo_ros.analysis.studies.ratings_io import RATING_MAX, RATING_MIN
from borfeo_ros.emotions import EMOTIONS

DEFAULT_PARTICIPANTS = 40


QUESTION_ADJECTIVES = {"anger": "angry", "disgust": "disgusted", "fear": "afraid", "happiness": "happy",
                       "sadness": "sad", "surprise": "surprised", "neutral": "neutral"}


SCALE_MIN_LABEL = "not at all"


SCALE_MAX_LABEL = "very much"


def participant_ids(n):
    """P01, P02, ...: n participant codes of equal width."""
    width = max(2, len(str(n)))
    return ["P%0*d" % (width, i + 1) for i in range(n)]


def presentation_orders(stimuli, n_participants, seed):
    """orders.csv rows: each participant's own seeded permutation of ``stimuli``.

    Participant i's order depends only on (seed, i, stimuli), not on how many
    participants there are.
    """
    stimuli = sorted(stimuli)
    rows = []
    for i, pid in enumerate(participant_ids(n_participants)):
        perm = np.random.default_rng(np.random.SeedSequence([int(seed), 1, i])).permutation(len(stimuli))
        rows.extend((pid, pos + 1, stimuli[j]) for pos, j in enumerate(perm))
    return pd.DataFrame(rows, columns=["participant", "position", "stimulus"])


def questionnaire(manifest):
    """questionnaire.csv rows: per stimulus, one 1..7 item per rated emotion."""
    rows = []
    for s in manifest.sort_values("stimulus").itertuples():
        for e in EMOTIONS:
            rows.append(dict(item="%s_%s" % (s.stimulus, e), stimulus=s.stimulus, image=s.image, rated=e,
                             question="How %s does this face look?" % QUESTION_ADJECTIVES[e],
                             scale_min=RATING_MIN, scale_max=RATING_MAX,
                             min_label="%d = %s" % (RATING_MIN, SCALE_MIN_LABEL),
                             max_label="%d = %s" % (RATING_MAX, SCALE_MAX_LABEL)))
    return pd.DataFrame(rows)
