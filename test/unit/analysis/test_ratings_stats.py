"""Operating characteristics of the RM-ANOVA pipeline on seeded synthetic studies."""

import warnings

import numpy as np
import pytest
from scipy import stats

from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import synthetic as S

N_SIM = 200
ALPHA = 0.05


def band(n=N_SIM, p=ALPHA, two_sided=0.001):
    """Counts a Binomial(n, p) stays within with probability 1 - two_sided."""
    return stats.binom.ppf(two_sided / 2, n, p), stats.binom.isf(two_sided / 2, n, p)


@pytest.mark.slow
def test_false_positive_rate_without_effect():
    """No condition effect: condition and interaction reject at ~alpha (pingouin table)."""
    hits = {"condition": 0, "condition * emotion": 0}
    p_cond = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for seed in range(N_SIM):
            st = S.simulate_study(n_participants=10, photos_per_cell=1,
                                  emotions=["anger", "fear", "happiness", "sadness"],
                                  condition_effect=0.0, emotion_effects={"happiness": 1.0, "fear": -0.5},
                                  participant_sd=0.5, stimulus_sd=0.0, noise_sd=1.0, seed=1000 + seed)
            cells = R.target_cells(st.ratings)
            t = R.pingouin_rm_anova(cells).set_index("Source")
            for src in hits:
                hits[src] += t.loc[src, "p_unc"] < ALPHA
            p_cond.append(t.loc["condition", "p_unc"])
    lo, hi = band()
    for src, k in hits.items():
        assert lo <= k <= hi, "%s: %d of %d rejections at alpha %.2f, expected %g..%g" % (src, k, N_SIM, ALPHA, lo, hi)
    # p-values are roughly uniform under the null (coarse check, ratings are discrete)
    assert stats.kstest(p_cond, "uniform").pvalue > 0.001


def test_large_effect_always_found():
    for seed in range(5):
        st = S.simulate_study(n_participants=12, photos_per_cell=1, emotions=["anger", "fear", "sadness"],
                              condition_effect=1.5, seed=seed)
        res = R.two_way_rm_anova(R.target_cells(R.validate_ratings(st.ratings)))
        assert res.row("condition")["p_unc"] < 0.001
        assert np.all(res.agreement["abs_diff_p"] <= 1e-6)
