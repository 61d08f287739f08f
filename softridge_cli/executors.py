"""Where a sweep's tasks run: in this process, in a pool of worker processes, or on a Dask cluster.

Every executor takes :class:`~softridge_cli.sweep.Task` objects and hands back
their events. The process pool and Dask both run each task in a
``softridge_cli.worker`` process with one thread, so a task gives the same bits
wherever it runs. :func:`execute` is the one scheduling loop on top of them: it
records what each task produced, turns a worker that raised, hung past the
per-point time limit or died into a failed point with its reason, and sends the
rest of that task (from the static state) to be solved again.
"""

from __future__ import annotations

import os
import queue
from collections import deque
import select
import signal
import subprocess
import sys
import threading
import time
import warnings
from dataclasses import dataclass, replace
from typing import Callable

from .results import PointResult, Status
from .sweep import Task, TaskRecord, follow, record_task
from .worker import SINGLE_THREAD, can_fork, forked, read_frame, write_frame

DEFAULT_TIME_LIMIT = 600.0   # seconds per speed point


def available_cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # not Linux
        return os.cpu_count() or 1


@dataclass
class Failure:
    """How a task ended when it did not finish: the status and message for the point in flight."""

    status: Status
    message: str


# ---------------------------------------------------------------------------
# one worker process, supervised
# ---------------------------------------------------------------------------

