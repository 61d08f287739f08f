"""The worker process: runs sweep tasks sent by its parent, one at a time, and streams their events.

Started as ``python -m softridge_cli.worker``; the parent writes framed pickles of
:class:`~softridge_cli.sweep.Task` on the worker's stdin and reads framed events
from its stdout (stray prints go to stderr). The worker ignores Ctrl-C (its parent
decides), runs its numerics single-threaded (the parent runs one worker per core),
and exits when its parent dies, so a killed sweep leaves no orphans computing.

For tests of the fault handling, ``SOFTRIDGE_FAULTS`` makes the worker misbehave at
chosen speeds: ``raise@0.5,hang@2,exit@3`` raises, sleeps for ever, or dies at once
when it starts the speed 0.5, 2 or 3 (in v*).
"""

from __future__ import annotations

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


def _faults() -> dict[float, str]:
    spec = os.environ.get("SOFTRIDGE_FAULTS", "")
    out = {}
    for item in filter(None, (s.strip() for s in spec.split(","))):
        kind, _, at = item.partition("@")
        out[float(at)] = kind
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
    """Serve tasks until stdin closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out_fd = os.dup(sys.stdout.fileno())
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())   # prints cannot corrupt the event stream
    in_fd = sys.stdin.fileno()
    threading.Thread(target=_exit_with_parent, daemon=True).start()
    from .sweep import SolverCache, run_task

    faults = _faults()
    cache = SolverCache()
    write_frame(out_fd, ("ready", os.getpid()))
    while True:
        task = read_frame(in_fd)
        if task is None:
            return
        try:
            for event in run_task(task, cache):
                write_frame(out_fd, event)
                if event[0] == "start" and event[1] in faults:
                    _misbehave(faults[event[1]], event[1])
        except Exception as exc:   # the parent records it on the point in flight
            write_frame(out_fd, ("error", f"{type(exc).__name__}: {exc}"))
            continue
        write_frame(out_fd, ("done", None))


if __name__ == "__main__":
    main()
