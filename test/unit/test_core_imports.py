"""The import rules of borfeo's three packages, for every module under src/.

* No module of the core (borfeo_ros) or of the web pieces (borfeo_web) imports
  rospy, directly or through anything it imports.
* The run-time modules never import pandas, matplotlib or the analysis package,
  at import time or inside a function: every core module outside ``analysis/``
  and every module of borfeo_wiring and borfeo_web except the TOOLS (what the
  nodes, the run loop and the optimizer load). pandas may still arrive with
  scikit-learn (``sklearn.utils.fixes`` imports it when installed): that is a
  third party's import, not ours.
* TOOLS are command lines a person runs (scripts/), outside any run; they may
  use analysis (a commissioning report, a rating study's files). None is a node,
  and no run-time module imports one, so what they import never reaches a node.
* Layers: the core imports neither borfeo_wiring nor borfeo_web, the web pieces
  do not import borfeo_wiring; only the run (run.runner) imports the run loop,
  the robot and scorer ports' users import run.ports.
* No import cycle, counting imports inside functions: a cycle dodged with a
  function-level import is still one idea in two homes.

The dynamic part imports every module in fresh interpreters with an import hook
that records who imports what; the static part reads every module's import
statements (ast), so lazy imports count too.
"""
import ast
import json
import os
import re
import subprocess
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(REPO, "src")
CORE, WIRING, WEB = "borfeo_ros", "borfeo_wiring", "borfeo_web"
PACKAGES = (CORE, WIRING, WEB)
ANALYSIS = CORE + ".analysis"
FORBIDDEN_AT_RUN_TIME = ("pandas", "matplotlib", ANALYSIS)
KNOWN_CYCLES = []      # none: a new one fails the test
# Command lines outside any run, exempt from the run-time rule: module -> why it may use analysis.
TOOLS = {
    WIRING + ".commission": "scripts/commission measures a face's actuators; its report is "
                            "analysis.commissioning_report (matplotlib)",
    WEB + ".study": "scripts/rating_study serves a rating study's questionnaire from its export "
                    "(analysis.stimuli's scale, analysis.jspsych, pandas)",
    WEB + ".study_store": "the rating study's answers, in the files analysis.ratings_io reads (study.py's)",
}
# The modules that may import the run loop: what runs one (everything else needs only run.ports).
LOOP = CORE + ".run.loop"
RUNS_A_LOOP = {CORE + ".run.runner"}


def package_modules(package):
    """{module name: path} of every .py under src/<package>."""
    mods = {}
    for d, dirs, files in os.walk(os.path.join(SRC, package)):
        dirs[:] = sorted(x for x in dirs if x != "__pycache__")
        for f in sorted(files):
            if f.endswith(".py"):
                path = os.path.join(d, f)
                name = os.path.relpath(path, SRC)[:-3].replace(os.sep, ".")
                mods[name[:-len(".__init__")] if name.endswith(".__init__") else name] = path
    return mods


def core_modules():
    """{module name: path} of every .py under src/borfeo_ros."""
    return package_modules(CORE)


def all_modules():
    """{module name: path} of every module of the three packages."""
    mods = {}
    for package in PACKAGES:
        mods.update(package_modules(package))
    return mods


def is_run_time(name):
    return not (_within(name, ANALYSIS) or name in TOOLS)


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
    if importer.split(".")[0] in ("borfeo_ros", "borfeo_wiring", "borfeo_web"):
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


def _ros_importable():
    """rospy and the workspace's messages, which the wiring's modules import (source tools/env.sh)."""
    try:
        import borfeo.msg  # noqa: F401
        import rospy  # noqa: F401
    except ImportError:
        return False
    return True


