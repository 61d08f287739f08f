"""The seed scenes' cost table: per scene, the time per speed point at solver.tolerance = 1e-4 and
1e-6 (median over 0.01, 1 and 100 v*, the refinements a point needs included, the static solves not),
the share of the method's kernel in the run (FFTs on the periodic grid; dense linear algebra on the
graded mesh: LU factorisations and solves, GMRES), and the wall time of a 24-speed sweep (0 and 23
speeds from 1e-2 to 1e2 v*, the scene's own tolerance) and of the scene file's own sweep (its speeds,
both signs, and its profiles) on 1 and 2 workers of the process pool, medians of interleaved runs;
beside each speed-up, the most that Amdahl's law allows it: T₁/(S + (T₁ − S)/2), with S a worker's
one-time work as a fresh process pays it (bench_parallel's measure) and T₁ the 1-worker time (with no
contention and perfect balance; S and T₁ are measured, so a run on a noisy host can lie a little above it).

All timings come from this one run (the machine is shared): compare them with each other only.
Run with `make bench`, or `python benchmarks/bench_scenes.py [--repeat N] [--scenes a,b]`.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()   # one core, as the CLI and its workers run

import numpy as np  # noqa: E402

from softridge_cli import fftplans  # noqa: E402
from softridge_cli.executors import ProcessExecutor, execute  # noqa: E402
from softridge_cli.nonlinear.graded import line as graded_line  # noqa: E402
from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import assemble, plan, run_scene  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
# the seed scenes as their files set them, and the working scene on the periodic grid (name:discretisation)
SEED = ("linear-check", "large-deformation", "symmetric-shuttleworth", "asymmetric-working",
        "asymmetric-working:periodic", "asymmetric-printed")
POINT_SPEEDS = [0.01, 1.0, 100.0]
SWEEP_SPEEDS = [0.0] + [float(x) for x in np.logspace(-2, 2, 23)]


FFT = ((fftplans.RealFFT, "forward"), (fftplans.RealFFT, "backward"))
DENSE = ((graded_line, "lu_factor"), (graded_line, "lu_solve"), (graded_line, "_gmres"), (graded_line, "refined_solve"))


class KernelClock:
    """Adds up the time spent in the methods' kernels (``targets``: (owner, name) of the functions):
    RealFFT.forward/backward (periodic grid); the dense linear algebra of the graded mesh, LU
    factorisations and solves, GMRES on the dense Jacobian (its products and preconditioner
    solves) and the passive strain's refined solve (its factors, products and solves). A kernel
    called inside another counts once."""

    def __init__(self, targets=FFT + DENSE):
        self.seconds = 0.0
        self._saved = list(targets)
        self._orig = [getattr(owner, name) for owner, name in self._saved]

    def __enter__(self):
        clock = self
        depth = [0]

        def timed(fn):
            def wrapper(*args, **kwargs):
                depth[0] += 1
                t0 = time.perf_counter()
                try:
                    return fn(*args, **kwargs)
                finally:
                    depth[0] -= 1
                    if depth[0] == 0:
                        clock.seconds += time.perf_counter() - t0
            return wrapper

        for (owner, name), fn in zip(self._saved, self._orig):
            setattr(owner, name, timed(fn))
        return self

    def __exit__(self, *exc):
        for (owner, name), fn in zip(self._saved, self._orig):
            setattr(owner, name, fn)


def per_point(path: Path, tolerance: float, sets=()) -> tuple[float, float, int, str]:
    """(median s per point, kernel share of the run, points converged, discretisation) at a tolerance."""
    scene = load_scenes(path, [f"solver.tolerance={tolerance}", "velocity.profiles=[]",
                               f"velocity.values={POINT_SPEEDS}", *sets])[0]
    with KernelClock() as clock:
        t0 = time.perf_counter()
        run = run_scene(scene)
        wall = time.perf_counter() - t0
    ok = sum(p.success for p in run.points)
    return statistics.median(p.wall_time for p in run.points), clock.seconds / wall, ok, scene.nonlinear_discretisation


def sweep(scenes, workers: int) -> tuple[float, int, str]:
    """Wall time of the whole sweep in the pool (its start-up included), the points converged, and the
    first failed point's status and message."""
    t0 = time.perf_counter()
    executor = ProcessExecutor(workers)
    tasks = plan(scenes)
    records = execute(tasks, executor, {})
    executor.close()
    wall = time.perf_counter() - t0
    run = assemble(scenes[0], tasks, records)
    failed = [p for p in run.points if not p.success]
    why = f"{failed[0].status.name.lower()}: {failed[0].message[:90]}" if failed else ""
    return wall, sum(p.success for p in run.points), why


