"""Every private parameter a node uses is in docs/nodes.md, and the page lists no other.

A node is a module src/borfeo_wiring/<name>.py with an entry point nodes/<name>. Its
"~name" string literals are read from the code (ast, no rospy, no roscore):

- parameters it reads: the first argument of rospy.get_param, of an alias of it
  (`p = rospy.get_param`) or of a helper that passes its argument on (camera_node's
  `optional`);
- parameters it writes (rospy.set_param): the page's "published as parameters" table;
- private topics (rospy.Publisher / Subscriber on "~name"): the page's private topic table.

A function of another borfeo_wiring module (params.py: load_robot_param, runs_root,
load_library) counts for every node that imports it, with what the functions it calls read.
A "~name" literal used any other way, and a parameter name built at run time, fail unless
KNOWN_DYNAMIC says why (the optimizer's RunConfig settings are docs/parameters.md's, checked
by test_run_config.py).
"""

import ast
import os
import re

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
WIRING = os.path.join(REPO, "src", "borfeo_wiring")
DOC = os.path.join(REPO, "docs", "nodes.md")

READERS = {"get_param", "has_param", "search_param"}
WRITERS = {"set_param", "delete_param"}
TOPICS = {"Publisher", "Subscriber"}
KINDS = ("read", "written", "topic")
WHAT = {"read": "is read", "written": "is written (rospy.set_param)", "topic": "is a private topic"}
GONE = {"read": "reads it", "written": "writes it", "topic": "has this private topic"}

# Table headers of docs/nodes.md, by the kind of name they list.
TABLES = {
    ("parameter", "default", "what it is"): "read",
    ("parameter", "what it holds"): "written",
    ("private topic", "type", "what it carries"): "topic",
}

# Parameter names built at run time: (module, source of the name) -> why the page need not list them.
KNOWN_DYNAMIC = {
    ("optimizer_node", '"~" + name'): "RunConfig's settings: docs/parameters.md (test_run_config.py)",
}

TILDE_LITERAL = re.compile(r"""(["'])~(\w+)\1""")


# ---- the code ---------------------------------------------------------------------------
def _call_name(func):
    if isinstance(func, ast.Attribute):
        return func.attr
    if isinstance(func, ast.Name):
        return func.id
    return None


def _readers(tree):
    """The names a call reads a parameter through: get_param and its aliases; the helpers
    that pass an argument on to one ({name: argument index}); and those forwarding calls."""
    aliases = set(READERS)
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and _call_name(node.value) in READERS:
            aliases.update(t.id for t in node.targets if isinstance(t, ast.Name))
    helpers, forwarding = {}, set()
    changed = True
    while changed:
        changed = False
        for f in ast.walk(tree):
            if not isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)) or f.name in helpers:
                continue
            args = [a.arg for a in f.args.args]
            for call in ast.walk(f):
                if not isinstance(call, ast.Call) or not call.args:
                    continue
                name = _call_name(call.func)
                index = 0 if name in aliases else helpers.get(name)
                if index is None or index >= len(call.args):
                    continue
                arg = call.args[index]
                if isinstance(arg, ast.Name) and arg.id in args:
                    helpers[f.name] = args.index(arg.id)
                    forwarding.add(id(call))
                    changed = True
    return aliases, helpers, forwarding


def _scan(nodes, text, aliases, helpers, forwarding):
    """({kind: {name: line}}, [(line, source of a name built at run time)], {(line, name)} seen)."""
    found = {kind: {} for kind in KINDS}
    dynamic, seen = [], set()
    for top in nodes:
        for call in ast.walk(top):
            if not isinstance(call, ast.Call) or not call.args:
                continue
            name = _call_name(call.func)
            if name in aliases:
                kind, index = "read", 0
            elif name in helpers:
                kind, index = "read", helpers[name]
            elif name in WRITERS:
                kind, index = "written", 0
            elif name in TOPICS:
                kind, index = "topic", 0
            else:
                continue
            if index >= len(call.args) or id(call) in forwarding:
                continue
            arg = call.args[index]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                if arg.value.startswith("~"):
                    found[kind].setdefault(arg.value, arg.lineno)
                    seen.add((arg.lineno, arg.value[1:]))
            elif kind != "topic":      # a topic named at run time is no private parameter
                dynamic.append((arg.lineno, ast.get_source_segment(text, arg)))
    return found, dynamic, seen


