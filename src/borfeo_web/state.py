"""What the console shows: one thread-safe picture of the run, fed from ROS callbacks.

The web node's subscribers (trials, actuator state, scores, camera, the
run's state, the rating request) write into a ConsoleState;
the pages read it through `snapshot()` (GET /api/state, and the first event
of every event stream) and `live()` plus `trials_since()` (the later events).
Every write calls `on_change(kind)`; the server coalesces those into events.
Nothing here knows about ROS or aiohttp, so it is tested on its own.
"""

from __future__ import annotations

import math
import re
import threading
import time
from typing import Callable, Dict, List, Optional

from borfeo_ros.emotions import EMOTIONS

# A run's states, as borfeo/run_state says them (borfeo_wiring.run_state).
ACTIVE = ("starting", "running", "cancelling", "writing_report")
ENDED = ("done", "cancelled", "failed")
RUN_STATES = ("idle",) + ACTIVE + ENDED
N_BEST = 3
# A list longer than this in a message (the library's 45 names) is cut to it and a count.
LIST_KEEP = 8
_LIST = re.compile(r"(?:[\w.@/-]+, ){%d,}[\w.@/-]+" % LIST_KEEP)


def _finite(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def shorten_lists(message: str, keep: int = LIST_KEEP) -> str:
    """`message` with every comma-separated list of more than `keep` names cut to its first
    `keep` and how many more ("a, b, ... and 37 more")."""
    def cut(match):
        names = match.group(0).split(", ")
        if len(names) <= keep:
            return match.group(0)
        return "%s ... and %d more" % (", ".join(names[:keep]), len(names) - keep)
    return _LIST.sub(cut, message or "")


class ConsoleState:
    def __init__(self, clock: Callable[[], float] = time.time,
                 on_change: Callable[[str], None] = lambda kind: None):
        self._clock = clock
        self.on_change = on_change
        self._lock = threading.Lock()
        self._run = {"status": "idle", "emotion": None, "n_trials": None, "started": None,
                     "ended": None, "message": "", "run_dir": None, "source": None, "best": None,
                     "report": None}
        self._trials: List[dict] = []
        self._arrivals: List[float] = []
        self._actuator: Optional[dict] = None
        self._scores: Optional[dict] = None
        self._ratings: dict = {"awaiting": False, "trial": None}
        self._error: Optional[dict] = None
        self._robot_error = ""    # the bridge's last_error as last seen: a new one is an event
        self._rating_deadline: Optional[float] = None
        self._links: dict = {}
        self._camera = {"seq": 0, "stamp": None, "jpeg": None, "rate_hz": None}
        self._camera_times: List[float] = []
        self._generation = 0    # +1 per run: a page that saw another run reloads the trial list

    # -- writes (from ROS threads) -------------------------------------------------------------
    def _changed(self, kind):
        self.on_change(kind)

    def run_started(self, emotion: str, n_trials: Optional[int], source: str) -> None:
        """A new run begins (its first trials are under way)."""
        with self._lock:
            self._start(emotion, n_trials, source, "running")
        self._changed("run")

    def _start(self, emotion, n_trials, source, status):
        self._run = {"status": status, "emotion": emotion, "n_trials": n_trials,
                     "started": self._clock(), "ended": None, "message": "", "run_dir": None,
                     "source": source, "best": None, "report": None}
        self._trials, self._arrivals = [], []
        self._error = None
        self._generation += 1

    def run_update(self, status: str, **fields) -> None:
        """The run's state (borfeo/run_state): `status` one of RUN_STATES, and what is known
        of emotion, n_trials, source, run_dir, message, best ({index, objective, rule}) and
        report (the index.html path). "starting", or an active state after an ended run, is
        a new run; a field given as None is left as it was."""
        if status not in RUN_STATES:
            raise ValueError("run status must be one of %s, got %r" % (", ".join(RUN_STATES), status))
        with self._lock:
            if status == "starting" or (status in ACTIVE and self._run["status"] not in ACTIVE):
                self._start(fields.get("emotion"), fields.get("n_trials"), fields.get("source"), status)
            self._run.update({k: v for k, v in fields.items() if v is not None}, status=status)
            if status in ENDED:
                self._run["ended"] = self._run["ended"] or self._clock()
                if status == "failed" and fields.get("message"):
                    self._set_error(fields["message"], "run")
        self._changed("run")

    def run_ended(self, status: str, message: str = "", run_dir: Optional[str] = None) -> None:
        self.run_update(status, message=message, run_dir=run_dir)

    def _set_error(self, message, source, trial=None):
        """The last error, with when it happened (time, and the trial under way)."""
        if trial is None and self._run["status"] in ACTIVE:
            trial = len(self._trials)
        self._error = {"message": shorten_lists(message), "source": source, "time": self._clock(), "trial": trial}

    def set_n_trials(self, n_trials: Optional[int]) -> None:
        with self._lock:
            self._run["n_trials"] = n_trials
        self._changed("run")

    def set_run_dir(self, run_dir: str) -> None:
        with self._lock:
            self._run["run_dir"] = run_dir
        self._changed("run")

    def add_trial(self, trial: dict) -> None:
        """A finished trial: index, phase, objective, best_objective, best_index, scores, values."""
        t = dict(trial)
        t["objective"] = _finite(t.get("objective"))
        t["best_objective"] = _finite(t.get("best_objective"))
        with self._lock:
            if self._run["status"] not in ACTIVE:
                # A trial of a run this console did not see start (started before it).
                self._start(t.get("emotion"), None, "observed", "running")
            known = {x["index"]: n for n, x in enumerate(self._trials)}
            if t["index"] in known:
                self._trials[known[t["index"]]].update(t)
            else:
                self._trials.append(t)
                self._arrivals.append(self._clock())
            self._trial_outcome(t)
        self._changed("trial")

    def _trial_outcome(self, t):
        """A failed trial is the last error; a later good one clears what came before it."""
        if t.get("status", "ok") != "ok":
            self._set_error(t.get("failure") or "failed", t.get("failure_cause") or "trial", t["index"])
        elif self._error is not None and self._error["source"] != "run":
            self._error = None

    def annotate_trial(self, index: int, **fields) -> None:
        """Add what the run directory knows (image, ratings, failure) to a trial."""
        with self._lock:
            for t in self._trials:
                if t["index"] == index:
                    t.update(fields)
                    break
            else:
                return
        self._changed("trial")

    def set_actuator(self, target, measured, moving: bool, last_error: str) -> None:
        with self._lock:
            self._actuator = {"target": list(target), "measured": list(measured), "moving": bool(moving),
                              "last_error": last_error}
            if last_error and last_error != self._robot_error:
                self._set_error(last_error, "robot")
            self._robot_error = last_error
        self._changed("actuator")

    def set_scores(self, scores: Dict[str, float], face_found: bool) -> None:
        with self._lock:
            self._scores = {"scores": {e: float(scores[e]) for e in EMOTIONS if e in scores},
                            "face_found": bool(face_found), "time": self._clock()}
        self._changed("scores")

    def set_ratings(self, snapshot: dict) -> None:
        with self._lock:
            if snapshot.get("awaiting") and self._run["status"] not in ACTIVE:
                # The first trial of a run this console did not see start awaits ratings.
                self._start(snapshot.get("emotion"), None, "observed", "running")
            self._ratings = dict(snapshot)
            timeout = snapshot.get("timeout_s") if snapshot.get("awaiting") else None
            self._rating_deadline = (None if not timeout else
                                     self._clock() + float(timeout) - float(snapshot.get("waiting_s") or 0.0))
        self._changed("ratings")

    def set_error(self, message: str, source: str) -> None:
        with self._lock:
            self._set_error(message, source)
        self._changed("error")

    def set_links(self, links: dict) -> None:
        """The URLs to show: `console`, `rate` (the rater's page, with the token if one is
        needed) and `reachable` (False: bound to loopback, a tablet cannot open them)."""
        with self._lock:
            self._links = dict(links)
        self._changed("links")

    def set_camera(self, jpeg: bytes, stamp: float) -> None:
        now = self._clock()
        with self._lock:
            self._camera_times = [t for t in self._camera_times if now - t < 5.0] + [now]
            span = self._camera_times[-1] - self._camera_times[0]
            rate = (len(self._camera_times) - 1) / span if span > 0 else None
            self._camera = {"seq": self._camera["seq"] + 1, "stamp": stamp, "jpeg": jpeg, "rate_hz": rate}
        self._changed("camera")

    # -- reads (from the server's loop) --------------------------------------------------------
    def camera(self):
        """(seq, jpeg bytes or None) of the newest frame."""
        with self._lock:
            return self._camera["seq"], self._camera["jpeg"]

    def trial(self, index: int) -> Optional[dict]:
        with self._lock:
            for t in self._trials:
                if t["index"] == index:
                    return dict(t)
        return None

    def run_dir(self) -> Optional[str]:
        with self._lock:
            return self._run["run_dir"]

    def report_path(self) -> Optional[str]:
        """The run's report (its index.html on disk), once written."""
        with self._lock:
            return self._run["report"]

    def trials_since(self, count: int) -> List[dict]:
        with self._lock:
            return [dict(t) for t in self._trials[count:]]

    def trial_count(self) -> int:
        with self._lock:
            return len(self._trials)

    def live(self) -> dict:
        """Everything but the trial list: small, sent whenever something changes."""
        with self._lock:
            return self._live()

    def snapshot(self) -> dict:
        with self._lock:
            state = self._live()
            state["trials"] = [dict(t) for t in self._trials]
        return state

    def _live(self):
        now = self._clock()
        run = dict(self._run)
        started, ended = run["started"], run["ended"]
        run["elapsed_s"] = None if started is None else round((ended or now) - started, 1)
        done = len(self._trials)
        run["trials_done"] = done
        run["eta_s"] = None
        run["report"] = "/report/" if run["report"] else None
        if run["status"] == "running" and run["n_trials"] and len(self._arrivals) >= 2:
            per_trial = (self._arrivals[-1] - self._arrivals[0]) / (len(self._arrivals) - 1)
            run["eta_s"] = round(max(0, run["n_trials"] - done) * per_trial, 1)
            run["seconds_per_trial"] = round(per_trial, 2)
        last = self._trials[-1] if self._trials else None
        current = None
        awaiting = bool(self._ratings.get("awaiting"))
        if run["status"] in ("running", "cancelling") and (awaiting or not run["n_trials"]
                                                           or done < run["n_trials"]):
            index = self._ratings["trial"] if awaiting else done
            current = {"index": index, "awaiting_ratings": awaiting,
                       "phase": "rating" if awaiting else "measuring"}
        ratings = dict(self._ratings)
        if awaiting:
            ratings["needed"] = max(0, int(ratings.get("min_raters") or 0) - len(ratings.get("raters") or []))
            ratings["remaining_s"] = (None if self._rating_deadline is None
                                      else round(max(0.0, self._rating_deadline - now), 1))
        ok = [t for t in self._trials if t.get("objective") is not None and t.get("status", "ok") == "ok"]
        best = sorted(ok, key=lambda t: -t["objective"])[:N_BEST]
        return {
            "server_time": now, "generation": self._generation, "run": run, "current_trial": current,
            "last_trial": dict(last) if last else None,
            "best": [{"index": t["index"], "objective": t["objective"], "phase": t.get("phase"),
                      "values": t.get("values"), "image": "/api/trials/%d/image" % t["index"]
                      if t.get("image") else None} for t in best],
            "actuator": self._actuator, "scores": self._scores, "ratings": ratings,
            "last_error": dict(self._error, age_s=round(now - self._error["time"], 1)) if self._error else None,
            "links": dict(self._links),
            "camera": {"seq": self._camera["seq"], "stamp": self._camera["stamp"],
                       "rate_hz": self._camera["rate_hz"]},
            "emotions": list(EMOTIONS),
        }
