"""The study as a jsPsych timeline, and jsPsych's data back as the ratings analyze_ratings reads."""

import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from borfeo_ros.analysis.studies import jspsych as J
from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import stimuli as X
from borfeo_ros.emotions import EMOTIONS
from borfeo_web import study
from test_stimuli import make_prototypes, make_run


@pytest.fixture
def export(tmp_path):
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(["sadness", "fear"])]
    out = str(tmp_path / "export")
    X.export_stimuli(runs, out, prototypes=make_prototypes(tmp_path, ["sadness", "fear"]), k=1, n_participants=3)
    return out


def timeline_in_node(path, participant):
    """Run timeline.js in node with a stand-in for the plugin; the trials it builds."""
    script = ("global.jsPsychSurveyLikert = 'survey-likert';\n" + open(path).read() +
              "\nconsole.log(JSON.stringify(borfeoTimeline(%s)));" % json.dumps(participant))
    r = subprocess.run(["node", "-e", script], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_timeline_and_data_round_trip(export, tmp_path):
    out = str(tmp_path / "jspsych")
    assert study.main([export, "--jspsych", out]) == 0
    d = J.study_definition(export)
    orders = {p: list(v) for p, v in d["orders"].items()}
    assert sorted(orders) == ["P01", "P02", "P03"]
    assert d["labels"][0] == "1 = not at all" and len(d["labels"]) == 7
    for rel in d["images"].values():
        assert os.path.isfile(os.path.join(out, rel))
    if shutil.which("node"):
        trials = timeline_in_node(os.path.join(out, "timeline.js"), "P02")
        assert [t["data"]["stimulus"] for t in trials] == orders["P02"]
        assert [q["name"] for q in trials[0]["questions"]] == list(EMOTIONS)
        assert all(q["required"] for q in trials[0]["questions"]) and trials[0]["type"] == "survey-likert"
    # jsPsych's data as it saves it: the 0-based label index per question
    rng = np.random.default_rng(0)
    data = [{"trial_type": "instructions"}]
    for p in ("P01", "P02"):
        for s in orders[p]:
            data.append(dict(tag=J.TRIAL_TAG, participant=p, stimulus=s, trial_type="survey-likert",
                             response={e: int(rng.integers(0, 7)) for e in EMOTIONS}))
    path = str(tmp_path / "data.json")
    json.dump(data, open(path, "w"))
    assert study.main([export, "--from-jspsych", path]) == 0
    ratings = os.path.join(export, "responses", "ratings.csv")
    df = R.load_ratings(ratings, manifest=os.path.join(export, "manifest.csv"))
    first = data[1]
    got = df[(df["participant"] == "P01") & (df["stimulus"] == first["stimulus"])].set_index("rated")["rating"]
    assert [got[e] for e in EMOTIONS] == [first["response"][e] + 1 for e in EMOTIONS]
    assert study.main([export, "--from-jspsych", path]) == 2          # never overwrites ratings.csv
    data[1]["response"]["anger"] = 7
    json.dump(data, open(path, "w"))
    with pytest.raises(R.RatingsFileError, match="label index 0..6"):
        J.ratings_from_jspsych(path, os.path.join(export, "manifest.csv"))
