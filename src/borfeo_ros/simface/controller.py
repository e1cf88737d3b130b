"""A stand-in for Nikola's own controller: strict command parsing, lagged
pneumatic-like actuators with noisy potentiometers, and fault injection for
tests. The simulated face renders `SimulatedController.positions()`.
"""

import random

import numpy as np

from ..robot import nikola_protocol as proto


class SimulatedActuators:
    """Each axis follows its target as a first-order lag (time constant tau)."""

    def __init__(self, start, tau=0.08, noise=0.0, seed=0):
        self.position = np.asarray(start, dtype=float)
        self.target = self.position.copy()
        self.tau = float(tau)
        self.noise = float(noise)
        self._rng = np.random.default_rng(seed)

    def set_target(self, values):
        self.target = np.asarray(values, dtype=float)

    def step(self, dt):
        if self.tau <= 0:
            self.position = self.target.copy()
        else:
            alpha = 1.0 - np.exp(-max(dt, 0.0) / self.tau)
            self.position += alpha * (self.target - self.position)

    def pose(self):
        """The current pose as integers (what the face shows)."""
        return [int(v) for v in np.clip(np.rint(self.position), 0, 255)]

    def measured(self):
        """Potentiometer readings: the pose plus sensor noise."""
        p = self.position + (self._rng.normal(0.0, self.noise, self.position.shape) if self.noise > 0 else 0.0)
        return [int(v) for v in np.clip(np.rint(p), 0, 255)]


class SimulatedController:
    """Receives rc/command strings; decides what reaches the actuators.

    Faults (for tests): drop a fraction of commands, add latency, freeze
    (stop answering and moving), ask to exit after N commands, and send
    malformed feedback (`feedback_fault`: "garbage" (not JSON) or "short"
    (too few values)) while still moving.
    """

    FEEDBACK_FAULTS = ("", "garbage", "short")

    def __init__(self, n_axes, start, tau=0.08, noise=0.0, seed=0,
                 drop_fraction=0.0, latency=0.0, freeze_after=-1, exit_after=-1):
        self.n_axes = n_axes
        self.actuators = SimulatedActuators(start, tau, noise, seed)
        self.drop_fraction = float(drop_fraction)
        self.latency = float(latency)
        self.freeze_after = int(freeze_after)
        self.exit_after = int(exit_after)
        self.frozen = False
        self.feedback_fault = ""
        self._garbage_count = 0
        self.received = 0        # valid commands accepted
        self.refused = 0         # malformed commands
        self.dropped = 0
        self.last_values = None
        self._rng = random.Random(seed)
        self._pending = []       # (apply_at, values)

    def handle(self, text, now):
        """Process one rc/command payload: (values or None, error text or None)."""
        if self.frozen:
            return None, None
        try:
            values = proto.parse_command(text, self.n_axes)
        except proto.ProtocolError as e:
            self.refused += 1
            return None, str(e)
        if self.drop_fraction > 0 and self._rng.random() < self.drop_fraction:
            self.dropped += 1
            return None, None
        self.received += 1
        self.last_values = values
        self._pending.append((now + self.latency, values))
        if 0 <= self.freeze_after <= self.received:
            self.frozen = True
        return values, None

    @property
    def should_exit(self):
        return 0 <= self.exit_after <= self.received

    def step(self, now, dt):
        if self.frozen:
            return
        while self._pending and self._pending[0][0] <= now:
            self.actuators.set_target(self._pending.pop(0)[1])
        self.actuators.step(dt)

    def positions(self):
        return self.actuators.pose()

    def feedback(self):
        """The rc/return payload to publish, or None when frozen."""
        if self.frozen:
            return None
        if self.feedback_fault == "garbage":
            self._garbage_count += 1
            return '{"Message": "PotentioVals", "Vals": ' + "\x00" * (self._garbage_count % 7)
        if self.feedback_fault == "short":
            return proto.encode_potentio_vals(self.actuators.measured()[:-1])
        return proto.encode_potentio_vals(self.actuators.measured())
