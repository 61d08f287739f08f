"""The periodic grid's Δθ_P of constant tensions against the graded mesh's (docs/accuracy.md, "The
passive strain of constant tensions"; the table of docs/validation-log.md, "The passive strain of
constant tensions"): Υ_SV = Υ_SL = Υ, θ = 90°, the linear check's scene file at its own tolerance, swept
once with solver.discretisation = "periodic" and once "graded" over the speeds of each (n, Υ). Prints
per point the front line's periodic and graded Δθ_P with their estimates and how far apart they lie
in units of the periodic estimate (the log's column "apart / periodic estimate": at most 0.31 on
2026-12-17, 0.40 on the code with the carry to R → ∞ measured).

    python benchmarks/passive_strain_periodic.py [--rows 0.5:10:1,0.7:10:0.1,...] [--tolerance T]
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "configs" / "seed-linear-check-nonlinear.toml"
# (n, Υ/γ, v/v*): the rows of the log's table
ROWS = ("0.5:10:1,0.5:10:0.1,0.5:10:10,0.5:10:100,0.5:10:0.01,0.5:10:0.001,0.2:10:1,0.3:10:1,"
        "0.7:10:1,0.7:10:0.1,0.5:30:1,0.5:100:1")


def sweep(n: float, upsilon: float, speeds, discretisation: str, tolerance: str | None) -> dict:
    """{speed: point} of the linear check at these parameters."""
    sets = [f"rheology.n={n}", f"velocity.values={[0.0] + sorted(speeds)}", "velocity.profiles=[]",
            f'solver.discretisation="{discretisation}"',
            f"surface.SV=[{upsilon}, 0.0, 0.0]", f"surface.SL=[{upsilon}, 0.0, 0.0]"]
    if tolerance is not None:
        sets.append(f"solver.tolerance={tolerance}")
    return {p.velocity: p for p in run_scene(load_scenes(SCENE, sets)[0]).points}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=ROWS, help="n:Upsilon:v triples, comma-separated")
    ap.add_argument("--tolerance", default=None, help="solver.tolerance (default: the scene file's)")
    args = ap.parse_args()
    groups = defaultdict(list)
    for row in args.rows.split(","):
        n, u, v = (float(x) for x in row.split(":"))
        groups[(n, u)].append(v)
    print(f"{'n':>4} {'U':>5} {'v':>6} {'periodic dtheta_P':>28} {'graded dtheta_P':>28} {'apart/periodic est':>19}")
    worst = 0.0
    for (n, u), speeds in groups.items():
        periodic = sweep(n, u, speeds, "periodic", args.tolerance)
        graded = sweep(n, u, speeds, "graded", args.tolerance)
        for v in speeds:
            p, g = periodic[v], graded[v]
            if not (p.success and g.success):
                print(f"{n:>4g} {u:>5g} {v:>6g}  periodic {p.status.name.lower()}, graded {g.status.name.lower()}")
                continue
            a, b = p.front, g.front
            ratio = abs(a.delta_theta_p - b.delta_theta_p) / a.delta_theta_p_error
            worst = max(worst, ratio)
            print(f"{n:>4g} {u:>5g} {v:>6g} {a.delta_theta_p:>16.10f} ± {a.delta_theta_p_error:<8.1e} "
                  f"{b.delta_theta_p:>16.10f} ± {b.delta_theta_p_error:<8.1e} {ratio:>19.3f}", flush=True)
    print(f"worst: {worst:.3f} of the periodic estimate")


if __name__ == "__main__":
    main()
