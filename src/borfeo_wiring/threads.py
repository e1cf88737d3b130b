"""One math thread per node.

The nodes share two cores with each other (camera rendering, scoring, GP
fits). Multi-threaded BLAS in that crowd spins and waits: a 100-point GP fit
took 4.6 s in the optimizer node instead of 0.15 s. Call this before numpy,
scipy, torch or OpenCV are imported; an explicit environment value wins.
"""

import os

_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
              "OPENCV_FOR_THREADS_NUM")


def single_threaded_math():
    for name in _VARIABLES:
        os.environ.setdefault(name, "1")
