"""Measurements from CSV files: a header line naming the columns, then rows; other columns are
ignored, ``#`` starts a comment. Every problem is one line naming the file, the row or the column.

- Contact angles θ(v): ``v`` (contact-line speed in the scene's velocity units, negative =
  receding), ``theta`` (liquid angle, degrees), optionally ``theta_error`` (degrees, one σ).
- Rheometry: ``omega`` (rad/s), ``G1`` = G′ and ``G2`` = G″ (Pa)."""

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
    rows: tuple[tuple[str, int], ...] | None = None   # (file, line) of each point, for messages; None: unknown

    def where(self, i: int) -> str:
        """The file and line of point i, as messages name it ("point i+1" where unknown)."""
        if self.rows is None:
            return f"{self.files[0] if len(self.files) == 1 else 'data'}: point {i + 1}"
        path, line = self.rows[i]
        return f"{path}: line {line}"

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


def _columns(path: Path, required, optional, allowed: dict, lines: list | None = None) -> dict[str, np.ndarray]:
    """The named columns of a CSV file, every cell a finite number that ``allowed[name]`` (a
    (test, text) pair) accepts; ``lines`` gets each row's line number."""
    rows = _rows(path)
    (_, header), body = rows[0], rows[1:]
    names = [h.lower() for h in header]
    listing = ", ".join(required) + (f" and optionally {', '.join(optional)}" if optional else "")
    for need in required:
        if need.lower() not in names:
            raise DataError(f"{path}: line {rows[0][0]}: no column '{need}' in the header ({', '.join(header)}); "
                            f"allowed: columns {listing}")
    cols = {name: names.index(name.lower()) for name in (*required, *optional) if name.lower() in names}
    if not body:
        raise DataError(f"{path}: no data rows below the header")
    values: dict[str, list] = {name: [] for name in cols}
    for line, row in body:
        for name, j in cols.items():
            cell = row[j] if j < len(row) else ""
            try:
                x = float(cell)
            except ValueError:
                raise DataError(f"{path}: line {line}: column {name}: {cell!r} is not a number") from None
            if not math.isfinite(x):
                raise DataError(f"{path}: line {line}: column {name}: {cell!r}; allowed: a finite number")
            test, text = allowed.get(name, (None, ""))
            if test is not None and not test(x):
                raise DataError(f"{path}: line {line}: column {name}: {x:g}; allowed: {text}")
            values[name].append(x)
        if lines is not None:
            lines.append(line)
    return {name: np.asarray(vals) for name, vals in values.items()}


def read_file(path: str | Path, lines: list | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(v, θ in rad, θ errors in rad or None) of one contact-angle file; ``lines`` gets each row's line."""
    cols = _columns(Path(path), ("v", "theta"), ("theta_error",), {
        "theta": (lambda x: 0.0 < x < 180.0, "a liquid angle in (0, 180) degrees"),
        "theta_error": (lambda x: x > 0.0, "a positive number (degrees)")}, lines)
    err = np.radians(cols["theta_error"]) if "theta_error" in cols else None
    return cols["v"], np.radians(cols["theta"]), err


def read_rheometry(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ω in rad/s, G′, G″ in Pa) of a rheometer file; at least four frequencies, all distinct."""
    positive = (lambda x: x > 0.0, "a positive number")
    cols = _columns(Path(path), ("omega", "G1", "G2"), (), {"omega": positive, "G1": positive, "G2": positive})
    omega = cols["omega"]
    if omega.size < 4 or np.unique(omega).size != omega.size:
        raise DataError(f"{path}: {omega.size} rows, {np.unique(omega).size} distinct frequencies; allowed: at least "
                        "4 distinct frequencies for the 3 parameters G, tau, n")
    return omega, cols["G1"], cols["G2"]


def read_measurements(paths) -> Measurements:
    """All points of one or more data files. theta_error must be in all of them or in none."""
    got, rows = [], []
    for p in paths:
        lines: list[int] = []
        got.append(read_file(p, lines))
        rows += [(str(p), n) for n in lines]
    with_err = [e is not None for _, _, e in got]
    if any(with_err) and not all(with_err):
        missing = [str(p) for p, w in zip(paths, with_err) if not w]
        raise DataError(f"{missing[0]}: no column theta_error, which the other data files have; allowed: "
                        "theta_error in every file or in none")
    v = np.concatenate([g[0] for g in got])
    theta = np.concatenate([g[1] for g in got])
    err = np.concatenate([g[2] for g in got]) if all(with_err) else None
    return Measurements(v, theta, err, tuple(str(p) for p in paths), tuple(rows))
