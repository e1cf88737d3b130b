"""Synthetic rating studies with known effects (for tests and the demo).

The model, per participant p and stimulus s (condition c, target emotion e):

    latent target rating = target_base + emotion_effects[e]
                           + (condition_effect + interaction_effects[e]) * [c == borfeo]
                           + u_p + v_s + noise
    latent other rating  = other_base + u_p + noise        (the six non-target emotions)

u_p ~ N(0, participant_sd), v_s ~ N(0, stimulus_sd), noise ~ N(0, noise_sd);
ratings are the latent values rounded and clipped to 1..7.  The machine score
of a stimulus grows with its expected target rating (a logistic of it plus
N(0, machine_noise_sd)), so it correlates with the mean human rating.

Note: with stimulus_sd > 0 the photos differ for real, so the RM-ANOVA over
participants (the paper's analysis) sees a condition difference even when
condition_effect is 0; simulate "no effect" with stimulus_sd = 0.
"""

import os
from dataclasses import dataclass
from typing import Dict, Optional, Sequence

import numpy as np
import pandas as pd

from borfeo_ros.analysis.studies.ratings_io import CONDITIONS, RATING_MAX, RATING_MIN
from borfeo_ros.emotions import EMOTIONS


@dataclass
class SyntheticStudy:
    """A simulated rating study: its ratings, its manifest, and the parameters it was drawn with."""
    ratings: pd.DataFrame   # participant, stimulus, condition, target, rated, rating
    manifest: pd.DataFrame  # stimulus, condition, target, machine_score, expected_target
    params: dict


def simulate_study(n_participants=40, photos_per_cell=3, emotions: Sequence[str] = EMOTIONS,
                   condition_effect=0.0, emotion_effects: Optional[Dict[str, float]] = None,
                   interaction_effects: Optional[Dict[str, float]] = None, target_base=4.0, other_base=2.0,
                   participant_sd=0.5, stimulus_sd=0.0, noise_sd=1.0, machine_noise_sd=0.05, seed=0):
    """A complete synthetic study; seeded, so the same arguments give the same data."""
    emotions = [e for e in EMOTIONS if e in set(emotions)]
    emotion_effects = dict(emotion_effects or {})
    interaction_effects = dict(interaction_effects or {})
    for d in (emotion_effects, interaction_effects):
        unknown = set(d) - set(EMOTIONS)
        if unknown:
            raise ValueError("unknown emotion(s) %s" % ", ".join(sorted(unknown)))
    rng = np.random.default_rng(seed)
    stimuli = []
    for e in emotions:
        for c in CONDITIONS:
            for _k in range(photos_per_cell):
                mu = target_base + emotion_effects.get(e, 0.0)
                if c == "borfeo":
                    mu += condition_effect + interaction_effects.get(e, 0.0)
                mu += rng.normal(0.0, stimulus_sd) if stimulus_sd > 0 else 0.0
                stimuli.append(dict(condition=c, target=e, expected_target=mu))
    order = rng.permutation(len(stimuli))
    width = max(3, len(str(len(stimuli))))
    for name_i, i in enumerate(order):
        stimuli[i]["stimulus"] = "stim_%0*d" % (width, name_i + 1)
    for s in stimuli:
        z = (s["expected_target"] - 4.0) / 1.5 + rng.normal(0.0, machine_noise_sd)
        s["machine_score"] = float(1.0 / (1.0 + np.exp(-z)))
    manifest = pd.DataFrame(stimuli)[["stimulus", "condition", "target", "machine_score", "expected_target"]]
    manifest = manifest.sort_values("stimulus").reset_index(drop=True)

    pwidth = max(2, len(str(n_participants)))
    rows = []
    n_emo = len(EMOTIONS)
    for p in range(n_participants):
        pid = "P%0*d" % (pwidth, p + 1)
        u = rng.normal(0.0, participant_sd) if participant_sd > 0 else 0.0
        for s in manifest.itertuples():
            latent = np.where(np.array(EMOTIONS) == s.target, s.expected_target, other_base) + u
            latent = latent + rng.normal(0.0, noise_sd, size=n_emo)
            r = np.clip(np.rint(latent), RATING_MIN, RATING_MAX).astype(int)
            for e, v in zip(EMOTIONS, r):
                rows.append((pid, s.stimulus, s.condition, s.target, e, int(v)))
    ratings = pd.DataFrame(rows, columns=["participant", "stimulus", "condition", "target", "rated", "rating"])
    params = dict(n_participants=n_participants, photos_per_cell=photos_per_cell, emotions=list(emotions),
                  condition_effect=condition_effect, emotion_effects=emotion_effects,
                  interaction_effects=interaction_effects, target_base=target_base, other_base=other_base,
                  participant_sd=participant_sd, stimulus_sd=stimulus_sd, noise_sd=noise_sd,
                  machine_noise_sd=machine_noise_sd, seed=seed)
    return SyntheticStudy(ratings=ratings, manifest=manifest, params=params)


def demo_study(seed=0):
    """A paper-sized study (40 participants, 3 photos per cell) where BORFEO helps most for some emotions."""
    return simulate_study(
        n_participants=40, photos_per_cell=3, condition_effect=0.4,
        emotion_effects={"happiness": 1.0, "surprise": 0.6, "fear": -0.6, "disgust": -0.4, "neutral": 0.3},
        interaction_effects={"fear": 0.6, "disgust": 0.4, "neutral": -0.4},
        participant_sd=0.5, stimulus_sd=0.3, noise_sd=1.0, seed=seed)


def write_demo(out_dir, seed=0):
    """Write the demo study's ratings.csv and manifest.csv to ``out_dir``; returns both paths."""
    os.makedirs(out_dir, exist_ok=True)
    study = demo_study(seed)
    rp = os.path.join(out_dir, "ratings.csv")
    mp = os.path.join(out_dir, "manifest.csv")
    study.ratings.to_csv(rp, index=False)
    study.manifest.to_csv(mp, index=False)
    return rp, mp
