"""A Shuttleworth effect on layers: configs/layers-asymmetric-working.toml (the seed's working surfaces,
h₀ = 0.03 … 30 γ/G, 0.01 … 10 v*) on the graded mesh against the periodic grid, at the config's tolerance
or another. Printed per thickness: the seconds each took (one process), the points each converged, and
the largest |graded − periodic| over the two estimates summed, over Δθ and θ_S of both lines.

    python benchmarks/layers_shuttleworth_graded.py [--tolerance 1e-2]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

CONFIG = Path(__file__).resolve().parent.parent / "configs/layers-asymmetric-working.toml"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tolerance", default=None, help="solver.tolerance (default: the config's)")
    args = ap.parse_args(argv)
    sets = [] if args.tolerance is None else [f"solver.tolerance={args.tolerance}"]
    print("h0 [gamma/G]  graded s  periodic s  converged g/p  worst |g - p| / (est_g + est_p)")
    for scene in load_scenes(CONFIG, sets):
        runs, seconds = {}, {}
        for disc in ("graded", "periodic"):
            start = time.perf_counter()
            runs[disc] = [p for p in run_scene(replace(scene, discretisation=disc)).points if p.velocity != 0.0]
            seconds[disc] = time.perf_counter() - start
        worst = 0.0
        for a, b in zip(runs["graded"], runs["periodic"]):
            if not (a.success and b.success):
                continue
            for x, y in ((a.front, b.front), (a.rear, b.rear)):
                for key in ("delta_theta", "theta_s"):
                    err = getattr(x, key + "_error") + getattr(y, key + "_error")
                    worst = max(worst, abs(getattr(x, key) - getattr(y, key)) / err)
        ok = [sum(p.success for p in runs[d]) for d in ("graded", "periodic")]
        print(f"{scene.thickness * scene.G / scene.gamma:12.4g}  {seconds['graded']:8.1f}  {seconds['periodic']:10.1f}  "
              f"{ok[0]:>5}/{ok[1]:<5}      {worst:.2f}", flush=True)


if __name__ == "__main__":
    main()
