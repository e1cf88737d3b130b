#!/usr/bin/env python3
"""How many public definitions of a Python tree carry a docstring, per package.

Public means what ruff's D101/D102/D103 check: a module-level function or class
whose name does not start with `_`, and the methods of a public class (nested
public classes too) other than `__init__`, dunders and property setters or
deleters; `__call__` and `__new__` count as methods, as ruff counts them.
Functions nested in functions are not counted.

    tools/docstring_coverage.py [--missing] [PATH ...]   (default: src/borfeo_ros)

prints a row per package (folder) and the total; --missing lists the
definitions without one as file:line name.
"""

import argparse
import ast
import os
import sys
from collections import defaultdict

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _is_setter(node):
    """True for a `@x.setter` or `@x.deleter` method."""
    for dec in node.decorator_list:
        if isinstance(dec, ast.Attribute) and dec.attr in ("setter", "deleter"):
            return True
    return False


def _public(name):
    return not name.startswith("_")


def _public_method(name):
    return _public(name) or name in ("__call__", "__new__")


def definitions(tree):
    """(line, qualified name, has a docstring) of each public definition of a module's tree."""
    out = []

    def walk_class(cls, prefix):
        for node in cls.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if _public_method(node.name) and not _is_setter(node):
                    out.append((node.lineno, prefix + node.name, ast.get_docstring(node) is not None))
            elif isinstance(node, ast.ClassDef) and _public(node.name):
                out.append((node.lineno, prefix + node.name, ast.get_docstring(node) is not None))
                walk_class(node, prefix + node.name + ".")

    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _public(node.name):
            out.append((node.lineno, node.name, ast.get_docstring(node) is not None))
        elif isinstance(node, ast.ClassDef) and _public(node.name):
            out.append((node.lineno, node.name, ast.get_docstring(node) is not None))
            walk_class(node, node.name + ".")
    return out


def python_files(paths):
    """Every .py file below the paths (or the paths themselves), sorted."""
    for path in paths:
        if os.path.isfile(path):
            yield path
            continue
        for root, dirs, files in os.walk(path):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(files):
                if name.endswith(".py"):
                    yield os.path.join(root, name)


def coverage(paths):
    """{package folder: [documented, total]} and the list of undocumented (file, line, name)."""
    counts = defaultdict(lambda: [0, 0])
    missing = []
    for path in python_files(paths):
        if os.path.basename(path).startswith("_") and os.path.basename(path) != "__init__.py":
            continue  # a private module: nothing in it is public
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read(), path)
        package = os.path.relpath(os.path.dirname(path), REPO)
        for line, name, documented in definitions(tree):
            counts[package][1] += 1
            if documented:
                counts[package][0] += 1
            else:
                missing.append((os.path.relpath(path, REPO), line, name))
    return dict(counts), missing


def _percent(done, total):
    return 100.0 * done / total if total else 100.0


def main(argv=None):
    """Print the coverage table; exit 0 (it measures, it does not judge)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="*", default=[os.path.join(REPO, "src", "borfeo_ros")])
    parser.add_argument("--missing", action="store_true", help="list the definitions without a docstring")
    args = parser.parse_args(argv)
    counts, missing = coverage(args.paths)
    width = max([len(p) for p in counts] + [len("total")])
    for package in sorted(counts):
        done, total = counts[package]
        print("%-*s  %4d / %4d  %5.1f%%" % (width, package, done, total, _percent(done, total)))
    done = sum(c[0] for c in counts.values())
    total = sum(c[1] for c in counts.values())
    print("%-*s  %4d / %4d  %5.1f%%" % (width, "total", done, total, _percent(done, total)))
    if args.missing:
        for path, line, name in missing:
            print("%s:%d %s" % (path, line, name))
    return 0


if __name__ == "__main__":
    sys.exit(main())
