"""A warm start's change test (run.prior_check) on the simulated face: stale trials of a face
that has since worn are noticed, fresh ones of the same face are not (over a few seeds)."""
import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.config import RunConfig
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.prior_check import face_changed
from borfeo_ros.scoring import make_backend
from borfeo_ros.simface import FaceRenderer
from helpers import NIKOLA

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
EMOTION = "sadness"
# Strong wear (gains times 0.05..1.48, seeded): on sadness the earlier trials' best falls from 0.75 to 0.5.
WEAR, WEAR_SEED = 0.95, 3


class Face:
    """The simulated face filmed with camera noise, scored with the face box locked at neutral
    (one scorer for every face: the head does not move, wear changes the expressions only)."""
    backend = None

    def __init__(self, wear=0.0):
        self.face = FaceRenderer(ROBOT, noise=2.0, lighting_jitter=0.02)
        if wear:
            self.face.actuation.wear_out(wear, WEAR_SEED)
        if Face.backend is None:
            box = make_backend("minixception", num_threads=1).score(self.face.render(list(ROBOT.neutral), seed=1))
            Face.backend = make_backend("minixception", num_threads=1, face_box=[int(v) for v in box.face_box])

    def objective(self, params, seed):
        r = self.backend.score(self.face.render(SPACE.to_values(params), seed=seed))
        return float(r.scores[EMOTIONS.index(EMOTION)]) if r.face_found else 0.0


@pytest.fixture(scope="module")
def warm():
    """A run's optimizer told 40 trials of the unworn face at uniform poses (the earlier runs'
    data), and those trials."""
    rng = np.random.default_rng(0)
    lo, hi = np.array(SPACE.bounds).T
    xs = [list(SPACE.repaired(rng.integers(lo, hi + 1).tolist())) for _ in range(40)]
    face = Face()
    ys = [face.objective(x, 1000 + i) for i, x in enumerate(xs)]
    opt = ExpressionOptimizer(SPACE, seed=0, **RunConfig(emotion=EMOTION).optimizer_options())
    opt.warm_start(xs, ys)
    return opt, xs, ys


def first_trials_verdict(warm, face, seed, k=5):
    """The test of a run's first k trials on `face`: poses near the earlier best ones (where a
    warm-started run goes first), each filmed anew."""
    opt, xs, ys = warm
    rng = np.random.default_rng(seed)
    best = [xs[i] for i in np.argsort(ys)[::-1][:k]]
    spans = np.array([hi - lo for lo, hi in SPACE.bounds])
    near = [list(SPACE.repaired(np.clip(np.add(x, rng.normal(0, 0.05, len(x)) * spans).round().astype(int),
                                        *np.array(SPACE.bounds).T).tolist())) for x in best]
    return face_changed(opt.prior_residuals(near, [face.objective(x, 5000 + 100 * seed + i)
                                                   for i, x in enumerate(near)]))


@pytest.mark.slow
def test_the_same_face_raises_no_alarm_and_a_worn_one_does(warm):
    same = Face()
    fresh = [first_trials_verdict(warm, same, seed) for seed in range(5)]
    assert not any(v.changed for v in fresh), [v.describe() for v in fresh]
    worn = Face(WEAR)
    stale = [first_trials_verdict(warm, worn, seed) for seed in range(3)]
    assert all(v.changed for v in stale), [v.describe() for v in stale]
    # the worn face scores below what the earlier trials predicted
    assert all(v.mean_z > 1.0 for v in stale)
