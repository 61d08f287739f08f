"""Benchmark of parallel fits: the joint fit of `make fit-shuttleworth` (theta and theta_s of water on
PDMS with a Shuttleworth effect on both surfaces, 16 speeds, gamma_SL^1 and gamma_SL^2 free, by the
nonlinear solver) on 1 and on 2 worker processes. Reports the median wall time of each over
interleaved runs, the speed-up of 2 workers over 1, the model evaluations, and checks that both give
the same fit bit for bit (values, errors, chi2, residuals, the fitted curve); then what this host
allows: two copies of the one-worker fit at once, each in its own process, against one.

All timings come from this one run (the machine is shared): compare them with each other only.
Run with `make bench`, or `python benchmarks/bench_fit.py [--repeat N]`.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

from softridge_cli.worker import pin_single_thread

pin_single_thread()   # as the CLI runs it: one thread here and in each worker

import numpy as np  # noqa: E402

from softridge_cli.fitting import fit  # noqa: E402
from softridge_cli.measurements import read_measurements  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "configs" / "pdms-water-shuttleworth.toml"
DATA = ROOT / "configs" / "data" / "pdms-water-shuttleworth-synthetic.csv"
START = ["surface.SL=[0.0536, 0.0, 0.2]"]          # make fit-shuttleworth's start
FREE = ["surface.SL[1]", "surface.SL[2]"]


def one(workers: int):
    data = read_measurements([str(DATA)])
    t0 = time.perf_counter()
    r = fit(SCENE.read_text(), str(SCENE), START, FREE, data, workers=workers)
    return time.perf_counter() - t0, r


def same(a, b) -> bool:
    """Whether two fits are the same bits."""
    arrays = [(a.value, b.value), (a.error, b.error), (a.correlation, b.correlation), (a.residuals, b.residuals)]
    return (a.success and b.success and a.chi2 == b.chi2 and a.nfev == b.nfev
            and json.dumps(a.curve, sort_keys=True) == json.dumps(b.curve, sort_keys=True)   # NaN where NaN
            and all(np.array_equal(x, y, equal_nan=True) for x, y in arrays))


def copies(count: int) -> float:
    """Wall time of ``count`` one-worker fits at once, each in a process of its own (the host's
    contention: two copies of a job that has no serial part)."""
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, __file__, "--single"], stdout=subprocess.DEVNULL)
             for _ in range(count)]
    for p in procs:
        if p.wait() != 0:
            raise SystemExit("a copy of the one-worker fit failed")
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs of each (interleaved)")
    ap.add_argument("--single", action="store_true", help=argparse.SUPPRESS)   # one copy, for copies()
    args = ap.parse_args()
    if args.single:
        one(1)
        return
    times: dict[int, list[float]] = {1: [], 2: []}
    alone, pair = [], []
    results = {}
    for _ in range(args.repeat):
        for w in (1, 2):
            t, results[w] = one(w)
            times[w].append(t)
        alone.append(copies(1))
        pair.append(copies(2))
    r1, r2 = results[1], results[2]
    med = {w: statistics.median(ts) for w, ts in times.items()}
    kappa = statistics.median(pair) / statistics.median(alone)
    print(f"joint fit of make fit-shuttleworth ({r1.n_points} values, {len(FREE)} free, {r1.nfev} model evaluations): "
          f"{', '.join(f'{k} = {v:.5g} +- {e:.2g}' for k, v, e in zip(FREE, r1.value, r1.error))}")
    print(f"{'workers':>8} {'median s':>9}   runs")
    for w in (1, 2):
        print(f"{w:>8} {med[w]:>9.2f}   {', '.join(f'{t:.2f}' for t in times[w])}")
    print(f"speed-up of 2 workers over 1: {med[1] / med[2]:.2f}x (target >= 1.7x)")
    print(f"this host: two one-worker fits at once take {kappa:.2f}x as long as one "
          f"(medians {statistics.median(pair):.2f} and {statistics.median(alone):.2f} s, in processes of their own), "
          f"so 2 workers can give at most {2.0 / kappa:.2f}x; the pool reaches {med[1] / med[2] / (2.0 / kappa):.0%} of that")
    print(f"the same fit on 1 and 2 workers, bit for bit: {'yes' if same(r1, r2) else 'NO'}")


if __name__ == "__main__":
    main()
