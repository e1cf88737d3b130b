"""The whole loop in one process: the simulated face filmed and scored
directly, no ROS. Used by tests and benchmarks; the same ports as the ROS
clients (run.ports, borfeo_wiring.clients), so OptimizationRun cannot tell.
"""

import time

from ..run.ports import Score
from ..run.stand_in import InstantRobot
from ..scoring import average_results


class InProcessRig(InstantRobot):
    """The stand-in robot (it reaches each pose at once, checked against the
    robot file's safety rules as robot_bridge would) with a camera and a scorer.

    `render(values, seed)` -> BGR frame; `backend.score(bgr)` -> EmotionResult.
    """

    def __init__(self, robot, render, backend, n_frames=1, move_time=0.0, keep_image=True):
        super().__init__(robot.neutral, robot=robot, move_time=move_time)
        self.render = render
        self.backend = backend
        self.n_frames = int(n_frames)
        self.keep_image = keep_image
        self.frame_seed = 0

    def score(self, not_before=None):
        """The run loop's scorer (ports.Scorer): `n_frames` renderings of the pose, averaged."""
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
