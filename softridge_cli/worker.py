"""The worker process: runs the tasks its parent sends (a sweep's, a fit's speed groups), one at a
time, and streams their events.

A worker is forked from its parent where the parent's numerics run on one thread
(:func:`can_fork`): it then starts in milliseconds with everything imported.
Elsewhere it is started as ``python -m softridge_cli.worker``. Either way the
parent writes framed pickles of :class:`~softridge_cli.sweep.Task` (or of
:class:`~softridge_cli.warmspeeds.SpeedGroup`) on one pipe
and reads framed events from another (stray prints go to stderr). The worker
ignores Ctrl-C (its parent decides), runs its numerics single-threaded (the
parent runs one worker per core), and exits when its parent dies, so a killed
sweep leaves no orphans computing.

For tests of the fault handling, ``SOFTRIDGE_FAULTS`` makes the worker misbehave at
chosen speeds: ``raise@0.5,hang@2,exit@3`` raises, sleeps for ever, or dies at once
when it starts the speed 0.5, 2 or 3 (in v*); ``exit@static`` dies at the start of
every static task.
"""

from __future__ import annotations

import math
import os
import pickle
import signal
import struct
import sys
import threading
import time

# one thread per worker: set before numpy or FFTW are imported
SINGLE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                 "SOFTRIDGE_FFT_THREADS": "1"}

_HEADER = struct.Struct("<Q")
_PINNED = False   # pin_single_thread() ran before numpy was imported


def pin_single_thread() -> None:
    """Run this process's numerics on one thread, as its workers do: call it before numpy is imported
    (the CLI and the benchmarks do). Workers of a pinned process can be forked from it."""
    global _PINNED
    os.environ.update(SINGLE_THREAD)
    _PINNED = _PINNED or "numpy" not in sys.modules


def _born_single_threaded() -> bool:
    """Whether this process started with SINGLE_THREAD in its environment (so every library it loaded
    saw it) and without the allocator settings a Dask nanny gives its workers (which slow the solver)."""
    try:
        with open("/proc/self/environ", "rb") as f:
            items = [item.split(b"=", 1) for item in f.read().split(b"\0") if b"=" in item]
    except OSError:
        return False
    env = {k.decode(errors="replace"): v.decode(errors="replace") for k, v in items}
    return all(env.get(k) == v for k, v in SINGLE_THREAD.items()) and "MALLOC_TRIM_THRESHOLD_" not in env


def can_fork() -> bool:
    """Whether workers may be forked from this process: on Linux, where its numerics run on one thread
    (a forked worker inherits the parent's BLAS and FFT libraries as they were loaded, and must compute
    the bits a fresh worker computes). ``SOFTRIDGE_WORKER_START=spawn`` always starts fresh ones."""
    if os.environ.get("SOFTRIDGE_WORKER_START", "") == "spawn" or not sys.platform.startswith("linux"):
        return False
    if any(os.environ.get(k) != v for k, v in SINGLE_THREAD.items()):
        return False
    return _PINNED or _born_single_threaded()


def write_frame(fd: int, obj) -> None:
    """Write one length-prefixed pickle to a file descriptor."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(_HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def read_exactly(fd: int, n: int) -> bytes | None:
    """n bytes from fd, or None at end of file."""
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, n - got)
        if not chunk:
            return None
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def read_frame(fd: int):
    """One length-prefixed pickle from a file descriptor (None at end of file)."""
    head = read_exactly(fd, _HEADER.size)
    if head is None:
        return None
    body = read_exactly(fd, _HEADER.unpack(head)[0])
    return None if body is None else pickle.loads(body)


def _faults() -> dict[float | str, str]:
    spec = os.environ.get("SOFTRIDGE_FAULTS", "")
    out = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        kind, _, at = item.partition("@")
        out[at if at == "static" else float(at)] = kind
    return out


def _misbehave(kind: str, v: float) -> None:
    if kind == "raise":
        raise RuntimeError(f"fault injected at v = {v:g}")
    if kind == "hang":
        while True:
            time.sleep(3600)
    if kind == "exit":
        os._exit(3)


def _exit_with_parent() -> None:
    parent = os.getppid()
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def main() -> None:
    """Serve tasks until stdin closes (a spawned worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out_fd = os.dup(sys.stdout.fileno())
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())   # prints cannot corrupt the event stream
    serve(sys.stdin.fileno(), out_fd)


def forked(in_fd: int, out_fd: int) -> None:
    """The body of a forked worker: serve tasks on the two pipes, then leave without running anything
    of the parent's (its buffers, atexit handlers, finalisers)."""
    code = 0
    try:
        import gc

        gc.freeze()   # the parent's objects stay as they are: no finaliser of theirs runs here
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        os.dup2(2, 1)   # prints cannot corrupt the event stream
        # fresh stream objects: the parent's may have been locked by another of its threads at the fork
        sys.stderr = open(2, "w", buffering=1, closefd=False)
        sys.stdout = sys.stderr
        serve(in_fd, out_fd)
    except BaseException:   # noqa: BLE001 - the parent sees the pipe close and records the failure
        code = 1
    finally:
        os._exit(code)


def serve(in_fd: int, out_fd: int) -> None:
    """Run the tasks read from in_fd (sweep tasks, a fit's speed groups: anything with ``kind`` and
    ``events(cache)``), writing their events to out_fd, until in_fd closes."""
    threading.Thread(target=_exit_with_parent, daemon=True).start()
    from .sweep import SolverCache

    faults = _faults()
    cache = SolverCache()
    write_frame(out_fd, ("ready", os.getpid()))
    while True:
        task = read_frame(in_fd)
        if task is None:
            return
        try:
            if task.kind == "static" and "static" in faults:
                _misbehave(faults["static"], math.nan)
            for event in task.events(cache):
                write_frame(out_fd, event)
                if event[0] == "start" and event[1] in faults:
                    _misbehave(faults[event[1]], event[1])
        except Exception as exc:   # the parent records it on the point in flight
            write_frame(out_fd, ("error", f"{type(exc).__name__}: {exc}"))
            continue
        write_frame(out_fd, ("done", None))


if __name__ == "__main__":
    main()