def _describe_exit(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


class _Forked:
    """A forked worker process, with the part of subprocess.Popen's interface a Supervisor uses."""

    def __init__(self, pid: int, task_fd: int, event_fd: int):
        self.pid, self.returncode = pid, None
        self.stdin, self.stdout = os.fdopen(task_fd, "wb", buffering=0), os.fdopen(event_fd, "rb", buffering=0)

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if deadline is not None and time.monotonic() > deadline:
                raise subprocess.TimeoutExpired(f"worker {self.pid}", timeout)
            time.sleep(0.005)
        return self.returncode

    def kill(self) -> None:
        if self.poll() is None:
            os.kill(self.pid, signal.SIGKILL)


# Python ≥ 3.12 warns of fork() in a process with threads (the supervisors'): the child runs only the
# worker loop, which takes no lock another thread of the parent can hold (see _fork_worker)
warnings.filterwarnings("ignore", message=r".*use of fork\(\) may lead to deadlocks", category=DeprecationWarning)
_FORK_LOCK = threading.Lock()
_PIPES: set[int] = set()   # the parent's ends of every forked worker's pipes (a new child closes them)


# what a worker runs, imported once in the process its workers are forked from
WORKER_MODULES = ("softridge_cli.sweep", "softridge_cli.nonlinear.isolated", "softridge_cli.nonlinear.graded",
                  "softridge_cli.fftplans")


def _preload() -> list[str]:
    """WORKER_MODULES and the FFT library, for a Dask worker to import as it starts."""
    import importlib.util

    return list(WORKER_MODULES) + (["pyfftw"] if importlib.util.find_spec("pyfftw") else [])


def _needs_fft(task: Task) -> bool:
    """Whether a task's solver transforms (the periodic grid's does; the graded mesh's and the linear
    theory do not)."""
    from .sweep import discretisation_of

    return task.scene.method == "nonlinear" and discretisation_of(task.scene).transforms


def _fork_worker(fft: bool) -> _Forked:
    """A worker forked from this process: it has every module imported and starts at once; with
    ``fft`` the FFT library too (else a worker imports it at its first transform, if any: 0.03 s a
    sweep spares where no task transforms)."""
    import importlib

    for name in WORKER_MODULES:
        importlib.import_module(name)
    if fft:
        from . import fftplans

        fftplans.import_backend()
    with _FORK_LOCK:   # pipes and fork together, so that no child holds another worker's pipe
        task_r, task_w = os.pipe()
        event_r, event_w = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            for fd in (*_PIPES, task_w, event_r):
                os.close(fd)
            forked(task_r, event_w)   # never returns
        os.close(task_r)
        os.close(event_w)
        proc = _Forked(pid, task_w, event_r)
        _PIPES.update((task_w, event_r))
    return proc


def _close(*pipes) -> None:
    """Close a worker's pipes, its numbers no longer among those a new child closes (an fd number
    freed here may be reused by the next pipe)."""
    with _FORK_LOCK:
        for pipe in pipes:
            if not pipe.closed:
                _PIPES.discard(pipe.fileno())
                pipe.close()


class Supervisor:
    """One worker process, started on demand, that runs one task at a time under a per-point time
    limit; a worker that hangs is killed and a new one started for the next task."""

    def __init__(self, time_limit: float = DEFAULT_TIME_LIMIT):
        self.time_limit = time_limit
        self.proc: subprocess.Popen | None = None
        self.stopping = threading.Event()

    def _start(self, task: Task) -> None:
        if can_fork():
            self.proc = _fork_worker(_needs_fft(task))
        else:
            self.proc = self._spawn()
            with _FORK_LOCK:   # a worker forked later must not hold this one's pipes either
                _PIPES.update((self.proc.stdin.fileno(), self.proc.stdout.fileno()))
        ready = self._next(time.monotonic() + 300.0)
        if not (isinstance(ready, tuple) and ready[0] == "ready"):
            self.kill()
            raise RuntimeError(f"the worker process did not start ({ready})")

    @staticmethod
    def _spawn() -> subprocess.Popen:
        """A fresh interpreter running ``python -m softridge_cli.worker`` (its imports take ~0.4 s)."""
        env = dict(os.environ, **SINGLE_THREAD)
        # a Dask nanny sets this for its workers; inherited, it sends every large array to mmap and
        # doubles the solver's time
        env.pop("MALLOC_TRIM_THRESHOLD_", None)
        src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        return subprocess.Popen([sys.executable, "-m", "softridge_cli.worker"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, env=env, bufsize=0)

    def _next(self, deadline: float):
        """The next event, "timeout" past the deadline, "stopped", or None if the worker died."""
        fd = self.proc.stdout.fileno()
        while True:
            if self.stopping.is_set():
                return "stopped"
            wait = min(1.0, deadline - time.monotonic())
            if wait <= 0:
                return "timeout"
            ready, _, _ = select.select([fd], [], [], wait)
            if ready:
                return read_frame(fd)

    def kill(self) -> None:
        """Stop the worker process now."""
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            _close(self.proc.stdin, self.proc.stdout)
            self.proc = None

    def close(self) -> None:
        """Let the worker process finish and exit."""
        if self.proc is not None:
            try:
                _close(self.proc.stdin)
                self.proc.wait(timeout=10)
            except (OSError, subprocess.TimeoutExpired):
                pass
            self.kill()

    def run(self, task: Task, emit: Callable[[tuple], None]) -> None:
        """Run one task, passing each event to ``emit``; it ends with ("done", None) or
        ("failed", Failure)."""
        if self.proc is None or self.proc.poll() is not None:
            self.kill()
            self._start(task)
        write_frame(self.proc.stdin.fileno(), task)
        deadline = time.monotonic() + self.time_limit
        while True:
            event = self._next(deadline)
            if event == "stopped":
                self.kill()
                return
            if event == "timeout":
                self.kill()
                emit(("failed", Failure(Status.TIMEOUT, f"exceeded the time limit of {self.time_limit:g} s "
                                        "per point (the worker was stopped)")))
                return
            if event is None:
                code = self.proc.wait()
                self.kill()
                emit(("failed", Failure(Status.ERROR, f"the worker process died ({_describe_exit(code)})")))
                return
            kind, value = event
            if kind == "error":
                emit(("failed", Failure(Status.ERROR, value)))
                return
            if kind == "start":
                deadline = time.monotonic() + self.time_limit
            emit(event)
            if kind == "done":
                return


# ---------------------------------------------------------------------------
# executors
# ---------------------------------------------------------------------------

class SerialExecutor:
    """Every task in this process, one after the other: no isolation and no time limit (for
    debugging, profiling and as the plain-loop reference of the benchmarks)."""

    name = "serial"
    workers = 1

    def __init__(self):
        from .sweep import SolverCache

        self._cache = SolverCache()
        self._queue: deque[Task] = deque()
        self._events: deque = deque()

    def submit(self, task: Task) -> None:
        self._queue.append(task)

    def next(self):
        """(task, event) of the next event."""
        while not self._events:
            task = self._queue.popleft()
            try:
                for event in task.events(self._cache):
                    self._events.append((task, event))
                self._events.append((task, ("done", None)))
            except Exception as exc:
                self._events.append((task, ("failed", Failure(Status.ERROR, f"{type(exc).__name__}: {exc}"))))
        return self._events.popleft()

    def close(self) -> None:
        pass

    def kill(self) -> None:
        pass


class ProcessExecutor:
    """A pool of ``workers`` supervised worker processes, each taking the next task when free."""

    name = "processes"

    def __init__(self, workers: int, time_limit: float = DEFAULT_TIME_LIMIT):
        self.workers = workers
        self._tasks: queue.Queue = queue.Queue()
        self._events: queue.Queue = queue.Queue()
        self._supervisors = [Supervisor(time_limit) for _ in range(workers)]
        self._threads = [threading.Thread(target=self._serve, args=(s,), daemon=True) for s in self._supervisors]
        for t in self._threads:
            t.start()

    def _serve(self, sup: Supervisor) -> None:
        while not sup.stopping.is_set():
            task = self._tasks.get()
            if task is None:
                break
            try:
                sup.run(task, lambda event: self._events.put((task, event)))
            except Exception as exc:   # the worker could not be started or written to
                sup.kill()
                self._events.put((task, ("failed", Failure(Status.ERROR, f"{type(exc).__name__}: {exc}"))))
        sup.close()

    def submit(self, task: Task) -> None:
        self._tasks.put(task)

    def next(self):
        while True:   # a short timeout keeps Ctrl-C responsive
            try:
                return self._events.get(timeout=0.2)
            except queue.Empty:
                continue

    def close(self) -> None:
        """Let the workers exit once idle."""
        for _ in self._threads:
            self._tasks.put(None)
        for t in self._threads:
            t.join()

    def kill(self) -> None:
        """Stop every worker now."""
        for s in self._supervisors:
            s.stopping.set()
        for _ in self._threads:
            self._tasks.put(None)
        for t in self._threads:
            t.join(timeout=10)
        for s in self._supervisors:
            s.kill()


_DASK_SUPERVISOR: Supervisor | None = None


def _dask_run(task: Task, time_limit: float, statics=None) -> list:
    """A task on a Dask worker: in that worker's own supervised worker process, so it runs as in
    the process pool (one thread, a time limit, a crash isolated). ``statics``: the task's static
    outcomes, scattered to the workers once rather than sent with every task."""
    global _DASK_SUPERVISOR
    if statics is not None:
        task = replace(task, statics=statics)
    if _DASK_SUPERVISOR is None:
        _DASK_SUPERVISOR = Supervisor(time_limit)
    _DASK_SUPERVISOR.time_limit = time_limit
    events: list = []
    _DASK_SUPERVISOR.run(task, events.append)
    return events


# Dask's own monitors, which compete with the solver for the cores: the statistical profiler (every 10 ms),
# the event-loop tick (20 ms), the memory and system monitors (100 and 500 ms) and, where gilknocker is
# installed, a GIL monitor (1 ms). Off or at 1 s for a LocalCluster (measured: docs/performance-log.md, "Dask's
# monitors"); the same settings for a cluster of one's own: docs/method.md.
QUIET_DASK = {"distributed.worker.profile.enabled": False,
              "distributed.admin.tick.interval": "1s",
              "distributed.worker.memory.monitor-interval": "1s",
              "distributed.admin.system-monitor.interval": "1s",
              "distributed.admin.system-monitor.gil.enabled": False}


def local_cluster(workers: int, quiet: bool = True):
    """A Dask LocalCluster of ``workers`` single-threaded processes made for sweeps: born with this
    process's SINGLE_THREAD environment and without the nanny's allocator setting, the solver imported
    as they start, so that their supervisors fork workers (:func:`can_fork`). Where this process may
    fork workers, the cluster's workers are forked from it too, the solver already imported (0.25 s to
    start two of them against 1.0 s spawned, and 0.02 s to close against 0.23 s, measured). ``quiet``:
    Dask's profiler off and its monitors slowed (QUIET_DASK; False: Dask's defaults, which the
    benchmark compares)."""
    import dask
    from dask.distributed import LocalCluster

    # one task at a time per worker (1.0): a worker never holds a queue of its own while another idles
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.worker.multiprocessing-method": "fork" if can_fork() else "spawn",
                          **(QUIET_DASK if quiet else {})}):
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                            preload=_preload())


