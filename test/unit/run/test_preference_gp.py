"""run/preference.py: the probit preference GP against brute force, on simulated raters, and its refusals."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.stats import norm, spearmanr

from borfeo_ros.run import preference as P
from borfeo_ros.run.preference import Comparison, PreferenceGP, simulate_answers
from optimizer_helpers import SPACE

BOUNDS2 = [(0, 100), (-50, 50)]
SMALL_POSES = [[10, -40], [40, 0], [70, 20], [95, 45]]
SMALL_ANSWERS = [(0, 1, "other"), (1, 2, "other"), (2, 3, "tie"), (0, 3, "other"), (1, 3, "trial"),
                 (0, 2, "other"), (2, 0, "trial"), (3, 1, "tie")]
FIXED = dict(lengthscale=0.6, noise=0.5, tie_margin=0.3)


def brute_log_posterior(poses, answers, bounds, lengthscale, noise, tie_margin, kernel="matern52"):
    """The same objective written plainly: probabilities with scipy's norm.cdf, K inverted directly."""
    b = np.asarray(bounds, dtype=float)
    x = (np.asarray(poses, dtype=float) - b[:, 0]) / (b[:, 1] - b[:, 0])
    K = P._kernel(x, x, lengthscale, kernel) + P.JITTER * np.eye(len(x))
    Kinv = np.linalg.inv(K)
    s = math.sqrt(2.0) * noise

    def log_lik(f):
        total = 0.0
        for i, j, c in answers:
            d = f[i] - f[j]
            if c == "trial":
                p = norm.cdf((d - tie_margin) / s)
            elif c == "other":
                p = norm.cdf((-d - tie_margin) / s)
            else:
                p = norm.cdf((tie_margin - d) / s) - norm.cdf((-tie_margin - d) / s)
            total += math.log(p)
        return total

    def objective(f):
        return log_lik(f) - 0.5 * f @ Kinv @ f

    return objective, K


def numeric_hessian(fun, x, h=1e-4):
    n = len(x)
    H = np.zeros((n, n))
    for a in range(n):
        for b in range(n):
            e_a, e_b = np.eye(n)[a] * h, np.eye(n)[b] * h
            H[a, b] = (fun(x + e_a + e_b) - fun(x + e_a - e_b) - fun(x - e_a + e_b) + fun(x - e_a - e_b)) / (4 * h * h)
    return H


@pytest.fixture(scope="module")
def small():
    return PreferenceGP(BOUNDS2, **FIXED).fit(SMALL_POSES, SMALL_ANSWERS)


# ---- against brute force ---------------------------------------------------------------------
@pytest.mark.parametrize("kernel", ["matern52", "rbf"])
def test_laplace_map_equals_the_numerically_optimized_log_posterior(kernel):
    small = PreferenceGP(BOUNDS2, kernel=kernel, **FIXED).fit(SMALL_POSES, SMALL_ANSWERS)
    objective, _ = brute_log_posterior(SMALL_POSES, SMALL_ANSWERS, BOUNDS2, kernel=kernel, **FIXED)
    res = minimize(lambda f: -objective(f), np.zeros(4), method="Nelder-Mead",
                   options={"xatol": 1e-9, "fatol": 1e-13, "maxiter": 20000, "maxfev": 40000})
    assert res.success
    f_map = small._fit.L @ small._fit.v
    np.testing.assert_allclose(f_map, res.x, atol=2e-4)
    np.testing.assert_allclose(small.utility_, res.x, atol=2e-4)
    # the order people expressed: 3 > 2 ~ 3 > 1 > 0
    assert np.argsort(small.utility_)[0] == 0 and np.argmax(small.utility_) in (2, 3)


def test_laplace_covariance_and_evidence_equal_brute_force(small):
    objective, K = brute_log_posterior(SMALL_POSES, SMALL_ANSWERS, BOUNDS2, **FIXED)
    f_map = small._fit.L @ small._fit.v
    H = -numeric_hessian(objective, f_map)              # K^-1 + W
    cov_ref = np.linalg.inv(H)
    _, cov = small.predict(SMALL_POSES, return_cov=True)
    np.testing.assert_allclose(cov, cov_ref, atol=2e-4)
    # Laplace evidence: Psi(f) - log|K|/2 - log|K^-1 + W|/2
    ref = objective(f_map) - 0.5 * np.linalg.slogdet(K)[1] - 0.5 * np.linalg.slogdet(H)[1]
    assert small.log_evidence_ == pytest.approx(ref, abs=1e-3)


