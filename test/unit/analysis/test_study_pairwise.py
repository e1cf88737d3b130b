"""analysis/studies/pairwise.py: Bradley-Terry scores on closed-form cases, and Wagner's Hu by hand."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import brentq, minimize

from borfeo_ros.analysis.studies import pairwise as PW


def two_stimuli(a_wins, b_wins, ties=0):
    return [("A", "B", "a")] * a_wins + [("B", "A", "a")] * b_wins + [("A", "B", "tie")] * ties


# ---- Bradley-Terry ------------------------------------------------------------------------------------
def test_two_stimuli_score_is_the_log_odds_of_the_win_share():
    fit = PW.bradley_terry(two_stimuli(30, 10), ridge=0)
    assert fit.score("A") - fit.score("B") == pytest.approx(math.log(3.0), abs=1e-9)
    assert fit.score("A") + fit.score("B") == pytest.approx(0.0, abs=1e-12)
    assert fit.probability("A", "B") == pytest.approx(0.75)
    # Fisher: var(s_A - s_B) = 1 / (n p (1 - p)), and s_A = (s_A - s_B) / 2
    se = math.sqrt(1.0 / (40 * 0.75 * 0.25)) / 2
    row = fit.scores.set_index("stimulus").loc["A"]
    assert row["se"] == pytest.approx(se, rel=1e-6)
    assert row["ci_low"] == pytest.approx(math.log(3) / 2 - 1.959964 * se, rel=1e-5)
    assert (row["wins"], row["losses"], row["ties"], row["n"], row["win_share"]) == (30, 10, 0, 40, 0.75)


def test_a_tie_is_half_a_win_each_way():
    fit = PW.bradley_terry(two_stimuli(20, 10, ties=10), ridge=0)
    assert fit.score("A") - fit.score("B") == pytest.approx(math.log(25.0 / 15.0), abs=1e-9)
    assert fit.scores.set_index("stimulus").loc["A", "win_share"] == pytest.approx(25.0 / 40.0)
    only_ties = PW.bradley_terry(two_stimuli(0, 0, ties=6), ridge=0)
    assert only_ties.score("A") == pytest.approx(0.0, abs=1e-12)


def test_the_ridge_keeps_an_always_winner_finite_and_meets_its_stationary_condition():
    comps = two_stimuli(12, 0)
    with pytest.raises(ValueError, match=r"'A' won every comparison, so its maximum-likelihood score is infinite"):
        PW.bradley_terry(comps, ridge=0)
    lam = 0.1
    fit = PW.bradley_terry(comps, ridge=lam)
    s = fit.score("A")
    assert math.isfinite(s) and s > 0 and fit.score("B") == pytest.approx(-s)
    # d/ds_A: 12 (1 - sigmoid(2 s)) - lam s = 0, solved on its own
    ref = brentq(lambda x: 12 * (1 - 1 / (1 + math.exp(-2 * x))) - lam * x, 0, 50)
    assert s == pytest.approx(ref, abs=1e-8)
    assert np.all(np.isfinite(fit.scores[["se", "ci_low", "ci_high"]].to_numpy()))


def test_equals_a_general_optimizer_on_four_stimuli():
    comps = [("A", "B", "a"), ("B", "C", "a"), ("C", "D", "tie"), ("A", "C", "a"), ("D", "A", "a"),
             ("B", "D", "b"), ("C", "B", "a"), ("A", "B", "a"), ("D", "C", "a"), ("B", "A", "tie")]
    lam = 0.3
    fit = PW.bradley_terry(comps, ridge=lam)
    names = ["A", "B", "C", "D"]
    idx = {n: k for k, n in enumerate(names)}

    def neg(s):
        total = 0.0
        for a, b, c in comps:
            d = s[idx[a]] - s[idx[b]]
            y = {"a": 1.0, "b": 0.0, "tie": 0.5}[c]
            total += y * math.log(1 / (1 + math.exp(-d))) + (1 - y) * math.log(1 / (1 + math.exp(d)))
        return -(total - 0.5 * lam * s @ s)

    res = minimize(neg, np.zeros(4), method="BFGS", options={"gtol": 1e-10})
    np.testing.assert_allclose([fit.score(n) for n in names], res.x, atol=1e-5)
    ours = fit.log_likelihood - 0.5 * lam * sum(fit.score(n) ** 2 for n in names)
    assert ours >= -res.fun - 1e-12 and ours == pytest.approx(-res.fun, abs=1e-6)


def simulated(n_stimuli=12, per_pair=6, n_participants=10, seed=0):
    rng = np.random.default_rng(seed)
    truth = rng.normal(0, 1.0, n_stimuli)
    names = ["s%02d" % k for k in range(n_stimuli)]
    rows = []
    for a in range(n_stimuli):
        for b in range(a + 1, n_stimuli):
            for _ in range(per_pair):
                p = 1 / (1 + math.exp(-(truth[a] - truth[b])))
                rows.append((names[a], names[b], "a" if rng.random() < p else "b",
                             "P%02d" % rng.integers(n_participants)))
    return pd.DataFrame(rows, columns=["stimulus_a", "stimulus_b", "choice", "participant"]), truth, names


def test_recovers_known_scores_with_intervals_that_cover_them():
    df, truth, names = simulated()
    fit = PW.bradley_terry(df, ridge=0.01)
    got = np.array([fit.score(n) for n in names])
    assert np.corrcoef(got, truth)[0, 1] > 0.9
    centred = truth - truth.mean()
    inside = (fit.scores["ci_low"] <= centred) & (centred <= fit.scores["ci_high"])
    assert inside.mean() >= 0.75


def test_bootstrap_intervals_are_close_to_fishers_and_repeatable():
    df, truth, names = simulated(n_stimuli=6, per_pair=15, seed=1)
    fisher = PW.bradley_terry(df, ridge=0.01)
    boot = PW.bradley_terry(df, ridge=0.01, interval="bootstrap", n_boot=300, seed=3)
    again = PW.bradley_terry(df, ridge=0.01, interval="bootstrap", n_boot=300, seed=3)
    pd.testing.assert_frame_equal(boot.scores, again.scores)
    wf = fisher.scores["ci_high"] - fisher.scores["ci_low"]
    wb = boot.scores["ci_high"] - boot.scores["ci_low"]
    assert np.all(np.abs(wb / wf - 1) < 0.35)
    np.testing.assert_allclose(boot.scores["score"], fisher.scores["score"])
    by_person = PW.bradley_terry(df, ridge=0.01, interval="bootstrap", resample="participants", n_boot=200)
    assert np.all(by_person.scores["ci_low"] < by_person.scores["score"])
    assert np.all(by_person.scores["score"] < by_person.scores["ci_high"])


def test_a_stimulus_never_compared_gets_the_priors_interval():
    fit = PW.bradley_terry(two_stimuli(5, 3), stimuli=["A", "B", "C"], ridge=0.25)
    c = fit.scores.set_index("stimulus").loc["C"]
    assert c["score"] == pytest.approx(0.0, abs=1e-12) and c["n"] == 0
    # the prior's variance 1/ridge for s_C and 2/ridge for s_A + s_B (the data tell only s_A - s_B),
    # centred: var(s_C - mean) = (4/9) / ridge + (1/9) 2 / ridge
    assert c["se"] == pytest.approx(math.sqrt((4 / 9 + 2 / 9) / 0.25), rel=1e-6)
    with pytest.raises(ValueError, match="every stimulus must be compared"):
        PW.bradley_terry(two_stimuli(5, 3), stimuli=["A", "B", "C"], ridge=0)


@pytest.mark.parametrize("comps, kwargs, message", [
    ([("A", "B", "left")], {}, r"comparison 0: choice must be one of a, b, tie, got 'left'"),
    ([("A", "A", "a")], {}, r"comparison 0 compares 'A' with itself"),
    ([("A", "B")], {}, r"each comparison is \(stimulus_a, stimulus_b, choice\[, participant\]\)"),
    (pd.DataFrame({"stimulus_a": ["A"], "choice": ["a"]}), {}, r"missing stimulus_b"),
    ([("A", "B", "a")], {"stimuli": ["A"]}, r"comparisons name stimuli not in stimuli: B"),
    ([], {}, r"no comparisons"),
    ([("A", "B", "a")], {"interval": "wald"}, r"interval must be one of fisher, bootstrap"),
    ([("A", "B", "a")], {"ridge": -1}, r"ridge must be >= 0"),
])
def test_bad_comparisons_are_refused(comps, kwargs, message):
    with pytest.raises(ValueError, match=message):
        PW.bradley_terry(comps, **kwargs)


# ---- Wagner's unbiased hit rate -------------------------------------------------------------------------
HAND = pd.DataFrame([[8, 1, 1], [2, 6, 2], [4, 0, 6]], index=["anger", "fear", "joy"],
                    columns=["anger", "fear", "joy"])


def test_hu_on_a_hand_computed_confusion_matrix():
    h = PW.hit_rates(HAND).set_index("category")
    # column totals 14, 7, 9; row totals 10 each; N = 30
    np.testing.assert_allclose(h["hit_rate"], [0.8, 0.6, 0.6])
    np.testing.assert_allclose(h["hu"], [64 / 140, 36 / 70, 36 / 90])
    np.testing.assert_allclose(h["chance"], [10 / 30 * 14 / 30, 10 / 30 * 7 / 30, 10 / 30 * 9 / 30])
    np.testing.assert_allclose(h["hu_arcsine"], np.arcsin(np.sqrt([64 / 140, 36 / 70, 36 / 90])))
    assert list(h["n_answers"]) == [14, 7, 9]
    # anger's raw rate is the best, but a third of the "anger" answers were wrong: fear's Hu is higher
    assert h["hit_rate"].idxmax() == "anger" and h["hu"].idxmax() == "fear"
    # an unlabelled square array gives the same numbers
    np.testing.assert_allclose(PW.hit_rates(HAND.to_numpy())["hu"], h["hu"].to_numpy())


def test_hu_does_not_reward_answering_one_emotion_for_everything():
    m = pd.DataFrame(0.0, index=list("abcdefg"), columns=list("abcdefg"))
    m["c"] = 7.0
    h = PW.hit_rates(m).set_index("category")
    assert h.loc["c", "hit_rate"] == 1.0
    assert h.loc["c", "hu"] == pytest.approx(1 / 7)
    assert h.loc["c", "hu"] == pytest.approx(h.loc["c", "chance"])     # no better than chance
    assert h.loc["a", "hu"] == 0.0 and h.loc["a", "hit_rate"] == 0.0


def test_targets_against_more_answer_columns_and_fractional_votes():
    votes = pd.DataFrame({"target": ["fear", "fear", "fear", "joy", "joy"],
                          "rated": ["fear", "surprise", "fear", "joy", "surprise"],
                          "vote": [1.0, 1.0, 0.5, 1.0, 0.5]})
    votes.loc[len(votes)] = ("fear", "surprise", 0.5)      # the other half of a two-way tie
    m = PW.confusion_counts(votes)
    assert list(m.columns) == ["fear", "joy", "surprise"] and list(m.index) == ["fear", "joy"]
    assert m.loc["fear", "fear"] == 1.5 and m.loc["fear", "surprise"] == 1.5
    h = PW.hit_rates(m).set_index("category")
    assert h.loc["fear", "hu"] == pytest.approx(1.5 ** 2 / (3.0 * 1.5))
    assert h.loc["joy", "hu"] == pytest.approx(1.0 / (1.5 * 1.0))


def test_hu_against_chance_over_raters():
    rng = np.random.default_rng(0)
    cats = ["anger", "fear", "joy", "sadness"]

    def rater(skill):
        rows = []
        for t in cats:
            for _ in range(10):
                rows.append((t, t if rng.random() < skill else cats[rng.integers(4)], 1.0))
        return PW.confusion_counts(pd.DataFrame(rows, columns=["target", "rated", "vote"]), categories=cats)

    good = PW.hu_against_chance({"r%d" % k: rater(0.8) for k in range(8)}).set_index("category")
    assert list(good.index) == cats
    assert np.all(good["t"] > 0) and np.all(good["p"] < 0.001) and np.all(good["df"] == 7)
    guess = PW.hu_against_chance({"r%d" % k: rater(0.0) for k in range(8)}).set_index("category")
    assert np.all(guess["p"] > 0.001)
    one = PW.hu_against_chance({"r0": HAND})
    assert np.isnan(one["p"]).all() and list(one["n_raters"]) == [1, 1, 1]


def test_bad_confusion_matrices_are_refused():
    with pytest.raises(ValueError, match="must be square"):
        PW.hit_rates(np.ones((2, 3)))
    with pytest.raises(ValueError, match="counts"):
        PW.hit_rates(-HAND)
    with pytest.raises(ValueError, match=r"rows joy have no answer column"):
        PW.hit_rates(HAND[["anger", "fear"]])
    with pytest.raises(ValueError, match="no raters"):
        PW.hu_against_chance({})


# ---- the balanced design ------------------------------------------------------------------------------
def test_pair_orders_is_balanced_within_and_across_participants():
    stimuli = ["f%d" % i for i in range(6)] + ["h%d" % i for i in range(5)]
    groups = {s: ("fear" if s[0] == "f" else "happiness") for s in stimuli}
    d = PW.pair_orders(stimuli, 6, seed=3, groups=groups, pairs_per_group=5)
    assert list(d.columns) == ["participant", "position", "group", "stimulus_a", "stimulus_b"]
    assert (d.groupby("participant").size() == 10).all()
    assert (d["stimulus_a"].map(groups) == d["group"]).all() and (d["stimulus_b"].map(groups) == d["group"]).all()
    for _, p in d.groupby("participant"):
        assert sorted(p["position"]) == list(range(1, 11))
        pairs = [frozenset(x) for x in zip(p["stimulus_a"], p["stimulus_b"])]
        assert len(pairs) == len(set(pairs))                           # no pair twice
        fear = p[p["group"] == "fear"]
        counts = pd.concat([fear["stimulus_a"], fear["stimulus_b"]]).value_counts()
        assert len(counts) == 6 and counts.max() - counts.min() <= 1   # 5 pairs: each of 6 stimuli 1-2 times
    # 6 participants x 5 = 30 fear pairs = every one of its 15 pairs twice; happiness: 10 pairs, 3 times
    counts = d.groupby(["group"]).apply(lambda g: pd.Series([frozenset(x) for x in zip(g.stimulus_a, g.stimulus_b)])
                                        .value_counts().agg(["min", "max"]))
    assert counts.loc["fear"].tolist() == [2, 2] and counts.loc["happiness"].tolist() == [3, 3]
    left = d["stimulus_a"].value_counts() / pd.concat([d["stimulus_a"], d["stimulus_b"]]).value_counts()
    assert left.between(0.3, 0.7).all()
    # seeded: the same again, and participant 1's pairs do not depend on how many there are
    pd.testing.assert_frame_equal(d, PW.pair_orders(stimuli, 6, seed=3, groups=groups, pairs_per_group=5))
    few = PW.pair_orders(stimuli, 2, seed=3, groups=groups, pairs_per_group=5)
    pd.testing.assert_frame_equal(few, d[d["participant"].isin(few["participant"])].reset_index(drop=True))


def test_pair_orders_refusals():
    with pytest.raises(ValueError, match="group 'x' has 1 stimulus"):
        PW.pair_orders(["a", "b", "c"], 2, 0, groups={"a": "x", "b": "y", "c": "y"})
    with pytest.raises(ValueError, match=r"pairs_per_group must be 1..3"):
        PW.pair_orders(["a", "b", "c"], 2, 0, pairs_per_group=4)
    with pytest.raises(ValueError, match="no group for c"):
        PW.pair_orders(["a", "b", "c"], 2, 0, groups={"a": "x", "b": "x"})
    every = PW.pair_orders(["a", "b", "c"], 1, 0)
    assert len(every) == 3


@pytest.mark.parametrize("k, want", [(11, 11), (7, 7), (9, 13), (5, 4), (10, 41)])
def test_pair_orders_keeps_each_participant_balanced_where_plain_greedy_did_not(k, want):
    # (11, 11) and (7, 7) need a cycle through every stimulus: one greedy draw often left a stimulus out
    stimuli = ["s%02d" % i for i in range(k)]
    d = PW.pair_orders(stimuli, 4, seed=k + want, pairs_per_group=want)
    for _, p in d.groupby("participant"):
        counts = pd.concat([p["stimulus_a"], p["stimulus_b"]]).value_counts().reindex(stimuli, fill_value=0)
        assert counts.max() - counts.min() <= 1
        assert len({frozenset(x) for x in zip(p["stimulus_a"], p["stimulus_b"])}) == want
    asked = pd.Series([frozenset(x) for x in zip(d["stimulus_a"], d["stimulus_b"])]).value_counts()
    least = asked.min() if len(asked) == k * (k - 1) // 2 else 0      # a pair nobody had counts 0
    assert asked.max() - least <= 2


def test_against_likert():
    df, truth, names = simulated(n_stimuli=10, per_pair=8, seed=5)
    fit = PW.bradley_terry(df)
    likert = pd.Series(4 + truth, index=names)
    likert["not_compared"] = 7.0
    table, summary = PW.against_likert(fit, likert)
    assert list(table.columns) == ["stimulus", "score", "likert"] and len(table) == 10
    assert summary["n"] == 10 and summary["spearman"] > 0.8 and summary["pearson_p"] < 0.01
    assert summary["spearman_ci_low"] < summary["spearman"] < summary["spearman_ci_high"] <= 1
    # Fisher z by hand
    r = summary["pearson"]
    half = 1.959964 / math.sqrt(7)
    assert summary["pearson_ci_low"] == pytest.approx(math.tanh(math.atanh(r) - half), rel=1e-5)
    # the same order exactly: rho 1
    exact = pd.Series({n: fit.score(n) * 2 + 1 for n in names})
    assert PW.against_likert(fit, exact)[1]["spearman"] == pytest.approx(1.0)
    few = PW.against_likert(fit, likert[names[:3]])[1]
    assert few["n"] == 3 and math.isnan(few["spearman_ci_low"])
