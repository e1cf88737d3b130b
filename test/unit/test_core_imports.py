"""The core's import rules, for every module under src/borfeo_ros/.

* No module of the core imports rospy, directly or through anything it imports.
* The run-time modules (every core module outside ``analysis/``: what the
  nodes, the run loop and the optimizer load) import neither pandas nor
  matplotlib nor the analysis package, at import time or inside a function.
  pandas may still arrive with scikit-learn (``sklearn.utils.fixes`` imports it
  when installed): that is a third party's import, not ours.
* The core has no import cycle, counting imports inside functions: a cycle
  dodged with a function-level import is still one idea in two homes.

The dynamic part imports every core module in one fresh interpreter with an
import hook that records who imports what; the static part reads every
module's import statements (ast), so lazy imports count too.
"""
import ast
import json
import os
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(REPO, "src")
CORE = "borfeo_ros"
ANALYSIS = CORE + ".analysis"
FORBIDDEN_AT_RUN_TIME = ("pandas", "matplotlib", ANALYSIS)
KNOWN_CYCLES = []      # none: a new one fails the test


def core_modules():
    """{module name: path} of every .py under src/borfeo_ros."""
    mods = {}
    for d, dirs, files in os.walk(os.path.join(SRC, CORE)):
        dirs[:] = sorted(x for x in dirs if x != "__pycache__")
        for f in sorted(files):
            if f.endswith(".py"):
                path = os.path.join(d, f)
                name = os.path.relpath(path, SRC)[:-3].replace(os.sep, ".")
                mods[name[:-len(".__init__")] if name.endswith(".__init__") else name] = path
    return mods


def is_run_time(name):
    return not (name == ANALYSIS or name.startswith(ANALYSIS + "."))


def _within(name, prefix):
    return name == prefix or name.startswith(prefix + ".")


def static_imports(name, path, modules=None):
    """Every module an import statement of ``path`` names (absolute), at any depth of the code.

    ``from pkg import sub`` names pkg.sub only when sub is one of ``modules``
    (importing a submodule runs its package's __init__, but that is not a
    dependency on what the __init__ defines).
    """
    package = name if path.endswith("__init__.py") else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(open(path).read(), path)):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                base = base + "." + node.module if node.module else base
            else:
                base = node.module
            subs = {base + "." + a.name for a in node.names if a.name != "*"}
            if modules is None or not subs or not subs <= set(modules):
                out.add(base)
            out.update(subs)
    return out


def import_graph(mods):
    return {m: {d for d in static_imports(m, p, mods) if d in mods and d != m} for m, p in mods.items()}


def cycles(graph):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(comp)

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


# Run in a fresh interpreter: import every module given, recording for each
# import statement executed the importing module and the imported name.
PROBE = r"""
import builtins, importlib, importlib.util, json, sys
seen = []
real = builtins.__import__
def hook(name, globals=None, locals=None, fromlist=(), level=0):
    importer = (globals or {}).get("__name__", "?")
    full = name
    if level:
        try:
            full = importlib.util.resolve_name("." * level + name, (globals or {}).get("__package__") or "")
        except (ImportError, ValueError):
            pass
    if importer.startswith("borfeo_ros"):
        seen.append([importer, full])
        seen.extend([importer, full + "." + f] for f in fromlist or () if f != "*")
    return real(name, globals, locals, fromlist, level)
builtins.__import__ = hook
failed = {}
for m in sys.argv[1:]:
    try:
        importlib.import_module(m)
    except Exception as e:
        failed[m] = "%s: %s" % (type(e).__name__, e)
print(json.dumps({"seen": seen, "failed": failed, "rospy": "rospy" in sys.modules}))
"""


@pytest.fixture(scope="module")
def probe():
    mods = core_modules()
    env = dict(os.environ, PYTHONPATH=SRC)
    run_time = sorted(m for m in mods if is_run_time(m))
    analysis = sorted(m for m in mods if not is_run_time(m))
    # Two fresh interpreters: the run-time modules alone (so anything loaded
    # there was loaded for them), then every module.
    out = {}
    for key, names in (("run_time", run_time), ("all", run_time + analysis)):
        r = subprocess.run([sys.executable, "-c", PROBE] + names, capture_output=True, text=True, env=env,
                           cwd=REPO, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        out[key] = json.loads(r.stdout.strip().splitlines()[-1])
    return mods, out


def test_there_are_core_modules_to_check():
    mods = core_modules()
    assert "borfeo_ros.run.loop" in mods and "borfeo_ros.run.trial_record" in mods and len(mods) > 40
    assert any(not is_run_time(m) for m in mods) and is_run_time("borfeo_ros.scoring.backends")


@pytest.mark.slow
def test_every_core_module_imports_in_a_fresh_interpreter_without_rospy(probe):
    mods, out = probe
    assert out["all"]["failed"] == {}
    # the hook sees imports (or an empty list below would prove nothing)
    assert ["borfeo_ros.analysis.ratings_io", "pandas"] in out["all"]["seen"]
    assert not out["all"]["rospy"], [s for s in out["all"]["seen"] if _within(s[1], "rospy")]
    assert [s for s in out["all"]["seen"] if _within(s[1], "rospy")] == []


def test_no_core_module_names_rospy_anywhere_in_its_code():
    offenders = {m: sorted(d for d in static_imports(m, p) if _within(d, "rospy"))
                 for m, p in core_modules().items()}
    assert {m: d for m, d in offenders.items() if d} == {}


@pytest.mark.slow
@pytest.mark.parametrize("what", FORBIDDEN_AT_RUN_TIME)
def test_run_time_modules_do_not_import_analysis_libraries(probe, what):
    mods, out = probe
    dynamic = sorted({"%s imports %s" % (imp, name) for imp, name in out["run_time"]["seen"]
                      if is_run_time(imp) and _within(name, what)})
    static = sorted("%s imports %s" % (m, d) for m, p in mods.items() if is_run_time(m)
                    for d in static_imports(m, p) if _within(d, what))
    assert dynamic == [] and static == []


@pytest.mark.slow
def test_the_run_time_interpreter_never_loads_matplotlib_or_the_analysis_package():
    env = dict(os.environ, PYTHONPATH=SRC)
    names = sorted(m for m in core_modules() if is_run_time(m))
    code = ("import importlib, sys\nfor m in sys.argv[1:]: importlib.import_module(m)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib' or m.startswith('%s')))"
            % ANALYSIS)
    r = subprocess.run([sys.executable, "-c", code] + names, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "[]"


def test_the_core_has_no_import_cycle():
    found = cycles(import_graph(core_modules()))
    assert [c for c in found if c not in KNOWN_CYCLES] == []


def test_the_cycle_check_finds_a_cycle_through_a_function_level_import(tmp_path):
    a = tmp_path / "a.py"
    b = tmp_path / "b.py"
    a.write_text("from .b import X\n")
    b.write_text("def f():\n    from . import a\n    return a\n")
    mods = {"pkg.a": str(a), "pkg.b": str(b)}
    assert cycles(import_graph(mods)) == [{"pkg.a", "pkg.b"}]
    b.write_text("X = 1\n")
    assert cycles(import_graph(mods)) == []