def test_answer_probabilities_equal_monte_carlo_over_the_laplace_posterior(small):
    rng = np.random.default_rng(3)
    s = math.sqrt(2.0) * small.noise_
    t = small.tie_margin_
    for a, b in [(SMALL_POSES[0], SMALL_POSES[3]), (SMALL_POSES[1], SMALL_POSES[2]), ([50, 10], [20, -20])]:
        mean, cov = small.predict([a, b], return_cov=True)
        f = rng.multivariate_normal(mean, cov, size=200000)
        d = f[:, 0] - f[:, 1]
        mc = np.array([norm.cdf((d - t) / s).mean(), (norm.cdf((t - d) / s) - norm.cdf((-t - d) / s)).mean(),
                       norm.cdf((-d - t) / s).mean()])
        got = np.array(small.answer_probs(a, b))
        np.testing.assert_allclose(got, mc, atol=4e-3)
        assert got.sum() == pytest.approx(1.0)
        assert small.prob_beats(a, b) == pytest.approx(got[0])
        assert small.prob_better(a, b) == pytest.approx(float(np.mean(d > 0)), abs=4e-3)


def test_eubo_equals_monte_carlo(small):
    rng = np.random.default_rng(4)
    a, cands = SMALL_POSES[2], [SMALL_POSES[3], [50, 10], SMALL_POSES[0]]
    got = small.eubo(a, cands)
    for k, c in enumerate(cands):
        mean, cov = small.predict([a, c], return_cov=True)
        f = rng.multivariate_normal(mean, cov, size=200000)
        assert got[k] == pytest.approx(float(np.max(f, 1).mean()), abs=5e-3)


def test_without_ties_the_likelihood_is_chu_and_ghahramanis():
    answers = [(0, 1, "other"), (1, 2, "other"), (0, 2, "other")]
    g = PreferenceGP(BOUNDS2, lengthscale=0.6, noise=0.5).fit(SMALL_POSES[:3], answers)
    assert g.tie_margin_ == 0.0
    f = g._fit.L @ g._fit.v
    s = math.sqrt(2.0) * 0.5
    lik = sum(norm.logcdf((f[j] - f[i]) / s) for i, j, _ in answers)
    logp, _, _ = P._ordinal_terms(np.array([f[i] - f[j] for i, j, _ in answers]), np.full(3, -np.inf),
                                  np.zeros(3), np.full(3, s))
    assert float(np.sum(logp)) == pytest.approx(lik)


# ---- recovery from simulated raters ----------------------------------------------------------------
def latent_problem(n=40, d=4, seed=0):
    rng = np.random.default_rng(seed)
    bounds = [(0, 200)] * d
    X = rng.integers(0, 201, size=(n, d))
    x = X / 200.0
    u = np.sin(2.5 * x[:, 0] + x[:, 1]) + 0.8 * x[:, 2] - 0.5 * (x[:, 3] - 0.5) ** 2
    return bounds, X, (u - u.mean()) / u.std(), rng


def random_pairs(rng, n, m):
    return [tuple(int(v) for v in rng.choice(n, 2, replace=False)) for _ in range(m)]


def test_recovers_the_order_of_a_known_utility_from_noisy_answers():
    bounds, X, u, rng = latent_problem()
    answers = simulate_answers(u, random_pairs(rng, len(X), 150), noise=0.4, rng=1)
    g = PreferenceGP(bounds).fit(X, answers)
    assert spearmanr(g.utility_, u)[0] > 0.8
    # and the utility between the fitted poses too: 20 fresh poses
    fresh = rng.integers(0, 201, size=(20, 4))
    xf = fresh / 200.0
    uf = np.sin(2.5 * xf[:, 0] + xf[:, 1]) + 0.8 * xf[:, 2] - 0.5 * (xf[:, 3] - 0.5) ** 2
    assert spearmanr(g.predict(fresh)[0], uf)[0] > 0.7


def test_ties_are_answers_of_their_own():
    bounds, X, u, rng = latent_problem(seed=1)
    answers = simulate_answers(u, random_pairs(rng, len(X), 200), noise=0.2, tie_margin=0.4, rng=2)
    n_ties = sum(a.choice == "tie" for a in answers)
    assert 20 < n_ties < 150
    g = PreferenceGP(bounds).fit(X, answers)
    assert g.has_ties_ and g.tie_margin_ > 0
    assert spearmanr(g.utility_, u)[0] > 0.8
    # the model predicts more ties between close poses than between far ones
    order = np.argsort(u)
    close = g.answer_probs(X[order[20]], X[order[21]])[1]
    far = g.answer_probs(X[order[0]], X[order[-1]])[1]
    assert close > 2 * far
    # predicted tie rate over the answered pairs is about the observed one
    predicted = np.mean([g.answer_probs(X[a.trial], X[a.other])[1] for a in answers])
    assert predicted == pytest.approx(n_ties / len(answers), abs=0.1)


