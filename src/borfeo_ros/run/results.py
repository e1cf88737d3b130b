"""The end of a run: the best expression, a dissimilar top set, a summary.

The top set follows the paper's human study, which used the five best
expressions that are not near-copies of one another: greedily, by
objective, keeping a trial only if its 35 actuator values are at least
`min_distance` (Euclidean, actuator units) from every one kept before.
With a confirm phase (confirm.py) the best is the pose it kept, valued at
its re-filmed mean; best.yaml and the library say which rule chose it.
"""

import collections

import numpy as np

from ..emotions import EMOTIONS
from .confirm import RULE_CONFIRMED, RULE_OBSERVED, RULE_PREFERENCE, best_rule_record
from .trial_record import DEFAULT_MIN_DISTANCE, DEFAULT_TOP_K, is_ok, prototype_trial, select_dissimilar


def best_record(trials, emotion, top_k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE, chosen=None):
    """best.yaml's content, or None when no trial succeeded.

    ``chosen``: (trial, rule record) of the confirm phase (OptimizationRun.confirmed_best):
    that pose is the best, valued at its re-filmed mean; the rest of the top set
    are the best trials far enough from it and from one another. Without it the
    best is the best observed trial."""
    if chosen is None:
        top = select_dissimilar(trials, top_k, min_distance)
        rule = best_rule_record(RULE_OBSERVED)
    else:
        first, rule = chosen
        v = np.asarray(first["values"], dtype=float)
        rest = [t for t in select_dissimilar(trials, len(trials), min_distance)
                if np.linalg.norm(np.asarray(t["values"], dtype=float) - v) >= min_distance]
        top = [first] + rest[:max(0, top_k - 1)]
    if not top:
        return None
    best = top[0]
    # the confirm phase's re-filmed mean, or a preference model's value refitted to every answer
    objective = float(rule.get("refilmed_mean", rule.get("refitted_objective", best["objective"])))
    record = {
        "emotion": emotion, "index": best["index"], "values": best["values"],
        "objective": objective, "scores": best["scores"], "image": best.get("image"),
        "rule": rule, "observed_objective": best["objective"],
        "origin": origin(trials, best),
        "model_trials": sum(1 for t in trials if t.get("phase") == "model"),
        "top_k": [{"index": t["index"], "values": t["values"], "objective": objective if i == 0 else t["objective"],
                   "image": t.get("image"), "phase": origin(trials, t)["phase"]} for i, t in enumerate(top)],
        "min_distance": float(min_distance),
    }
    proto = prototype_trial(trials)
    if proto is not None and is_ok(proto):
        record["prototype"] = {"index": proto["index"], "objective": proto["objective"]}
    return record


def origin(trials, trial):
    """{index, phase[, seed]} of the trial that first tried `trial`'s pose: a confirm-phase
    re-film comes from the seed, initial or model trial it re-films."""
    first = trial
    if trial.get("phase") == "confirm":
        first = next((t for t in trials if t.get("phase") != "confirm" and list(t["params"]) == list(trial["params"])),
                     trial)
    found = {"index": first["index"], "phase": first.get("phase", "?")}
    if first.get("seed"):
        found["seed"] = first["seed"]
    return found


# The seed that re-films the earlier trials' best for this run's objective (runner.seeds_for): a pose
# the library does not hold for it, found by earlier searches and measured again on today's face.
PRIOR_BEST_SEED = "prior_best"


def earned_problem(record):
    """'' when the run earned its best a place in the library: the model guided the search,
    proposed the best's pose (or it is the earlier trials' best, seed prior_best), and the
    confirm phase re-filmed it; else why not."""
    if not record.get("model_trials"):
        return "the model proposed none of the run's trials (a random search)"
    if (record.get("rule") or {}).get("rule") == RULE_PREFERENCE:
        return ("a preference run's value is a utility of its own model of people's choices, comparable "
                "with no saved entry")
    if (record.get("rule") or {}).get("rule") != RULE_CONFIRMED:
        return "the best was not confirmed by re-filming (confirm_top 0, or a budget too short for the confirm phase)"
    came = record.get("origin") or {}
    if came.get("phase") != "model" and came.get("seed") != PRIOR_BEST_SEED:
        what = ("the %s seed" % came["seed"] if came.get("seed") else
                "a space-filling trial" if came.get("phase") == "initial" else "a %s trial" % came.get("phase", "?"))
        return "the confirmed best is trial %s's pose, %s, not one the model proposed" % (came.get("index", "?"), what)
    return ""


