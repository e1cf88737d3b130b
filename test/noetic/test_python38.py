"""ROS Noetic (Ubuntu 20.04, Python 3.8) without a Noetic machine.

Two checks, run by tools/run_tests.sh as their own step (they need vermin and
the package registry, so they stay out of the offline core tests):

1. the code needs no Python newer than 3.8: `vermin -t=3.8-` over src/,
   nodes/, scripts/ (no .py extension: passed by name), test/, benchmarks/
   and tools/, with annotations evaluated;
2. requirements-noetic.txt resolves for Python 3.8 on manylinux x86_64 with
   binary wheels only (`pip install --dry-run --report`, metadata only), every
   pin at its own version; requirements-noetic-nodeps.txt has cp38 wheels too.

The registry is asked with pip's configuration files switched off
(PIP_CONFIG_FILE=/dev/null): a local wheel folder or mirror index would hide
what a Noetic machine gets, and local file indexes carry no Requires-Python.

    .venv/bin/python -m pytest test/noetic -q
"""

import glob
import json
import os
import subprocess
import sys

from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet
from packaging.utils import canonicalize_name, parse_wheel_filename

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NOETIC = os.path.join(REPO, "requirements-noetic.txt")
NOETIC_NODEPS = os.path.join(REPO, "requirements-noetic-nodeps.txt")
TARGET = ["--python-version", "3.8", "--only-binary=:all:", "--platform", "manylinux2014_x86_64",
          "--implementation", "cp"]
# In requirements.txt for CI only: not needed on the robot's machine.
NOT_ON_NOETIC = {"vermin", "ruff"}   # CI-only tools: the code check and the linter


def vermin_paths():
    """Every place Python code lives; the extension-less nodes and scripts by name."""
    dirs = [os.path.join(REPO, d) for d in ("src", "test", "benchmarks", "tools")]
    files = sorted(glob.glob(os.path.join(REPO, "nodes", "*")) + glob.glob(os.path.join(REPO, "scripts", "*")))
    return [d for d in dirs if os.path.isdir(d)] + [f for f in files if os.path.isfile(f)]


def vermin(paths):
    cmd = [sys.executable, "-c", "import sys, vermin; sys.exit(vermin.main())", "-t=3.8-", "--no-tips", "--violations",
           "--eval-annotations", "--no-parse-comments"] + paths
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)


def pins(path):
    """{canonical name: Requirement} of a requirements file (comments and options skipped)."""
    out = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line and not line.startswith("-"):
                req = Requirement(line)
                out[canonicalize_name(req.name)] = req
    return out


def registry_env():
    env = dict(os.environ, PIP_CONFIG_FILE=os.devnull, PIP_DISABLE_PIP_VERSION_CHECK="1")
    for var in ("PIP_FIND_LINKS", "PIP_INDEX_URL", "PIP_EXTRA_INDEX_URL", "PIP_NO_INDEX"):
        env.pop(var, None)
    if "PIP_CERT" not in env and os.path.exists("/etc/ssl/certs/ca-certificates.crt"):
        env["PIP_CERT"] = "/etc/ssl/certs/ca-certificates.crt"  # Debian's bundle (a proxy's CA may be in it)
    return env


def resolve(tmp_path, args):
    """pip's --report of a dry-run install for Python 3.8 (downloads metadata, installs nothing)."""
    report = tmp_path / "report.json"
    cmd = [sys.executable, "-m", "pip", "install", "--dry-run", "--ignore-installed", "-q",
           "--target", str(tmp_path / "target"), "--report", str(report)] + TARGET + args
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True,
                          env=registry_env(), timeout=300)
    assert done.returncode == 0, "pip cannot resolve for Python 3.8:\n" + done.stdout[-4000:]
    with open(str(report)) as f:
        return {canonicalize_name(i["metadata"]["name"]): i for i in json.load(f)["install"]}


def test_the_code_needs_no_python_newer_than_3_8():
    paths = vermin_paths()
    assert any(p.endswith(os.sep + "optimizer_node") for p in paths)  # the extension-less files are passed
    done = vermin(paths)
    assert done.returncode == 0, done.stdout


def test_vermin_catches_newer_code_in_an_extensionless_node(tmp_path):
    node = tmp_path / "some_node"
    node.write_text("#!/usr/bin/env python3\nimport functools\n\n\n@functools.cache\ndef f(x: list[int]):\n"
                    "    return x\n")
    done = vermin([str(node)])
    assert done.returncode != 0, done.stdout
    assert "functools.cache" in done.stdout and "Target versions not met" in done.stdout


def test_the_noetic_set_lists_every_dependency_of_the_main_set():
    main = set(pins(os.path.join(REPO, "requirements.txt")))
    assert main - set(pins(NOETIC)) - NOT_ON_NOETIC == set()
    nodeps = set(pins(os.path.join(REPO, "requirements-nodeps.txt")))
    assert nodeps == set(pins(NOETIC_NODEPS))


def test_every_noetic_requirement_is_pinned_to_one_version():
    for path in (NOETIC, NOETIC_NODEPS):
        for _name, req in pins(path).items():
            specs = list(req.specifier)
            assert len(specs) == 1 and specs[0].operator == "==", "%s: %s is not pinned with ==" % (path, req)


def test_the_noetic_requirements_resolve_for_python_3_8(tmp_path):
    wanted = pins(NOETIC)
    got = resolve(tmp_path, ["-r", NOETIC])
    py38 = "3.8.10"  # Ubuntu 20.04's Python
    for name, req in wanted.items():
        assert name in got, "%s is not in the resolution" % name
        version = got[name]["metadata"]["version"]
        assert req.specifier.contains(version), "%s resolved to %s, pinned %s" % (name, version, req)
    for name, item in got.items():
        url = item["download_info"]["url"]
        assert url.endswith(".whl"), "%s comes as %s, not a wheel" % (name, url)
        requires = item["metadata"].get("requires_python")
        if requires:
            assert SpecifierSet(requires).contains(py38), "%s %s requires Python %s" % (
                name, item["metadata"]["version"], requires)
    assert got["numpy"]["metadata"]["version"].startswith("1.24.")  # cv_bridge wants numpy 1.x


def test_the_noetic_nodeps_wheels_exist_for_python_3_8(tmp_path):
    wanted = pins(NOETIC_NODEPS)
    got = resolve(tmp_path, ["--no-deps", "--ignore-requires-python", "-r", NOETIC_NODEPS])
    assert set(got) == set(wanted)
    for name, req in wanted.items():
        assert req.specifier.contains(got[name]["metadata"]["version"])
        wheel = got[name]["download_info"]["url"].rsplit("/", 1)[-1]
        tags = parse_wheel_filename(wheel)[3]
        assert any(t.interpreter in ("py3", "cp38") and t.abi in ("none", "abi3", "cp38") for t in tags), wheel