def test_only_ties_leave_the_utility_flat():
    answers = [(0, 1, "tie"), (1, 2, "tie"), (0, 2, "tie")]
    g = PreferenceGP(BOUNDS2, lengthscale=0.6, noise=0.5).fit(SMALL_POSES[:3], answers)
    assert np.ptp(g.utility_) < 1e-6
    assert g.prob_better(SMALL_POSES[0], SMALL_POSES[2]) == pytest.approx(0.5)


def test_a_tie_margin_of_zero_with_ties_is_refused():
    with pytest.raises(ValueError, match="tie_margin must be > 0"):
        PreferenceGP(BOUNDS2, tie_margin=0.0).fit(SMALL_POSES, SMALL_ANSWERS)


def test_several_raters_pool_their_answers():
    bounds, X, u, rng = latent_problem(seed=2)
    pairs = random_pairs(rng, len(X), 150)
    named = simulate_answers(u, pairs, noise=0.4, raters=("ann", "bob", "cy"), rng=3)
    anonymous = [Comparison(a.trial, a.other, a.choice) for a in named]
    g1 = PreferenceGP(bounds).fit(X, named)
    g2 = PreferenceGP(bounds).fit(X, anonymous)
    np.testing.assert_allclose(g1.utility_, g2.utility_, atol=1e-9)
    assert g1.raters_ == ["ann", "bob", "cy"]
    # one rater's third alone knows less than the pool
    ann = [a for a in named if a.rater == "ann"]
    g3 = PreferenceGP(bounds).fit(X, ann)
    assert spearmanr(g1.utility_, u)[0] > spearmanr(g3.utility_, u)[0]


def test_per_rater_noise_finds_the_careless_rater():
    bounds, X, u, rng = latent_problem(seed=3)
    pairs = random_pairs(rng, len(X), 240)
    answers = simulate_answers(u, pairs, noise={"careful": 0.2, "careless": 3.0}, raters=("careful", "careless"),
                               rng=4)
    shared = PreferenceGP(bounds).fit(X, answers)
    per = PreferenceGP(bounds, per_rater_noise=True).fit(X, answers)
    assert per.rater_noise_["careless"] > 2 * per.rater_noise_["careful"]
    assert shared.rater_noise_["careless"] == shared.rater_noise_["careful"]
    assert per.log_evidence_ > shared.log_evidence_
    assert spearmanr(per.utility_, u)[0] >= spearmanr(shared.utility_, u)[0] - 0.02
    # a careless rater's answer is predicted closer to a coin toss
    a, b = X[np.argmax(u)], X[np.argmin(u)]
    assert per.prob_beats(a, b, "careful") > per.prob_beats(a, b, "careless") > 0.5


# ---- stability and speed ----------------------------------------------------------------------------
def test_consistent_answers_and_an_always_winner_stay_finite():
    bounds, X, u, rng = latent_problem(n=60, seed=4)
    pairs = random_pairs(rng, len(X), 300)
    answers = simulate_answers(u, pairs, noise=0.0, rng=5)        # noise-free: no contradiction at all
    best = int(np.argmax(u))
    answers += [Comparison(best, k, "trial", "x") for k in range(len(X)) if k != best]
    g = PreferenceGP(bounds, noise=0.1).fit(X, answers)
    assert np.all(np.isfinite(g.utility_)) and np.isfinite(g.log_evidence_)
    assert g.incumbent() == best
    mean, sd = g.predict(X)
    assert np.all(np.isfinite(sd)) and np.all(sd >= 0)
    assert spearmanr(g.utility_, u)[0] > 0.9


