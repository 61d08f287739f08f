"""A layer's passive strain of constant tensions on the graded mesh against the periodic grid (docs/accuracy.md,
"Layers"; docs/validation-log.md): Υ_SV = Υ_SL = Υ, θ = 90°, n = ½, the linear check's scene file on a layer
of thickness h₀, swept once with solver.discretisation = "periodic" and once "graded" at the same
tolerance, with profiles at one speed. Prints per point the front line's Δθ_P of both with their
estimates and how far apart they lie in units of the two estimates together, and per profile the
largest |ε_graded − ε_periodic| over the points within 3 ridges of the front line and beyond 20 periodic
spacings from it, against the two eps_error together (the periodic one is only the change from the next
smaller drop: it bounds no resolution error), and that largest difference less the two gauges' constant
(mean ε = 0 over the periodic grid's period, ε(±∞) = 0 on the graded mesh).

    python benchmarks/layer_strain_periodic.py [--rows 1:10:0.1,1:10:1,...] [--tolerance T] [--profile V]
"""

from __future__ import annotations

import argparse
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

SCENE = Path(__file__).resolve().parent.parent / "configs" / "seed-linear-check-nonlinear.toml"
ELL = 0.072 / 390.0   # γ/G of the scene, m
# (h₀ γ/G, Υ/γ, v/v*)
ROWS = ",".join(f"{h}:{u}:{v}" for h in (0.1, 1, 10) for u in (1, 10) for v in (-10, -1, -0.1, 0.1, 1, 10))


def sweep(h: float, upsilon: float, speeds, discretisation: str, tolerance: str, profile: float):
    """The scene's run at these parameters."""
    sets = [f"velocity.values={[0.0] + sorted(speeds)}", f"velocity.profiles=[{profile}]",
            f'solver.discretisation="{discretisation}"', f"substrate.thickness={h * ELL!r}",
            f"surface.SV=[{upsilon}, 0.0, 0.0]", f"surface.SL=[{upsilon}, 0.0, 0.0]", f"solver.tolerance={tolerance}"]
    return run_scene(load_scenes(SCENE, sets)[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=ROWS, help="h0:Upsilon:v triples, comma-separated")
    ap.add_argument("--tolerance", default="1e-4", help="solver.tolerance of both sweeps")
    ap.add_argument("--profile", type=float, default=1.0, help="the profiles' speed, v*")
    args = ap.parse_args()
    groups = defaultdict(list)
    for row in args.rows.split(","):
        h, u, v = (float(x) for x in row.split(":"))
        groups[(h, u)].append(v)
    print(f"{'h0':>4} {'U':>4} {'v':>6} {'periodic dtheta_P':>28} {'graded dtheta_P':>28} {'apart/both':>10}")
    worst = 0.0
    for (h, u), speeds in groups.items():
        runs = {d: sweep(h, u, speeds, d, args.tolerance, args.profile) for d in ("periodic", "graded")}
        periodic = {p.velocity: p for p in runs["periodic"].points}
        graded = {p.velocity: p for p in runs["graded"].points}
        for v in speeds:
            p, g = periodic[v], graded[v]
            if not (p.success and g.success):
                print(f"{h:>4g} {u:>4g} {v:>6g}  periodic {p.status.name.lower()}, graded {g.status.name.lower()}")
                continue
            a, b = p.front, g.front
            ratio = abs(a.delta_theta_p - b.delta_theta_p) / (a.delta_theta_p_error + b.delta_theta_p_error)
            worst = max(worst, ratio)
            print(f"{h:>4g} {u:>4g} {v:>6g} {a.delta_theta_p:>16.10f} ± {a.delta_theta_p_error:<8.1e} "
                  f"{b.delta_theta_p:>16.10f} ± {b.delta_theta_p_error:<8.1e} {ratio:>10.3f}", flush=True)
        (pp,), (pg,) = runs["periodic"].profiles, runs["graded"].profiles
        # ε at the graded profile's points within 3 ridges of the front line and beyond 20 periodic spacings
        # from it (the periodic grid does not resolve the strain's tip), the periodic one interpolated
        ridge = max(h, (u * h**3 / 3.0) ** 0.25)
        dx = float(np.min(np.diff(np.sort(pp.x))))
        near = (np.abs(pg.x) < 3.0 * ridge) & (np.abs(pg.x) > 20.0 * dx)
        xs = pg.x[near]
        order = np.argsort(pp.x)
        ep = np.interp(xs, pp.x[order], pp.eps[order])
        ep_err = np.interp(xs, pp.x[order], pp.extra["front_eps_error"][order])
        diff = np.abs(pg.eps[near] - ep)
        both = pg.extra["front_eps_error"][near] + ep_err
        k = int(np.argmax(diff / both))
        # the periodic grid gauges mean ε = 0 over its period, the isolated line ε(±∞) = 0: apart by a constant
        offset = float(np.median(pg.eps[near] - ep))
        shifted = np.abs(pg.eps[near] - ep - offset)
        print(f"{h:>4g} {u:>4g} eps at {args.profile:g} v*: largest |graded - periodic| {diff.max():.2e} "
              f"(|eps| up to {np.abs(pg.eps[near]).max():.2e}); worst against both eps_error "
              f"{diff[k] / both[k]:.3f} at x = {xs[k]:.3g}; less the gauges' constant {offset:.2e}: "
              f"{shifted.max():.2e}", flush=True)
    print(f"worst dtheta_P: {worst:.3f} of the two estimates")


if __name__ == "__main__":
    main()
