"""run.objective: the objectives mix (a weighted blend of emotions) and imitate (a profile), by hand."""

import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.objective import objective_range, objective_value, parse_mix, parse_profile, vector_emotion

#         anger disgust fear happiness sadness surprise neutral
SCORES = [0.05, 0.05, 0.10, 0.50, 0.05, 0.20, 0.05]


def test_mix_is_the_weighted_sum_of_the_scores_with_weights_scaled_to_one():
    w = parse_mix("happiness:0.6, Surprise:0.4")
    assert list(w) == [0, 0, 0, 0.6, 0, 0.4, 0]
    assert objective_value(SCORES, "happiness", "mix", vector=w) == pytest.approx(0.6 * 0.5 + 0.4 * 0.2)
    # 3:1 is 0.75:0.25; the emotion passed is not used
    w = parse_mix("fear:3,happiness:1")
    assert objective_value(SCORES, "fear", "mix", vector=w) == pytest.approx(0.75 * 0.1 + 0.25 * 0.5)
    assert objective_value(SCORES, "fear", "mix", vector=parse_mix("fear:2")) == pytest.approx(
        objective_value(SCORES, "fear", "target"))


def test_imitate_is_one_minus_the_total_variation_distance_to_the_profile():
    assert objective_value(SCORES, "happiness", "imitate", vector=SCORES) == pytest.approx(1.0)
    profile = parse_profile("0,0,0,1,0,0,0")
    # |0.5 - 1| + 0.5 of the rest = 1.0, half of it is 0.5
    assert objective_value(SCORES, "happiness", "imitate", vector=profile) == pytest.approx(0.5)
    # both sides are scaled to sum to 1: a profile of percentages, and scores summing to 2
    assert objective_value([2 * s for s in SCORES], "fear", "imitate",
                           vector=[100 * s for s in SCORES]) == pytest.approx(1.0)
    # disjoint profiles: distance 1, similarity 0; a face of all zeros: 0
    assert objective_value([1, 0, 0, 0, 0, 0, 0], "anger", "imitate", vector=profile) == pytest.approx(0.0)
    assert objective_value(np.zeros(7), "anger", "imitate", vector=profile) == 0.0
    assert objective_range("imitate") == objective_range("mix") == (0.0, 1.0)


def test_a_vector_objective_without_its_vector_is_an_error():
    with pytest.raises(ValueError, match="needs its seven-number target"):
        objective_value(SCORES, "fear", "mix")
    with pytest.raises(ValueError, match="expected 7 numbers"):
        objective_value(SCORES, "fear", "imitate", vector=[1, 2])


@pytest.mark.parametrize("text, problem", [
    ("joy:1", "'joy' is not one of anger"),
    ("happiness:0", "weight must be a positive number"),
    ("happiness:-0.5,fear:1", "weight must be a positive number"),
    ("happiness:nan", "weight must be a positive number"),
    ("happiness:lots", "weight 'lots' is not a number"),
    ("happiness=0.6", "is not EMOTION:WEIGHT"),
    ("happiness:0.5,happiness:0.5", "happiness is named twice"),
    ("", "mix is empty"),
])
def test_a_mix_that_does_not_parse_is_refused_naming_the_item(text, problem):
    with pytest.raises(ValueError, match=problem):
        parse_mix(text)


@pytest.mark.parametrize("text, problem", [
    ("0.1,0.2", "profile needs 7 scores"),
    ("0,0,0,a,0,0,0", "every score must be a number"),
    ("0,0,0,-1,0,0,2", "0 or more"),
    ("0,0,0,0,0,0,0", "not all 0"),
])
def test_a_profile_that_is_not_seven_scores_is_refused(text, problem):
    with pytest.raises(ValueError, match=problem):
        parse_profile(text)


def test_the_emotion_of_a_vector_is_its_highest_the_first_on_a_tie():
    assert vector_emotion(parse_mix("surprise:0.4,happiness:0.6")) == "happiness"
    assert vector_emotion(parse_mix("surprise:1,fear:1")) == "fear"
    assert vector_emotion(parse_profile(",".join(str(s) for s in SCORES))) == "happiness"
    assert len(EMOTIONS) == 7