def test_far_off_differences_keep_finite_likelihood_terms():
    d = np.array([-60.0, -5.0, 0.0, 5.0, 60.0] * 3)
    inf = np.inf
    lo = np.repeat([0.1, -inf, -0.1], 5)
    hi = np.repeat([inf, -0.1, 0.1], 5)
    logp, g, w = P._ordinal_terms(d, lo, hi, np.full(15, 0.2))
    assert np.all(np.isfinite(logp)) and np.all(np.isfinite(g)) and np.all(np.isfinite(w))
    assert np.all(w >= 0)
    # against the plain formula where it does not underflow
    with np.errstate(divide="ignore"):
        plain = np.log(norm.cdf((hi - d) / 0.2) - norm.cdf((lo - d) / 0.2))
    ok = plain > -20                          # where the plain formula has not lost its digits
    assert ok.sum() >= 7 and np.all(np.isinf(plain[[0, 10]]))   # ... and where it underflowed
    np.testing.assert_allclose(logp[ok], plain[ok], rtol=1e-9, atol=1e-15)
    # far in the tail: log Phi(-z) ~ -z^2/2 - log(z sqrt(2 pi))
    z = (60 + 0.1) / 0.2
    assert logp[0] == pytest.approx(-z * z / 2 - math.log(z * math.sqrt(2 * math.pi)), rel=1e-4)
    # the derivative by finite differences
    h = 1e-6
    up = P._ordinal_terms(d + h, lo, hi, np.full(15, 0.2))[0]
    down = P._ordinal_terms(d - h, lo, hi, np.full(15, 0.2))[0]
    np.testing.assert_allclose(g[ok], ((up - down) / (2 * h))[ok], rtol=1e-5, atol=1e-6)


# ---- choosing -------------------------------------------------------------------------------------
def test_incumbent_partner_and_next_pose():
    bounds, X, u, rng = latent_problem(seed=5)
    answers = simulate_answers(u, random_pairs(rng, 30, 120), noise=0.3, rng=6)   # poses 30..39 never compared
    g = PreferenceGP(bounds).fit(X, answers)
    inc = g.incumbent()
    compared = {a.trial for a in answers} | {a.other for a in answers}
    assert inc in compared and g.utility_[inc] == max(g.utility_[k] for k in compared)
    new = X[35]
    assert g.choose_partner(new, "incumbent") == inc
    partner = g.choose_partner(new, "eubo")
    values = g.eubo(new, X)
    values[35] = -np.inf
    assert partner == int(np.argmax(values))
    assert g.choose_partner(X[inc], "incumbent") != inc      # never a pose with itself
    assert g.choose_partner(new, "eubo", among=[1, 2, 3]) in (1, 2, 3)
    cands = rng.integers(0, 201, size=(50, 4))
    mean, sd = g.predict(cands)
    assert g.next_pose(cands, "ucb", kappa=0.0) == int(np.argmax(mean))
    assert g.next_pose(cands, "ucb", kappa=1e6) == int(np.argmax(sd))
    assert g.next_pose(cands, "thompson", rng=1) == g.next_pose(cands, "thompson", rng=1)
    draws = {g.next_pose(cands, "thompson", rng=k) for k in range(20)}
    assert len(draws) > 1
    e = g.eubo(X[inc], cands)
    assert g.next_pose(cands, "eubo") == int(np.argmax(e))


def test_before_any_answer_the_model_is_the_prior():
    empty = PreferenceGP(BOUNDS2).fit([], [])
    np.testing.assert_allclose(np.array(empty.predict(SMALL_POSES)), [[0.0] * 4, [1.0] * 4])
    g = PreferenceGP(BOUNDS2).fit(SMALL_POSES, [])
    mean, sd = g.predict(SMALL_POSES)
    np.testing.assert_allclose(mean, 0.0)
    np.testing.assert_allclose(sd, 1.0, atol=1e-5)
    with pytest.raises(ValueError, match="no comparison yet"):
        g.incumbent()
    assert g.choose_partner([50, 0], "incumbent") in range(4)
    assert g.next_pose(SMALL_POSES, "eubo") in range(4)


def test_a_parameter_space_and_poses_named_in_the_answers():
    lo = np.array([b[0] for b in SPACE.bounds])
    hi = np.array([b[1] for b in SPACE.bounds])
    rng = np.random.default_rng(9)
    X = [tuple(int(v) for v in rng.integers(lo, hi + 1)) for _ in range(12)]
    answers = [Comparison(X[k], X[k + 1], "trial" if k % 3 else "other", "r") for k in range(11)]
    g = PreferenceGP(SPACE).fit(None, answers)
    assert len(g.poses_) == 12 and g.n_dims == SPACE.n_dims
    bad = list(X[0])
    bad[2] = 999
    with pytest.raises(ValueError, match=r"outside the space: x8\|x9 = 999, its range is -255..255"):
        g.predict([bad])


def test_identical_poses_share_a_latent_value():
    poses = SMALL_POSES + [SMALL_POSES[0]]
    answers = [(0, 1, "other"), (4, 1, "other"), (1, 2, "other"), (4, 0, "tie")]
    g = PreferenceGP(BOUNDS2, **FIXED).fit(poses, answers)
    assert g.utility_[0] == pytest.approx(g.utility_[4])
    assert len(g._x) == 4


