"""Benchmark of parallel sweeps: a 32-point nonlinear sweep (the working asymmetric Shuttleworth
scene of `make sweep`, 16 speeds each way from 1e-3 to 1e2 v*) in a plain loop in this process, in the
process pool with 1 and 2 workers, on a Dask LocalCluster with 1 and 2 workers started for each sweep
(as `--scheduler local` does), and on a running LocalCluster of 1 and 2 workers (cluster start-up not
counted: both clusters outlive the sweeps). Reports the median wall time of each over interleaved
runs (after one untimed run each), the speed-up of 2 workers over 1 and the parallel efficiency, and
the per-point overhead of the pool and of Dask against the plain loop; the CPU an idle LocalCluster
of 2 takes with Dask's default monitors and with the tool's; then the 24-speed sweep of a
new user for solver.chain = 8 and 4, and where its time goes: each worker's one-time work before its
first task, the tasks' time on 1 and on 2 workers (their ratio: what two at once cost each other),
how far apart the 2 workers end, and the speed-up Amdahl's law allows with these; then, per graded
seed scene (its own sweep and the 24-speed one), the speed-up the pool's schedule allows 2 workers,
the schedule replayed in this process with a solver cache per worker, a fresh worker's one-time work
and the work a sweep then needs for 1.85x; the seed scenes' 96-speed sweeps on 1 and 2 workers;
last, what this host allows any job: two copies at once against one of a compute-bound job in
cache and of the finer level's preconditioner solve (the sweep's part that streams the most
memory). Every variant must give the same numbers; the benchmark checks it.

All timings come from this one run (the machine is shared): compare them with each other only.
Run with `make bench`, or `python benchmarks/bench_parallel.py [--repeat N]`.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from softridge_cli.worker import pin_single_thread

pin_single_thread()   # the plain loop single-threaded too, as the CLI runs it

import numpy as np  # noqa: E402

from softridge_cli.executors import ProcessExecutor, SerialExecutor, available_cores, execute  # noqa: E402
from softridge_cli.scene import load_scenes  # noqa: E402
from softridge_cli.sweep import assemble, plan  # noqa: E402

from bench_scenes import CONFIGS, SWEEP_SPEEDS  # noqa: E402  (the seed scenes and the new user's 24 speeds)

SCENE = """
name = "bench-32"
[liquid]
gamma = 0.072
[rheology]
G = 390.0
tau = 0.54
n = 0.5
[surface]
SV = [5.5, 5.5, 10.0]
SL = [5.0, 4.5, 10.0]
[velocity]
values = {values}
[solver]
method = "nonlinear"
"""


def scenes(tmp: str):
    v = np.logspace(-3, 2, 16)
    path = os.path.join(tmp, "bench-32.toml")
    with open(path, "w") as f:
        f.write(SCENE.format(values=[float(x) for x in np.concatenate([-v[::-1], v])]))
    return load_scenes(path)


def sweep(sc, make_executor):
    """Wall time of one whole sweep (executor start-up included), its Δθ values and the executor."""
    t0 = time.perf_counter()
    executor = make_executor()
    tasks = plan(sc)
    records = execute(tasks, executor, {})
    executor.close()
    wall = time.perf_counter() - t0
    run = assemble(sc[0], tasks, records)
    assert run.all_converged
    return wall, np.array([p.front.delta_theta for p in run.points]), executor


class Timeline:
    """A pool executor whose events are timed as they reach the scheduler: per task the time of its
    first event (the static state ready) and of its end, counted from the executor's start."""

    def __init__(self, workers: int):
        self.executor, self.t0, self.first, self.done = ProcessExecutor(workers), time.perf_counter(), {}, {}
        self.workers, self.name = workers, self.executor.name

    def submit(self, task) -> None:
        self.executor.submit(task)

    def next(self):
        task, event = self.executor.next()
        now = time.perf_counter() - self.t0
        self.first.setdefault(task, now)
        if event[0] in ("done", "failed"):
            self.done[task] = now
        return task, event

    def close(self) -> None:
        self.executor.close()

    def parts(self) -> tuple[float, float, float]:
        """(one-time work: the median over workers of their first task's first event; the tasks' time
        after it, summed; the time between the workers' last ends)."""
        order = sorted(self.done, key=lambda t: self.first[t])
        starts = [self.first[t] for t in order[: self.workers]]
        busy = sum(self.done[t] - self.first[t] for t in order)
        ends = sorted(self.done.values())
        return statistics.median(starts), busy, ends[-1] - ends[-self.workers] if len(ends) >= self.workers else 0.0


