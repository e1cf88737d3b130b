"""The health of the controller's position feedback, on an injected clock.

A pose is trusted only while the feedback is fresh: its age is bounded by
the robot file's feedback_timeout. Every fresh -> stale transition is counted
(`gaps`), so a client can tell that the feedback lapsed between two looks.
The pose the bridge plans from and measures arrival with is the per-axis
median of the last few readings: one in-range outlier (a glitch on the wire,
a noisy potentiometer) never moves it. A face at rest is judged on the median of a
longer run (`held`): two spikes on one axis close together (one reading in 500 is
one, on 35 axes at 20 Hz) would move the short median for a reading or two, and a
trial would be thrown away for a face that never left its pose.
"""

import collections


class RateMeter:
    """Events per second over a sliding window, and the age of the last, on an injected clock."""

    def __init__(self, window=1.0):
        self.window = float(window)
        self.times = collections.deque()

    def add(self, now):
        """One event at `now`."""
        self.times.append(now)

    def rate(self, now):
        """Events per second over the last window."""
        while self.times and self.times[0] < now - self.window:
            self.times.popleft()
        return len(self.times) / self.window

    def age(self, now):
        """Seconds since the last event (None before the first)."""
        return None if not self.times else now - self.times[-1]


def median_pose(poses):
    """Per axis, the median of a few poses (the lower middle value for an even count)."""
    columns = [sorted(values) for values in zip(*poses)]
    return [c[(len(c) - 1) // 2] for c in columns]


class FeedbackMonitor:
    """The controller's readings: filtered pose, freshness, gaps and malformed messages."""

    def __init__(self, timeout, window=1.0, filter_length=3, hold_filter_length=5):
        self.timeout = float(timeout)
        self.measured = None          # the filtered readings (list of ints): the pose the bridge trusts
        self.held = None              # the same over the longer run: a face at rest is judged on it
        self.latest = None            # the last readings as they came
        self.last = None              # when they arrived
        self.filter_length = int(filter_length)
        self._recent = collections.deque(maxlen=max(self.filter_length, int(hold_filter_length)))
        self.gaps = 0                 # times the feedback went stale
        self.malformed = 0            # messages that were not valid feedback, since the last good one
        self.last_malformed = ""
        self._arrivals = RateMeter(window)
        self._stale = True

    def on_values(self, values, now):
        """Readings in command units arrived at `now`."""
        if self.last is not None and now - self.last > self.timeout:
            self._recent.clear()      # readings from before a lapse say nothing of the face now
        self.latest = [int(v) for v in values]
        self._recent.append(self.latest)
        readings = list(self._recent)
        self.measured = median_pose(readings[-self.filter_length:])
        # the longer median once it is full since the last lapse, else the short one
        self.held = median_pose(readings) if len(readings) == self._recent.maxlen else self.measured
        self.last = now
        self.malformed = 0
        self._arrivals.add(now)
        self._stale = False

    def on_malformed(self, reason):
        """A message that was not valid feedback; the last good readings stand."""
        self.malformed += 1
        self.last_malformed = str(reason)

    @property
    def filled(self):
        """The filter holds its full count of readings since the last lapse."""
        return len(self._recent) >= self.filter_length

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