def main() -> None:
    from bench_parallel import _fresh_one_time, amdahl_bound   # (it imports this module's constants)

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--scenes", default=",".join(SEED))
    args = ap.parse_args()
    print(f"seed scenes: s per point at tolerance 1e-4 and 1e-6 (median of {POINT_SPEEDS} v*; converged of "
          f"{len(POINT_SPEEDS)}), kernel share; 24-speed sweep (0, 1e-2 ... 1e2 v*) on 1 and 2 workers, "
          f"medians of {args.repeat} interleaved runs")
    print(f"{'scene':>24} {'method':>8} {'1e-4 s/pt':>9} {'kernel':>6} {'1e-6 s/pt':>9} {'kernel':>6}"
          f" {'1 worker':>8} {'2 workers':>9} {'speed-up':>8} {'bound':>6} {'points':>7} {'own: 1 worker':>13}"
          f" {'2 workers':>9} {'speed-up':>8} {'bound':>6} {'S ms':>5}")
    for name in args.scenes.split(","):
        name, _, forced = name.partition(":")
        sets = [f"solver.discretisation={forced}"] if forced else []
        path = CONFIGS / f"seed-{name}-nonlinear.toml"
        t4, k4, ok4, method = per_point(path, 1e-4, sets)
        t6, k6, ok6, _ = per_point(path, 1e-6, sets) if ok4 else (0.0, 0.0, 0, method)
        scenes = load_scenes(path, ["velocity.profiles=[]", f"velocity.values={SWEEP_SPEEDS}", *sets])
        own = load_scenes(path, sets)   # the scene file's own speeds and profiles
        walls: dict[int, list[float]] = {1: [], 2: []}
        own_walls: dict[int, list[float]] = {1: [], 2: []}
        converged = 0
        for _ in range(args.repeat):
            for w in walls:
                wall, converged, why = sweep(scenes, w)
                walls[w].append(wall)
                own_walls[w].append(sweep(own, w)[0])
        one, two = (statistics.median(walls[w]) for w in (1, 2))
        own_one, own_two = (statistics.median(own_walls[w]) for w in (1, 2))
        if not converged:   # nothing to time: every point is refused (no solution), as the run file says why
            print(f"{name:>24} {method:>8}  no point converges ({why}): nothing to time", flush=True)
            continue
        S = _fresh_one_time(name, 3, sets)
        print(f"{name:>24} {method:>8} {t4:>6.2f} ({ok4}) {k4:>6.0%} {t6:>6.2f} ({ok6}) {k6:>6.0%}"
              f" {one:>7.2f}s {two:>8.2f}s {one / two:>7.2f}x {amdahl_bound(one, S):>5.2f}x"
              f" {converged:>3}/{len(SWEEP_SPEEDS)}"
              f" {own_one:>12.2f}s {own_two:>8.2f}s {own_one / own_two:>7.2f}x {amdahl_bound(own_one, S):>5.2f}x"
              f" {S * 1e3:>5.0f}"
              f"   (2 workers: {' '.join(f'{w:.2f}' for w in walls[2])}; own {' '.join(f'{w:.2f}' for w in own_walls[2])})",
              flush=True)


if __name__ == "__main__":
    main()
