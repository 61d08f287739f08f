"""Finite drops against the isolated line: Δθ of the front line of a drop of half-width R (a few
ridge sizes up), tail-corrected on one grid, against the isolated line (R → ∞) of the default
ladder. Shows where the isolated-line answer stops describing a real drop.
Usage: python benchmarks/finite_drops.py
"""

from __future__ import annotations

from softridge_cli.nonlinear import IsolatedLineSolver, Ladder, auto_ladder, solve_points
from softridge_cli.surfaces import SurfaceEnergy

SCENES = {
    "linear-check (U = 10)": (SurfaceEnergy(10.0), SurfaceEnergy(10.0)),
    "asymmetric-working": (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0)),
}


def main() -> None:
    v = 1.0
    for name, (sv, sl) in SCENES.items():
        u = max(float(sv.stress(0.0)), float(sl.stress(0.0)))
        ridge = max(0.5 * u, 0.5)
        base = auto_ladder(0.5, float(sv.stress(0.0)), float(sl.stress(0.0)), v)
        iso = solve_points(IsolatedLineSolver(0.5, sv, sl, base), [0.0, v])[1]
        ref = iso.front.delta_theta
        print(f"{name}: isolated line dtheta(v*) = {ref:.6e} +- {iso.front.delta_theta_error:.1e}")
        print(f"  {'R/ridge':>8} {'dtheta':>13} {'relative to isolated':>21}")
        for r in (2, 5, 10, 20, 40, 160):
            lad = Ladder(r * ridge, base.spacing, levels=1, refine=0)
            p = solve_points(IsolatedLineSolver(0.5, sv, sl, lad, drop_traction=True), [0.0, v])[1]
            d = p.front.delta_theta
            print(f"  {r:>8} {d:>13.6e} {(d - ref) / ref:>+21.2e}")


if __name__ == "__main__":
    main()
