"""The whole loop in one process: the simulated face filmed and scored
directly, no ROS. Used by tests and benchmarks; the same interfaces as the
ROS clients (borfeo_wiring.clients), so OptimizationRun cannot tell.
"""

import time

from ..run.loop import Arrival, Score
from ..robot.safety import require_safe
from ..scoring import average_results


class InProcessRig:
    """A robot that reaches each pose at once, with a camera and a scorer.

    `render(values, seed)` -> BGR frame; `backend.score(bgr)` -> EmotionResult.
    Every pose is checked against the safety rules, as robot_bridge would.
    """

    def __init__(self, robot, render, backend, n_frames=1, move_time=0.0, keep_image=True):
        self.robot = robot
        self.render = render
        self.backend = backend
        self.n_frames = int(n_frames)
        self.move_time = float(move_time)
        self.keep_image = keep_image
        self.pose = list(robot.neutral)
        self.frame_seed = 0
        self.moves = 0

    def move(self, values):
        self.pose = require_safe(self.robot, values)
        self.moves += 1
        if self.move_time:
            time.sleep(self.move_time)
        return Arrival(time.monotonic(), list(self.pose))

    def start_move(self, values):
        self.pose = require_safe(self.robot, values)

    def wait_idle(self):
        return Arrival(time.monotonic(), list(self.pose))

    def verify(self, arrival, after=None):
        """The face is exactly where it was told: the pose is the measurement."""
        return list(self.pose)

    def score(self, not_before=None):
        results, frame = [], None
        capture = inference = 0.0
        for _ in range(self.n_frames):
            t0 = time.perf_counter()
            frame = self.render(self.pose, seed=self.frame_seed)
            t1 = time.perf_counter()
            self.frame_seed += 1
            results.append(self.backend.score(frame))
            capture, inference = capture + t1 - t0, inference + time.perf_counter() - t1
        r = average_results(results)
        return Score(r.scores, r.face_found, frame if self.keep_image else None,
                     "%s %s" % (r.backend, r.version), r.message, capture_s=capture, inference_s=inference)