class DaskExecutor:
    """Tasks on a Dask cluster: ``address`` is a scheduler address (tcp://host:8786), a scheduler
    file (JSON, as written by ``dask scheduler --scheduler-file``) or "local" for a LocalCluster
    of ``workers`` single-threaded processes on this machine."""

    name = "dask"

    def __init__(self, address: str, workers: int, time_limit: float = DEFAULT_TIME_LIMIT):
        try:
            from dask.distributed import Client, as_completed
        except ImportError:
            raise RuntimeError("--scheduler needs dask.distributed: pip install 'softridge[dask]'") from None
        self.time_limit = time_limit
        self._cluster = None
        if address == "local":
            self._cluster = local_cluster(workers)
            self._client = Client(self._cluster)
        elif address.endswith(".json"):
            self._client = Client(scheduler_file=address, timeout="10s")
        else:
            self._client = Client(address, timeout="10s")
        self.workers = workers if address == "local" else len(self._client.scheduler_info().get("workers", {}))
        self._done = as_completed()
        self._futures: dict = {}
        self._submitted = 0
        self._scattered: dict = {}   # id of a statics tuple → (the tuple, its future on the workers)
        self._events: deque = deque()
        self.address = address

    def submit(self, task: Task) -> None:
        self._submitted += 1   # the order execute() submits in (longest first) is the order to run in
        statics = None
        if task.statics is not None:   # a shared domain's static outcomes go to each worker once
            if id(task.statics) not in self._scattered:
                whole = self._client.scatter([task.statics], broadcast=True)[0]   # one future for the tuple
                self._scattered[id(task.statics)] = (task.statics, whole)
            statics = self._scattered[id(task.statics)][1]
        fut = self._client.submit(_dask_run, replace(task, statics=None), self.time_limit, statics, pure=False,
                                  priority=-self._submitted, key=f"softridge-{task.key}-{self._submitted}")
        self._futures[fut.key] = (fut, task)
        self._done.add(fut)

    def next(self):
        while not self._events:
            fut = next(self._done)
            _, task = self._futures.pop(fut.key)
            try:
                events = fut.result()
            except Exception as exc:
                events = [("failed", Failure(Status.ERROR, f"dask: {type(exc).__name__}: {exc}"))]
            self._events.extend((task, e) for e in events)
        return self._events.popleft()

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def kill(self) -> None:
        for fut, _ in self._futures.values():
            fut.cancel()
        self.close()


