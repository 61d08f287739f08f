"""Output files: written under a temporary name beside their place and renamed into it, with the
permissions any other program's output gets (0666 less the umask), and checked before any work."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def umask() -> int:
    """The process's umask, read without changing it where the system says it (Linux), else by the
    set-and-restore dance."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def temporary_beside(path: Path) -> tuple[int, str]:
    """(fd, name) of a new empty file beside ``path``, to be renamed onto it, with the mode a plain
    ``open`` would give it (mkstemp's 0600 would leave the output readable by its owner alone)."""
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, 0o666 & ~umask())
    return fd, tmp


def unwritable(path: Path, folder: bool = False) -> str | None:
    """Why ``path`` (a file, or with ``folder`` a folder for files) cannot be written, or None: checked
    before the work that would write it, so that no fit or sweep runs for an output it cannot keep."""
    target = path if folder else path.parent
    if not folder and path.is_dir():
        return f"{path} is a directory"
    if folder and path.exists() and not path.is_dir():
        return f"{path} is a file"
    existing = target
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        return f"{existing} is not a directory"
    try:   # a probe, not os.access: root passes every access check, and /proc refuses files anyway
        fd, probe = tempfile.mkstemp(prefix=".softridge-probe-", dir=existing)
    except OSError as exc:
        return f"cannot write in {existing} ({exc.strerror or exc})"
    os.close(fd)
    os.unlink(probe)
    return None
