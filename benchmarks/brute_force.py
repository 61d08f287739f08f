"""The isolated line at Υ = γ (n = ½, θ = 90°) by brute force, beside the graded mesh's value and
estimate: raw line pairs on the periodic grid, with no tail correction and no drop traction, so
none of the graded mesh's formulation and none of the periodic path's tail model enter.

- Δ → 0: at R = 10 and 20 γ/G on spacings 0.01 … 7.8e-5 γ/G (up to 10⁶ points), Richardson fits
  on the finest spacings with the powers (½, 1), (½, 1, 3/2), (½, 1, 3/2, 2) and (½, 1, Δ ln Δ).
  Their spread is the brute force's uncertainty.
- R → ∞: at Δ = 0.005 on R = 10 … 320 γ/G, the sequence summed geometrically with its last ratio.
  The R and Δ dependences separate (checked at Δ = 0.0025).

Usage: python benchmarks/brute_force.py [speeds, default 1,10]   (a few minutes a speed)
"""

from __future__ import annotations

import sys
import time

import numpy as np

from softridge_cli.nonlinear import NonlinearProblem, NonlinearSolver
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
from softridge_cli.surfaces import SurfaceEnergy

N_EXP, U = 0.5, 1.0
SPACINGS = [0.01 / 2**k for k in range(8)]   # 0.01 … 7.8e-5
RADII_FIT = (10.0, 20.0)
RADII_FAR = [10.0 * 2**k for k in range(6)]   # 10 … 320
FITS = {"(1/2, 1)": (0.5, 1.0), "(1/2, 1, 3/2)": (0.5, 1.0, 1.5), "(1/2, 1, 3/2, 2)": (0.5, 1.0, 1.5, 2.0),
        "(1/2, 1, D ln D)": (0.5, 1.0, "log")}


def raw_delta_theta(R: float, dx: float, v: float) -> float:
    """Front Δθ of a raw line pair (L = 4R, no drop traction), continued from rest in steps of √10."""
    N = int(round(4 * R / dx))
    N += N % 2
    s = NonlinearSolver(NonlinearProblem(N_EXP, SurfaceEnergy(U), SurfaceEnergy(U), R, 4 * R, N, "pyfftw",
                                         drop_traction=False))
    st = s.solve(0.0)
    u, res = st.state, st
    for w in [x for x in 10.0 ** np.arange(-0.5, 4.0, 0.5) if x < v] + [v]:
        res = s.solve(w, u)
        if not res.success:
            raise RuntimeError(f"R = {R}, dx = {dx}, v = {w}: {res.message}")
        u = res.state
    return res.theta_f - st.theta_f


def fit(dx, q, powers) -> float:
    cols = [np.ones_like(dx)] + [dx * np.log(dx) if p == "log" else dx**p for p in powers]
    return float(np.linalg.lstsq(np.column_stack(cols), q, rcond=None)[0][0])


def main(speeds) -> None:
    for v in speeds:
        t0 = time.perf_counter()
        far = np.array([raw_delta_theta(R, 0.005, v) for R in RADII_FAR])
        d = np.diff(far)
        ratio = d[-1] / d[-2]
        far_inf = far[-1] + d[-1] * ratio / (1.0 - ratio)
        print(f"v = {v:g} v*: R = {RADII_FAR} at dx = 0.005: {np.round(far, 6)}; ratios {np.round(d[1:] / d[:-1], 3)}")
        limits = []
        for R in RADII_FIT:
            dx = np.array(SPACINGS)
            q = np.array([raw_delta_theta(R, h, v) for h in SPACINGS])
            shift = far_inf - far[RADII_FAR.index(R)]
            vals = {name: fit(dx[-len(p) - 1:], q[-len(p) - 1:], p) + shift for name, p in FITS.items()}
            limits += list(vals.values())
            print(f"  R0 = {R:g}: finest raw {q[-1]:.6f}; + (R -> inf) {shift:.3e}; limits "
                  + ", ".join(f"{k} {x:.6f}" for k, x in vals.items()))
        s = GradedSolver(N_EXP, U, U, GradedMesh(v_max=v))
        s.prepare()
        p = graded_point(s, v)
        print(f"  brute force {min(limits):.6f} ... {max(limits):.6f};  graded {p.front.delta_theta:.6f} "
              f"± {p.front.delta_theta_error:.2g}  ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main([float(x) for x in sys.argv[1].split(",")] if len(sys.argv) > 1 else [1.0, 10.0])