def _run_probe(names, pythonpath):
    r = subprocess.run([sys.executable, "-c", PROBE] + names, capture_output=True, text=True, cwd=REPO,
                       env=dict(os.environ, PYTHONPATH=os.pathsep.join(pythonpath)), timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def probe():
    """The imports seen in fresh interpreters: "run_time", the core's and the web pieces' run-time
    modules alone (so anything loaded there was loaded for them), "all" of their modules, both with
    only src/ on the path (no ROS); "wiring", the wiring's run-time modules with the ROS workspace
    on the path (None without it)."""
    mods = all_modules()
    ros_free = sorted(m for m in mods if not _within(m, WIRING))
    run_time = [m for m in ros_free if is_run_time(m)]
    out = {"run_time": _run_probe(run_time, [SRC]),
           "all": _run_probe(run_time + [m for m in ros_free if not is_run_time(m)], [SRC]),
           "wiring": None}
    if _ros_importable():
        wiring = sorted(m for m in mods if _within(m, WIRING) and is_run_time(m))
        out["wiring"] = _run_probe(wiring, [SRC] + sys.path)
    return mods, out


def test_there_are_modules_to_check():
    mods = all_modules()
    assert "borfeo_ros.run.loop" in mods and "borfeo_ros.run.trial_record" in mods and len(core_modules()) > 40
    assert any(not is_run_time(m) for m in mods) and is_run_time("borfeo_ros.scoring.backends")
    assert {"borfeo_wiring.optimizer_node", "borfeo_web.console"} <= set(mods) and set(TOOLS) <= set(mods)


@pytest.mark.slow
def test_every_core_and_web_module_imports_in_a_fresh_interpreter_without_rospy(probe):
    mods, out = probe
    assert out["all"]["failed"] == {}
    # the hook sees imports (or an empty list below would prove nothing)
    assert ["borfeo_ros.analysis.ratings_io", "pandas"] in out["all"]["seen"]
    assert ["borfeo_web.console", "aiohttp"] in out["run_time"]["seen"]
    assert not out["all"]["rospy"], [s for s in out["all"]["seen"] if _within(s[1], "rospy")]
    assert [s for s in out["all"]["seen"] if _within(s[1], "rospy")] == []


def test_no_core_or_web_module_names_rospy_anywhere_in_its_code():
    offenders = {m: sorted(d for d in static_imports(m, p) if _within(d, "rospy"))
                 for m, p in all_modules().items() if not _within(m, WIRING)}
    assert {m: d for m, d in offenders.items() if d} == {}


@pytest.mark.slow
@pytest.mark.parametrize("what", FORBIDDEN_AT_RUN_TIME)
def test_run_time_modules_do_not_import_analysis_libraries(probe, what):
    mods, out = probe
    seen = out["run_time"]["seen"] + (out["wiring"]["seen"] if out["wiring"] else [])
    dynamic = sorted({"%s imports %s" % (imp, name) for imp, name in seen
                      if is_run_time(imp) and _within(name, what)})
    static = sorted("%s imports %s" % (m, d) for m, p in mods.items() if is_run_time(m)
                    for d in static_imports(m, p) if _within(d, what))
    assert dynamic == [] and static == []


def test_the_wiring_modules_import_with_ros(probe):
    mods, out = probe
    if out["wiring"] is None:
        pytest.skip("rospy or the workspace's messages are not importable (source tools/env.sh)")
    assert out["wiring"]["failed"] == {}
    assert ["borfeo_wiring.optimizer_node", "borfeo_ros.run.runner.Runner"] in out["wiring"]["seen"]


@pytest.mark.slow
def test_the_run_time_interpreter_never_loads_matplotlib_or_the_analysis_package():
    code = ("import importlib, sys\nfor m in sys.argv[1:]: importlib.import_module(m)\n"
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'matplotlib' or m.startswith('%s')))"
            % ANALYSIS)
    names = sorted(m for m in all_modules() if is_run_time(m))
    ros_free = [m for m in names if not _within(m, WIRING)]
    runs = [(ros_free, [SRC])]
    if _ros_importable():
        runs.append(([m for m in names if _within(m, WIRING)], [SRC] + sys.path))
    for modules, path in runs:
        r = subprocess.run([sys.executable, "-c", code] + modules, capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, PYTHONPATH=os.pathsep.join(path)))
        assert r.returncode == 0, r.stderr[-2000:]
        assert r.stdout.strip() == "[]", modules


def _script_modules():
    """The modules whose main() a command line in scripts/ runs."""
    found = set()
    for name in os.listdir(os.path.join(REPO, "scripts")):
        with open(os.path.join(REPO, "scripts", name)) as f:
            found.update(re.findall(r"^from (borfeo_\w+(?:\.\w+)*) import main\b", f.read(), re.M))
    return found


def test_tools_are_command_lines_that_no_node_and_no_run_time_module_imports():
    mods = all_modules()
    graph = import_graph(mods)
    scripts, nodes = _script_modules(), {WIRING + "." + n for n in os.listdir(os.path.join(REPO, "nodes"))}
    for tool in TOOLS:
        importers = {m for m, deps in graph.items() if tool in deps}
        # A command line's own module, or a part of tools alone.
        assert tool in scripts or (importers and importers <= set(TOOLS)), tool
        assert tool not in nodes
    reaches = sorted("%s imports %s" % (m, d) for m, deps in graph.items() if is_run_time(m)
                     for d in deps if d in TOOLS)
    assert reaches == []


def test_the_layers_point_one_way():
    """The core imports neither the wiring nor the web pieces; the web pieces do not import the wiring."""
    above = {CORE: (WIRING, WEB), WEB: (WIRING,), WIRING: ()}
    wrong = sorted("%s imports %s" % (m, d) for m, p in all_modules().items()
                   for d in static_imports(m, p) if any(_within(d, up) for up in above[m.split(".")[0]]))
    assert wrong == []


def test_only_what_runs_a_loop_imports_it_the_rest_take_the_ports():
    graph = import_graph(all_modules())
    assert sorted(m for m, deps in graph.items() if LOOP in deps) == sorted(RUNS_A_LOOP)


def test_the_packages_have_no_import_cycle():
    found = cycles(import_graph(all_modules()))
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
