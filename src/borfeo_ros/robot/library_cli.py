"""`rosrun borfeo expressions`: list the optimized expressions a runs root
keeps, what made each, what was replaced, and restore a replaced one; say
what a name resolves to and from where.

The runs root is --runs-root (anywhere on the line), else the running
graph's (when the caller gives a way to ask it: `borfeo_wiring.expressions_cli`
asks the ROS master), else ~/borfeo_runs; the first line says which."""

import argparse
import os
import sys

from ..emotions import EMOTIONS
from .expressions import ExpressionError, ExpressionLibrary
from .robot_file import RobotFileError, default_robot_file, load_robot

DEFAULT_RUNS_ROOT = "~/borfeo_runs"


def build_parser():
    """The `expressions` command line: its commands and the options each takes."""
    # Given to the main parser and to each command, so the options work before or after the command.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--runs-root", default=argparse.SUPPRESS,
                        help="the folder whose expressions.yaml to read (default: the running graph's "
                             "/borfeo/runs_root, else %s)" % DEFAULT_RUNS_ROOT)
    common.add_argument("--robot", default=argparse.SUPPRESS, help="robot file (default: Nikola's)")
    p = argparse.ArgumentParser(prog="expressions", description=__doc__.split("\n\n")[0], parents=[common])
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", parents=[common],
                   help="every saved expression, the entries replaced since, and what each emotion's name resolves to")
    s = sub.add_parser("show", parents=[common], help="what a name resolves to, from where, and its pose")
    s.add_argument("name")
    r = sub.add_parser("restore", parents=[common], help="put back the entry a later save replaced")
    r.add_argument("name")
    return p


def choose_runs_root(given, graph_runs_root=None):
    """(folder, where it came from): `given` (--runs-root), else what `graph_runs_root()`
    answers ((folder or None, why)), else the default."""
    if given:
        return os.path.expanduser(given), "from --runs-root"
    why = "no ROS graph asked"
    if graph_runs_root is not None:
        found, why = graph_runs_root()
        if found:
            return os.path.expanduser(found), why
    return os.path.expanduser(DEFAULT_RUNS_ROOT), "the default: %s" % why


def _describe(name, e):
    return "%-24s %7s  %-20s trial %-4s %s  %s" % (
        name, "%.3f" % e["objective"] if "objective" in e else "-", e.get("scorer", "?"), e.get("trial", "?"),
        e.get("saved", "?"), e.get("run_dir", ""))


def _list(library, out):
    entries = library.entries()
    print("saved (%s):" % library.saved_file, file=out)
    for name in sorted(entries):
        print("  " + _describe(name, entries[name]), file=out)
    history = library.history()
    if history:
        print("replaced (oldest first; `expressions restore NAME` puts the last one back):", file=out)
        for h in history:
            print("  %s  by %s at %s" % (_describe(h["name"], h["entry"]), h.get("by", "?"),
                                         h.get("replaced", "?")), file=out)
    print("what an emotion's name resolves to (set_expression \"name: sadness\"):", file=out)
    for name in EMOTIONS:
        if name != "neutral" and library.resolve(name):
            print("  %-10s -> %s" % (name, library.describe_resolution(name)), file=out)
    own = sorted(n for n in library.names() if library.resolve(n) == (n, "robot"))
    print("the robot's named poses (%s): %s" % (library.expression_file or library.robot.source, ", ".join(own)),
          file=out)


def _show(library, name, out):
    print("%s resolves to %s" % (name, library.describe_resolution(name)), file=out)
    entry_name, source = library.resolve(name)
    entry = library.entry(entry_name) if source == "saved" else None
    if entry:
        print("  objective %s (%s), scorer %s, saved %s" % tuple(
            entry.get(k, "?") for k in ("objective", "objective_kind", "scorer", "saved")), file=out)
    robot = library.robot
    moved = [(a, v) for a, v in zip(robot.axes, library.get(name)) if v != a.neutral]
    print("  %d of %d axes away from neutral%s" % (len(moved), robot.n_axes, ":" if moved else ""), file=out)
    for axis, v in moved:
        print("    %2d %-24s %3d (neutral %d)" % (axis.id, axis.name, v, axis.neutral), file=out)


def main(argv=None, out=None, graph_runs_root=None):
    """The command line; `graph_runs_root()` -> (folder or None, why) asks the running graph (None: not asked)."""
    out = out or sys.stdout
    args = build_parser().parse_args(argv)
    try:
        root, where = choose_runs_root(getattr(args, "runs_root", None), graph_runs_root)
        print("runs root: %s (%s)" % (root, where), file=out)
        robot = load_robot(getattr(args, "robot", None) or default_robot_file())
        library = ExpressionLibrary(robot, robot.expression_file, os.path.join(root, "expressions.yaml"))
        if args.command == "list":
            _list(library, out)
            return 0
        if args.command == "show":
            _show(library, args.name, out)
            return 0
        old = library.restore(args.name)
        print("restored %s" % _describe(args.name, old), file=out)
        return 0
    except (KeyError, ExpressionError, RobotFileError, OSError) as e:
        print("error: %s" % (e.args[0] if isinstance(e, KeyError) else e), file=sys.stderr)
        return 2
