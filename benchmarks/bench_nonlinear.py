"""Benchmark of the nonlinear isolated-line solver: time per speed point on the default ladder,
Newton and GMRES iterations, the FFT share of the time, and pyfftw against numpy's FFT (periodic
path); then the 1e-4 sweeps of the working asymmetric scene (periodic) and of the large-deformation
scene (graded mesh).

Medians of repeated runs in one single-threaded process; ratios are within this run. Run with `make bench`.
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()   # one core, as the CLI and its workers run (BLAS threads otherwise)

from bench_scenes import FFT, KernelClock  # noqa: E402 - the kernel clock of the seed-scene table
from softridge_cli.nonlinear import IsolatedLineSolver, auto_ladder  # noqa: E402
from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.substrate import Layer  # noqa: E402
from softridge_cli.surfaces import SurfaceEnergy  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
WORKING = CONFIGS / "seed-asymmetric-working-nonlinear.toml"
LARGE = CONFIGS / "seed-large-deformation-nonlinear.toml"   # Υ = γ: the graded mesh

SCENES = {
    "linear-check (U = 10)": (SurfaceEnergy(10.0), SurfaceEnergy(10.0)),
    "large-deformation (U = 1)": (SurfaceEnergy(1.0), SurfaceEnergy(1.0)),
    "asymmetric-working": (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0)),
}


class FFTClock(KernelClock):
    """Adds up the time spent inside RealFFT.forward/backward."""

    def __init__(self):
        super().__init__(FFT)


def run(surfaces, v: float, backend: str, repeat: int = 3, thickness: float = math.inf):
    sv, sl = surfaces
    ladder = auto_ladder(0.5, float(sv.stress(0.0)), float(sl.stress(0.0)), v, thickness=thickness)
    solver = IsolatedLineSolver(0.5, sv, sl, ladder, backend,
                                substrate=Layer(thickness) if math.isfinite(thickness) else None)
    solver.prepare()
    times, ffts = [], []
    for _ in range(repeat):
        solver.restart()
        with FFTClock() as clock:
            t0 = time.perf_counter()
            got = solver.solve(v)
            front, levels = got.lines["front"], got.solves
            times.append(time.perf_counter() - t0)
        ffts.append(clock.seconds)
    newton = sum(l.result.nit for l in levels)
    gm = sum(l.result.gmres_iterations for l in levels)
    rel = front["delta_theta"].error / abs(front["delta_theta"].value)
    sizes = [s.problem.points for s in solver.solvers]
    return statistics.median(times), statistics.median(ffts), newton, gm, rel, sizes


def main() -> None:
    print("nonlinear solver, one speed point from the static state (default ladder for that speed), median of 3")
    print(f"{'scene':>26} {'v/v*':>6} {'fft':>7} {'s/point':>8} {'FFT share':>9} {'Newton':>6} {'GMRES':>6}"
          f" {'est. rel. err':>13}  grid sizes")
    for name, surfaces in SCENES.items():
        for v in (1.0, 100.0):
            res = {}
            for backend in ("pyfftw", "numpy"):
                t, tf, nit, gm, rel, sizes = run(surfaces, v, backend)
                res[backend] = t
                print(f"{name:>26} {v:>6g} {backend:>7} {t:>8.3f} {tf / t:>9.0%} {nit:>6d} {gm:>6d} {rel:>13.1e}  {sizes}")
            print(f"{'':>26} {'':>6} numpy/pyfftw time ratio {res['numpy'] / res['pyfftw']:.2f}")
    layers()
    at_tolerance(WORKING, 1e-4)
    at_tolerance(LARGE, 1e-4)


def layers() -> None:
    """Time per point on layers beside the half-space (constant tensions, periodic grid, pyfftw)."""
    print("\nlayers (periodic grid, layer kernel): one point from the static state, median of 3")
    print(f"{'scene':>26} {'h0':>6} {'v/v*':>6} {'s/point':>8} {'FFT share':>9} {'est. rel. err':>13}  grid sizes")
    for name in ("linear-check (U = 10)", "large-deformation (U = 1)"):
        for h in (math.inf, 10.0, 1.0, 0.1):
            t, tf, nit, gm, rel, sizes = run(SCENES[name], 1.0, "pyfftw", thickness=h)
            print(f"{name:>26} {h:>6g} {1.0:>6g} {t:>8.3f} {tf / t:>9.0%} {rel:>13.1e}  {sizes}")


def at_tolerance(path: Path, tolerance: float) -> None:
    """A seed scene's sweep (17 speeds, 0 and ±1e-4 … ±1e3 v*) at `tolerance`, in this process on one
    core: time per point (its refinements included, the static solves of each ladder not), and the
    sweep's wall time over its points (everything included)."""
    scene = load_scenes(path, [f"solver.tolerance={tolerance}", "velocity.profiles=[]"])[0]
    t0 = time.perf_counter()
    run = run_scene(scene)
    wall = time.perf_counter() - t0
    moving = [p for p in run.points if p.velocity != 0.0]
    ok = [p for p in moving if p.success]
    times = [p.wall_time for p in moving]
    print(f"\n{scene.name} sweep ({scene.nonlinear_discretisation}) at solver.tolerance = {tolerance:g}: "
          f"{len(ok)} of {len(moving)} moving points "
          f"converged; per point median {statistics.median(times):.2f} s (range {min(times):.2f} ... "
          f"{max(times):.2f}); sweep {wall:.1f} s = {wall / len(run.points):.2f} s per point, static solves included")
    for p in moving:
        rel = max(p.front.delta_theta_error / abs(p.front.delta_theta), p.rear.delta_theta_error / abs(p.rear.delta_theta)) \
            if p.success else float("nan")
        grid = (f"panels/decade {p.diagnostics['per_decade']:.0f}" if "per_decade" in p.diagnostics
                else f"spacing {p.diagnostics.get('spacing', float('nan')):.4g}")
        print(f"  v = {p.velocity:>8g} v*  {p.wall_time:6.2f} s  {grid}"
              f"  est. rel. err {rel:.1e}  {p.status.name.lower()}")


if __name__ == "__main__":
    main()
