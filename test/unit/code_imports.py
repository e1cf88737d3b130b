"""What borfeo's code imports, read from its import statements (ast): the one walker
that test_core_imports (the import rules) and test_architecture_doc (the layer table
of docs/architecture.md) share.

Imports inside functions count: a lazy import is still a dependency.
"""
import ast
import os

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SRC = os.path.join(REPO, "src")
CORE, WIRING, WEB = "borfeo_ros", "borfeo_wiring", "borfeo_web"
PACKAGES = (CORE, WIRING, WEB)


def within(name, prefix):
    """`name` is the module `prefix` or one inside it."""
    return name == prefix or name.startswith(prefix + ".")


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


def all_modules():
    """{module name: path} of every module of the three packages."""
    mods = {}
    for package in PACKAGES:
        mods.update(package_modules(package))
    return mods


def static_imports(name, path, modules=None):
    """Every module an import statement of ``path`` names (absolute), at any depth of the code.

    ``from pkg import sub`` names pkg.sub only when sub is one of ``modules``
    (importing a submodule runs its package's __init__, but that is not a
    dependency on what the __init__ defines).
    """
    return {imported for imported, _ in import_statements(name, path, modules)}


def import_statements(name, path, modules=None):
    """[(module named, line)] of every import statement of ``path``, as static_imports resolves them."""
    package = name if path.endswith("__init__.py") else name.rsplit(".", 1)[0]
    with open(path) as f:
        tree = ast.parse(f.read(), path)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((a.name, node.lineno) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                base = base + "." + node.module if node.module else base
            else:
                base = node.module
            subs = {base + "." + a.name for a in node.names if a.name != "*"}
            if modules is None or not subs or not subs <= set(modules):
                out.append((base, node.lineno))
            out.extend((s, node.lineno) for s in sorted(subs))
    return out


def owning_module(imported, modules):
    """The module of ``modules`` that ``imported`` (a module, or a name inside one) lives in, or None."""
    name = imported
    while name not in modules and "." in name:
        name = name.rsplit(".", 1)[0]
    return name if name in modules else None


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
