"""`rosrun borfeo expressions`: list the optimized expressions a runs root
keeps, what made each, what was replaced, and restore a replaced one."""

import argparse
import os
import sys

from .expressions import ExpressionError, ExpressionLibrary
from .robot_file import RobotFileError, default_robot_file, load_robot


def build_parser():
    p = argparse.ArgumentParser(prog="expressions", description=__doc__)
    p.add_argument("--runs-root", default=os.path.expanduser("~/borfeo_runs"),
                   help="the folder whose expressions.yaml to read (default ~/borfeo_runs)")
    p.add_argument("--robot", default=None, help="robot file (default: Nikola's)")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="every saved expression and the entries replaced since")
    r = sub.add_parser("restore", help="put back the entry a later save replaced")
    r.add_argument("name")
    return p


def _describe(name, e):
    return "%-24s %7s  %-20s trial %-4s %s  %s" % (
        name, "%.3f" % e["objective"] if "objective" in e else "-", e.get("scorer", "?"), e.get("trial", "?"),
        e.get("saved", "?"), e.get("run_dir", ""))


def main(argv=None, out=None):
    out = out or sys.stdout
    args = build_parser().parse_args(argv)
    try:
        robot = load_robot(args.robot or default_robot_file())
        library = ExpressionLibrary(robot, None, os.path.join(os.path.expanduser(args.runs_root), "expressions.yaml"))
        if args.command == "list":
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
            return 0
        old = library.restore(args.name)
        print("restored %s" % _describe(args.name, old), file=out)
        return 0
    except (KeyError, ExpressionError, RobotFileError, OSError) as e:
        print("error: %s" % (e.args[0] if isinstance(e, KeyError) else e), file=sys.stderr)
        return 2
