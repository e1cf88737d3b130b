"""The bridge's core driving a simulated pneumatic face, in virtual time.

`PlantLoop` steps a `BridgeCore` and a `PneumaticPlant` together on a simulated
clock: the steps the bridge sends reach the plant, the plant's readings reach the
bridge at sim_nikola's feedback rate. The controller's faults are flags, as
sim_nikola injects them: silent, frozen, an echo of the commands, spikes on an axis.
No ROS here: the unit tests and benchmarks/bridge_hold.py run the safety gate on it.
"""

from .commission_port import FEEDBACK_RATE


class PlantLoop:
    """A BridgeCore in front of a PneumaticPlant; `run` advances both."""

    def __init__(self, core, plant, feedback_rate=FEEDBACK_RATE):
        self.core = core
        self.plant = plant
        self.read_period = 1.0 / float(feedback_rate)
        self.now, self.next_reading = 0.0, 0.0
        self.sent = []             # (time, pose sent, the face's pose then)
        self.silent = False        # the controller neither reads commands nor sends readings
        self.frozen = False        # silent, and the face stands still
        self.echo = False          # the readings are the last command, the face does not move
        self.glitches = []         # (axis id, raw value) for the next readings, one each
        self.face = []             # (time, pose) every step of the clock

    def reading(self):
        """The controller's next readings (raw units)."""
        raw = list(self.plant.target) if self.echo else self.plant.readings()
        if self.glitches:
            axis, value = self.glitches.pop(0)
            raw[axis - 1] = value
        return raw

    def run(self, seconds, dt=0.005):
        """Advance `seconds` in steps of `dt`; the bridge's status at the end."""
        end = self.now + seconds
        while self.now < end - 1e-9:
            self.now += dt
            if self.echo or self.frozen:
                self.plant.hold(self.now)
            else:
                self.plant.step(self.now)
            self.face.append((self.now, self.plant.pose()))
            pose = self.core.tick(self.now)
            if pose is not None:
                self.sent.append((self.now, pose, self.plant.pose()))
                if not (self.silent or self.frozen):   # a silent controller hears nothing either
                    self.plant.set_target(pose, self.now)
            if self.now >= self.next_reading - 1e-9:
                self.next_reading += self.read_period
                if not (self.silent or self.frozen):
                    self.core.on_feedback(self.reading(), self.now)
            self.core.status(self.now)
        return self.core.status(self.now)

    def move(self, pose, duration=0.0, lease="", source="test"):
        """Request a move now; a refusal raises ValueError with the bridge's message."""
        r = self.core.request(pose, duration, self.now, source, lease)
        if not r.ok:
            raise ValueError(r.message)
        return r
