"""A study, not used by the solver: a Shuttleworth effect on one interface as the limit of two-sided
scenes. The solid–vapour surface's strain dependence γ_SV² is taken to 0 by continuation (static front
line on the graded half-space) while SL keeps its own; printed per γ_SV²: θ, ε⁻ (SL side), ε⁺ (SV side),
μ_SL(ε⁻) and Υ_SV(ε⁺), on two mesh levels.

    python benchmarks/one_sided_shuttleworth_limit.py [--levels 2,4]

The question it poses: with γ_SV′ ≡ 0 the chemical-potential condition reads μ_SL(ε⁻) = 0, which would
pin the SL strain at the line to a root of γ_SL′. Does the two-sided model tend to that? (It does not
here: ε⁺ grows as (μ_SL(ε⁻)/γ_SV²)^{1/3}, a strain boundary layer on the SV side absorbs the condition,
Υ_SV(ε⁺) → γ⁰_SV as (γ_SV²)^{1/3}, and μ_SL(ε⁻) tends to a non-zero value.) The scene: water on PDMS,
n = 0.58, SV = [0.042, 0, γ_SV²], SL = [0.058, 0, 0.01] N/m, γ = 0.072 N/m.
"""

from __future__ import annotations

import argparse
import math

from softridge_cli.nonlinear.graded.mesh import GradedMesh
from softridge_cli.nonlinear.graded.strain import GradedStrainLine
from softridge_cli.surfaces import SurfaceEnergy

GAMMA = 0.072
STRAIN = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-5, 1e-6)   # γ_SV² in units of γ


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="2,4", help="panels per decade of the meshes, comma-separated")
    args = ap.parse_args(argv)
    sl = SurfaceEnergy(0.058 / GAMMA, 0.0, 0.01 / GAMMA)
    print("per_decade  g2_SV/gamma  theta [deg]  eps-       eps+      mu_SL(eps-)  Upsilon_SV(eps+)  iterations")
    for pd in (int(x) for x in args.levels.split(",")):
        state = None
        for e in STRAIN:
            sv = SurfaceEnergy(0.042 / GAMMA, 0.0, e)
            line = GradedStrainLine(0.58, sl, sv, GradedMesh(v_max=1.0), pd)
            got = line.solve(0.0, state)
            if not got.success and state is not None:
                got = line.solve(0.0)
            if not got.success:
                print(f"{pd:10d}  {e:11.1e}  {got.message}")
                continue
            state = got.state
            print(f"{pd:10d}  {e:11.1e}  {math.degrees(got.theta):11.6f}  {got.eps_minus:9.6f}  {got.eps_plus:8.4f}  "
                  f"{float(sl.chemical_potential(got.eps_minus)):11.4g}  {float(sv.stress(got.eps_plus)):16.5f}  {got.nit:10d}")


if __name__ == "__main__":
    main()