def balance(repeat: int) -> None:
    """The 24-speed sweep of a new user (0 and 23 speeds from 1e-2 to 1e2 v*, working asymmetric
    scene): 1 against 2 workers for solver.chain = 8 and 4 (on the graded mesh each line of a chain a
    task: 4 and 6 tasks), medians of interleaved runs."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench-24.toml")
        with open(path, "w") as f:
            f.write(SCENE.format(values=SWEEP_SPEEDS).replace("bench-32", "bench-24"))
        by_chain = {c: load_scenes(path, [f"solver.chain={c}"]) for c in (8, 4)}
    walls = {(c, w): [] for c in by_chain for w in (1, 2)}
    parts = {key: [] for key in walls}
    for _ in range(repeat):
        for (c, w) in walls:
            wall, _, timeline = sweep(by_chain[c], lambda: Timeline(w))
            walls[(c, w)].append(wall)
            parts[(c, w)].append(timeline.parts())
    print(f"\n24-point sweep (0 and 23 speeds 1e-2 ... 1e2 v*), pool, medians of {repeat} interleaved runs")
    for c in by_chain:
        one, two = (statistics.median(walls[(c, w)]) for w in (1, 2))
        tasks = [t for t in plan(by_chain[c]) if t.kind == "points"]
        print(f"  solver.chain = {c} ({len(tasks)} tasks): 1 worker {one:6.2f} s, 2 workers {two:6.2f} s, "
              f"speed-up {one / two:.2f}x")
        (s1, w1, _), (s2, w2, gap) = ([statistics.median(x[i] for x in parts[(c, w)]) for i in range(3)]
                                      for w in (1, 2))
        kappa = w2 / w1
        print(f"    where the time goes: one-time work before a worker's first task {s1:.2f} s (1 worker), "
              f"{s2:.2f} s (2 workers); tasks {w1:.2f} s and {w2:.2f} s in all (two at once: {kappa:.2f}x); "
              f"the 2 workers end {gap:.2f} s apart; Amdahl's bound with these, (S + W)/(S + kW/2): "
              f"{(s1 + w1) / (s2 + kappa * w1 / 2):.2f}x")


GRADED_SEED = ("linear-check", "large-deformation", "symmetric-shuttleworth", "asymmetric-working")


def _submitted(scenes) -> list:
    """A sweep's tasks in the order execute() submits them: static tasks first, then the costliest."""
    return sorted(plan(scenes), key=lambda t: (t.kind != "static", -t.cost))


def _timed(task, cache) -> float:
    """Seconds of one task run in this process with the solver cache ``cache``."""
    from softridge_cli.sweep import run_task

    t0 = time.perf_counter()
    for _event in run_task(task, cache):
        pass
    return time.perf_counter() - t0


def _replay(tasks, workers: int, kappa: float) -> tuple[float, list[float]]:
    """The pool's schedule replayed in this process: each task, in the order the pool takes them, runs
    on the worker that frees first, in that worker's own solver cache (so every piece of one-time
    work, the kernels, static states and meshes a worker builds, is paid where the pool pays it),
    its time κ times its time alone. Returns (when the last worker ends, each worker's busy time)."""
    from softridge_cli.sweep import SolverCache

    caches, clocks = [SolverCache() for _ in range(workers)], [0.0] * workers
    for task in tasks:
        k = clocks.index(min(clocks))
        clocks[k] += kappa * _timed(task, caches[k])
    return max(clocks), clocks


def _one_time(task) -> float:
    """Seconds a worker's one-time work adds to its first task: the task in a fresh solver cache less
    the same task again in that cache (the kernels, static states and meshes then kept)."""
    from softridge_cli.sweep import SolverCache

    cache = SolverCache()
    return _timed(task, cache) - _timed(task, cache)


