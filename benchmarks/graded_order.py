"""The graded mesh's order test (nonlinear/graded/orders.py, `order_bound`) against meshes four times finer.

For constant and strain-dependent tensions from Υ = 0.6γ to 1e4γ and n = 0.05 to 0.9, each line is
solved on 2, 3, 4, 6, 8 and 16 panels per decade (the 16 the reference; 8 at n = 0.9) at 0.01 … 100
v* (continued in v), both signs. Per quantity (Δθ, and θ_S where it moves) the table gives, for the
triples (2, 3, 4) (the default mesh) and (4, 6, 8) (its refinement), how often the three values pass
the order test, the worst ratio of the finest's actual error to the tested bound where they pass
(≤ 1: honest), and how much tighter the bound is than the plain change from the coarsest level.
Values whose changes lie within rounding (below 1e-11 rad, NEWTON_ATOL) are left out: there the bound
is NEWTON_ATOL. What the mesh ends could miss (the same on every level) is not part of this test.

Usage: python benchmarks/graded_order.py [case,case,…]   (about 15 minutes for all; `make stress`)
"""

from __future__ import annotations

import sys
import time

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.nonlinear.graded import (NEWTON_ATOL, GradedLine, GradedMesh, GradedStrainLine,  # noqa: E402
                                           _line_values, order_bound)
from softridge_cli.surfaces import SurfaceEnergy  # noqa: E402

SPEEDS = [0.01, 0.1, 1.0, 10.0, 100.0]
# name → (n, (liquid side, vapour side) tensions or energies (g0, g1, g2), speeds); the seed and stress scenes
CASES = {
    "U=1": (0.5, (1.0, 1.0), SPEEDS),
    "U=0.9/1.3": (0.5, (0.9, 1.3), SPEEDS),
    "U=0.6": (0.5, (0.6, 0.6), [0.01, 0.03, 0.1]),   # critical speed 0.134 v*
    "U=10": (0.5, (10.0, 10.0), SPEEDS),
    "U=1e4": (0.5, (1e4, 1e4), SPEEDS),
    "U=1, n=0.3": (0.3, (1.0, 1.0), SPEEDS),
    "U=2, n=0.75": (0.75, (2.0, 2.0), SPEEDS),
    "U=10, n=0.05": (0.05, (10.0, 10.0), SPEEDS),
    "U=10, n=0.9": (0.9, (10.0, 10.0), [0.01, 1.0, 100.0]),
    "working": (0.5, ((5.0, 4.5, 10.0), (5.5, 5.5, 10.0)), SPEEDS),
    "symmetric": (0.5, ((5.0, 5.0, 10.0), (5.0, 5.0, 10.0)), SPEEDS),
    "shuttleworth-strong": (0.5, ((2.5, -1.0, 5.0), (3.0, 3.0, 5.0)), [0.01, 0.1, 1.0, 3.0]),   # rear v_c ≈ 5 v*
}
LEVELS = (2, 3, 4, 6, 8, 16)
TRIPLES = ((2, 3, 4), (4, 6, 8))


def values(n, sides, speeds, per_decade) -> dict:
    """(speed, quantity) → value of the front line on one mesh (rear lines: the front at −v)."""
    mesh = GradedMesh(v_max=max(speeds))
    if isinstance(sides[0], tuple):
        line = GradedStrainLine(n, SurfaceEnergy(*sides[0]), SurfaceEnergy(*sides[1]), mesh, per_decade)
    else:
        line = GradedLine(n, sides[0], sides[1], mesh, per_decade)
    st = line.solve(0.0)
    assert st.success, st.message
    rest = _line_values(st, "front")
    out = {}
    for sign in (1.0, -1.0):
        z = st.state
        line.forget_factors()
        for v in speeds:
            got = line.solve(sign * v, z)
            assert got.success, f"{per_decade} per decade, v = {sign * v}: {got.message}"
            z = got.state
            d = _line_values(got, "front")
            out[(sign * v, "delta_theta")] = d["theta"] - rest["theta"]
            out[(sign * v, "theta_s")] = d["theta_s"]
    return out


def main(names) -> None:
    print(f"{'case':>20} {'triple':>9} {'tested':>9} {'worst error/bound':>17} {'bound/plain change':>18}"
          f" {'levels (s)':>30}")
    worst_all = 0.0
    for name in names:
        n, sides, speeds = CASES[name]
        levels = LEVELS if n < 0.8 else LEVELS[:-1]   # n = 0.9: 8 per decade is the reference (6000 unknowns)
        got, times = {}, []
        for pd in levels:
            t0 = time.perf_counter()
            got[pd] = values(n, sides, speeds, pd)
            times.append(time.perf_counter() - t0)
        ref = got[levels[-1]]
        for triple in TRIPLES:
            if triple[-1] >= levels[-1]:
                continue
            c, m, f = (got[k] for k in triple)
            passed, total, worst, tight = 0, 0, 0.0, []
            for key in ref:
                if abs(c[key] - f[key]) < 10.0 * NEWTON_ATOL:   # within rounding: nothing to test
                    continue
                total += 1
                bound = order_bound(c[key], m[key], f[key], triple, 4)
                if bound < abs(c[key] - f[key]):   # the order test passed
                    passed += 1
                    worst = max(worst, abs(f[key] - ref[key]) / bound)
                    tight.append(bound / abs(c[key] - f[key]))
            worst_all = max(worst_all, worst)
            span = f"{min(tight):.3f}-{max(tight):.3f}" if tight else "-"
            print(f"{name:>20} {str(triple):>9} {passed:>4}/{total:<4} {worst:>17.3f} {span:>18}"
                  f" {' '.join(f'{t:.1f}' for t in times):>30}", flush=True)
    print(f"worst error/bound over all cases: {worst_all:.3f} (≤ 1: the tested bounds hold)")


if __name__ == "__main__":
    main(sys.argv[1].split(",") if len(sys.argv) > 1 else list(CASES))
