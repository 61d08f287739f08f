"""The graded mesh as n → 1 (the enriched tip, GradedMesh.enriched): each speed's stored Δθ and its
estimate on the default mesh (levels 2, 4) against a mesh twice as fine (4, 8), the tip's share
against the change when the first panel ends deeper, and Δθ against the linear theory at large Υ
(the nonlinear gap falls like Υ^−2).

Run with `python benchmarks/graded_high_n.py [--n 0.97] [--upsilon 10] [--speeds 0.01,1,100]
[--linear]`; each case takes minutes on one core.
"""

from __future__ import annotations

import argparse
import math
import time

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point


def chain(n: float, upsilon: float, speeds, **mesh):
    """The points of a chain from rest through ``speeds`` (each sign; both lines) on one mesh, with
    intermediate speeds a factor √10 apart; {v: point} of the asked speeds."""
    s = GradedSolver(n, upsilon, upsilon, GradedMesh(v_max=max(speeds), **mesh))
    assert s.prepare() is None
    out = {}
    for sign in (1.0, -1.0):
        s.restart()
        ladder = sorted({*speeds, *(10.0 ** (k / 2.0) for k in range(-4, 5))})
        for v in ladder:
            if v > max(speeds):
                break
            p = graded_point(s, sign * v)
            if v in speeds:
                out[sign * v] = p
            if not p.success:
                break
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=float, default=0.97)
    ap.add_argument("--upsilon", type=float, default=10.0)
    ap.add_argument("--speeds", default="0.01,1,100")
    ap.add_argument("--linear", action="store_true", help="the gap to the linear theory at Υ = 100, 1000 γ")
    args = ap.parse_args()
    n, U = args.n, args.upsilon
    speeds = [float(x) for x in args.speeds.split(",")]
    if args.linear:
        print(f"n = {n}: Δθ against the linear theory, front line (gap relative; its fall Υ^−2)")
        for v in speeds:
            gaps = []
            for Ups in (100.0, 1000.0):
                p = chain(n, Ups, [v])[v]
                ref = LinearTheory(LinearProblem(n, Ups, 0.5 * math.pi, rtol=1e-12)).delta_theta(v).value
                gaps.append((p.front.delta_theta - ref) / ref)
                print(f"  v = {v:g}, Υ = {Ups:g}: {p.front.delta_theta:.10g} ± {p.front.delta_theta_error:.2g} "
                      f"against {ref:.10g}: gap {gaps[-1]:+.3e}", flush=True)
            print(f"  v = {v:g}: gap falls by {gaps[0] / gaps[1]:.1f} from Υ = 100 to 1000 (Υ^−2: 100)")
        return
    t0 = time.perf_counter()
    base = chain(n, U, speeds)
    t1 = time.perf_counter()
    fine = chain(n, U, speeds, per_decade=4)
    deep = chain(n, U, speeds, tip_digits=12.0)
    print(f"n = {n}, Υ = {U}γ (default mesh {t1 - t0:.0f} s): stored Δθ ± estimate, |Δ| to levels 4, 8 "
          "(and its ratio to the estimate), tip share, |Δ| to tip_digits 12")
    for v, p in sorted(base.items()):
        if not p.success:
            print(f"  {v:+g}: {p.status.value}: {p.message}")
            continue
        for line in ("front", "rear"):
            a, f, d = getattr(p, line), getattr(fine[v], line), getattr(deep[v], line)
            err = abs(a.delta_theta - f.delta_theta)
            print(f"  {v:+g} {line:>5}: {a.delta_theta:.10g} ± {a.delta_theta_error:.2g}; fine {f.delta_theta:.10g} "
                  f"± {f.delta_theta_error:.2g}: |Δ| {err:.2g} ({err / a.delta_theta_error:.3f}); tip share "
                  f"{p.diagnostics['tip_share']:.2g}; deeper |Δ| {abs(a.delta_theta - d.delta_theta):.2g}", flush=True)


if __name__ == "__main__":
    main()
