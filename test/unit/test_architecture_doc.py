"""docs/architecture.md's layer table is the imports as they are.

The table's rows name a layer, the code it holds (folders and files) and the
layers it may import. Every .py file of src/, every file of nodes/ and scripts/
and every .py of benchmarks/ is read (code_imports, the walker
test_core_imports uses too; imports inside functions count); each import of
borfeo_ros, borfeo_wiring or borfeo_web is resolved to the file it names and
so to a layer. The test fails naming the file, the line and the import when
code imports a layer its row does not allow, when a file of src/ belongs to
no row, and when the table claims a dependency that no code has.

The links of README.md and docs/ are checked too: every relative link names
a file that exists, and a #fragment a heading of it.
"""
import os
import re

from code_imports import PACKAGES, REPO, SRC, all_modules, import_statements, owning_module

DOC = os.path.join(REPO, "docs", "architecture.md")
LAYER_HEADER = ("layer", "code", "may import")
SCRIPT_FOLDERS = ("nodes", "scripts")       # files without .py: command lines in Python


def layer_table(text):
    """[(layer, [code paths], [layers it may import])] of the first table whose header begins
    with LAYER_HEADER. Names are the `backticked` words of each cell; '-' is none."""
    rows, header = [], None
    for line in text.splitlines():
        if not line.startswith("|"):
            if header is not None and rows:
                break
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            if tuple(c.lower() for c in cells[:3]) == LAYER_HEADER:
                header = cells
            continue
        if set(cells[0]) <= set("-: "):
            continue
        names = [re.findall(r"`([^`]+)`", c) for c in cells[:3]]
        assert len(names[0]) == 1, "a layer row names one `layer`: %s" % line
        rows.append((names[0][0], names[1], names[2]))
    return rows


def code_files(repo, path):
    """The files a code cell's path holds: a file itself, or under a folder the .py files
    (every file of nodes/ and scripts/)."""
    full = os.path.join(repo, path)
    if os.path.isfile(full):
        return [full]
    found = []
    for d, dirs, files in os.walk(full):
        dirs[:] = sorted(x for x in dirs if x != "__pycache__")
        script_folder = os.path.relpath(d, repo).split(os.sep)[0] in SCRIPT_FOLDERS
        found.extend(os.path.join(d, f) for f in sorted(files) if f.endswith(".py") or script_folder)
    return found


def module_name(repo, src, path):
    """A file's module name: its import name under src/, else its path as dots (a script)."""
    base = src if path.startswith(src + os.sep) else repo
    name = os.path.relpath(path, base).replace(os.sep, ".")
    name = name[:-3] if name.endswith(".py") else name
    return name[:-len(".__init__")] if name.endswith(".__init__") else name


def layer_problems(rows, repo, src, modules):
    """The table against the code: (wrong imports, unowned src files, claimed dependencies no code has)."""
    owner = {}                          # file -> layer: the row with the longest path that holds it
    for layer, paths, _ in rows:
        for p in paths:
            assert os.path.exists(os.path.join(repo, p)), "the layer table names %s, which does not exist" % p
            for f in code_files(repo, p):
                if f not in owner or len(p) > owner[f][1]:
                    owner[f] = (layer, len(p))
    owner = {f: layer for f, (layer, _) in owner.items()}
    allowed = {layer: set(may) for layer, _, may in rows}
    unknown = sorted("%s may import %s, which is no layer of the table" % (layer, m)
                     for layer, may in allowed.items() for m in may if m not in allowed)
    assert unknown == [], unknown
    unowned = sorted(os.path.relpath(p, repo) for p in modules.values() if p not in owner)
    wrong, seen = set(), set()
    for path, layer in sorted(owner.items()):
        name = module_name(repo, src, path)
        for imported, line in import_statements(name, path, modules):
            if imported.split(".")[0] not in PACKAGES:
                continue
            target = owning_module(imported, modules)
            if target is None:
                continue                # not our code (a name the package does not have fails at run time)
            to = owner.get(modules[target])
            if to is None or to == layer:
                continue
            seen.add((layer, to))
            if to not in allowed[layer]:
                wrong.add("%s:%d imports %s: layer %s may not import %s (docs/architecture.md)"
                          % (os.path.relpath(path, repo), line, target, layer, to))
    unused = sorted("the table says %s imports %s; no code of %s does" % (layer, m, layer)
                    for layer, may in allowed.items() for m in sorted(may) if (layer, m) not in seen)
    return sorted(wrong), unowned, unused


def _rows():
    with open(DOC) as f:
        return layer_table(f.read())


