"""benchmarks/babble_reach.py: the neighbours it re-films around a babble's best pose."""
import numpy as np

from helpers import load_benchmark

BR = load_benchmark("babble_reach")

BOUNDS = [(0, 255), (0, 140), (-255, 255)]


def test_one_axis_moves_cover_every_axis_on_the_grid_and_two_axis_moves_change_at_most_two():
    best = [255, 70, 0]
    ones, pairs = BR.neighbours(best, BOUNDS, 50, np.random.default_rng(0))
    per_axis = {i: set() for i in range(len(BOUNDS))}
    for p in ones:
        [i] = [k for k in range(len(best)) if p[k] != best[k]]
        per_axis[i].add(p[i])
    for i, (lo, hi) in enumerate(BOUNDS):
        grid = set(np.linspace(lo, hi, BR.GRID).round().astype(int).tolist())
        assert per_axis[i] == grid - {best[i]}     # the grid, the value it has left out
    assert len(ones) == sum(len(v) for v in per_axis.values())
    assert len(pairs) == 50
    for p in pairs:
        assert sum(a != b for a, b in zip(p, best)) <= 2
        assert all(lo <= v <= hi for v, (lo, hi) in zip(p, BOUNDS))
    assert any(sum(a != b for a, b in zip(p, best)) == 2 for p in pairs)
