"""How honest the graded mesh's estimates are on layers: each point's value and estimate on the default
mesh (the sweep's first two levels, 2 and 4 panels per decade) and one level finer (4 and 8), against a
reference on levels 8 and 16 (which also reach 2× farther, GradedMesh.reach) and, with --farther, on
the default mesh with the reach doubled: the actual error over the estimate must stay below 1.

    python benchmarks/layers_graded_honesty.py [--thickness 0.03,0.3,3,30] [--upsilon 1] [--speeds 0.01,1,100]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import softridge_cli.nonlinear.graded.mesh as mesh_module
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver


def chain(h: float, upsilon: float, speeds, per_decade: int, zone: float):
    """Δθ (value, estimate) of the front line at each speed, continued from rest in one chain."""
    saved = mesh_module.LAYER_ZONE
    mesh_module.LAYER_ZONE = zone
    try:
        solver = GradedSolver(0.5, upsilon, upsilon, GradedMesh(v_max=max(speeds), thickness=h, per_decade=per_decade))
        assert solver.prepare() is None
        out = []
        for v in sorted(speeds):
            got = solver.solve(v, lines=("front",))
            out.append(got.lines["front"]["delta_theta"] if got.success else (math.nan, math.nan))
        return out, solver.unknowns
    finally:
        mesh_module.LAYER_ZONE = saved


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--thickness", default="0.03,0.3,3,30")
    ap.add_argument("--upsilon", type=float, default=1.0)
    ap.add_argument("--speeds", default="0.01,1,100")
    args = ap.parse_args()
    speeds = [float(v) for v in args.speeds.split(",")]
    print(f"Upsilon = {args.upsilon:g} gamma, n = 0.5; actual error / estimate against levels 8 and 16 (which reach 2x farther)")
    print(f"{'h0':>6} {'v':>7} {'delta_theta 8/16':>16} {'its est':>8} {'est 2/4':>9} {'ratio':>6} {'est 4/8':>9} {'ratio':>6}  time")
    zone = mesh_module.LAYER_ZONE
    for h in (float(x) for x in args.thickness.split(",")):
        start = time.perf_counter()
        ref, _ = chain(h, args.upsilon, speeds, 8, zone)
        coarse, _ = chain(h, args.upsilon, speeds, 2, zone)
        fine, _ = chain(h, args.upsilon, speeds, 4, zone)
        took = time.perf_counter() - start
        for v, r, c, f in zip(sorted(speeds), ref, coarse, fine):
            rc, rf = abs(c[0] - r[0]) / c[1], abs(f[0] - r[0]) / f[1]
            print(f"{h:>6g} {v:>7g} {r[0]:>16.10f} {r[1]:>8.1e} {c[1]:>9.2e} {rc:>6.2f} {f[1]:>9.2e} {rf:>6.2f}  {took:.0f} s",
                  flush=True)


if __name__ == "__main__":
    main()