def library_names(emotion, count, name=""):
    """`borfeo_<emotion>` (or `name`) for the best, `_2.._k` for the rest of the top set."""
    base = name or "borfeo_%s" % emotion
    return [base if rank == 1 else "%s_%d" % (base, rank) for rank in range(1, count + 1)]


def library_decision(library, record, outcome, rule="better", scorer="", objective="target", name=""):
    """(save, why): whether this run's best may change the expression library.

    Only a finished run whose best was earned (earned_problem: the model's, and
    confirmed) and beats the saved entry's score, measured by the same scorer and
    objective, replaces it; `always` saves any run's best, `never` none. An entry
    made by another scorer or objective is not comparable and is kept.
    """
    if rule == "never":
        return False, "~save is never"
    if record is None:
        return False, "no trial succeeded"
    if rule == "always":
        return True, "~save is always"
    if outcome != "done":
        return False, "the run did not finish (%s): only a finished run changes the library" % outcome
    problem = earned_problem(record)
    if problem:
        return False, "%s; save:=always saves it" % problem
    base = library_names(record["emotion"], 1, name)[0]
    saved = library.entry(base)
    if saved is None:
        return True, "no %s saved yet" % base
    if saved.get("scorer") != scorer or saved.get("objective_kind", "target") != objective:
        return False, ("the saved %s was scored by %s (objective %s), this run by %s (%s): not comparable; "
                       "~save:=always replaces it" % (base, saved.get("scorer"), saved.get("objective_kind", "target"),
                                                     scorer, objective))
    if float(record["objective"]) <= float(saved.get("objective", float("-inf"))):
        return False, "the saved %s (%.3f, %s) is at least as good as this run's best (%.3f)" % (
            base, float(saved["objective"]), saved.get("run_dir", "?"), float(record["objective"]))
    return True, "beats the saved %s (%.3f > %.3f)" % (base, float(record["objective"]), float(saved["objective"]))


def save_to_library(library, record, run_dir, scorer, objective="target", name=""):
    """The best and its dissimilar runners-up replace the previous group together
    (the library never mixes two runs); returns the names. A runner-up that is a
    seed trial (the prototype, an earlier best) is not this run's: it is left out."""
    emotion = record["emotion"]
    top = record["top_k"][:1] + [t for t in record["top_k"][1:] if t.get("phase") != "seed"]
    names = library_names(emotion, len(top), name)
    base = names[0]
    stale = [n for n in library.entries() if n == base or (n.startswith(base + "_") and n[len(base) + 1:].isdigit())]
    poses = {}
    for n, t in zip(names, top):
        poses[n] = (t["values"], {"objective": float(t["objective"]), "objective_kind": objective,
                                  "emotion": emotion, "run_dir": run_dir, "trial": int(t["index"]), "scorer": scorer,
                                  "rule": (record.get("rule") or {}).get("rule", RULE_OBSERVED)})
    library.save_group(poses, remove=[n for n in stale if n not in poses], replaced_by=run_dir)
    return names


def summary_text(trials, record, emotion, elapsed, scorer, feedback=True):
    """The run's summary (Markdown): trials and failures, how arrival was checked, the scorer and the best."""
    ok = [t for t in trials if is_ok(t)]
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
    rule = record.get("rule") or {}
    lines.append("- best: %.3f at trial %d%s" % (record["objective"], record["index"], (
        " (confirmed: re-filmed mean over %d trial%s, of the %d best candidates by posterior mean; "
        "observed %.3f)" % (rule.get("refilmed_trials", 0), "" if rule.get("refilmed_trials") == 1 else "s",
                            rule.get("confirm_top", 0), record["observed_objective"])
        if rule.get("rule") == "confirmed" else "")))
    if "prototype" in record:
        lines.append("- prototype (same scorer): %.3f at trial %d"
                     % (record["prototype"]["objective"], record["prototype"]["index"]))
    lines += ["", "| emotion | best's score |", "|---|---|"]
    lines += ["| %s | %.3f |" % (e, record["scores"][e]) for e in EMOTIONS]
    lines += ["", "Top %d dissimilar (min distance %.0f): %s" % (
        len(record["top_k"]), record["min_distance"],
        ", ".join("trial %d (%.3f)" % (t["index"], t["objective"]) for t in record["top_k"]))]
    return "\n".join(lines) + "\n"
