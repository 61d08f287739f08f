"""Benchmark of the linear theory: time per speed point and per profile point.

Medians of repeated runs, measured in one process; ratios are within this run.
Run with `make bench`.
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.substrate import HalfSpace, Layer


def median_time(fn, repeat=7):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    print("linear theory, one speed point (delta_theta + delta_theta_P), median of 7")
    print(f"{'substrate':>12} {'n':>5} {'v/v*':>8} {'ms/point':>9} {'evals':>7}")
    for sub, label in ((HalfSpace(), "half-space"), (Layer(1.0), "layer h=1")):
        for n in (0.3, 0.5, 0.9):
            for v in (1e-4, 1.0, 1e4):
                t = LinearTheory(LinearProblem(n, 10.0, math.pi / 2, sub))
                dt = median_time(lambda: t.solve(v))
                print(f"{label:>12} {n:>5} {v:>8.0e} {1e3 * dt:>9.2f} {t.solve(v).nfev:>7d}")
    print()
    print("profiles: phi(x) and h(x) at 100 points, median of 3")
    t = LinearTheory(LinearProblem(0.5, 10.0, math.pi / 2))
    x = np.linspace(-30, 30, 100)
    for v in (0.0, 1.0, 100.0):
        dt = median_time(lambda: t.profile(v, x), repeat=3)
        print(f"  v = {v:>6} v*: {1e3 * dt / x.size:.2f} ms per x point")


if __name__ == "__main__":
    main()
