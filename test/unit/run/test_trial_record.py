"""The trial record's one module: building, judging, reading and writing a trial."""
import json
import os

import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run import results as run_results
from borfeo_ros.run import trial_log
from borfeo_ros.run.ports import Arrival
from borfeo_ros.run.trial_record import (
    FIELDS,
    TrialFileError,
    append_trial,
    is_ok,
    new_trial,
    prototype_trial,
    read_trials_file,
)

SCORES = [0.1, 0.0, 0.0, 0.0, 0.8, 0.1, 0.0]


def ok_trial(index=0, objective=0.8, **kw):
    return new_trial(index, "model", "sadness", [1, 2], [10, 20], SCORES, objective,
                     arrival=Arrival(stamp=1.0, measured=[10, 20], seconds=0.51234, max_error=1.0), **kw)


def test_a_trial_with_an_objective_is_ok_and_documented_field_by_field():
    t = ok_trial(seed="prototype", backend="sim")
    assert t["status"] == "ok" and t["face_found"] and t["failure"] is None and t["failure_cause"] is None
    assert t["arrival"] == {"feedback": True, "seconds": 0.512, "max_error": 1.0}
    assert list(t["scores"]) == list(EMOTIONS) and t["scores"]["sadness"] == 0.8
    assert is_ok(t) and set(t) <= set(FIELDS)


def test_a_trial_without_an_objective_is_failed_with_its_cause():
    t = new_trial(3, "initial", "anger", [0], [5], SCORES, None, failure="robot: lost", failure_cause="robot")
    assert t["status"] == "failed" and not t["face_found"] and t["failure_cause"] == "robot"
    assert t["arrival"] is None and "seed" not in t and not is_ok(t)
    with pytest.raises(ValueError, match="failure_cause"):
        new_trial(3, "initial", "anger", [0], [5], SCORES, None, failure="x", failure_cause="weather")
    with pytest.raises(ValueError, match="7 scores"):
        new_trial(3, "initial", "anger", [0], [5], SCORES[:3], 0.5)


def test_is_ok_reads_older_records_and_refuses_nan():
    assert is_ok({"objective": 0.2}) and not is_ok({"objective": float("nan")})
    assert not is_ok({"objective": 0.2, "face_found": False}) and not is_ok({"objective": None})


def test_one_prototype_trial_for_the_run_end_and_the_report():
    failed_proto = dict(new_trial(0, "seed", "fear", [0], [5], SCORES, None, failure="no face",
                                  failure_cause="setup"), seed="prototype")
    trials = [failed_proto, ok_trial(1, 0.9)]
    assert prototype_trial(trials) is failed_proto            # the report shows it, failed or not
    assert "prototype" not in run_results.best_record(trials, "fear")   # best.yaml only keeps an ok one
    trials[0] = ok_trial(0, 0.4, seed="prototype_fear")
    trials[0]["phase"] = "seed"
    assert run_results.best_record(trials, "fear")["prototype"] == {"index": 0, "objective": 0.4}


def test_read_and_write_round_trip_and_name_the_bad_line(tmp_path):
    path = str(tmp_path / "trials.jsonl")
    with pytest.raises(TrialFileError, match="no such file"):
        read_trials_file(path)
    assert trial_log.read_trials(str(tmp_path)) == ([], None)      # a run not started yet
    for i in range(3):
        append_trial(path, ok_trial(i))
    trials, problem = read_trials_file(path, line_numbers=True)
    assert problem is None and [t["_line"] for t in trials] == [1, 2, 3]
    assert trials[1] == dict(json.loads(json.dumps(ok_trial(1))), _line=2)
    with open(path, "a") as f:
        f.write('{"index": 3, "sta')
    trials, problem = read_trials_file(path)
    assert len(trials) == 3 and "line 4 is half-written" in problem
    with open(path, "a") as f:
        f.write('\n' + json.dumps({"index": 5}) + "\n")
    with pytest.raises(TrialFileError, match="trials.jsonl: line 4: invalid JSON"):
        read_trials_file(path)
    with open(path, "w") as f:
        f.write('{"index": 0}\n[1, 2]\n')
    with pytest.raises(TrialFileError, match="line 2: expected a JSON object"):
        read_trials_file(path)
    with open(path, "w") as f:
        f.write('{"phase": "seed"}\n')
    with pytest.raises(TrialFileError, match="line 1: key 'index' missing"):
        read_trials_file(path)
    assert os.path.isfile(path)
