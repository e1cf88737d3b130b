"""The end of a run: the best expression, a dissimilar top set, a summary.

The top set follows the paper's human study, which used the five best
expressions that are not near-copies of one another: greedily, by
objective, keeping a trial only if its 35 actuator values are at least
`min_distance` (Euclidean, actuator units) from every one kept before.
"""

import collections

from .analysis.stimuli import select_dissimilar
from .emotions import EMOTIONS

DEFAULT_TOP_K = 5
DEFAULT_MIN_DISTANCE = 60.0


def prototype_trial(trials):
    for t in trials:
        if t.get("phase") == "seed" and t.get("seed") == "prototype" and t.get("status") == "ok":
            return t
    return None


def best_record(trials, emotion, top_k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE):
    """best.yaml's content, or None when no trial succeeded."""
    top = select_dissimilar(trials, top_k, min_distance)
    if not top:
        return None
    best = top[0]
    record = {
        "emotion": emotion, "index": best["index"], "values": best["values"],
        "objective": best["objective"], "scores": best["scores"], "image": best.get("image"),
        "top_k": [{"index": t["index"], "values": t["values"], "objective": t["objective"],
                   "image": t.get("image")} for t in top],
        "min_distance": float(min_distance),
    }
    proto = prototype_trial(trials)
    if proto is not None:
        record["prototype"] = {"index": proto["index"], "objective": proto["objective"]}
    return record


def save_to_library(library, record, run_dir, scorer):
    """`borfeo_<emotion>` is the best; `borfeo_<emotion>_2..k` the rest of the top set."""
    emotion = record["emotion"]
    names = []
    for rank, t in enumerate(record["top_k"], 1):
        name = "borfeo_%s" % emotion if rank == 1 else "borfeo_%s_%d" % (emotion, rank)
        library.save(name, t["values"], objective=float(t["objective"]), run_dir=run_dir,
                     trial=int(t["index"]), scorer=scorer)
        names.append(name)
    return names


def summary_text(trials, record, emotion, elapsed, scorer, feedback=True):
    ok = [t for t in trials if t.get("status") == "ok"]
    causes = collections.Counter(t.get("failure_cause") or "?" for t in trials if t.get("status") != "ok")
    lines = ["# Run summary: %s" % emotion, "",
             "- trials: %d (%d failed%s)" % (len(trials), len(trials) - len(ok), "".join(
                 ", %d %s" % (n, cause) for cause, n in sorted(causes.items()))),
             "- arrival: " + ("measured (controller feedback): every ok trial was scored at its pose" if feedback
                              else "OPEN LOOP: the robot file says its controller reports no positions; "
                                   "poses were sent, not verified"),
             "- scorer: %s" % scorer,
             "- time: %.1f s (%.2f s per trial)" % (elapsed, elapsed / max(1, len(trials)))]
    if record is None:
        lines.append("- no trial succeeded: nothing to save")
        return "\n".join(lines) + "\n"
    lines.append("- best: %.3f at trial %d" % (record["objective"], record["index"]))
    if "prototype" in record:
        lines.append("- prototype (same scorer): %.3f at trial %d"
                     % (record["prototype"]["objective"], record["prototype"]["index"]))
    lines += ["", "| emotion | best's score |", "|---|---|"]
    lines += ["| %s | %.3f |" % (e, record["scores"][e]) for e in EMOTIONS]
    lines += ["", "Top %d dissimilar (min distance %.0f): %s" % (
        len(record["top_k"]), record["min_distance"],
        ", ".join("trial %d (%.3f)" % (t["index"], t["objective"]) for t in record["top_k"]))]
    return "\n".join(lines) + "\n"
