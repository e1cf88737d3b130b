"""Test rigs for the optimization loop: the core's stand-in robot and an analytic face."""
import numpy as np

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.ports import Score, ScorerUnavailable
from borfeo_ros.run.stand_in import InstantRobot

__all__ = ["AnalyticFace", "InstantRobot"]


class AnalyticFace:
    """Seven softmax scores; sadness peaks at a hidden pose of the space."""

    def __init__(self, robot, space, peak_params, width=350.0, fail=(), hides=None, blind_from=None):
        self.robot, self.space = robot, space
        self.peak = np.array(space.to_values(peak_params), dtype=float)
        self.width = width
        self.fail = set(fail)      # call numbers that raise ScorerUnavailable
        self.hides = hides         # values -> True where the pose hides the face
        self.blind_from = blind_from   # from this call on no face anywhere (camera off)
        self.calls = 0
        self.neutral = list(robot.neutral)

    def scores_for(self, values):
        d = np.linalg.norm(np.asarray(values, dtype=float) - self.peak)
        logits = np.zeros(len(EMOTIONS))
        logits[EMOTIONS.index("sadness")] = 4.0 * np.exp(-(d / self.width) ** 2)
        logits[EMOTIONS.index("neutral")] = 1.0
        p = np.exp(logits)
        return p / p.sum()

    def __call__(self, robot_rig):
        def score(not_before):
            self.calls += 1
            if self.calls in self.fail:
                raise ScorerUnavailable("timeout")
            pose = list(robot_rig.pose)
            found = not (self.blind_from is not None and self.calls >= self.blind_from) and \
                not (self.hides is not None and pose != self.neutral and self.hides(pose))
            return Score(self.scores_for(pose), found, np.full((8, 8, 3), 128, np.uint8), "analytic")
        return score
