"""A study: the apparent exponent of θ_S(v) of an advancing line, the question the seed's experiments
pose (they fit θ_S − θ_S(0) ∝ v^{n/2}; the model's constant-tension and two-sided scenes give vⁿ at
small speed). Water on PDMS (configs/pdms-water-one-sided.toml: n = 0.58, G = 390 Pa, τ = 0.54 s,
γ = 72 mN/m), the advancing (front) line on the graded half-space at solver.tolerance, for:

- ``one-sided``: SV constant at 42 mN/m, SL = [0.058, 0, γ_SL²] N/m (58 mN/m at rest, rising with
  strain; decision 19 of docs/model.md), for each ``--g2``;
- ``two-sided``: configs/pdms-water-shuttleworth.toml (42 and 58 mN/m at rest, both rising);
- ``nearly one-sided``: SV = [0.042, 0, γ_SV²] for each ``--near``, SL as the first one-sided scene;
- ``constant``: Υ_SV = 42, Υ_SL = 58 mN/m, no strain dependence.

Printed per scene and speed: θ_S and its error estimate, θ_S − θ_S(0) and its local exponent
d ln|θ_S − θ_S(0)|/d ln v, the step from the previous speed and its local exponent (reference-free:
θ_S = a + b v^α has steps ∝ v^α); then the exponents of straight-line fits of both against ln v over
each window of ``--decades`` decades the speeds allow, up to the line's critical speed where it has one.

    python benchmarks/theta_s_exponent.py [--g2 0.01,0.1] [--near 1e-3,1e-4] [--tolerance 1e-5]
        [--decades 2] [--vmin 1e-9] [--vmax 1e-4] [--per-decade 4] [--figure PNG]

The line moves into its passive side (SV) here: decision 19's A = 0 branch. The drop's receding line
of a one-sided scene moves away from it and has no solution here; the advancing line, which
experiments read, exists up to its own critical speed (a sweep of it alone: velocity.lines = "front").
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from softridge_cli.scene import load_scenes
from softridge_cli.sweep import SolverCache, discretisation_of, to_tolerance

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "configs" / "pdms-water-one-sided.toml"   # water on PDMS; each case sets its surfaces and speeds


def advancing(scene, speeds_vstar):
    """θ_S (rad), its error, the static θ_S, and where the chain stopped (message) of the front line."""
    disc = discretisation_of(scene)
    cache = SolverCache()
    domain = disc.domain(max(speeds_vstar))   # (the graded mesh: the scene's one mesh, for its speeds)
    solver, failure = cache.get(scene, domain)
    if failure is not None:
        raise SystemExit(f"{scene.name}: no static state: {failure.message}")
    solver.restart()
    rest, _, _ = to_tolerance(scene, 0.0, domain, solver, None, cache, ("front",))
    out, stop = [], None
    for v in speeds_vstar:
        point, domain, solver = to_tolerance(scene, v, domain, solver, None, cache, ("front",))
        if not point.success:
            stop = f"stops at v = {v:.4g} v*: {point.status.name.lower()}: {point.message[:160]}"
            break
        out.append((v, point.front.theta_s, point.front.theta_s_error))
    return rest.front.theta_s, out, stop


def windows(v, d, decades: float):
    """(v_lo, v_hi, exponent) of straight-line fits of ln|d| against ln v over every window of
    ``decades`` decades (to 1e-6) from a speed of v."""
    lv, ld = np.log(v), np.log(np.abs(d))
    span = decades * math.log(10.0)
    got = []
    for i in range(len(v)):
        j = int(np.searchsorted(lv, lv[i] + span + 1e-6, side="right"))
        if j - i < 3 or lv[j - 1] - lv[i] < span - 1e-6:
            continue
        got.append((v[i], v[j - 1], float(np.polyfit(lv[i:j], ld[i:j], 1)[0])))
    return got


def local(v, d):
    """The local exponents d ln|d|/d ln v between neighbours (NaN where d changes sign or vanishes)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.diff(np.log(np.abs(d))) / np.diff(np.log(v))
    out[(d[1:] * d[:-1]) <= 0] = np.nan
    return np.concatenate([[np.nan], out])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--g2", default="0.01,0.1", help="gamma_SL^2 of the one-sided scenes, N/m (comma list)")
    ap.add_argument("--near", default="1e-3,1e-4",
                    help="gamma_SV^2 (N/m, comma list) of nearly one-sided scenes: SV = [0.042, 0, it], SL as the "
                         "first one-sided scene ('' for none)")
    ap.add_argument("--tolerance", type=float, default=1e-5)
    ap.add_argument("--decades", type=float, default=2.0)
    ap.add_argument("--vmin", type=float, default=1e-9, help="m/s")
    ap.add_argument("--vmax", type=float, default=1e-4, help="m/s")
    ap.add_argument("--per-decade", type=int, default=4)
    ap.add_argument("--figure", metavar="PNG", help="also draw theta_S(v) of every scene to this file")
    args = ap.parse_args()
    drawn = []
    cases = [(f"one-sided, gamma_SL^2 = {g} N/m", "[0.042, 0.0, 0.0]", f"[0.058, 0.0, {g}]")
             for g in (float(s) for s in args.g2.split(","))]
    first = float(args.g2.split(",")[0])
    cases += [(f"nearly one-sided, gamma_SV^2 = {g} N/m, gamma_SL^2 = {first} N/m", f"[0.042, 0.0, {g}]",
               f"[0.058, 0.0, {first}]") for g in (float(x) for x in args.near.split(",") if x)]
    cases += [("two-sided (configs/pdms-water-shuttleworth.toml)", "[0.035, 0.007, 0.1]", "[0.0536, 0.0044, 0.3]"),
              ("constant tensions", "[0.042, 0.0, 0.0]", "[0.058, 0.0, 0.0]")]
    count = int(round(math.log10(args.vmax / args.vmin) * args.per_decade)) + 1
    v_si = np.geomspace(args.vmin, args.vmax, count)
    n = 0.58
    print(f"advancing line, water on PDMS (n = {n}), tolerance {args.tolerance:g}; n/2 = {n / 2:.3g}, n = {n:.3g}")
    for name, sv, sl in cases:
        (scene,) = load_scenes(SCENE, [f"surface.SV={sv}", f"surface.SL={sl}", f"solver.tolerance={args.tolerance!r}",
                                       "velocity.values=[" + ", ".join(repr(float(x)) for x in v_si) + "]"])
        vstar = v_si / scene.v_star
        rest, rows, stop = advancing(scene, list(vstar))
        print(f"\n{name}: theta_S(0) = {math.degrees(rest):.6f} deg (at rest)")
        print(f"{'v [m/s]':>10} {'v/v*':>10} {'theta_S deg':>12} {'err deg':>9} {'minus rest':>11} {'exp':>6} "
              f"{'step deg':>11} {'exp':>6}")
        v = np.array([r[0] for r in rows])
        ts = np.array([r[1] for r in rows])
        err = np.array([r[2] for r in rows])
        d = ts - rest                       # against the static state, as an experiment reads it
        step = np.diff(ts)                  # reference-free: θ_S = a + b v^α has steps ∝ v^α
        mid = np.sqrt(v[1:] * v[:-1])
        a_rest, a_step = local(v, d), np.concatenate([[np.nan], local(mid, step)])
        for k, (vv, t, e) in enumerate(rows):
            st = f"{math.degrees(step[k - 1]):11.3e}" if k else " " * 11
            print(f"{vv * scene.v_star:10.3g} {vv:10.3g} {math.degrees(t):12.6f} {math.degrees(e):9.1e} "
                  f"{math.degrees(d[k]):11.4e} {a_rest[k]:6.3f} {st} {a_step[k]:6.3f}")
        if stop:
            print(f"  {stop}")
        drawn.append((name, v * scene.v_star, ts, rest))
        if len(rows) < 3 or np.max(np.abs(d)) < 10.0 * np.max(err):
            print("  theta_S does not move beyond its error estimates: no exponent to read")
            continue
        print(f"  theta_S at {v[0] * scene.v_star:g} m/s minus at rest: {math.degrees(d[0]):+.4g} deg; from there "
              f"to {v[-1] * scene.v_star:g} m/s: {math.degrees(ts[-1] - ts[0]):+.4g} deg")
        for what, vv, dd in (("theta_S - theta_S(rest)", v, d), ("the steps of theta_S", mid, step)):
            fits = windows(vv, dd, args.decades)
            if not fits:
                continue
            slopes = [f[2] for f in fits]
            print(f"  exponent of {what} over {args.decades:g}-decade windows: {min(slopes):.3f} ... {max(slopes):.3f}")
            for lo, hi, sl in fits:
                print(f"    {lo * scene.v_star:9.3g} ... {hi * scene.v_star:9.3g} m/s: {sl:.3f}")
    if args.figure:
        figure(drawn, n, args.figure)