def scan_module(text):
    """What one module uses: the whole module's names, and each top-level function's or
    class's (with those of the module's functions it calls) for the modules importing it."""
    tree = ast.parse(text)
    aliases, helpers, forwarding = _readers(tree)
    found, dynamic, seen = _scan([tree], text, aliases, helpers, forwarding)
    unknown = []
    for m in TILDE_LITERAL.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        if (line, m.group(2)) not in seen:
            unknown.append((line, "~" + m.group(2)))
    tops = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    own, calls = {}, {}
    for name, node in tops.items():
        own[name] = _scan([node], text, aliases, helpers, forwarding)[0]
        calls[name] = {c.func.id for c in ast.walk(node)
                       if isinstance(c, ast.Call) and isinstance(c.func, ast.Name) and c.func.id in tops}
    exports = {}
    for name in tops:
        todo, done = [name], set()
        while todo:
            n = todo.pop()
            if n not in done:
                done.add(n)
                todo.extend(calls[n])
        exports[name] = {kind: {p: (n, own[n][kind][p]) for n in sorted(done) for p in own[n][kind]}
                         for kind in KINDS}
    imports = [(node.module[len("borfeo_wiring."):], alias.name) for node in ast.walk(tree)
               if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("borfeo_wiring.")
               for alias in node.names]
    return {"found": found, "dynamic": dynamic, "unknown": unknown, "exports": exports, "imports": imports}


def scan_modules(modules):
    return {name: scan_module(text) for name, text in modules.items()}


def node_uses(scans, node):
    """{kind: {name: where}} for one node module (`scans`: scan_modules' result): its own
    names and its imported helpers'."""
    uses = {kind: {p: "%s.py:%d" % (node, line) for p, line in scans[node]["found"][kind].items()}
            for kind in KINDS}
    for module, name in scans[node]["imports"]:
        exported = scans[module]["exports"].get(name) if module in scans else None
        for kind in KINDS:
            for p, (fn, line) in (exported or {}).get(kind, {}).items():
                via = "" if fn == name else " via %s()" % name
                uses[kind].setdefault(p, "%s.py:%d, %s()%s" % (module, line, fn, via))
    return uses


# ---- the page ---------------------------------------------------------------------------
def _cells(line):
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def doc_sections(text):
    """({section: {kind: [names]}}, problems): the names in each `## node` section's tables."""
    sections, problems = {}, []
    section, kind, header = None, None, None
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("## "):
            section = line[3:].strip().strip("`")
            if section in sections:
                problems.append("docs/nodes.md:%d: a second ## %s" % (number, section))
            sections.setdefault(section, {k: [] for k in KINDS})
            header = None
            continue
        if not line.startswith("|"):
            header = None
            continue
        cells = _cells(line)
        if header is None:
            header = tuple(c.lower() for c in cells)
            kind = TABLES.get(header)
            if kind is None:
                problems.append("docs/nodes.md:%d: a table this test does not know (%s); headers: %s"
                                % (number, " | ".join(cells), "; ".join(" | ".join(h) for h in TABLES)))
            elif section is None:
                problems.append("docs/nodes.md:%d: a table before the first ## node section" % number)
            continue
        if kind is None or section is None or set(line) <= set("|-: "):
            continue
        sections[section][kind].extend(re.findall(r"`(~\w+)`", cells[0]))
    return sections, problems


# ---- the two together -------------------------------------------------------------------
def check(modules, nodes, doc_text, known_dynamic=KNOWN_DYNAMIC):
    """Every disagreement between the node modules (`modules`: {module name: source}) and the page."""
    sections, problems = doc_sections(doc_text)
    scans = scan_modules(modules)
    for section in sorted(set(sections) - set(nodes)):
        problems.append("docs/nodes.md: ## %s is not a node (nodes: %s)" % (section, ", ".join(sorted(nodes))))
    for module in sorted(modules):
        scan = scans[module]
        for line, name in scan["unknown"]:
            problems.append("%s.py:%d: %r is used in a way this test does not read (a parameter? a topic?)"
                            % (module, line, name))
        for line, source in scan["dynamic"]:
            if (module, source) not in known_dynamic:
                problems.append("%s.py:%d: a parameter name built at run time (%s): document what it reads "
                                "and add it to KNOWN_DYNAMIC" % (module, line, source))
    for node in sorted(nodes):
        uses = node_uses(scans, node)
        if node not in sections:
            problems.append("docs/nodes.md: no ## %s section" % node)
        documented = sections.get(node, {k: [] for k in KINDS})
        for kind in KINDS:
            names = documented[kind]
            for p in sorted({p for p in names if names.count(p) > 1}):
                problems.append("%s: %s is listed twice in docs/nodes.md" % (node, p))
            for p in sorted(set(uses[kind]) - set(names)):
                problems.append("%s: %s %s (%s) but is not in docs/nodes.md" % (node, p, WHAT[kind], uses[kind][p]))
            for p in sorted(set(names) - set(uses[kind])):
                problems.append("%s: %s is in docs/nodes.md but the code no longer %s" % (node, p, GONE[kind]))
    return problems


def repository():
    nodes = sorted(n for n in os.listdir(os.path.join(REPO, "nodes")) if not n.startswith("."))
    modules = {}
    for name in sorted(os.listdir(WIRING)):
        if name.endswith(".py"):
            with open(os.path.join(WIRING, name), encoding="utf-8") as f:
                modules[name[:-3]] = f.read()
    with open(DOC, encoding="utf-8") as f:
        doc = f.read()
    return modules, nodes, doc


