"""The health of the controller's position feedback, on an injected clock.

A pose is trusted only while the feedback is fresh: its age is bounded by
the robot file's feedback_timeout. Every fresh -> stale transition is counted
(`gaps`), so a client can tell that the feedback lapsed between two looks.
"""

import collections


class RateMeter:
    """Events per second over a sliding window, and the age of the last, on an injected clock."""

    def __init__(self, window=1.0):
        self.window = float(window)
        self.times = collections.deque()

    def add(self, now):
        self.times.append(now)

    def rate(self, now):
        while self.times and self.times[0] < now - self.window:
            self.times.popleft()
        return len(self.times) / self.window

    def age(self, now):
        return None if not self.times else now - self.times[-1]


class FeedbackMonitor:
    def __init__(self, timeout, window=1.0):
        self.timeout = float(timeout)
        self.measured = None          # the last readings (list of ints)
        self.last = None              # when they arrived
        self.gaps = 0                 # times the feedback went stale
        self.malformed = 0            # messages that were not valid feedback, since the last good one
        self.last_malformed = ""
        self._arrivals = RateMeter(window)
        self._stale = True

    def on_values(self, values, now):
        self.measured = [int(v) for v in values]
        self.last = now
        self.malformed = 0
        self._arrivals.add(now)
        self._stale = False

    def on_malformed(self, reason):
        self.malformed += 1
        self.last_malformed = str(reason)

    def age(self, now):
        """Seconds since the last readings, or None before the first."""
        return None if self.last is None else max(0.0, now - self.last)

    def rate(self, now):
        """Readings per second over the last `window` seconds."""
        return self._arrivals.rate(now)

    def fresh(self, now):
        """True while the readings are recent enough to trust; counts lapses."""
        ok = self.last is not None and now - self.last <= self.timeout
        if not ok and not self._stale:
            self._stale = True
            self.gaps += 1
        return ok

    def describe_silence(self, now, topic):
        """Why there is no usable feedback, naming the topic and what was heard."""
        heard = ("nothing" if not self.malformed else
                 "%d malformed message%s (last: %s)" % (self.malformed, "s" if self.malformed != 1 else "",
                                                         self.last_malformed))
        if self.last is None:
            return "no position feedback from the controller on %s yet (heard: %s)" % (topic, heard)
        return ("no position feedback on %s for %.1f s: the controller stopped answering (heard since: %s)"
                % (topic, now - self.last, heard))