TARGET = 1.85   # the 2-worker speed-up aimed at (docs/accuracy.md)


def _fresh_one_time(name: str, repeat: int, sets=()) -> float:
    """A worker's one-time work as a fresh process pays it (every array on new pages, as in a forked
    worker): :func:`_one_time` of the scene file's first task (``sets``: its overrides), in a new
    interpreter each time (median)."""
    import subprocess
    import sys

    code = ("import sys; sys.path.insert(0, {here!r}); import bench_parallel as bp; "
            "from softridge_cli.scene import load_scenes; "
            "print(bp._one_time(bp._submitted(load_scenes(bp.CONFIGS / 'seed-{name}-nonlinear.toml', {sets!r}))[0]))")
    here = os.path.dirname(os.path.abspath(__file__))
    runs = [float(subprocess.run([sys.executable, "-c", code.format(here=here, name=name, sets=list(sets))],
                                 check=True, capture_output=True, text=True).stdout) for _ in range(repeat)]
    return statistics.median(runs)


def amdahl_bound(one: float, S: float, kappa: float = 1.0) -> float:
    """The 2-worker speed-up a perfectly balanced sweep of ``one`` seconds on 1 worker allows when each
    worker pays the one-time work S first and two at once cost each other κ: (S + W)/(κ(S + W/2)),
    W = one − S."""
    return one / (kappa * (one + S) / 2.0)


def needed_work(S: float, kappa: float, target: float = TARGET) -> float:
    """The tasks' work W at which a perfectly balanced sweep reaches ``target`` on 2 workers that each
    pay the one-time work S and cost each other κ: (S + W)/(κ(S + W/2)) = target."""
    return S * (kappa * target - 1.0) / (1.0 - kappa * target / 2.0)


def schedules(kappa: float = 1.04, repeat: int = 3) -> None:
    """The speed-up of 2 workers over 1 that the pool's schedule allows each graded seed scene's own
    sweep and its 24-speed sweep: the schedule replayed in this process with one cache per worker
    (:func:`_replay`, κ: what two at once cost each other; best of ``repeat`` interleaved runs)
    against one worker's time; and a worker's one-time work S (:func:`_one_time`, median), which
    both pay: with perfect balance the speed-up would be (S + W)/(κ(2S + W)/2). Last, per scene, S as
    a fresh process pays it (:func:`_fresh_one_time`) and the work a sweep needs for TARGET
    (:func:`needed_work`)."""
    print(f"\nwhat the schedule allows 2 workers, replayed in this process with a cache per worker "
          f"(two at once: {kappa}x; best of {repeat})")
    for name in GRADED_SEED:
        work = {}   # label → the tasks' time W on one worker, its one-time work left out
        for label, sets in (("own sweep", []), ("24 speeds", ["velocity.profiles=[]", f"velocity.values={SWEEP_SPEEDS}"])):
            tasks = _submitted(load_scenes(CONFIGS / f"seed-{name}-nonlinear.toml", sets))
            one, two, once = [], [], []
            for _ in range(repeat):
                one.append(_replay(tasks, 1, 1.0)[0])
                two.append(_replay(tasks, 2, kappa)[0])
                once.append(_one_time(tasks[0]))
            one, two, S = min(one), min(two), statistics.median(once)
            balanced = amdahl_bound(one, S, kappa)
            work[label] = one - S
            print(f"  {name:>22} {label}: 1 worker {one:5.2f} s, 2 workers {two:5.2f} s in {len(tasks)} tasks: "
                  f"{one / two:.2f}x; a worker's one-time work {S * 1e3:3.0f} ms ({balanced:.2f}x balanced)")
        fresh = _fresh_one_time(name, repeat)
        print(f"  {'':>22} in a fresh process the one-time work is {fresh * 1e3:3.0f} ms (median of {repeat}): "
              f"{TARGET:.2f}x on 2 workers needs tasks of >= {needed_work(fresh, kappa):.1f} s (these sweeps': "
              f"{', '.join(f'{w:.1f} s' for w in work.values())})")


