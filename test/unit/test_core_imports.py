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
* Inside analysis: every module is a run's report (``analysis.reports``), a
  rating study (``analysis.studies``) or one of ANALYSIS_SHARED, which both use;
  a report imports no study, and the shared modules import neither.

The dynamic part imports every module in fresh interpreters with an import hook
that records who imports what; the static part reads every module's import
statements (ast), so lazy imports count too.
"""
import json
import os
import re
import subprocess
import sys

import pytest

from code_imports import (
    CORE,
    REPO,
    SRC,
    WEB,
    WIRING,
    all_modules,
    cycles,
    import_graph,
    package_modules,
    static_imports,
)
from code_imports import within as _within

ANALYSIS = CORE + ".analysis"
FORBIDDEN_AT_RUN_TIME = ("pandas", "matplotlib", ANALYSIS)
REPORTS, STUDIES = ANALYSIS + ".reports", ANALYSIS + ".studies"
# What a run's report and a rating study both use, beside the two subpackages.
ANALYSIS_SHARED = {ANALYSIS + ".run_folders", ANALYSIS + ".face_crop", ANALYSIS + ".palette"}
KNOWN_CYCLES = []      # none: a new one fails the test
# Command lines outside any run, exempt from the run-time rule: module -> why it may use analysis.
TOOLS = {
    WIRING + ".commission": "scripts/commission measures a face's actuators; its report is "
                            "analysis.reports.commissioning_report (matplotlib)",
    WEB + ".study": "scripts/rating_study serves a rating study's questionnaire from its export "
                    "(analysis.studies: stimuli's scale, jspsych; pandas)",
    WEB + ".study_store": "the rating study's answers, in the files analysis.studies.ratings_io reads (study.py's)",
    WEB + ".pair_store": "the pairwise study's choices, in the files analysis.studies.pair_study reads (study.py's)",
}
# The modules that may import the run loop: what runs one (everything else needs only run.ports).
LOOP = CORE + ".run.loop"
RUNS_A_LOOP = {CORE + ".run.runner"}


def core_modules():
    """{module name: path} of every .py under src/borfeo_ros."""
    return package_modules(CORE)


def is_run_time(name):
    return not (_within(name, ANALYSIS) or name in TOOLS)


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
        import rospy  # noqa: F401

        import borfeo.msg  # noqa: F401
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
    assert ["borfeo_ros.analysis.studies.ratings_io", "pandas"] in out["all"]["seen"]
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


def test_every_analysis_module_is_a_report_a_study_or_shared_by_both():
    mods = all_modules()
    analysis = sorted(m for m in mods if _within(m, ANALYSIS) and m != ANALYSIS)
    loose = [m for m in analysis if not (_within(m, REPORTS) or _within(m, STUDIES) or m in ANALYSIS_SHARED)]
    assert loose == [] and ANALYSIS_SHARED <= set(analysis)
    assert REPORTS + ".report" in mods and STUDIES + ".ratings" in mods
    graph = import_graph(mods)
    for shared in sorted(ANALYSIS_SHARED):   # shared means a report and a study use it, or it belongs to one
        users = {m for m, deps in graph.items() if shared in deps}
        assert any(_within(u, REPORTS) for u in users) and any(_within(u, STUDIES) for u in users), shared


def test_a_report_imports_no_study_and_the_shared_modules_neither():
    """A study may read a run as the report does (machine_rating takes report_run's best trial); not the reverse."""
    wrong = []
    for m, p in all_modules().items():
        banned = (STUDIES,) if _within(m, REPORTS) else (STUDIES, REPORTS) if m in ANALYSIS_SHARED else ()
        wrong += ["%s imports %s" % (m, d) for d in sorted(static_imports(m, p)) if any(_within(d, b) for b in banned)]
    assert wrong == []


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
