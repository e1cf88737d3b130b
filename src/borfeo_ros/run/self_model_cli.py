"""`rosrun borfeo self_model`: fit the self-model of the face from every compatible trial
under a runs root, say per emotion how high a score the face can reach, and save the model.

Compatible (prior_runs' rules): the robot file's sha256, the space and antagonists, the
scorer (default: the newest such run's) and the face lock. The runs root is --runs-root,
else the running graph's (when the caller gives a way to ask it:
`borfeo_wiring.self_model_cli` asks the ROS master), else ~/borfeo_runs. The model goes to
--out, default <runs root>/self_model/<robot name>: self_model.npz (the trials and the
kernel's hyperparameters, no pickle) and self_model.yaml (what it was fitted on, the
predicted bests)."""

import argparse
import os
import sys
import time

from ..emotions import EMOTIONS
from ..robot.library_cli import DEFAULT_RUNS_ROOT, choose_runs_root
from ..robot.robot_file import RobotFileError, default_robot_file, load_robot
from ..robot.space import ParameterSpace
from .config import RunConfig
from .self_model import HYPER_TRIALS, SelfModel, collect, fitted_on, run_dirs_under, scorer_of_newest, why_none

# A predicted best whose interval stays below this is called out of reach.
REACH = 0.5


def build_parser():
    """The command line's options."""
    defaults = RunConfig()
    p = argparse.ArgumentParser(prog="self_model", description=__doc__.split("\n\n")[0])
    p.add_argument("--runs-root", default=None,
                   help="the folder of the run directories (default: the running graph's /borfeo/runs_root, "
                        "else %s)" % DEFAULT_RUNS_ROOT)
    p.add_argument("--robot", default=None, help="robot file (default: config/nikola.yaml)")
    p.add_argument("--out", default=None, help="where to save the model (default: <runs root>/self_model/<robot>)")
    p.add_argument("--space", default=defaults.space, help="parameter space (default: %(default)s)")
    p.add_argument("--antagonists", default=defaults.antagonists, help="antagonist encoding (default: %(default)s)")
    p.add_argument("--face-lock", default=defaults.face_lock, help="the runs' face_lock (default: %(default)s)")
    p.add_argument("--scorer", default=None,
                   help="BACKEND:VERSION of the runs to use (default: the newest compatible run's scorer)")
    p.add_argument("--seed", type=int, default=0, help="seed of the hyperparameters' subset and the search")
    p.add_argument("--no-save", action="store_true", help="fit and report, write nothing")
    return p


def parse_scorer(text):
    """'backend:version' (or 'backend') -> run.yaml's scorer mapping."""
    backend, _, version = text.partition(":")
    return {"backend": backend.strip(), "version": version.strip() or "unknown"}


def main(argv=None, out=None, graph_runs_root=None):
    """The command line; `graph_runs_root()` -> (folder or None, why) asks the running graph (None: not asked).
    0: fitted; 2: refused (no robot file, no compatible trials)."""
    out = out or sys.stdout
    args = build_parser().parse_args(argv)
    root, where = choose_runs_root(args.runs_root, graph_runs_root)
    print("runs root: %s (%s)" % (root, where), file=out)
    try:
        robot = load_robot(os.path.expanduser(args.robot) if args.robot else default_robot_file())
        space = ParameterSpace(robot, args.space, args.antagonists)
    except (RobotFileError, ValueError, OSError) as e:
        print("self_model: %s" % e, file=sys.stderr)
        return 2
    settings = {"space": args.space, "antagonists": args.antagonists, "face_lock": args.face_lock}
    dirs = run_dirs_under(root)
    if args.scorer:
        scorer, scorer_from = parse_scorer(args.scorer), "from --scorer"
    else:
        scorer, scorer_from = scorer_of_newest(dirs, robot.sha256, settings), "the newest compatible run's"
    if scorer is not None:
        settings["scorer"] = scorer
    print("robot %s (%s, sha256 %s), space %s, antagonists %s, face_lock %s, scorer %s (%s)" % (
        robot.name, robot.source, robot.sha256[:12], args.space, args.antagonists, args.face_lock,
        "%s %s" % (scorer["backend"], scorer["version"]) if scorer else "none found", scorer_from), file=out)
    training = collect(dirs, robot.sha256, space, settings)
    if not len(training):
        print("self_model: %s" % why_none(training, root, len(dirs)), file=sys.stderr)
        return 2
    used = [r for r in training.runs if r["used"]]
    print("used %d trials of %d run%s:" % (len(training), len(used), "" if len(used) == 1 else "s"), file=out)
    for r in used:
        extra = "".join(", %d %s" % (r[k], k.replace("_", " ")) for k in ("no_scores", "outside_space") if r.get(k))
        print("  %-40s %5d trials%s" % (os.path.basename(r["dir"]), r["used"], extra), file=out)
    if training.skipped:
        print("skipped %d run%s:" % (len(training.skipped), "" if len(training.skipped) == 1 else "s"), file=out)
        for r in training.skipped:
            print("  %-40s %s" % (os.path.basename(r["dir"]), r["skipped"]), file=out)
    started = time.perf_counter()
    meta = fitted_on(training, robot, args.space, args.antagonists, scorer, args.face_lock)
    model = SelfModel.fit(training, space, meta=meta, seed=args.seed)
    fit_s = time.perf_counter() - started
    best = model.best(seed=args.seed)
    print("fitted in %.2f s (hyperparameters on %d of %d trials), best poses searched in %.2f s" % (
        fit_s, min(HYPER_TRIALS, len(training)), len(training), time.perf_counter() - started - fit_s), file=out)
    print("predicted best reachable score per emotion (median and 90% interval of a trial there; "
          "the best trial seen):", file=out)
    for e in EMOTIONS:
        b = best[e]
        note = "  out of reach (< %.1f)" % REACH if b["high"] < REACH else ""
        print("  %-10s %.3f  [%.3f, %.3f]   best trial %.3f%s" % (e, b["score"], b["low"], b["high"],
                                                                  b["best_trial"], note), file=out)
    if not args.no_save:
        folder = os.path.expanduser(args.out) if args.out else os.path.join(root, "self_model", robot.name)
        model.save(folder, best=best)
        print("wrote %s (self_model.npz, self_model.yaml)" % folder, file=out)
    return 0