def longer(repeat: int) -> None:
    """Where the one-time work no longer caps the speed-up: each graded seed scene's sweep of 96 speeds
    (0 and 95 from 1e-2 to 1e2 v*, 4× the new user's) on 1 and 2 workers of the pool, medians of
    ``repeat`` interleaved runs."""
    speeds = [0.0] + [float(x) for x in np.logspace(-2, 2, 95)]
    print(f"\n96-speed sweeps (0 and 95 speeds 1e-2 ... 1e2 v*), pool, medians of {repeat} interleaved runs")
    for name in GRADED_SEED:
        sc = load_scenes(CONFIGS / f"seed-{name}-nonlinear.toml", ["velocity.profiles=[]", f"velocity.values={speeds}"])
        walls = {1: [], 2: []}
        for _ in range(repeat):
            for w in walls:
                walls[w].append(sweep(sc, lambda: ProcessExecutor(w))[0])
        one, two = (statistics.median(walls[w]) for w in walls)
        print(f"  {name:>22}: 1 worker {one:5.2f} s, 2 workers {two:5.2f} s, {one / two:.2f}x")


def _reference_job(kind: str, scene) -> float:
    """Seconds of a fixed amount of one kind of work: "compute", matrix products of 48² in cache; or
    "gmres", GMRES's iterations on the scene's finer level at v* (a product with the Jacobian, whose
    kernel is read once per field, and the single-precision LU solve that preconditions it: the
    sweep's part that streams the most memory)."""
    if kind == "compute":
        rng = np.random.default_rng(0)
        a, b = rng.random((48, 48)), rng.random((48, 48))
        t0 = time.perf_counter()
        for _ in range(100000):
            a @ b
        return time.perf_counter() - t0
    line, jac, precondition = _finer_level(scene)
    x = np.ones(jac.size)
    t0 = time.perf_counter()
    for _ in range(1000):
        x = precondition(jac @ x)
        x /= np.abs(x).max()
    return time.perf_counter() - t0


def _finer_level(scene):
    """The finer level's line at v*, its Jacobian at the static state and the preconditioner of its
    factors, as a chain's GMRES uses them."""
    from softridge_cli.nonlinear.graded import GradedSolver

    solver = GradedSolver(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, plan([scene])[0].domain,
                          (scene.sv, scene.sl))
    assert solver.prepare() is None
    line = solver.lines[-1]
    line.set_velocity(1.0)
    jac = line.linearise(solver.static[-1].state, line._unscale)
    return line, jac, line._preconditioner(line._factor(jac))


def host(repeat: int, sc) -> None:
    """What this host allows any job on 2 workers: the slowdown of two copies of a job at once against
    one (interleaved, medians), for work in cache and for the finer level's GMRES iterations."""
    from multiprocessing import get_context

    line, jac, _ = _finer_level(sc[0])
    factors = jac.size ** 2 * 4 / 2**20
    kernel = line.A.nbytes / 2**20
    kinds = {"compute": "a compute-bound job in cache (48x48 matrix products)",
             "gmres": f"GMRES's iterations on the finer level ({jac.size} unknowns: {factors:.0f} MiB of "
                      f"single-precision LU factors, a {kernel:.0f} MiB kernel read {len(jac.at)} times)"}
    slow = {kind: [] for kind in kinds}
    with get_context("fork").Pool(2) as pool:
        for _ in range(repeat):
            for kind in kinds:
                alone = pool.apply(_reference_job, (kind, sc[0]))
                pair = max(pool.starmap(_reference_job, [(kind, sc[0])] * 2))
                slow[kind].append(pair / alone)
    print(f"\nthis host, two copies of a job at once against one (medians of {repeat} interleaved runs):")
    for kind, what in kinds.items():
        print(f"  {what}: {statistics.median(slow[kind]):.2f}x")
    best = 2.0 / statistics.median(slow["compute"])
    print(f"  so a job with no serial part and no memory traffic gains at most {best:.2f}x from 2 workers here")


