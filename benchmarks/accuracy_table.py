"""The accuracy table of docs/accuracy.md: each seed scene with a solution at 0.1, 1 and 100 v* on
its default ladder, against a ladder with twice the drops and half the spacing. Prints one Markdown
row per (scene, speed), front line: Δθ, its relative estimate, the relative change against the
reference, the reference's own estimate, and θ_S's estimate and change. A few minutes.

Run with `python benchmarks/accuracy_table.py`.
"""

from __future__ import annotations

from dataclasses import replace

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.nonlinear import IsolatedLineSolver, auto_ladder, solve_points  # noqa: E402
from softridge_cli.surfaces import SurfaceEnergy as S  # noqa: E402

SCENES = {"linear check, Υ = 10γ": (S(10.0), S(10.0)),
          "symmetric Shuttleworth": (S(5.0, 5.0, 10.0), S(5.0, 5.0, 10.0)),
          "asymmetric working": (S(5.5, 5.5, 10.0), S(5.0, 4.5, 10.0)),
          "large deformation, Υ = γ": (S(1.0), S(1.0))}


def row(name: str, sv: S, sl: S, v: float) -> str:
    lad = auto_ladder(0.5, float(sv.stress(0.0)), float(sl.stress(0.0)), v)
    ref = replace(lad, half_width=2 * lad.half_width, spacing=lad.spacing / 2)
    a = solve_points(IsolatedLineSolver(0.5, sv, sl, lad), [0.0, v])[1].front
    b = solve_points(IsolatedLineSolver(0.5, sv, sl, ref), [0.0, v])[1].front
    exact = not (sv.has_shuttleworth or sl.has_shuttleworth)   # θ_S from the rigid triangle
    ts = ("exact", "exact") if exact else (f"{a.theta_s_error:.1e}", f"{abs(a.theta_s - b.theta_s):.1e}")
    return (f"| {name} | {v:g} | {a.delta_theta:.7f} | {a.delta_theta_error / abs(a.delta_theta):.1e} | "
            f"{abs(a.delta_theta - b.delta_theta) / abs(a.delta_theta):.1e} | "
            f"{b.delta_theta_error / abs(b.delta_theta):.1e} | {ts[0]} | {ts[1]} |")


def main() -> None:
    print("| scene | v/v* | Δθ (rad) | estimate (rel.) | actual (rel.) | reference's estimate "
          "| θ_S estimate (rad) | θ_S actual (rad) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (sv, sl) in SCENES.items():
        for v in (0.1, 1.0, 100.0):
            print(row(name, sv, sl, v), flush=True)


if __name__ == "__main__":
    main()
