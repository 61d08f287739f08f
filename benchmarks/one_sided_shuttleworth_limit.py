"""A study: a Shuttleworth effect on one interface as the limit of two-sided scenes, against the
one-sided line (docs/model.md, decision 19). The solid–vapour surface's strain dependence (γ_SV², or γ_SV¹
with ``--path g1``) is taken to 0 by continuation (front line on the graded half-space, at rest or at
``--speed``) while SL keeps its own; printed per coefficient: θ, ε⁻ (SL side), ε⁺ (SV side), μ_SL(ε⁻),
Υ_SV(ε⁺) and ε√x on the SV side at x = 1e-6 γ/G, then the limit extrapolated (Aitken on the last three
decades, beside the power law (γ²)^{1/3} or (γ¹)^{1/2} alone) and the one-sided line's solve
(:class:`OneSidedStrainLine`), on each mesh level.

    python benchmarks/one_sided_shuttleworth_limit.py [--levels 2,4] [--path g2|g1] [--speed V] [--smallest 12]
        [--tip-digits 8]

What it shows (docs/model.md, decision 19): at rest ε⁺ grows as (μ_SL(ε⁻)/γ_SV²)^{1/3}, a strain boundary
layer on the SV side absorbs the chemical-potential condition, Υ_SV(ε⁺) → γ⁰_SV, μ_SL(ε⁻) tends to a
non-zero value, and the SV strain outside the layer tends to A x^{−1/2} with πA² = μ_SL(ε⁻): the one-sided
line's θ (8 panels per decade: 108.652219°) is the limit's (108.652220°, γ² = 1e-13 … 1e-15). Moving into
the SV side (``--speed 0.01 --path g1 --smallest 15 --tip-digits 16 --levels 4``: 120.557458° against the
one-sided 120.557459°) the limit has A = 0; moving away (``--speed=-1e-4 --path g1``)
μ_SL(ε⁻) → 0 and the one-sided line adds the bounded mode x^{n−1/2}. The scene: water on PDMS, n = 0.58,
SV = [0.042, γ_SV¹, γ_SV²], SL = [0.058, 0, 0.01] N/m, γ = 0.072 N/m. The γ² path fails at v ≠ 0 once the
passive SV strain is compressed below −1/3, where dΥ_SV/dε = γ²(1 + 3ε) < 0 (the γ¹ path has no such
bound).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from softridge_cli.nonlinear.graded.mesh import GradedMesh
from softridge_cli.nonlinear.graded.onesided import OneSidedStrainLine
from softridge_cli.nonlinear.graded.strain import GradedStrainLine
from softridge_cli.surfaces import SurfaceEnergy

GAMMA = 0.072
RAMP = (1e-3, 1e-2, 3e-2, 0.1, 0.3, 0.6, 1.0)   # continuation in v from rest, as fractions of --speed


def _limit(values, ratio: float) -> tuple[float, float]:
    """(Aitken's limit of the last three, the limit of the power law whose ratio per decade is ``ratio``)."""
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    return values[-1] + d2 * d2 / (d1 - d2), values[-1] + d2 * ratio / (1.0 - ratio)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", default="2,4", help="panels per decade of the meshes, comma-separated")
    ap.add_argument("--path", choices=("g2", "g1"), default="g2", help="the SV coefficient taken to 0")
    ap.add_argument("--speed", type=float, default=0.0, help="the front line's speed (v*)")
    ap.add_argument("--smallest", type=int, default=12, help="the last coefficient is 10^-SMALLEST gamma")
    ap.add_argument("--tip-digits", type=float, default=8.0,
                    help="GradedMesh.tip_digits of the two-sided meshes (16 reaches 1e-38: a moving line's boundary "
                         "layer, ~(gamma1)^(1/(1-n)), passes the default first panel beyond gamma1 ~ 1e-9)")
    args = ap.parse_args(argv)
    sl, sv0, v = SurfaceEnergy(0.058 / GAMMA, 0.0, 0.01 / GAMMA), 0.042 / GAMMA, args.speed
    ratio = 10.0 ** (-1.0 / 3.0) if args.path == "g2" else 10.0 ** -0.5
    mesh = GradedMesh(v_max=max(1.0, abs(v)), tip_digits=args.tip_digits)
    print(f"path {args.path}, v = {v:g} v*")
    print("per_decade  coefficient  theta [deg]  eps-       eps+        mu_SL(eps-)  Upsilon_SV(eps+)  "
          "eps*sqrt(x) at 1e-6")
    for pd in (int(x) for x in args.levels.split(",")):
        state, theta, eps = None, [], []
        for k in range(1, args.smallest + 1):
            c = 10.0 ** -k
            sv = SurfaceEnergy(sv0, 0.0, c) if args.path == "g2" else SurfaceEnergy(sv0, c, 0.0)
            line = GradedStrainLine(0.58, sl, sv, mesh, pd)
            if state is None:   # rest, then continuation in v
                state = line.solve(0.0).state
                for f in RAMP[:-1] if v != 0.0 else ():
                    state = line.solve(f * v, state).state
            got = line.solve(v, state)
            if not got.success:
                print(f"{pd:10d}  {c:11.1e}  {got.message}")
                break
            state = got.state
            theta.append(math.degrees(got.theta)), eps.append(got.eps_minus)
            h = line.unpack_all(got.state)[1]
            right = line.x > 0.0
            i = np.argmin(np.abs(np.log(line.x[right] / 1e-6)))
            tail = line.integrate(h)[right][i] * math.sqrt(line.x[right][i])
            print(f"{pd:10d}  {c:11.1e}  {theta[-1]:11.7f}  {got.eps_minus:9.6f}  {got.eps_plus:10.4f}  "
                  f"{float(sl.chemical_potential(got.eps_minus)):11.5g}  {float(sv.stress(got.eps_plus)):16.6f}  "
                  f"{tail:10.5f}")
        if len(theta) >= 3:
            (t_a, t_p), (e_a, e_p) = _limit(theta, ratio), _limit(eps, ratio)
            print(f"{pd:10d}  limit        {t_a:11.7f}  {e_a:9.6f}   (the power law alone: {t_p:.7f}, {e_p:.6f})")
        one = OneSidedStrainLine(0.58, sl, SurfaceEnergy(sv0), GradedMesh(v_max=max(1.0, abs(v))), pd)
        got = one.solve(0.0)
        if got.success and v != 0.0:
            got = one.solve(v, got.state)
        if got.success:
            energy = f", pi A^2 = {math.pi * got.strain_amplitude**2:.5g}" if v == 0.0 else ""
            print(f"{pd:10d}  one-sided    {math.degrees(got.theta):11.7f}  {got.eps_minus:9.6f}  (A = "
                  f"{got.strain_amplitude:.6f}{energy})")
        else:
            print(f"{pd:10d}  one-sided    {got.message}")


if __name__ == "__main__":
    main()
