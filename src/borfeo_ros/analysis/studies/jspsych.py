"""The same study for a lab that runs its own tool: a jsPsych 7 timeline, and its data back as ratings.

:func:`write_jspsych` writes, beside a copy of the stimuli,

* ``timeline.js`` -- ``const BORFEO_STUDY = {...}`` (the questions, the scale
  labels and every participant's order from ``orders.csv``) and
  ``borfeoTimeline(participant)``, which builds the participant's trials:
  one ``jsPsychSurveyLikert`` trial per face with the seven questions (1..7,
  required), each trial's data tagged with participant and stimulus;
* ``index.html`` -- a page that loads jsPsych and the survey-likert plugin
  from ``jspsych/`` (the lab's own copy: ``npm install jspsych@7
  @jspsych/plugin-survey-likert``, the ``dist`` files), asks for the
  participant code in the URL (``?participant=P01``) and saves the data as
  JSON when done.

:func:`ratings_from_jspsych` turns jsPsych's data (``jsPsych.data.get().json()``)
back into the long ratings CSV that ``analyze_ratings`` reads.  jsPsych's
survey-likert stores the 0-based index of the chosen label; the rating is
that index + 1.  No ROS here.
"""

import json
import os
import shutil

import pandas as pd

from borfeo_ros.analysis.studies.ratings_io import RATING_MAX, RATING_MIN, RatingsFileError, load_manifest
from borfeo_ros.analysis.studies.study_design import QUESTION_ADJECTIVES, SCALE_MAX_LABEL, SCALE_MIN_LABEL
from borfeo_ros.emotions import EMOTIONS

TRIAL_TAG = "borfeo_face"

_TIMELINE_JS = """// A borfeo rating study as a jsPsych 7 timeline (written by rating_study --jspsych).
// borfeoTimeline("P01") -> the trials of participant P01, in their order.
const BORFEO_STUDY = %s;

function borfeoTimeline(participant) {
  const order = BORFEO_STUDY.orders[participant];
  if (!order) { throw new Error("unknown participant " + participant); }
  return order.map(function (stimulus, i) {
    return {
      type: jsPsychSurveyLikert,
      preamble: '<img src="' + BORFEO_STUDY.images[stimulus] + '" style="max-height:45vh">' +
                '<p>Face ' + (i + 1) + ' of ' + order.length + '</p>',
      questions: BORFEO_STUDY.questions.map(function (q) {
        return { prompt: q.prompt, name: q.name, labels: BORFEO_STUDY.labels, required: true };
      }),
      data: { tag: "%s", participant: participant, stimulus: stimulus }
    };
  });
}
"""

_INDEX_HTML = """<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Rating study</title>
<script src="jspsych/jspsych.js"></script>
<script src="jspsych/plugin-survey-likert.js"></script>
<link rel="stylesheet" href="jspsych/jspsych.css">
<script src="timeline.js"></script></head>
<body><script>
const participant = new URLSearchParams(window.location.search).get("participant");
const jsPsych = initJsPsych({ on_finish: function () {
  jsPsych.data.get().localSave("json", "borfeo_" + participant + ".json");
} });
jsPsych.run(borfeoTimeline(participant));
</script></body></html>
"""


def study_definition(export_dir, image_prefix="stimuli/"):
    """The questions, labels and orders of an export folder, as ``timeline.js`` embeds them."""
    manifest = load_manifest(os.path.join(export_dir, "manifest.csv"))
    orders = pd.read_csv(os.path.join(export_dir, "orders.csv"), dtype={"participant": str, "stimulus": str})
    images = {r.stimulus: image_prefix + os.path.basename(r.image) for r in manifest.itertuples()}
    by_p = {p: g.sort_values("position")["stimulus"].tolist() for p, g in orders.groupby("participant")}
    labels = [str(v) for v in range(RATING_MIN, RATING_MAX + 1)]
    labels[0] = "%d = %s" % (RATING_MIN, SCALE_MIN_LABEL)
    labels[-1] = "%d = %s" % (RATING_MAX, SCALE_MAX_LABEL)
    questions = [dict(name=e, prompt="How %s does this face look?" % QUESTION_ADJECTIVES[e]) for e in EMOTIONS]
    return dict(questions=questions, labels=labels, orders=by_p, images=images)


def write_jspsych(export_dir, out_dir):
    """Write timeline.js, index.html and stimuli/ for jsPsych into ``out_dir``; returns the written paths."""
    definition = study_definition(export_dir)
    os.makedirs(os.path.join(out_dir, "stimuli"), exist_ok=True)
    for _stim, rel in definition["images"].items():
        src = os.path.join(export_dir, "stimuli", os.path.basename(rel))
        shutil.copyfile(src, os.path.join(out_dir, rel))
    paths = [os.path.join(out_dir, "timeline.js"), os.path.join(out_dir, "index.html")]
    with open(paths[0], "w") as f:
        f.write(_TIMELINE_JS % (json.dumps(definition, indent=1), TRIAL_TAG))
    with open(paths[1], "w") as f:
        f.write(_INDEX_HTML)
    return paths


def ratings_from_jspsych(data, manifest):
    """The long ratings table (participant, stimulus, condition, target, rated, rating) from jsPsych's data.

    ``data``: the parsed JSON list of trials (or a path to the file).  Only
    trials tagged by :func:`write_jspsych` are read.  Raises
    :class:`RatingsFileError` for a trial without a valid answer.
    """
    src = "<jspsych data>"
    if isinstance(data, (str, os.PathLike)):
        src = os.fspath(data)
        with open(data) as f:
            data = json.load(f)
    if not isinstance(manifest, pd.DataFrame):
        manifest = load_manifest(manifest)
    key = {r.stimulus: r for r in manifest.itertuples()}
    rows = []
    for n, trial in enumerate(data):
        if not isinstance(trial, dict) or trial.get("tag") != TRIAL_TAG:
            continue
        stim = trial.get("stimulus")
        resp = trial.get("response")
        if isinstance(resp, str):
            resp = json.loads(resp)
        where = "%s: trial %d (stimulus %r)" % (src, n, stim)
        if stim not in key:
            raise RatingsFileError("%s: stimulus not in the manifest" % where, path=src)
        if not isinstance(resp, dict) or set(resp) != set(EMOTIONS):
            raise RatingsFileError("%s: expected a response for each of the seven emotions, got %r" % (where, resp),
                                   path=src)
        for e in EMOTIONS:
            v = resp[e]
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= RATING_MAX - RATING_MIN:
                raise RatingsFileError("%s: response %r for %s is not a label index 0..%d"
                                       % (where, v, e, RATING_MAX - RATING_MIN), path=src)
            r = key[stim]
            rows.append((str(trial.get("participant")), stim, r.condition, r.target, e, v + RATING_MIN))
    return pd.DataFrame(rows, columns=["participant", "stimulus", "condition", "target", "rated", "rating"])
