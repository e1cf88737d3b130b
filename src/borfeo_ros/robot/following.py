"""Where the face should read now, and whether it does: a lag model of the
actuators, driven by the steps the bridge sent.

Each axis is a first-order lag with a dead time (the commissioned plant, or a
loose default without commissioning). Its prediction is compared with the
filtered readings: a face that does not follow (a controller that restarted at
neutral, a stuck sensor, a weak or dead axis) and readings that follow the
commands with no lag at all (an echo of the commands, a replay) are beyond the
band the model allows. The band is wide where the model is unsure: a margin
(tolerance, deadband, hysteresis, noise) plus a share of the lag the model
predicts, so a model within 20% of the plant never trips on a normal move.
"""

import collections
import math
from dataclasses import dataclass
from typing import List


@dataclass(frozen=True)
class AxisLag:
    """One axis's lag model: time constant, dead time, and the margin always allowed."""
    tau: float           # s, first-order time constant
    dead_time: float     # s, before a step starts to act
    margin: float        # units: always allowed (tolerance, deadband, hysteresis, noise)


# Without commissioning: a slow pneumatic axis, and a band as wide as the whole
# predicted lag (the model is a guess; only gross departures are caught), plus half the
# command's distance from neutral, so that a weak axis (one commissioning is there to
# find) reaching half its travel is no fault; a restart to neutral, a stuck sensor are.
UNCOMMISSIONED_TAU, UNCOMMISSIONED_DEAD_TIME = 0.25, 0.05
COMMISSIONED_SHARE, UNCOMMISSIONED_SHARE = 0.35, 1.0
UNCOMMISSIONED_WEAK_SHARE = 0.5


class LagPredictor:
    """The predicted pose of every axis from the steps sent, on an injected clock."""

    def __init__(self, lags, start, now):
        self.lags = list(lags)
        self.state = [float(v) for v in start]
        self.drive = [float(v) for v in start]      # the command in effect (after dead time)
        self.sent = [float(v) for v in start]       # the last command sent
        self.time = float(now)
        self._queue = [collections.deque() for _ in self.lags]   # (effective at, value) per axis

    def reset(self, pose, now):
        """The face is measured at `pose` and taken to rest there (start, a cleared fault)."""
        self.state = [float(v) for v in pose]
        self.drive = list(self.state)
        self.sent = list(self.state)
        self.time = float(now)
        for q in self._queue:
            q.clear()

    def command(self, pose, now):
        """A step sent at `now`: each axis starts to follow it after its dead time."""
        self.predict(now)
        for i, (lag, v) in enumerate(zip(self.lags, pose)):
            self._queue[i].append((now + lag.dead_time, float(v)))
            self.sent[i] = float(v)

    def _decay(self, i, dt):
        """Axis i's state after dt s towards its drive (exact for a first-order lag)."""
        if dt > 0:
            tau = self.lags[i].tau
            alpha = 1.0 if tau <= 0 else 1.0 - math.exp(-dt / tau)
            self.state[i] += alpha * (self.drive[i] - self.state[i])

    def predict(self, now):
        """The predicted pose at `now` (floats); time only moves forward."""
        if now <= self.time:
            return list(self.state)
        for i, q in enumerate(self._queue):
            t = self.time
            while q and q[0][0] <= now:
                at, value = q.popleft()
                self._decay(i, at - t)
                t = max(t, at)
                self.drive[i] = value
            self._decay(i, now - t)
        self.time = float(now)
        return list(self.state)


@dataclass
class FollowingResult:
    """One comparison of the readings with the lag model."""
    error: float            # largest |measured - predicted|
    over: List[int]         # axis ids beyond their band
    predicted: List[float]
    share: float = 0.0      # largest |measured - predicted| / its band (over 1: beyond it)