def test_the_layer_table_is_there_and_holds_the_packages():
    rows = _rows()
    layers = [r[0] for r in rows]
    assert len(layers) == len(set(layers)) and len(layers) >= 8, layers
    named = {p.rstrip("/") for _, paths, _ in rows for p in paths}
    assert {"src/borfeo_wiring", "src/borfeo_web", "src/borfeo_ros/run", "nodes", "scripts"} <= named


def test_code_imports_only_the_layers_the_table_allows():
    wrong, _, _ = layer_problems(_rows(), REPO, SRC, all_modules())
    assert wrong == []


def test_every_module_of_src_is_in_a_layer():
    _, unowned, _ = layer_problems(_rows(), REPO, SRC, all_modules())
    assert unowned == []


def test_every_dependency_the_table_claims_is_in_the_code():
    _, _, unused = layer_problems(_rows(), REPO, SRC, all_modules())
    assert unused == []


def test_the_check_finds_a_wrong_import_an_unowned_module_and_a_claim_no_code_has(tmp_path):
    table = ("| layer | code | may import | holds |\n|---|---|---|---|\n"
             "| `low` | `src/borfeo_ros/low/` | - | x |\n"
             "| `high` | `src/borfeo_ros/high/`, `scripts/` | `low` | y |\n")
    for folder, text in (("src/borfeo_ros/low", "def f():\n    from borfeo_ros.high.h import X\n"),
                         ("src/borfeo_ros/high", "X = 1\n"), ("src/borfeo_ros/other", "")):
        os.makedirs(str(tmp_path / folder))
        (tmp_path / folder / (folder[-1] + ".py")).write_text(text)
    (tmp_path / "scripts").mkdir()
    (tmp_path / "scripts" / "tool").write_text("#!/usr/bin/env python3\nimport borfeo_ros.high.h\n")
    src = str(tmp_path / "src")
    modules = {"borfeo_ros.%s.%s" % (p, p[-1]): os.path.join(src, "borfeo_ros", p, p[-1] + ".py")
               for p in ("low", "high", "other")}
    wrong, unowned, unused = layer_problems(layer_table(table), str(tmp_path), src, modules)
    assert wrong == ["src/borfeo_ros/low/w.py:2 imports borfeo_ros.high.h: layer low may not import high "
                     "(docs/architecture.md)"]
    assert unowned == ["src/borfeo_ros/other/r.py"]
    assert unused == ["the table says high imports low; no code of high does"]


# ---- links -----------------------------------------------------------------------------------

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path):
    with open(path) as f:
        text = re.sub(r"```.*?```", "", f.read(), flags=re.S)
    return {slug(m) for m in re.findall(r"^#+\s+(.+?)\s*$", text, re.M)}


def pages():
    docs = os.path.join(REPO, "docs")
    return [os.path.join(REPO, "README.md")] + sorted(
        os.path.join(docs, f) for f in os.listdir(docs) if f.endswith(".md"))


def test_every_link_of_the_readme_and_the_docs_resolves():
    broken = []
    for page in pages():
        with open(page) as f:
            text = re.sub(r"```.*?```", "", f.read(), flags=re.S)
        for target in LINK.findall(text):
            if re.match(r"[a-z]+:", target):
                continue                # http(s), mailto: not this test's
            path, _, fragment = target.partition("#")
            full = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
            where = "%s: %s" % (os.path.relpath(page, REPO), target)
            if not os.path.exists(full):
                broken.append(where + " (no such file)")
            elif fragment and full.endswith(".md") and fragment not in anchors(full):
                broken.append(where + " (no such heading)")
    assert broken == []


def test_the_slugs_are_githubs():
    assert slug("A trial, end to end") == "a-trial-end-to-end"
    assert slug("`optimize.launch`: its arguments") == "optimizelaunch-its-arguments"
    assert slug("camera_node") == "camera_node" and slug("The py-feat scorer's venv") == "the-py-feat-scorers-venv"


def test_running_md_lists_every_argument_of_optimize_launch_with_its_default():
    """docs/running.md's argument table is the launch file's <arg> docs (regenerate it from them)."""
    import xml.etree.ElementTree as ET
    launch = ET.parse(os.path.join(REPO, "launch", "optimize.launch")).getroot()
    args = {a.get("name"): a.get("default").replace("$(env HOME)", "~") for a in launch.findall("arg")
            if a.get("doc") is not None and a.get("value") is None}
    with open(os.path.join(REPO, "docs", "running.md")) as f:
        rows = re.findall(r"^\| `([^`]+)` \| `([^`]*)` \|", f.read(), re.M)
    assert dict(rows) == args and len(rows) == len(args)
