"""The report's "Started from" section: the earlier trials a run started from, told first or
as a self-model (run.yaml's prior, prior_trials, prior_check, prior_dropped_at; docs/running.md)."""

import html
import os

from borfeo_ros.run.prior_check import PRIOR_CHECK, PRIOR_DROPPED


def started_from(meta):
    """One sentence per fact of a run's warm start, or [] for a run.yaml that records none
    (a babble run, or one from before the warm start was recorded)."""
    told = meta.get("prior_trials")
    if not isinstance(told, dict):
        given = str(meta.get("prior", meta.get("prior_runs", "")) or "none")
        return ["cold start: prior %s" % given] if given == "none" else []
    runs = [r for r in told.get("runs") or [] if isinstance(r, dict)]
    used = [r for r in runs if r.get("told", r.get("used"))]
    n, available = int(told.get("trials") or 0), told.get("available")
    if not n:
        lines = ["cold start: no compatible earlier run"]
    else:
        lines = ["%d trials from %d earlier run%s%s%s" % (
            n, len(used), "" if len(used) == 1 else "s",
            " (%d available, subsampled)" % available if available and available > n else "",
            ", a self-model of their scores as the model's prior mean" if told.get("used_as") == "prior_mean"
            else "")]
        lines += ["%s: %d trials%s" % (os.path.basename(str(r.get("dir"))), r.get("told", r.get("used")),
                                       " (%s)" % ("babble" if r.get("mode") == "babble" else r["emotion"])
                                       if r.get("mode") == "babble" or r.get("emotion") else "") for r in used]
    lines += ["skipped %s: %s" % (os.path.basename(str(r.get("dir"))), r["skipped"]) for r in runs if r.get("skipped")]
    check = meta.get(PRIOR_CHECK)
    if isinstance(check, dict):
        verdict = ("the face had changed: the earlier trials were dropped after trial %s and the run went on "
                   "from its own" % meta.get(PRIOR_DROPPED) if check.get("changed") else
                   "the face agreed with them")
        lines.append("tested after %s of the run's own trials: chi2 %s, p = %s (alpha %s): %s" % (
            check.get("trials"), check.get("chi2"), check.get("p_value"), check.get("alpha"), verdict))
    return lines


def started_from_html(meta):
    """The section's HTML (a heading and a list), '' when run.yaml records no warm start."""
    lines = started_from(meta)
    if not lines:
        return ""
    return "<h2>Started from</h2><ul>%s</ul>" % "".join("<li>%s</li>" % html.escape(x) for x in lines)
