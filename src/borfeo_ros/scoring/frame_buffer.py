"""The scorer's camera frames, kept by stamp: a scoring waits for `n` frames
stamped at or after a time (never an older one, so a pose is scored on
frames that show it), or returns what it has when the camera stays silent.
The clock is injected, so the waiting is tested without ROS.
"""

import collections
import threading
import time


class FrameBuffer:
    """The last `size` camera frames, and a wait for frames stamped after a time."""

    def __init__(self, size=30, clock=time.monotonic, stamp_of=lambda frame: frame.header.stamp):
        self.frames = collections.deque(maxlen=int(size))
        self.clock = clock
        self.stamp_of = stamp_of
        self.cond = threading.Condition()

    @property
    def size(self):
        """How many frames it keeps."""
        return self.frames.maxlen

    def add(self, frame):
        """Keep a frame (the oldest goes when full) and wake whoever waits for one."""
        with self.cond:
            self.frames.append(frame)
            self.cond.notify_all()

    def nearest(self, distance):
        """The kept frame with the smallest `distance(frame)`, or None when there is none."""
        with self.cond:
            return min(self.frames, key=distance) if self.frames else None

    def wait(self, n, not_before, timeout, stopped=lambda: False):
        """`n` frames stamped at or after `not_before`, oldest first; fewer when
        `timeout` seconds pass (or `stopped()`) before they arrive."""
        deadline = self.clock() + timeout
        with self.cond:
            while True:
                fresh = [f for f in self.frames if self.stamp_of(f) >= not_before]
                if len(fresh) >= n or stopped():
                    return fresh[:n]
                left = deadline - self.clock()
                if left <= 0:
                    return fresh
                self.cond.wait(min(left, 0.1))
