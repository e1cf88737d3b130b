"""A pose that hid the face, modelled as a constraint (hidden_face="model",
face_visibility.py) instead of told as the worst value seen."""
import numpy as np
import pytest

from borfeo_ros.run.face_visibility import FaceVisibility, length_scales
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA
from test_optimizer_acquisition import fill

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
SPAN = np.array([b[1] - b[0] for b in SPACE.bounds], dtype=float)


def test_the_visibility_model_is_low_near_hidden_poses_and_high_near_visible_ones():
    rng = np.random.default_rng(0)
    visible = rng.random((40, 3)) * 0.6           # the box's lower part
    hidden = 0.9 + rng.random((4, 3)) * 0.1        # a corner
    model = FaceVisibility(visible, hidden, np.full(3, 0.3))
    near_hidden, near_visible = model.probability([[0.95, 0.95, 0.95], [0.3, 0.3, 0.3]])
    assert near_hidden < 0.5 < near_visible
    with pytest.raises(ValueError, match="visible and hidden"):
        FaceVisibility(visible, np.empty((0, 3)), np.full(3, 0.3))


def test_the_next_proposal_leaves_a_region_that_hid_the_face_without_a_made_up_value():
    # kappa 0: the proposal is the posterior mean's best, at the bump's centre;
    # that is where the face gets hidden, again and again.
    opt = ExpressionOptimizer(SPACE, n_initial=5, kappa=0.0, seed=3, hidden_face="model")
    centre = np.array(fill(opt, 40, seed=3, width=3.0, at=0.5), dtype=float)
    told = len(opt.skopt_optimizer.yi)
    first, _ = opt.ask()
    assert np.max(np.abs(np.array(first) - centre) / SPAN) < 0.5     # the model goes for the bump
    hidden = [first]
    opt.mark_face_hidden(first)
    for _ in range(3):
        x, phase = opt.ask()
        assert phase == "model"
        # away from every pose that hid the face, where the visibility model expects a face
        assert min(np.max(np.abs(np.array(x, dtype=float) - h) / SPAN) for h in hidden) > 0.02
        assert opt._face_visible([x])[0] and not opt._face_visible([hidden[0]])[0]
        hidden.append(x)
        opt.mark_face_hidden(x)
    assert len(opt.skopt_optimizer.yi) == told       # nothing told for the hidden poses


def test_told_as_the_worst_value_by_default():
    opt = ExpressionOptimizer(SPACE, n_initial=5, kappa=0.0, seed=3)
    fill(opt, 40, seed=3, width=3.0, at=0.5)
    x, _ = opt.ask()
    opt.mark_face_hidden(x)
    assert opt.skopt_optimizer.yi[-1] == max(opt.skopt_optimizer.yi)    # skopt minimizes the negated worst
    assert opt._face_visible([x])[0]                                    # no visibility model
    with pytest.raises(ValueError, match="hidden_face"):
        ExpressionOptimizer(SPACE, hidden_face="ignore")


def test_length_scales_are_read_from_the_fitted_kernel():
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=1)
    fill(opt, 20, seed=1)
    scales = length_scales(opt.model.kernel_)
    assert scales.shape == (len(SPACE.bounds),) and np.all(scales > 0)
