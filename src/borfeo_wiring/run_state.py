"""How the optimizer's run stands, for every client: the latched borfeo/run_state topic
(borfeo/RunState) and the borfeo/cancel_run service (std_srvs/Trigger).

optimizer_node keeps one RunStatus. It says when a run starts, runs, is asked to
stop, writes its report and how it ended, with the result best.yaml holds, so a
console shows the end of a run as a state of its own. cancel_run stops the run
in progress however it was started (an actionlib goal, or the node's own
~emotion, which has no goal to cancel); the run ends as cancelled, with its
report.
"""

import copy
import threading

import rospy
from std_srvs.srv import Trigger, TriggerResponse

from borfeo.msg import RunState

TOPIC = "borfeo/run_state"
CANCEL = "borfeo/cancel_run"
ACTIVE = ("starting", "running", "cancelling", "writing_report")
ENDED = ("done", "cancelled", "failed")
# An outcome of a run (run.runner.EXIT), as the state that ends it.
OUTCOME_STATE = {"done": "done", "cancelled": "cancelled", "failed": "failed", "refused": "failed"}


class RunStatus:
    def __init__(self):
        self._lock = threading.Lock()
        self._msg = RunState(state="idle", best_index=-1)
        self._cancel = None          # the threading.Event that stops the run in progress
        self.pub = rospy.Publisher(TOPIC, RunState, queue_size=10, latch=True)
        self._publish()
        self.service = rospy.Service(CANCEL, Trigger, self._on_cancel)

    def begin(self, emotion, n_trials, source):
        """A run starts its checks; returns the Event that cancel_run sets."""
        with self._lock:
            self._cancel = threading.Event()
            self._msg = RunState(state="starting", source=source, emotion=emotion or "", n_trials=int(n_trials),
                                 best_index=-1)
            cancel = self._cancel
        self._publish()
        return cancel

    def running(self, run_dir, trials_done=0):
        self.update("running", run_dir=run_dir, trials_done=trials_done)

    @property
    def run_dir(self):
        """The directory of the run in progress ('' before the runner has opened it)."""
        with self._lock:
            return self._msg.run_dir

    def writing_report(self, trials_done, record):
        self.update("writing_report", trials_done=trials_done, **best_fields(record))

    def ended(self, outcome, message, report="", record=None):
        """How the run ended (an optimizer outcome: done, cancelled, failed, refused)."""
        fields = best_fields(record) if record is not None else {}
        self.update(OUTCOME_STATE[outcome], message=message, report=report or "", **fields)
        with self._lock:
            self._cancel = None

    def cancelling(self, how):
        """The run was asked to stop (cancel_run, or an actionlib cancel): it stops at the current
        trial's next step (a trial cut short is not written) and goes on to its report."""
        with self._lock:
            going = self._msg.state in ("starting", "running")
        if going:
            self.update("cancelling", message="cancel asked %s; the run stops within its current trial" % how)

    def update(self, state, **fields):
        with self._lock:
            self._msg.state = state
            for name, value in fields.items():
                setattr(self._msg, name, value)
        self._publish()

    def _publish(self):
        with self._lock:
            self._msg.header.stamp = rospy.Time.now()
            # A copy: rospy keeps the latched message object for late subscribers.
            self.pub.publish(copy.deepcopy(self._msg))

    def _on_cancel(self, _req):
        with self._lock:
            cancel, state = self._cancel, self._msg.state
        if cancel is None or state not in ACTIVE:
            return TriggerResponse(success=False, message="no run is going on")
        if state in ("cancelling", "writing_report"):
            return TriggerResponse(success=False, message="the run is ending already (%s)" % state.replace("_", " "))
        cancel.set()
        self.cancelling("through %s" % rospy.resolve_name(CANCEL))
        return TriggerResponse(success=True, message="cancel sent; the run stops within its current trial, "
                                                     "then writes its report")


def best_fields(record):
    """A best.yaml record (results.best_record) as RunState's best_* fields."""
    if record is None:
        return {"best_index": -1, "best_objective": float("nan"), "best_rule": ""}
    return {"best_index": int(record["index"]), "best_objective": float(record["objective"]),
            "best_rule": (record.get("rule") or {}).get("rule", "")}
