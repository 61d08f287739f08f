"""The graded mesh's Newton solves: what a factorisation of the dense Jacobian costs against a GMRES
iteration preconditioned with kept factors (the break-even that sets KRYLOV_PER_ITERATION), and the
time per point of a continuation chain with kept factors against exact Newton (a factorisation at
every iterate), both lines, on the meshes a 1e-4 and a 1e-6 sweep of the large-deformation scene use;
and the time per point as n → 1 (n = 0.97, 0.99, the enriched tip: GradedMesh.enriched) at Υ = 10γ.

All timings come from this one run (the machine is shared): compare them with each other only.
Run with `make bench`, or `python benchmarks/bench_graded.py [--repeat N]`.
"""

from __future__ import annotations

import argparse
import statistics
import time

from softridge_cli.worker import pin_single_thread

pin_single_thread()   # one core, as the CLI and its workers run

import numpy as np  # noqa: E402

from softridge_cli.nonlinear import graded  # noqa: E402
from softridge_cli.nonlinear.graded import GradedLine, GradedMesh, GradedSolver, graded_point  # noqa: E402

UPSILON = 1.0   # the large-deformation scene: Υ = γ, n = ½
SPEEDS = [float(x) for x in np.logspace(-2, 2, 23)]


def break_even(per_decade: int, repeat: int) -> tuple[int, float, float]:
    """(unknowns, ms per factorisation, ms per GMRES iteration) on the mesh of ``per_decade``: a
    factorisation as a solve makes one (the dense Jacobian formed, its rows equilibrated, LU in single
    precision), an iteration's product from the blocks' coefficients and its preconditioner solve."""
    line = GradedLine(0.5, UPSILON, UPSILON, GradedMesh(v_max=100.0, per_decade=per_decade))
    z = line.solve(0.0).state
    line.set_velocity(1.0)
    lu = []
    for _ in range(repeat):
        jac = line.linearise(z, line._unscale)
        t0 = time.perf_counter()
        factors = line._factor(jac)
        lu.append(time.perf_counter() - t0)
    line.set_velocity(3.0)   # a Jacobian the factors are not exact for: GMRES runs its whole cap
    other = line.linearise(z, line._unscale)
    b = np.random.default_rng(0).standard_normal(z.size)
    cap, its = 30, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        graded._gmres(other, b, line._preconditioner(factors), 1e-30, cap)
        its.append((time.perf_counter() - t0) / cap)
    return line.size + 2, 1e3 * statistics.median(lu), 1e3 * statistics.median(its)


def _exact_step(self, jac, F, fresh):
    """Exact Newton's step: the Jacobian factored in double precision at every iterate, solved directly."""
    if not fresh[0]:
        self._factor(jac, np.float64)
        fresh[0] = True
    return self._preconditioner(self._factors[int(np.sign(self.v))])(-F) * self._unscale


def chain(per_decade: int, speeds, exact: bool) -> tuple[float, float, int, list]:
    """(static solve s, median s per point, factorisations, values) of one chain; ``exact``: exact
    Newton (:func:`_exact_step`)."""
    count = [0]
    factor, step = GradedLine._factor, GradedLine._newton_step

    def counted(self, jac, dtype=np.float32):
        count[0] += 1
        return factor(self, jac, dtype)

    GradedLine._factor = counted
    if exact:
        GradedLine._newton_step = _exact_step
    try:
        solver = GradedSolver(0.5, UPSILON, UPSILON, GradedMesh(v_max=100.0, per_decade=per_decade))
        t0 = time.perf_counter()
        assert solver.prepare() is None
        static = time.perf_counter() - t0
        for line in solver.lines:   # the kernels of both signs, assembled once per mesh, outside the timing
            line.set_velocity(1.0)
            line.set_velocity(-1.0)
        points = [graded_point(solver, v) for v in speeds]
    finally:
        GradedLine._factor, GradedLine._newton_step = factor, step
    assert all(p.success for p in points)
    values = [(p.front.delta_theta, p.rear.delta_theta) for p in points]
    return static, statistics.median(p.wall_time for p in points), count[0], values


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--high-n-once", action="store_true", help="the n → 1 rows once (each takes minutes)")
    args = ap.parse_args()
    print("graded mesh, Υ = γ, n = ½: a factorisation against a GMRES iteration (medians of "
          f"{args.repeat}); the break-even is KRYLOV_PER_ITERATION's")
    print(f"{'unknowns':>8} {'LU ms':>8} {'GMRES it ms':>11} {'break-even':>10} {'n / it':>7}")
    for pd in (2, 4, 8, 16):
        n, lu, it = break_even(pd, args.repeat)
        print(f"{n:>8} {lu:>8.1f} {it:>11.2f} {lu / it:>10.1f} {n / (lu / it):>7.0f}", flush=True)
    print("\nchains of speeds, kept factors against exact Newton (both lines, both levels; median s per point)")
    print(f"{'levels':>10} {'speeds':>6} {'static s':>17} {'s per point':>17} {'factorisations':>15} {'max |Δ| rad':>11}")
    for pd, speeds in ((2, SPEEDS), (8, SPEEDS[::6])):
        runs = {True: [], False: []}
        for _ in range(args.repeat):
            for exact in (True, False):
                runs[exact].append(chain(pd, speeds, exact))
        (s_e, p_e, f_e, v_e), (s_k, p_k, f_k, v_k) = (
            (statistics.median(r[0] for r in runs[x]), statistics.median(r[1] for r in runs[x]), runs[x][0][2],
             runs[x][0][3]) for x in (True, False))
        gap = max(abs(a - b) for pa, pb in zip(v_e, v_k) for a, b in zip(pa, pb))
        print(f"{f'{pd}, {2 * pd}':>10} {len(speeds):>6} {s_e:>7.3f} → {s_k:>6.3f} s {p_e:>7.3f} → {p_k:>6.3f} s"
              f" {f_e:>6} → {f_k:>5} {gap:>11.1e}   ({p_e / p_k:.2f}x per point)", flush=True)
    high_n(1 if args.high_n_once else args.repeat)


def high_n(repeat: int) -> None:
    """The median s per point of a chain 0.01 … 1 v* (both lines, the default mesh, Υ = 10γ) at n = 0.97
    and 0.99, where the first panels carry the tip's cusp (GradedMesh.enriched), and the static solve."""
    print("\nn → 1, the enriched tip: Υ = 10γ, chain 0.01 … 1 v* (both lines, both levels; median s per point)")
    print(f"{'n':>5} {'x_min':>9} {'unknowns':>8} {'static s':>9} {'s per point':>11}")
    speeds = [0.01, 0.03, 0.1, 0.3, 1.0]
    for n in (0.97, 0.99):
        statics, points = [], []
        for _ in range(repeat):
            mesh = GradedMesh(v_max=1.0)
            solver = GradedSolver(n, 10.0, 10.0, mesh)
            t0 = time.perf_counter()
            assert solver.prepare() is None
            statics.append(time.perf_counter() - t0)
            got = [graded_point(solver, v) for v in speeds]
            assert all(p.success for p in got)
            points.append(statistics.median(p.wall_time for p in got))
        print(f"{n:>5} {mesh.x_min(n, 10.0):>9.2g} {solver.unknowns:>8} {statistics.median(statics):>9.2f} "
              f"{statistics.median(points):>11.2f}", flush=True)


if __name__ == "__main__":
    main()