SCHEDULERS = ('processes, serial, local, a Dask scheduler address (tcp://HOST:PORT, tls://…) or a scheduler '
              'file (*.json)')


def check_scheduler(scheduler: str) -> str | None:
    """Why a --scheduler value cannot be used, or None."""
    if scheduler in ("processes", "serial", "local") or "://" in scheduler:
        return None
    if scheduler.endswith(".json"):
        return None if os.path.isfile(scheduler) else "no such scheduler file"
    return "unknown scheduler"


def make_executor(scheduler: str, workers: int, time_limit: float):
    """The executor named by --scheduler: "processes", "serial", "local" or a Dask address."""
    if scheduler == "processes":
        return ProcessExecutor(workers, time_limit)
    if scheduler == "serial":
        return SerialExecutor()
    return DaskExecutor(scheduler, workers, time_limit)


# ---------------------------------------------------------------------------
# the scheduling loops
# ---------------------------------------------------------------------------

def outcomes(executor, tasks: list) -> list[tuple[object, str | None]]:
    """Run tasks that each end with one ("outcome", value) event (a fit's speed groups) on
    ``executor``, the longest first: per task in order, (value, None), or (None, why) where its
    worker raised, hung past the time limit or died."""
    live, got, failed = set(tasks), {}, {}
    for task in sorted(tasks, key=lambda t: -t.cost):
        executor.submit(task)
    while live:
        task, (kind, value) = executor.next()
        if kind == "outcome":
            got[task] = value
        elif kind in ("done", "failed"):
            live.discard(task)
            if kind == "failed" or task not in got:
                failed[task] = value.message if kind == "failed" else "the task ended without an outcome"
    return [(None, failed[t]) if t in failed else (got[t], None) for t in tasks]


