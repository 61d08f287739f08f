"""The graded mesh's estimates where "auto" sends constant tensions at small slopes (docs/accuracy.md,
"The passive strain of constant tensions"): n = 0.2, 0.5, 0.7, 0.85 × Υ = 10γ, 100γ (Υ_SV = Υ_SL, θ = 90°)
× v = 0.01, 0.1, 1, 100 v*, the front line on the default mesh (levels 2 and 4 panels per decade)
against a mesh with twice the panels per decade, its first panel 4 digits deeper and its far end 100×
farther. Prints per point the change over the default mesh's estimate for Δθ, Δθ_P and θ_S, and the
worst of each over all points (docs/accuracy.md: at most 0.11, 0.23 and 0 over the 32 points).

    python benchmarks/graded_constant_scan.py [--n 0.2,0.5,0.7,0.85] [--upsilon 10,100] [--speeds 0.01,0.1,1,100]
"""

from __future__ import annotations

import argparse
import dataclasses

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver  # noqa: E402

QUANTITIES = ("delta_theta", "delta_theta_p", "theta_s")


def front(n: float, upsilon: float, speeds, mesh: GradedMesh) -> dict:
    """{speed: {quantity: (value, estimate)}} of the front line, continued from rest in one chain."""
    solver = GradedSolver(n, upsilon, upsilon, mesh)
    failed = solver.prepare()
    assert failed is None, failed.message
    out = {}
    for v in sorted(speeds):
        got = solver.solve(v, lines=("front",))
        assert got.success, got.message
        out[v] = got.lines["front"]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="0.2,0.5,0.7,0.85")
    ap.add_argument("--upsilon", default="10,100")
    ap.add_argument("--speeds", default="0.01,0.1,1,100")
    args = ap.parse_args()
    speeds = [float(v) for v in args.speeds.split(",")]
    worst = dict.fromkeys(QUANTITIES, 0.0)
    print(f"{'n':>5} {'U':>5} {'v':>6} " + " ".join(f"{q + ' change/est':>24}" for q in QUANTITIES))
    for n in (float(x) for x in args.n.split(",")):
        for upsilon in (float(x) for x in args.upsilon.split(",")):
            default = GradedMesh(v_max=max(speeds))
            finer = dataclasses.replace(default, per_decade=2 * default.per_decade,
                                        tip_digits=default.tip_digits + 4, decades_far=default.decades_far + 2)
            a, b = front(n, upsilon, speeds, default), front(n, upsilon, speeds, finer)
            for v in sorted(speeds):
                ratios = []
                for q in QUANTITIES:
                    (value, est), (ref, _) = a[v][q], b[v][q]
                    r = abs(value - ref) / est if est > 0 else (0.0 if value == ref else float("inf"))
                    worst[q] = max(worst[q], r)
                    ratios.append(r)
                print(f"{n:>5g} {upsilon:>5g} {v:>6g} " + " ".join(f"{r:>24.3f}" for r in ratios), flush=True)
    print("worst change / estimate: " + ", ".join(f"{q} {worst[q]:.3f}" for q in QUANTITIES))


if __name__ == "__main__":
    main()
