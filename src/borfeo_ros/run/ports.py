"""The run loop's ports: what it asks of a robot and of a scorer, and what they answer.

The loop (run.loop) is written against these alone. The ROS clients
(borfeo_wiring.clients), the stand-in robots of tests and benchmarks
(simface.rig) and the scorer that waits for people's ratings
(run.ratings_collector) implement them, so none of them imports the loop.

A robot's errors say what the run can still do: RobotUnavailable may pass
(retried a bounded number of times), RobotFault and FaceTaken do not,
RobotShutdown means this process is going; TrialInvalid spoils one trial and
the run goes on. A scorer raises ScorerUnavailable. Either may raise
RunCancelled when the run is asked to stop while it waits.
"""

from dataclasses import dataclass
from typing import Any, Callable, List, Optional, Protocol, Sequence

import numpy as np


class RobotUnavailable(RuntimeError):
    """The robot refused a command or stopped answering."""


class RobotFault(RobotUnavailable):
    """The robot reports a fault (a controller error, a publisher bypassing the
    safety gate) and refuses moves until it is cleared; retrying cannot help."""


class FaceTaken(RobotUnavailable):
    """The run lost the face: the operator took it back, or the lease expired."""


class RobotShutdown(RobotUnavailable):
    """This process is shutting down (Ctrl-C, the launch ends): the robot cannot be asked
    any more, and the bridge's own last move (~neutral_on_shutdown) takes the face to neutral."""


class TrialInvalid(RuntimeError):
    """The face did not do what this trial told it (pose not reached, moved by
    someone else, feedback lapsed): the trial cannot be trusted, the run goes on."""


class ScorerUnavailable(RuntimeError):
    """The scorer could not be reached or timed out."""


class RunCancelled(Exception):
    """The run was asked to stop (the loop raises it; so may a port that was waiting)."""


@dataclass
class Arrival:
    """A move that arrived: when (the clock of not_before), and where the face was measured."""
    stamp: float
    measured: Optional[List[int]] = None     # None: the robot has no feedback (open loop)
    seconds: float = 0.0                     # from the command to the measured arrival
    max_error: float = 0.0                   # largest |measured - target| at arrival
    snapshot: Any = None                     # the robot's own record, for verify()


@dataclass
class Score:
    """A scorer's answer for the frames after a time: seven scores, and what else it knows."""
    scores: np.ndarray              # 7 probabilities, project order
    face_found: bool
    image: Optional[np.ndarray] = None   # the scored frame (BGR), saved with the trial
    backend: str = ""
    message: str = ""
    # Where the scoring time went, if the scorer says: waiting for frames, scoring them.
    capture_s: Optional[float] = None
    inference_s: Optional[float] = None
    # Stamp of the last scored frame (the clock of not_before), if the scorer
    # films: a retry then asks for frames after it, not the same frames again.
    frame_stamp: Optional[float] = None
    # 1 - correlation of the scored frames' locked face crop with the neutral one
    # (None: the scorer locks no face box): the camera's own look at whether the face moved.
    change_from_neutral: Optional[float] = None
    # A frame that was scored but gives no objective (e.g. "rating": too few people rated
    # it in time): the trial fails with this cause and `message`, and keeps its image and scores.
    failure_cause: Optional[str] = None


class Robot(Protocol):
    """The face the loop moves. Values are the robot's actuator values (0..255 each)."""

    def move(self, values: Sequence[int]) -> Arrival:
        """Move to `values` and wait until the face is there (measured, when the robot can)."""

    def start_move(self, values: Sequence[int]) -> None:
        """Start a move to `values` without waiting for it."""

    def wait_idle(self) -> Arrival:
        """Wait for the move in progress to arrive."""

    def verify(self, arrival: Arrival, after: Optional[float] = None) -> Optional[List[int]]:
        """The measured pose now (None open loop), judged after the time `after` (the
        scored frame's stamp); TrialInvalid if the face did not hold the pose since `arrival`."""


class PausingRobot(Robot, Protocol):
    """A robot for on_robot_fault "pause": the run waits for its fault to be cleared."""

    def wait_fault_cleared(self, should_stop: Callable[[], bool]) -> None:
        """Return once the robot's fault is cleared, or when `should_stop()` says so."""


class Scorer(Protocol):
    """The loop's `score`: the face in the frames filmed from `not_before` on.

    A scorer that locks the face box may also offer `face_at_neutral(not_before)
    -> bool`, the loop's look at neutral after a pose showed no face (the lock is
    checked anew there); without it the loop scores once and reads face_found."""

    def __call__(self, not_before: float) -> Score:
        """Score the frames from `not_before` on; ScorerUnavailable if it cannot."""
