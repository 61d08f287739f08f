"""The isolated line at Υ = γ (n = ½, θ = 90°) by brute force, beside the graded mesh's value and
estimate: raw line pairs on the periodic grid, with no tail correction and no drop traction, so
none of the graded mesh's formulation and none of the periodic path's tail model enter.

- Δ → 0: at R = 10 and 20 γ/G on spacings 0.01 … 7.8e-5 γ/G (up to 10⁶ points), Richardson fits
  on the finest spacings with the powers (½, 1), (½, 1, 3/2), (½, 1, 3/2, 2) and (½, 1, Δ ln Δ).
  Their spread is the brute force's uncertainty.
- R → ∞: at Δ = 0.005 on R = 10 … 320 γ/G, the sequence summed geometrically with its last ratio.
  The R and Δ dependences separate (checked at Δ = 0.0025).

On a layer (`--thickness H`, γ/G) the same raw line pairs carry the layer's kernel, and the
comparison is with the sweep's own periodic path (ladder, tail model, R → ∞ fit, refinement to
1e-3): a layer's far field decays over h₀, so R = R₁ and 2R₁ bracket the R → ∞ limit directly
(their difference is printed; R₁ = 10 γ/G, or 4h₀ on thicker layers, as the sweep's own drops), and
only Δ → 0 is fitted, at R₁.

Usage: python benchmarks/brute_force.py [speeds, default 1,10] [--thickness H]   (a few minutes a speed)
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from softridge_cli.nonlinear import NonlinearProblem, NonlinearSolver
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
from softridge_cli.substrate import Layer
from softridge_cli.surfaces import SurfaceEnergy

N_EXP, U = 0.5, 1.0
SPACINGS = [0.01 / 2**k for k in range(8)]   # 0.01 … 7.8e-5
RADII_FIT = (10.0, 20.0)
RADII_FAR = [10.0 * 2**k for k in range(6)]   # 10 … 320
FITS = {"(1/2, 1)": (0.5, 1.0), "(1/2, 1, 3/2)": (0.5, 1.0, 1.5), "(1/2, 1, 3/2, 2)": (0.5, 1.0, 1.5, 2.0),
        "(1/2, 1, D ln D)": (0.5, 1.0, "log")}


def raw_delta_theta(R: float, dx: float, v: float, thickness: float = math.inf) -> float:
    """Front Δθ of a raw line pair (L = 4R, no drop traction), continued from rest in steps of √10."""
    N = int(round(4 * R / dx))
    N += N % 2
    s = NonlinearSolver(NonlinearProblem(N_EXP, SurfaceEnergy(U), SurfaceEnergy(U), R, 4 * R, N, "pyfftw",
                                         drop_traction=False,
                                         substrate=Layer(thickness) if math.isfinite(thickness) else None))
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


def layer_check(speeds, h: float) -> None:
    """Brute force on a layer of thickness h (γ/G) beside the sweep's periodic path."""
    from softridge_cli.scene import scenes_from_text
    from softridge_cli.sweep import run_scene

    ell = 0.072 / 390.0
    text = (f'name = "b"\n[liquid]\ngamma = 0.072\n[rheology]\nG = 390.0\ntau = 0.54\nn = {N_EXP}\n[surface]\n'
            f'SV = [{U}, 0.0, 0.0]\nSL = [{U}, 0.0, 0.0]\n[substrate]\nthickness = {h * ell!r}\n[velocity]\n'
            f'values = [0.0, {", ".join(repr(v) for v in speeds)}]\n[solver]\nmethod = "nonlinear"\ntolerance = 1e-3\n')
    (scene,) = scenes_from_text(text, "brute")
    run = {p.velocity: p for p in run_scene(scene).points}
    R1 = max(10.0, 4.0 * h)   # the layer's far field decays over h: the sweep's smallest drop is 4h
    for v in speeds:
        t0 = time.perf_counter()
        far = [raw_delta_theta(R, 0.005, v, h) for R in (R1, 2.0 * R1)]
        dx = np.array(SPACINGS)
        q = np.array([raw_delta_theta(R1, s, v, h) for s in SPACINGS])
        vals = {name: fit(dx[-len(p) - 1:], q[-len(p) - 1:], p) for name, p in FITS.items()}
        p = run[v]
        print(f"h0 = {h:g}, v = {v:g} v*: R = {R1:g}, {2 * R1:g} at dx = 0.005: {far[0]:.7f}, {far[1]:.7f} (difference "
              f"{far[1] - far[0]:.1e}); finest raw {q[-1]:.6f}; limits "
              + ", ".join(f"{k} {x:.6f}" for k, x in vals.items()))
        print(f"  brute force {min(vals.values()):.6f} ... {max(vals.values()):.6f};  sweep {p.front.delta_theta:.6f} "
              f"± {p.front.delta_theta_error:.2g} ({p.status.name.lower()})  ({time.perf_counter() - t0:.0f} s)",
              flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    thickness = math.inf
    if "--thickness" in args:
        i = args.index("--thickness")
        thickness = float(args[i + 1])
        del args[i:i + 2]
    speeds = [float(x) for x in args[0].split(",")] if args else [1.0, 10.0]
    if math.isfinite(thickness):
        layer_check(speeds, thickness)
    else:
        main(speeds)
