"""Paths shared by the core tests, and the loader of a benchmark script."""
import importlib.util
import os

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NIKOLA = os.path.join(REPO, "config", "nikola.yaml")
EXPRESSIONS = os.path.join(REPO, "config", "expressions.yaml")
TINY = os.path.join(REPO, "test", "fixtures", "robots", "tiny_face.yaml")


def load_benchmark(name):
    """benchmarks/<name>.py as a module of its own (a script, not a package module), for its tests."""
    spec = importlib.util.spec_from_file_location(name + "_under_test", os.path.join(REPO, "benchmarks", name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
