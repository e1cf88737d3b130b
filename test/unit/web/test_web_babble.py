"""The console follows a babble run: run_state names it babble, its trials have no emotion,
and a console started mid-run reads its log as any run's."""

import os

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.trial_record import append_trial
from borfeo_web.rundir import TrialFeed
from borfeo_web.state import ConsoleState


def babble_trial(index, strongest, score):
    scores = {e: 0.01 for e in EMOTIONS}
    scores[strongest] = score
    return {"index": index, "emotion": "", "phase": "seed" if index < 6 else "initial", "objective": score,
            "status": "ok", "scores": scores, "values": [128] * 3, "image": "images/trial_%04d.png" % index}


def test_a_babble_run_on_the_console(tmp_path):
    d = str(tmp_path / "babble_20261220-100000")
    os.makedirs(os.path.join(d, "images"))
    state = ConsoleState()
    feed = TrialFeed(state)
    # a console started after the run's first trials: their lines are in the log
    for i, (e, s) in enumerate([("anger", 0.3), ("fear", 0.2)]):
        append_trial(os.path.join(d, "trials.jsonl"), babble_trial(i, e, s))
    state.run_update("running", emotion="babble", n_trials=8, source="launch", run_dir=d)
    feed.follow(d)
    rec = babble_trial(2, "sadness", 0.6)
    append_trial(os.path.join(d, "trials.jsonl"), rec)
    assert feed.trial(dict(rec, run_dir=d))
    snap = state.snapshot()
    assert snap["run"]["emotion"] == "babble" and snap["run"]["run_dir"] == d
    assert [t["index"] for t in snap["trials"]] == [0, 1, 2]
    assert [t["emotion"] for t in snap["trials"]] == ["", "", ""]
    assert snap["best"][0]["objective"] == 0.6         # the highest of the six scores so far