def dask_monitors(seconds: float = 3.0) -> None:
    """The CPU an idle LocalCluster of 2 takes (its workers, and the scheduler and nannies in this
    process), with Dask's default monitors and with the tool's (executors.QUIET_DASK): on 2 cores,
    time a running cluster takes from the solver."""
    import psutil

    from softridge_cli import executors

    me = psutil.Process()

    def idle(quiet: bool) -> float:
        cluster = executors.local_cluster(2, quiet)
        try:
            time.sleep(1.0)   # past its start
            procs = [me] + me.children(recursive=True)
            before = [sum(p.cpu_times()[:2]) for p in procs]
            t0 = time.perf_counter()
            time.sleep(seconds)
            wall = time.perf_counter() - t0
            return sum(sum(p.cpu_times()[:2]) - b for p, b in zip(procs, before)) / wall
        finally:
            cluster.close()

    print(f"an idle LocalCluster of 2 takes {idle(False):.1%} of a core with Dask's default monitors, "
          f"{idle(True):.1%} with the tool's ({seconds:.0f} s each)")


def main() -> None:
    import tempfile

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sc = scenes(tmp)
    variants = {
        "plain loop": SerialExecutor,
        "pool, 1 worker": lambda: ProcessExecutor(1),
        "pool, 2 workers": lambda: ProcessExecutor(2),
    }
    import importlib.util

    clusters, started = {}, {}
    if importlib.util.find_spec("distributed") is not None:
        from softridge_cli.executors import DaskExecutor, local_cluster

        variants["dask local, 1 worker"] = lambda: DaskExecutor("local", 1)
        variants["dask local, 2 workers"] = lambda: DaskExecutor("local", 2)
        def running(w):   # a cluster of w workers, started before the timed runs and kept until the end
            t0 = time.perf_counter()
            clusters[w] = local_cluster(w)
            started[w] = time.perf_counter() - t0
            return lambda: DaskExecutor(clusters[w].scheduler_address, w)

        variants["dask running, 1 worker"] = running(1)
        variants["dask running, 2 workers"] = running(2)
    else:
        print("dask.distributed is not installed: no Dask rows")
    tasks = plan(sc)
    print(f"32-point sweep: {len(tasks)} tasks (continuation chains of {sc[0].chain} speeds on average), "
          f"{available_cores()} cores, medians of {args.repeat} interleaved runs")
    walls, ref = {name: [] for name in variants}, None
    for name, make in variants.items():   # each executor's first use (imports, a cluster's warm-up), not timed
        sweep(sc, make)
    for _ in range(args.repeat):
        for name, make in variants.items():
            wall, values, _ = sweep(sc, make)
            walls[name].append(wall)
            if ref is None:
                ref = values
            assert np.array_equal(values, ref), f"{name} gave other numbers"
    times = {name: statistics.median(w) for name, w in walls.items()}
    for name in variants:
        print(f"  {name:<24} {times[name]:7.2f} s   ({' '.join(f'{w:.2f}' for w in walls[name])})")
    base = times["plain loop"]
    print(f"speed-up of 2 workers over 1 (pool): {times['pool, 1 worker'] / times['pool, 2 workers']:.2f}x, "
          f"parallel efficiency {times['pool, 1 worker'] / (2 * times['pool, 2 workers']):.0%}")
    print(f"per-point overhead of the pool (1 worker) against the plain loop: "
          f"{(times['pool, 1 worker'] - base) / 32 * 1e3:+.0f} ms")
    for kind in ("local", "running"):
        if f"dask {kind}, 1 worker" in times:
            one, two = times[f"dask {kind}, 1 worker"], times[f"dask {kind}, 2 workers"]
            print(f"dask {kind}: speed-up of 2 workers over 1 {one / two:.2f}x, parallel efficiency "
                  f"{one / (2 * two):.0%}; per-point overhead (1 worker) against the plain loop "
                  f"{(one - base) / 32 * 1e3:+.0f} ms")
    for w, seconds in started.items():
        print(f"a LocalCluster of {w} (not counted in the 'running' rows) started in {seconds:.2f} s")
    for cluster in clusters.values():
        cluster.close()
    print("all variants gave identical numbers")
    if clusters:
        dask_monitors()
    balance(args.repeat)
    schedules(repeat=args.repeat)
    longer(args.repeat)
    host(2 * args.repeat + 1, sc)


if __name__ == "__main__":
    main()