def figure(drawn, n: float, path: str) -> None:
    """θ_S(v) of each scene (left) and θ_S − θ_S(rest) on logarithmic axes with the slopes n and n/2
    (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, v, ts, rest in drawn:
        line, = a.semilogx(v, np.degrees(ts), ".-", label=name)
        a.semilogx([v[0] / 3], [math.degrees(rest)], "o", mfc="none", color=line.get_color())
        d = np.degrees(ts - rest)
        if np.max(np.abs(d)) > 1e-6:
            b.loglog(v, np.abs(d), ".-", color=line.get_color())
    v0, v1 = 1e-9, 1e-5
    for k, style in ((n, "k--"), (n / 2, "k:")):
        b.loglog([v0, v1], [1e-2, 1e-2 * (v1 / v0) ** k], style, lw=1, label=f"slope {k:.2f}")
    a.set_xlabel("v (m/s)")
    a.set_ylabel("theta_S (deg); open circles: at rest")
    b.set_xlabel("v (m/s)")
    b.set_ylabel("|theta_S - theta_S(rest)| (deg)")
    a.legend(fontsize=7)
    b.legend(fontsize=7)
    fig.suptitle("advancing line, water on PDMS (n = 0.58): theta_S(v) of one-sided, nearly one-sided and two-sided scenes",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
