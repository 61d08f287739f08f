"""A tabulated gel on the graded mesh: configs/pdms-water-table.toml with Υ_SV = Υ_SL = γ (its own
tensions, 0.375γ each, close no Neumann triangle: the nonlinear model has no solution there) and the
speeds 1e-9 … 1e-5 m/s at solver.tolerance = 1e-4, one core, one process, on the graded mesh (where
"auto" sends it) and on the periodic grid; how many points converge, the median and largest seconds a
point (its refinements included, the static solve and the kernel's one-time tabulation not), the
whole run, and the kernel's tabulation. With `--scene layer`: configs/pdms-water-layer-table.toml (the same
table on a 1 mm film, its own tensions 42/58 mN/m, 1e-9 … 1e-4 m/s), on the graded mesh by default.

All timings come from this one run (the machine is shared): compare them with each other only.
Run with `python benchmarks/bench_table.py [--scene half-space|layer] [--discretisations graded,periodic]
[--tolerance 1e-4]`.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.nonlinear.graded.layer import layer_kernels  # noqa: E402
from softridge_cli.nonlinear.graded.table import table_kernel  # noqa: E402
from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SPEEDS = [1e-9, 1e-8, 1e-7, 1e-6, 1e-5]   # m/s (v* = 0.311 mm/s for the table's τ)
LAYER_SPEEDS = [1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", choices=("half-space", "layer"), default="half-space")
    ap.add_argument("--discretisations", default=None, help="default: graded,periodic (half-space), graded (layer)")
    ap.add_argument("--tolerance", default="1e-4")
    args = ap.parse_args()
    layer = args.scene == "layer"
    discretisations = args.discretisations or ("graded" if layer else "graded,periodic")
    speeds = LAYER_SPEEDS if layer else SPEEDS
    sets = [f"velocity.values={speeds}", "velocity.profiles=[]", 'solver.method="nonlinear"',
            f"solver.tolerance={args.tolerance}"]
    if not layer:
        sets += ["surface.SV=[0.072,0.0,0.0]", "surface.SL=[0.072,0.0,0.0]"]
    config = "pdms-water-layer-table.toml" if layer else "pdms-water-table.toml"
    what = "1 mm film, 42/58 mN/m, 1e-9 ... 1e-4" if layer else "Upsilon = gamma, 1e-9 ... 1e-5"
    print(f"{config[:-5]}, {what} m/s, tolerance {args.tolerance}, one core")
    print(f"{'discretisation':>14} {'ok':>5} {'median s':>9} {'max s':>8} {'run s':>8}   dtheta_adv (error)")
    for disc in discretisations.split(","):
        (scene,) = load_scenes(CONFIGS / config, sets + [f'solver.discretisation="{disc}"'])
        if disc == "graded":
            start = time.perf_counter()
            table_kernel(scene.gel)   # (once per process: the points' times leave it out)
            if layer:   # and the layer kernels of the table's n and low-frequency b
                layer_kernels(scene.gel.n), layer_kernels(scene.gel.n_low)
            print(f"{'':>14} the table's kernel tabulated in {time.perf_counter() - start:.1f} s", flush=True)
        start = time.perf_counter()
        run = run_scene(scene)
        seconds = time.perf_counter() - start
        moving = [p for p in run.points if p.velocity != 0.0]
        times = [p.wall_time for p in moving]
        values = "  ".join(f"{p.front.delta_theta:.7g} ({p.front.delta_theta_error:.1e})" if p.success
                           else p.status.name for p in moving)
        print(f"{disc:>14} {sum(p.success for p in moving):>2}/{len(moving):<2} {statistics.median(times):>9.2f} "
              f"{max(times):>8.2f} {seconds:>8.1f}   {values}", flush=True)


if __name__ == "__main__":
    main()
