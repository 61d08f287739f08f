"""Layers on the graded mesh: per thickness, Υ = γ, n = ½, the speeds ±0.01 … ±100 v* (both lines of
each) at solver.tolerance = 1e-4 on one core, in one process: how many points converge (or stop at a
critical speed), the median and largest time a point (its refinements included, the static solve not),
and the same points on a half-space; then configs/layers-large-deformation.toml and
configs/pdms-water-layer.toml as their files set them, at 1e-4, on one core.

All timings come from this one run (the machine is shared): compare them with each other only.
Run with `make bench`, or `python benchmarks/bench_layers.py [--thickness 0.03,0.1,...]`.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()

from softridge_cli.results import Status  # noqa: E402
from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import run_scene  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SPEEDS = [0.0, 0.01, -0.01, 0.1, -0.1, 1.0, -1.0, 10.0, -10.0, 100.0, -100.0]
ELL = 0.072 / 390.0   # γ/G of the scene files, m


def _points(path: Path, sets: list[str]):
    """(points, seconds) of one scene's run on one core."""
    (scene,) = load_scenes(path, sets)
    start = time.perf_counter()
    run = run_scene(scene)
    return run.points, time.perf_counter() - start


def _row(label: str, points, seconds: float) -> str:
    moving = [p for p in points if p.velocity != 0.0]
    done = sum(p.success for p in moving)
    critical = sum(p.status == Status.NO_SOLUTION for p in moving)
    times = [p.wall_time for p in moving]
    return (f"{label:>16} {done:>3}/{len(moving):<3} {critical:>8} {statistics.median(times):>9.3f} "
            f"{max(times):>8.3f} {seconds:>8.2f}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--thickness", default="0.03,0.1,0.3,1,3,10,30")
    args = ap.parse_args()
    import tempfile

    text = (CONFIGS / "layers-large-deformation.toml").read_text()
    scene = Path(tempfile.mkdtemp()) / "layer.toml"   # the scene file without its [sweep] of thicknesses
    scene.write_text(text[: text.index("[sweep]")] + '\n[substrate]\nthickness = "inf"\n')
    speeds = [f"velocity.values={SPEEDS}", "velocity.profiles=[]", "solver.tolerance=1e-4"]
    print("Upsilon = gamma, n = 1/2, +-0.01 ... +-100 v*, tolerance 1e-4, one core")
    print(f"{'substrate':>16} {'ok':>7} {'critical':>8} {'median s':>9} {'max s':>8} {'run s':>8}")
    half = None
    for h in (float(x) for x in args.thickness.split(",")):
        points, seconds = _points(scene, speeds + [f"substrate.thickness={h * ELL!r}"])
        print(_row(f"h0 = {h:g} gamma/G", points, seconds), flush=True)
    points, seconds = _points(scene, speeds + ['substrate.thickness="inf"'])
    half = statistics.median(p.wall_time for p in points if p.velocity != 0.0)
    print(_row("half-space", points, seconds))
    print(f"(the half-space's median point: {half:.3f} s)")
    print("\nthe scene files at tolerance 1e-4, one core")
    timings = {}
    for name in ("layers-large-deformation", "pdms-water-layer"):
        start = time.perf_counter()
        scenes = load_scenes(CONFIGS / f"{name}.toml", ["solver.tolerance=1e-4"])
        runs = [run_scene(s) for s in scenes]
        points = [p for r in runs for p in r.points]
        timings[name] = (time.perf_counter() - start, len(scenes), [float(v) for v in scenes[0].velocities])
        print(_row(name, points, timings[name][0]))
    seconds, count, own = timings["layers-large-deformation"]
    points, half_run = _points(scene, [f"velocity.values={own}", "velocity.profiles=[]", "solver.tolerance=1e-4"])
    print(_row("same on half-sp.", points, half_run))
    print(f"layers-large-deformation against its {count} scenes' points on a half-space: {seconds / (count * half_run):.2f}x")


if __name__ == "__main__":
    main()