# ---- refusals -------------------------------------------------------------------------------------
@pytest.mark.parametrize("answer, message", [
    ((0, 7, "trial"), r"comparison 0: other 7 is not a known pose \(there are 4: 0..3\)"),
    ((-1, 2, "trial"), r"trial -1 is not a known pose"),
    ((0, 1, "left"), r"comparison 0: choice must be one of trial, other, tie, got 'left'"),
    ((0, 1, None), r"choice must be one of"),
    ((2, 2, "tie"), r"compares pose 2 with itself"),
    ((0.5, 1, "trial"), r"trial must be an index into the 4 poses, got 0.5"),
    ((True, 1, "trial"), r"trial must be an index"),
    ({"trial": 0, "choice": "tie"}, r"missing other"),
    ("0 beats 1", r"expected a Comparison, a mapping or a \(trial, other, choice\[, rater\]\) tuple"),
])
def test_bad_comparisons_are_refused_with_a_message(answer, message):
    with pytest.raises(ValueError, match=message):
        PreferenceGP(BOUNDS2).fit(SMALL_POSES, [answer])


@pytest.mark.parametrize("pose, message", [
    ([10, -60], r"pose 1 is outside the space: dimension 2 = -60, its range is -50..50"),
    ([10.5, 0], r"pose 1: dimension 1 = 10.5 is not an integer"),
    ([10, 0, 3], r"pose 1 has 3 values, the space has 2 dimensions"),
    ([float("nan"), 0], r"is not an integer"),
])
def test_a_pose_outside_the_space_is_refused(pose, message):
    with pytest.raises(ValueError, match=message):
        PreferenceGP(BOUNDS2).fit([SMALL_POSES[0], pose], [(0, 1, "trial")])


def test_bad_settings_and_use_before_fit_are_refused():
    with pytest.raises(ValueError, match="kernel must be one of"):
        PreferenceGP(BOUNDS2, kernel="linear")
    with pytest.raises(ValueError, match="noise must be > 0"):
        PreferenceGP(BOUNDS2, noise=0)
    with pytest.raises(ValueError, match="low <= high"):
        PreferenceGP([(5, 1)])
    with pytest.raises(RuntimeError, match="not fitted"):
        PreferenceGP(BOUNDS2).predict([[0, 0]])
    g = PreferenceGP(BOUNDS2).fit(SMALL_POSES, SMALL_ANSWERS)
    with pytest.raises(ValueError, match="method must be one of"):
        g.choose_partner([50, 0], "random")
    with pytest.raises(ValueError, match="among: 9 is not a known pose"):
        g.choose_partner([50, 0], among=[9])


def test_mappings_as_the_console_posts_them():
    answers = [{"trial": 0, "other": 1, "rater": "tablet-1", "choice": "other"},
               {"trial": 1, "other": 2, "rater": "tablet-2", "choice": "tie"}]
    g = PreferenceGP(BOUNDS2, **FIXED).fit(SMALL_POSES, answers)
    assert g.raters_ == ["tablet-1", "tablet-2"]
    assert g.prob_better(SMALL_POSES[1], SMALL_POSES[0]) > 0.5


def test_candidate_poses_are_repaired_unique_and_new():
    rng = np.random.default_rng(10)
    lo = np.array([b[0] for b in SPACE.bounds])
    hi = np.array([b[1] for b in SPACE.bounds])
    tried = [SPACE.repaired(list(rng.integers(lo, hi + 1))) for _ in range(5)]
    cands = P.candidate_poses(SPACE, rng=1, n_random=100, around=[tried[0]], n_local=100, exclude=tried)
    assert cands.shape[1] == SPACE.n_dims and 150 < len(cands) <= 200
    assert len({tuple(c) for c in cands}) == len(cands)
    assert not {tuple(c) for c in cands} & {tuple(t) for t in tried}
    for c in cands[::10]:
        assert SPACE.repaired(list(c)) == list(c)
    assert np.all(cands >= lo) and np.all(cands <= hi)
    # the local half sits near the centre
    span = np.maximum(hi - lo, 1)
    near = np.abs((cands - np.array(tried[0])) / span).max(1) < 0.3
    assert near.sum() >= 80
    # and a model picks among them
    answers = [Comparison(0, k, "trial", "r") for k in range(1, 5)]
    g = PreferenceGP(SPACE).fit(tried, answers)
    k = g.next_pose(cands, "ucb", kappa=1.0)
    assert 0 <= k < len(cands)
    plain = P.candidate_poses([(0, 10), (0, 10)], rng=2, n_random=30)
    assert plain.shape[1] == 2 and len(plain) <= 30