# ---- the tests --------------------------------------------------------------------------
def test_every_entry_point_has_its_module():
    modules, nodes, _ = repository()
    assert {"camera_node", "health_monitor", "optimizer_node", "robot_bridge", "run_recorder", "scorer_node",
            "sim_nikola", "web_node"} <= set(nodes)
    assert [n for n in nodes if n not in modules] == []


def test_every_node_parameter_is_documented_and_every_documented_one_is_used():
    modules, nodes, doc = repository()
    assert check(modules, nodes, doc) == []


def test_the_names_built_at_run_time_are_still_there():
    """A KNOWN_DYNAMIC entry the code no longer has would excuse a future one unseen."""
    modules, _, _ = repository()
    found = {(module, source) for module, scan in scan_modules(modules).items() for _, source in scan["dynamic"]}
    assert set(KNOWN_DYNAMIC) - found == set()


def test_the_scan_sees_helpers_aliases_writes_and_topics():
    """What the real nodes use through each path the scan follows (a scan finding nothing
    would otherwise only show as the page's rows being reported as unused)."""
    modules, _, _ = repository()
    scans = scan_modules(modules)
    bridge = node_uses(scans, "robot_bridge")
    assert {"~robot_file", "~expression_file", "~runs_root", "~lease_ttl"} <= set(bridge["read"])
    camera = node_uses(scans, "camera_node")
    assert {"~exposure", "~white_balance", "~focus", "~zoom", "~source"} <= set(camera["read"])
    sim = node_uses(scans, "sim_nikola")
    assert {"~face_file", "~lens_cap", "~freeze"} <= set(sim["read"])         # p passed into VirtualCamera
    assert set(sim["topic"]) == {"~last_command", "~command_count", "~refused_count"}
    web = node_uses(scans, "web_node")
    assert set(web["written"]) == {"~bound_port"}
    assert "~runs_root" in web["read"] and "~robot_file" not in web["read"]


FAKE_PARAMS = '''
import rospy

def runs_root():
    return rospy.get_param("~runs_root", "~/runs")

def load_library(root=None):
    return root or runs_root(), rospy.get_param("~expression_file", "")
'''

FAKE_NODE = '''
import rospy
from borfeo_wiring.fake_params import load_library

def optional(name):
    value = rospy.get_param(name, None)
    return None if value in (None, "", -1) else value

def main():
    p = rospy.get_param
    rate = p("~rate", 10.0)
    zoom = optional("~zoom")
    rospy.set_param("~bound_port", 8080)
    rospy.Publisher("~count", object)
    what = rospy.get_param("~" + rate, 0)
    print("~stray")
    return load_library(), zoom, what
'''

FAKE_DOC = '''# Node parameters

## fake_node

| parameter | default | what it is |
|---|---|---|
| `~rate` | `10.0` | Hz |
| `~gone` | `1` | a parameter the code no longer reads |

## not_a_node

Text only.
'''


def test_the_checker_reports_what_is_missing_unused_or_unknown():
    problems = check({"fake_node": FAKE_NODE, "fake_params": FAKE_PARAMS}, ["fake_node"], FAKE_DOC)
    assert problems == [
        "docs/nodes.md: ## not_a_node is not a node (nodes: fake_node)",
        "fake_node.py:16: '~stray' is used in a way this test does not read (a parameter? a topic?)",
        'fake_node.py:15: a parameter name built at run time ("~" + rate): document what it reads and add it '
        'to KNOWN_DYNAMIC',
        "fake_node: ~expression_file is read (fake_params.py:8, load_library()) "
        "but is not in docs/nodes.md",
        "fake_node: ~runs_root is read (fake_params.py:5, runs_root() via load_library()) but is not in docs/nodes.md",
        "fake_node: ~zoom is read (fake_node.py:12) but is not in docs/nodes.md",
        "fake_node: ~gone is in docs/nodes.md but the code no longer reads it",
        "fake_node: ~bound_port is written (rospy.set_param) (fake_node.py:13) but is not in docs/nodes.md",
        "fake_node: ~count is a private topic (fake_node.py:14) but is not in docs/nodes.md",
    ]


def test_a_fully_documented_fake_node_passes():
    doc = FAKE_DOC.replace("## not_a_node\n\nText only.\n", "").replace(
        "| `~gone` | `1` | a parameter the code no longer reads |\n",
        "| `~zoom` | unset | zoom |\n| `~expression_file` | `\"\"` | poses |\n| `~runs_root` | `~/runs` | runs |\n") + (
        "\n| parameter | what it holds |\n|---|---|\n| `~bound_port` | the port |\n"
        "\n| private topic | type | what it carries |\n|---|---|---|\n| `~count` | `x` | a count |\n")
    node = FAKE_NODE.replace('    print("~stray")\n', "")
    known = {("fake_node", '"~" + rate'): "a test"}
    assert check({"fake_node": node, "fake_params": FAKE_PARAMS}, ["fake_node"], doc, known) == []
