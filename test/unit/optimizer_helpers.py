"""What the optimizer tests share: Nikola's 12-dimension space and a bump told to an optimizer."""
import numpy as np

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
SPAN = np.array([b[1] - b[0] for b in SPACE.bounds], dtype=float)


def fill(opt, n, seed=0, width=20.0, at=0.63, centre_first=True):
    """n told points on a bump (exp(-width * squared distance), box-scaled) around
    the point `at` of the way across the box: its centre first (the best seen) and
    random points, or random points only. Returns the centre."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in SPACE.bounds], dtype=float)
    hi = np.array([b[1] for b in SPACE.bounds], dtype=float)
    centre = SPACE.repaired([int(v) for v in lo + at * (hi - lo)])
    pts = [centre] if centre_first else []
    pts += [SPACE.repaired([int(rng.integers(a, b + 1)) for a, b in SPACE.bounds]) for _ in range(n - len(pts))]
    ys = [float(np.exp(-width * np.sum(((np.array(p, dtype=float) - centre) / (hi - lo)) ** 2))) for p in pts]
    opt.tell_many(pts, ys)     # one fit
    return centre