def _failed_record(task: Task, events: list, failure: Failure) -> TaskRecord:
    """The record of a task that ended abnormally: what it finished, and its point in flight failed."""
    record = record_task(task, events)
    if task.kind != "points":
        return record
    started = task.views[:sum(kind == "start" for kind, _ in events)]   # a start event per view, in order
    finished = {(p.velocity, p.line) for p in record.points}
    in_flight = [view for view in started if view not in finished]
    targets = in_flight or ([] if started else list(task.views))   # before any speed: the static solve
    why = failure.message if in_flight else f"{failure.message} (in the static solve)"
    for v, line in targets:
        record.points.append(PointResult(velocity=v, line=line).failed(failure.status, f"{why} (v = {v:g} v*)"))
    return record


def execute(tasks: list[Task], executor, records: dict[str, list[TaskRecord]],
            on_record: Callable[[Task, TaskRecord], None] | None = None,
            on_point: Callable[[Task, PointResult], None] | None = None) -> dict[str, list[TaskRecord]]:
    """Run what ``records`` lacks of ``tasks`` on ``executor``; every finished or failed task's
    record is passed to ``on_record`` (the journal) and added to ``records``. A shared domain's static tasks
    run first; the tasks on that domain wait for them and carry their outcomes (the same bits as
    solving them where they run, which they do if a static task failed). Static outcomes are not
    records: a resumed sweep solves them again."""
    todo = [rest for task in tasks if task.kind != "static" if (rest := follow(task, records)[1]) is not None]
    needed = {(t.scene_index, t.domain) for t in todo}
    # per (scene, domain): its static tasks not finished, their outcomes by level, the tasks held for
    # them, and whether one failed (the held tasks then solve the static state themselves)
    statics = {}
    for t in tasks:
        if t.kind == "static" and (t.scene_index, t.domain) in needed:
            group = statics.setdefault((t.scene_index, t.domain),
                                       {"pending": set(), "outcomes": {}, "held": [], "failed": False})
            group["pending"].add(t)
    live: dict[Task, list] = {}   # the events of each running task (tasks hash by identity)

    def submit(task: Task) -> None:
        live[task] = []
        executor.submit(task)

    def release(key) -> None:   # the domain's static tasks are done: its tasks go, with the outcomes
        group, n = statics[key], len(key[1].grids())
        out = group["outcomes"]
        whole = None if group["failed"] or any(k not in out for k in range(n)) else tuple(out[k] for k in range(n))
        for task in sorted(group["held"], key=lambda t: -t.cost):
            submit(task if whole is None else replace(task, statics=whole))
        group["held"] = []

    ready = []
    for task in todo:
        group = statics.get((task.scene_index, task.domain))
        (group["held"] if group else ready).append(task)
    for group in statics.values():
        ready.extend(group["pending"])
    for task in sorted(ready, key=lambda t: (t.kind != "static", -t.cost)):   # static tasks first, then the longest
        submit(task)
    while live:
        task, (kind, value) = executor.next()
        if kind not in ("done", "failed"):
            live[task].append((kind, value))
            if kind == "point" and on_point is not None:
                on_point(task, value)
            continue
        events = live.pop(task)
        if task.kind == "static":
            key = (task.scene_index, task.domain)
            group = statics[key]
            group["pending"].discard(task)
            if kind == "done":
                for level, outcome in next((v for k, v in events if k == "statics"), []):
                    group["outcomes"][level] = outcome
            else:
                group["failed"] = True
            if not group["pending"]:
                release(key)
            continue
        if kind == "done":
            record = record_task(task, events)
        else:
            record = _failed_record(task, events, value)
            streamed = sum(k == "point" for k, _ in events)
            for p in record.points[streamed:] if on_point is not None else ():
                on_point(task, p)
        records.setdefault(task.key, []).append(record)
        if on_record is not None:
            on_record(task, record)
        rest = task.remainder({(p.velocity, p.line) for p in record.points})
        if rest is not None:
            submit(rest)
    return records
