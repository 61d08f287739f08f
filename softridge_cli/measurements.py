"""Measured contact angles θ(v) from CSV files: a header line naming the columns ``v`` (contact-line
speed in the scene's velocity units, negative = receding), ``theta`` (liquid angle, degrees) and
optionally ``theta_error`` (degrees, one standard deviation); other columns are ignored, ``#``
starts a comment. Every problem is one line naming the file, the row or the column."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class DataError(ValueError):
    """A data file that cannot be used, with the file, row or column and what is allowed."""


@dataclass(frozen=True)
class Measurements:
    """Speeds (scene velocity units), angles and their errors (rad; None: unweighted)."""

    v: np.ndarray
    theta: np.ndarray
    theta_error: np.ndarray | None
    files: tuple[str, ...]

    @property
    def size(self) -> int:
        """Number of points."""
        return int(self.v.size)


def _rows(path: Path):
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: cannot read: {exc}") from None
    lines = [(i + 1, line.split("#", 1)[0]) for i, line in enumerate(text.splitlines())]
    lines = [(n, line) for n, line in lines if line.strip()]
    if not lines:
        raise DataError(f"{path}: no header line; allowed: a header naming the columns v, theta[, theta_error]")
    reader = csv.reader(io.StringIO("\n".join(line for _, line in lines)))
    return [(n, [c.strip() for c in row]) for (n, _), row in zip(lines, reader)]


def read_file(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(v, θ in rad, θ errors in rad or None) of one data file."""
    path = Path(path)
    rows = _rows(path)
    (_, header), body = rows[0], rows[1:]
    names = [h.lower() for h in header]
    for need in ("v", "theta"):
        if need not in names:
            raise DataError(f"{path}: line {rows[0][0]}: no column '{need}' in the header ({', '.join(header)}); "
                            "allowed: columns v, theta and optionally theta_error")
    cols = {name: names.index(name) for name in ("v", "theta", "theta_error") if name in names}
    if not body:
        raise DataError(f"{path}: no data rows below the header")
    values = {name: [] for name in cols}
    for line, row in body:
        for name, j in cols.items():
            cell = row[j] if j < len(row) else ""
            try:
                x = float(cell)
            except ValueError:
                raise DataError(f"{path}: line {line}: column {name}: {cell!r} is not a number") from None
            if not math.isfinite(x):
                raise DataError(f"{path}: line {line}: column {name}: {cell!r}; allowed: a finite number")
            if name == "theta" and not 0.0 < x < 180.0:
                raise DataError(f"{path}: line {line}: column theta: {x:g}; allowed: a liquid angle in (0, 180) degrees")
            if name == "theta_error" and not x > 0.0:
                raise DataError(f"{path}: line {line}: column theta_error: {x:g}; allowed: a positive number (degrees)")
            values[name].append(x)
    err = np.radians(values["theta_error"]) if "theta_error" in values else None
    return np.asarray(values["v"]), np.radians(values["theta"]), err


def read_measurements(paths) -> Measurements:
    """All points of one or more data files. theta_error must be in all of them or in none."""
    got = [read_file(p) for p in paths]
    with_err = [e is not None for _, _, e in got]
    if any(with_err) and not all(with_err):
        missing = [str(p) for p, w in zip(paths, with_err) if not w]
        raise DataError(f"{missing[0]}: no column theta_error, which the other data files have; allowed: "
                        "theta_error in every file or in none")
    v = np.concatenate([g[0] for g in got])
    theta = np.concatenate([g[1] for g in got])
    err = np.concatenate([g[2] for g in got]) if all(with_err) else None
    return Measurements(v, theta, err, tuple(str(p) for p in paths))
