"""The periodic grid's error estimates against the graded mesh, an independent route (no tail model,
no R → ∞ fit): constant tensions Υ on both sides (θ = 90°) over a table of n, Υ and speeds, each
scene swept as a user would (discretisation = "periodic", at each tolerance given) and on the graded
mesh at tolerance 1e-7 (its estimate far below the periodic one's). Prints per point the worst ratio
|periodic − graded| / periodic estimate over Δθ, θ_S and Δθ_P of both lines (above 1: the periodic
estimate is exceeded), with the graded estimate over the periodic one beside it (the ratio means
something only where that is small), or both statuses where a point did not converge; last the worst
ratio over all converged points.

The periodic grid is the only route for tabulated gels, layers with a Shuttleworth effect and n > 0.95;
on the half-space its
estimates can be checked, and this is that check (docs/method.md, "Honesty of the periodic path").
Run with `make stress`, or `python benchmarks/periodic_against_graded.py [--n 0.3,0.5,0.7]
[--upsilon 2,10,100] [--tolerances 1e-2,1e-4] [--speeds 0.01,1,100,1000] [--scene FILE]` (about ten
minutes for the default table; ``--scene`` keeps a scene file's surfaces, a Shuttleworth effect say).
"""

from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "configs" / "seed-linear-check-nonlinear.toml"
SPEEDS = [0.0, 0.01, 1.0, 100.0, 1000.0]
QUANTITIES = ("delta_theta", "theta_s", "delta_theta_p")


def sweep(n: float, upsilon: float | None, discretisation: str, tolerance: float, speeds=SPEEDS,
          scene: Path = SCENE) -> dict:
    """{speed: point} of the scene at these parameters (``upsilon`` None: the scene file's surfaces)."""
    sets = [f"rheology.n={n}", f"velocity.values={speeds}", "velocity.profiles=[]",
            f'solver.discretisation="{discretisation}"', f"solver.tolerance={tolerance}"]
    if upsilon is not None:
        sets += [f"surface.SV=[{upsilon}, 0.0, 0.0]", f"surface.SL=[{upsilon}, 0.0, 0.0]"]
    return {p.velocity: p for p in run_scene(load_scenes(scene, sets)[0]).points}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="0.3,0.5,0.7")
    ap.add_argument("--upsilon", default="2,10,100")
    ap.add_argument("--tolerances", default="1e-2,1e-4")
    ap.add_argument("--speeds", default=",".join(f"{v:g}" for v in SPEEDS[1:]), help="in v*")
    ap.add_argument("--scene", type=Path, default=None,
                    help="a nonlinear scene file whose surfaces to keep (--upsilon is then ignored)")
    args = ap.parse_args()
    speeds = [0.0] + [float(v) for v in args.speeds.split(",")]
    scene = args.scene or SCENE
    upsilons = [None] if args.scene else [float(x) for x in args.upsilon.split(",")]
    worst = 0.0
    for n, upsilon in itertools.product([float(x) for x in args.n.split(",")], upsilons):
        graded = sweep(n, upsilon, "graded", 1e-7, speeds, scene)
        for tol in (float(t) for t in args.tolerances.split(",")):
            periodic = sweep(n, upsilon, "periodic", tol, speeds, scene)
            for v in speeds[1:]:
                p, g = periodic[v], graded[v]
                what = scene.stem if upsilon is None else f"Upsilon = {upsilon:g} gamma"
                where = f"n = {n:g}, {what}, tolerance {tol:g}, {v:g} v*"
                if not (p.success and g.success):
                    print(f"{where}: periodic {p.status.name.lower()}, graded {g.status.name.lower()}: {p.message[:100]}")
                    continue
                rows = []
                for line in ("front", "rear"):
                    a, b = getattr(p, line), getattr(g, line)
                    for q in QUANTITIES:
                        est = getattr(a, q + "_error")
                        off = abs(getattr(a, q) - getattr(b, q))
                        rows.append((off / est if est > 0.0 else (0.0 if off == 0.0 else math.inf),
                                     getattr(b, q + "_error") / est if est > 0.0 else 0.0, f"{line} {q}"))
                ratio, scale, what = max(rows)
                worst = max(worst, ratio)
                print(f"{where}: {ratio:.2f} of the estimate ({what}; graded estimate {scale:.2g} of it)", flush=True)
    print(f"worst over the converged points: {worst:.2f} of the periodic estimate")


if __name__ == "__main__":
    main()
