"""What makes a sweep resumable and safe to run: the journal of finished tasks and the output lock.

The journal (``OUT.h5.journal``) is an append-only file of checksummed records,
one per finished task, each flushed to disk before the next task is counted. A
sweep killed at any moment (kill -9 or power loss included) leaves at worst one
torn record at the end, which the next run detects by its checksum and drops.
Started again, the sweep takes the recorded tasks and runs only the rest. The
run file is written from the journal once every task is done, then the journal
is removed.

The lock (``OUT.h5.lock``) is an exclusive ``flock`` held while a sweep runs, so a
second sweep writing the same file is refused instead of interleaved; the kernel
drops it when its process dies, however it dies.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import socket
import struct
import time
from pathlib import Path

JOURNAL_FORMAT = "softridge-journal"
JOURNAL_VERSION = 1
_HEAD = struct.Struct("<Q32s")   # length, sha256 of the body


class JournalError(RuntimeError):
    """A journal that cannot be used for this sweep."""


def _frame(obj) -> bytes:
    body = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return _HEAD.pack(len(body), hashlib.sha256(body).digest()) + body


def _read_frames(data: bytes):
    """(objects, length of the intact prefix)."""
    out, pos = [], 0
    while pos + _HEAD.size <= len(data):
        length, digest = _HEAD.unpack_from(data, pos)
        end = pos + _HEAD.size + length
        body = data[pos + _HEAD.size:end]
        if end > len(data) or hashlib.sha256(body).digest() != digest:
            break
        try:
            out.append(pickle.loads(body))
        except Exception:
            break
        pos = end
    return out, pos


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class Journal:
    """The finished tasks of one sweep, on disk. ``fingerprint`` names the sweep: a journal of
    another sweep is refused (or, with ``discard=True``, replaced)."""

    def __init__(self, path: str | Path, fingerprint: str, software_version: str, discard: bool = False):
        self.path = Path(path)
        self.fingerprint = fingerprint
        self.records: list = []
        header = {"format": JOURNAL_FORMAT, "version": JOURNAL_VERSION, "fingerprint": fingerprint,
                  "software_version": software_version}
        if self.path.exists() and not discard:
            frames, intact = _read_frames(self.path.read_bytes())
            head = frames[0] if frames else None
            if not frames:
                pass   # torn before its header was whole: start afresh
            elif not isinstance(head, dict) or head.get("format") != JOURNAL_FORMAT:
                raise JournalError(f"{self.path} is not a softridge journal")
            elif head.get("fingerprint") != fingerprint:
                raise JournalError(f"{self.path} holds partial results of another scene")
            elif head.get("software_version") != software_version:
                raise JournalError(f"{self.path} was written by softridge {head.get('software_version')}, "
                                   f"this is {software_version}")
            if frames:
                self.records = frames[1:]
                self._fd = os.open(self.path, os.O_WRONLY)
                os.ftruncate(self._fd, intact)   # drop a torn last record
                os.lseek(self._fd, intact, os.SEEK_SET)
                return
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        self._write(_frame(header))
        _fsync_dir(self.path.parent)

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]
        os.fsync(self._fd)

    def append(self, record) -> None:
        """Add one finished task's record, durably."""
        self._write(_frame(record))
        self.records.append(record)

    def close(self) -> None:
        """Stop writing (the file stays, for a later resume)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def remove(self) -> None:
        """Delete the journal once its results are in the run file."""
        self.close()
        self.path.unlink(missing_ok=True)


class LockedError(RuntimeError):
    """Another process holds the lock."""


class OutputLock:
    """An exclusive lock on an output file for the lifetime of a sweep."""

    def __init__(self, target: str | Path):
        self.path = Path(str(target) + ".lock")
        self._fd: int | None = None

    def acquire(self) -> "OutputLock":
        """Take the lock or raise LockedError naming its holder."""
        import fcntl

        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 4096).decode(errors="replace").strip() or "another process"
                os.close(fd)
                raise LockedError(holder) from None
            try:   # the holder before us may have removed the file after we opened it: lock the live one
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()} since {stamp}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        """Remove the lock file and drop the lock."""
        if self._fd is None:
            return
        self.path.unlink(missing_ok=True)
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> "OutputLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
