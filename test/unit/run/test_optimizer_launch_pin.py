"""The launch's optimizer proposes what it proposed when the pin was made: the first 30
proposals for three seeds on a fixed objective (test/fixtures/optimizer/). A change that
moves them changes the product; regenerate the pin only for a change measured to be better
(docs/benchmarks.md), with make_launch_proposals.py. Both make them on numpy's AVX2 kernels,
so the pin holds on CPUs with AVX-512 too (the maker's docstring says why)."""
import json
import os

import pytest

from helpers import REPO

FIXTURES = os.path.join(REPO, "test", "fixtures", "optimizer")


def load_maker():
    import importlib.util
    spec = importlib.util.spec_from_file_location("make_launch_proposals",
                                                  os.path.join(FIXTURES, "make_launch_proposals.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_launch_settings_propose_as_pinned(seed):
    with open(os.path.join(FIXTURES, "launch_proposals.json")) as f:
        pinned = json.load(f)["seeds"][str(seed)]
    made = load_maker().proposals_on_avx2(seed)
    assert [p["phase"] for p in made] == [p["phase"] for p in pinned]
    for k, (got, want) in enumerate(zip(made, pinned)):
        assert got["params"] == want["params"], "proposal %d of seed %d moved" % (k, seed)