class FollowingCheck:
    """Compares readings with the lag model; `persist` readings in a row beyond
    the band make a fault (one outlier never does; the filter rejects it too).

    The filtered readings are the median of the last `filter_length` ones, which
    on a moving face is the middle one: they are compared with the median of the
    predictions at those readings' times, not with the prediction now."""

    def __init__(self, axis_ids, lags, start, now, share, persist=3, filter_length=3, neutral=None,
                 weak_share=0.0):
        self.axis_ids = list(axis_ids)
        self.model = LagPredictor(lags, start, now)
        self.share = float(share)
        self.neutral = [float(v) for v in (start if neutral is None else neutral)]
        self.weak_share = float(weak_share)
        self.persist = int(persist)
        self.strikes = 0
        self._predictions = collections.deque(maxlen=int(filter_length))
        self.last = FollowingResult(0.0, [], list(self.model.state))

    def reset(self, pose, now):
        """The face is at rest at `pose` (located, or a cleared fault): no strikes, no history."""
        self.model.reset(pose, now)
        self.strikes = 0
        self._predictions.clear()
        self.last = FollowingResult(0.0, [], list(self.model.state))

    def forgive(self):
        """The operator cleared the fault: the strikes so far no longer count (the model goes on)."""
        self.strikes = 0

    def sent(self, pose, now):
        """A step went to the controller: the model follows it."""
        self.model.command(pose, now)

    def band(self, i, predicted):
        """How far axis i's reading may be from `predicted` (units): the margin plus shares of the lag and travel."""
        sent = self.model.sent[i]
        return (self.model.lags[i].margin + self.share * abs(sent - predicted)
                + self.weak_share * abs(sent - self.neutral[i]))

    def check(self, measured, now):
        """Compare the filtered readings with the model; counts strikes."""
        self._predictions.append(self.model.predict(now))
        predicted = [sorted(column)[(len(column) - 1) // 2] for column in zip(*self._predictions)]
        errors = [abs(m - p) for m, p in zip(measured, predicted)]
        bands = [self.band(i, p) for i, p in enumerate(predicted)]
        over = [a for a, e, b in zip(self.axis_ids, errors, bands) if e > b]
        self.strikes = self.strikes + 1 if over else 0
        share = max((e / b if b > 0 else (0.0 if e == 0 else float("inf"))) for e, b in zip(errors, bands)) \
            if errors else 0.0
        self.last = FollowingResult(max(errors) if errors else 0.0, over, predicted, share)
        return self.last

    def consistent(self, measured, now):
        """True when this reading (a raw one, of now) is within the band (no strike counted)."""
        predicted = self.model.predict(now)
        return all(abs(m - p) <= self.band(i, p) for i, (m, p) in enumerate(zip(measured, predicted)))

    @property
    def failed(self):
        """Enough readings in a row were beyond the band: the face does not follow."""
        return self.strikes >= self.persist

    def describe(self, measured, neutral, most=4):
        """Why the face is beyond the band: 'x14 reads 27, the plant predicts 200 (...)'."""
        r = self.last
        parts = []
        for a in r.over[:most]:
            i = self.axis_ids.index(a)
            parts.append("x%d reads %d, the plant predicts %.0f (sent %.0f)" % (
                a, measured[i], r.predicted[i], self.model.sent[i]))
        return "the face does not follow the commands: %s (%s)" % (
            ", ".join(parts), self._likely_cause(measured, neutral))

    def _likely_cause(self, measured, neutral):
        idx = [self.axis_ids.index(a) for a in self.last.over]
        sent, predicted = self.model.sent, self.last.predicted
        if all(abs(measured[i] - sent[i]) < abs(measured[i] - predicted[i]) for i in idx):
            return "the readings track the commands with no lag: an echo of the commands or a replay, " \
                   "not the face's potentiometers?"
        if all(abs(measured[i] - neutral[i]) <= 3 for i in idx):
            return "the face is at neutral: did the controller restart?"
        return "a stuck or reversed sensor, a weak or dead actuator, or a controller that restarted?"
