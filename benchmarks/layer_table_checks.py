"""The PDMS rheometer table on a 1 mm film (5.43 γ/G) on the graded mesh against a route that shares none
of its kernels: the table's linear layer theory (Fourier quadrature of μ̂ and the layer's compliance) at
large Υ, where the slopes are ~1/Υ and the two differ at O(Υ⁻²) once the tangential traction's coupling
into the normal balance, which the linear theory leaves out (docs/model.md, decision 18), is removed.

    python benchmarks/layer_table_checks.py [--upsilon 1000] [--speeds 1e-3,1e-2,0.1,0.3] [--coupled]

Printed per speed (units of v*): the graded Δθ of the front line with its estimate, the linear theory's,
their relative difference, and the seconds the graded point took (one core).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.measurements import read_rheometry
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
from softridge_cli.nonlinear.graded.line import GradedLine
from softridge_cli.rheology import TabulatedGel
from softridge_cli.substrate import Layer

TABLE = Path(__file__).resolve().parents[1] / "configs/data/pdms-rheometry-synthetic.csv"
THICKNESS = 5.43   # 1 mm in units of γ/G of the table (G = 390.7 Pa, γ = 0.072 N/m: 5.43)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--upsilon", type=float, default=1000.0, help="Υ_SV = Υ_SL in units of γ")
    ap.add_argument("--coupled", action="store_true", help="keep the tangential traction's coupling (the model's)")
    ap.add_argument("--speeds", default="1e-3,1e-2,0.1,0.3", help="speeds in units of v*, comma-separated")
    ap.add_argument("--tolerance", type=float, default=1e-6)
    args = ap.parse_args(argv)
    if not args.coupled:
        built = GradedLine._layer_kernels

        def uncoupled(self):
            built(self)
            self.B[:] = 0.0

        GradedLine._layer_kernels = uncoupled
    data = np.column_stack(read_rheometry(TABLE))
    gel = TabulatedGel(data[:, 0], data[:, 1], data[:, 2])
    speeds = [float(s) for s in args.speeds.split(",")]
    U = args.upsilon
    linear = LinearTheory(LinearProblem(gel.n, U, 0.5 * math.pi, Layer(THICKNESS), rtol=1e-10, gel=gel))
    mesh = GradedMesh(v_max=max(speeds), thickness=THICKNESS)
    solver = GradedSolver(gel.n, U, U, mesh, gel=gel)
    assert solver.prepare() is None
    print(f"{'coupled' if args.coupled else 'uncoupled'}, Upsilon = {U:g} gamma, h0 = {THICKNESS} gamma/G, {gel.describe()}")
    print("v/v*      graded dtheta (front)   estimate   linear dtheta       relative diff   s")
    for v in speeds:
        t0 = time.perf_counter()
        p = graded_point(solver, v, tested=True)
        dt = time.perf_counter() - t0
        lin = linear.delta_theta(v).value
        if not p.success:
            print(f"{v:<8g}  {p.status.name}: {p.message}")
            continue
        f = p.front
        print(f"{v:<8g}  {f.delta_theta:.12e}  {f.delta_theta_error:.1e}   {lin:.12e}  {f.delta_theta / lin - 1.0:+.2e}  {dt:6.1f}")


if __name__ == "__main__":
    main()
