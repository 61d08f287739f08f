"""Measurements from CSV files: a header line naming the columns, then rows; other columns are
ignored, ``#`` starts a comment. Every problem is one line naming the file, the row or the column.

- Contact lines: ``v`` (contact-line speed in the scene's velocity units, negative = receding)
  and any of the observables ``theta`` (liquid angle), ``theta_s`` (the solid's opening angle at
  the tip), ``rotation`` (the ridge rotation), in degrees, each optionally with its error
  ``theta_error``, ``theta_s_error``, ``rotation_error`` (degrees, one σ). An empty cell is a value
  not measured; every row measures at least one. Errors are all or none: for every observable
  given, in every file, or for none.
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


OBSERVABLES = ("theta", "theta_s", "rotation")   # the columns a contact-line file may measure, in this order
OBSERVABLE_RANGE = {"theta": (0.0, 180.0, "a liquid angle in (0, 180) degrees"),
                    "theta_s": (0.0, 180.0, "a solid opening angle in (0, 180) degrees"),
                    "rotation": (-90.0, 90.0, "a ridge rotation in (-90, 90) degrees")}


@dataclass(frozen=True)
class Measurements:
    """Speeds (scene velocity units) and the measured observables of each row (rad), with their
    errors (rad; None: unweighted). ``theta`` is always an array; ``theta_s`` and ``rotation`` are
    None where no file has the column. A value that a row did not measure is NaN (its error too)."""

    v: np.ndarray
    theta: np.ndarray
    theta_error: np.ndarray | None
    files: tuple[str, ...]
    rows: tuple[tuple[str, int], ...] | None = None   # (file, line) of each point, for messages; None: unknown
    theta_s: np.ndarray | None = None
    theta_s_error: np.ndarray | None = None
    rotation: np.ndarray | None = None
    rotation_error: np.ndarray | None = None

    def where(self, i: int) -> str:
        """The file and line of point i, as messages name it ("point i+1" where unknown)."""
        if self.rows is None:
            return f"{self.files[0] if len(self.files) == 1 else 'data'}: point {i + 1}"
        path, line = self.rows[i]
        return f"{path}: line {line}"

    @property
    def size(self) -> int:
        """Number of rows (speeds)."""
        return int(self.v.size)

    @property
    def weighted(self) -> bool:
        """True when every observable given has its errors."""
        return self.theta_error is not None if self.theta_only else all(
            getattr(self, f"{name}_error") is not None for name in self.observables)

    @property
    def observables(self) -> tuple[str, ...]:
        """The observables some row measures, in the order of OBSERVABLES."""
        return tuple(name for name in OBSERVABLES
                     if getattr(self, name) is not None and bool(np.isfinite(getattr(self, name)).any()))

    @property
    def theta_only(self) -> bool:
        """True for the plain contact-angle data: theta at every row, nothing else measured."""
        return self.observables == ("theta",) and bool(np.isfinite(self.theta).all())

    def measured(self, name: str) -> np.ndarray:
        """The rows that measure ``name`` (a boolean mask)."""
        values = getattr(self, name)
        return np.zeros(self.size, dtype=bool) if values is None else np.isfinite(values)

    def error(self, name: str) -> np.ndarray | None:
        """The errors (rad) of ``name`` at every row, or None without errors."""
        return getattr(self, f"{name}_error")

    @property
    def n_values(self) -> int:
        """Number of measured values, all observables together."""
        return int(sum(self.measured(name).sum() for name in self.observables))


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


def _number(path: Path, line: int, name: str, cell: str) -> float:
    """A cell as a finite number, or the one-line error naming the file, line and column."""
    try:
        x = float(cell)
    except ValueError:
        raise DataError(f"{path}: line {line}: column {name}: {cell!r} is not a number") from None
    if not math.isfinite(x):
        raise DataError(f"{path}: line {line}: column {name}: {cell!r}; allowed: a finite number")
    return x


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
            x = _number(path, line, name, row[j] if j < len(row) else "")
            test, text = allowed.get(name, (None, ""))
            if test is not None and not test(x):
                raise DataError(f"{path}: line {line}: column {name}: {x:g}; allowed: {text}")
            values[name].append(x)
        if lines is not None:
            lines.append(line)
    return {name: np.asarray(vals) for name, vals in values.items()}


def read_file(path: str | Path, lines: list | None = None) -> dict[str, np.ndarray]:
    """The columns of one contact-line file: ``v`` and each observable of OBSERVABLES the header
    names, in rad with NaN where a row leaves the cell empty, and ``<name>_error`` (rad) where the
    header has it; ``lines`` gets each row's line. Every row measures at least one observable, and
    every value given has its error where the file has that error column."""
    path = Path(path)
    rows = _rows(path)
    (head_line, header), body = rows[0], rows[1:]
    names = [h.lower() for h in header]
    given = [name for name in OBSERVABLES if name in names]
    listing = ("columns v and at least one of theta (deg), theta_s (deg), rotation (deg), each optionally "
               "with its error column theta_error, theta_s_error, rotation_error (deg, one sigma)")
    if "v" not in names:
        raise DataError(f"{path}: line {head_line}: no column 'v' in the header ({', '.join(header)}); "
                        f"allowed: {listing}")
    if not given:
        raise DataError(f"{path}: line {head_line}: no column 'theta' (nor theta_s, rotation) in the header "
                        f"({', '.join(header)}); allowed: {listing}")
    errors = [name for name in given if f"{name}_error" in names]
    if errors and len(errors) < len(given):
        lacking = next(name for name in given if name not in errors)
        raise DataError(f"{path}: line {head_line}: column {lacking} has no {lacking}_error, which "
                        f"{', '.join(errors)} {'has' if len(errors) == 1 else 'have'} "
                        f"({', '.join(e + '_error' for e in errors)}); allowed: an error column for every "
                        "observable given, or for none")
    if not body:
        raise DataError(f"{path}: no data rows below the header")
    index = {name: names.index(name) for name in ("v", *given, *(f"{e}_error" for e in errors))}
    values: dict[str, list] = {name: [] for name in index}

    for line, row in body:
        cells = {name: (row[j] if j < len(row) else "") for name, j in index.items()}
        values["v"].append(_number(path, line, "v", cells["v"]))
        got = 0
        for name in given:
            cell = cells[name]
            if cell == "":   # not measured on this row
                values[name].append(math.nan)
                if name in errors:
                    values[f"{name}_error"].append(math.nan)
                continue
            x = _number(path, line, name, cell)
            lo, hi, text = OBSERVABLE_RANGE[name]
            if not lo < x < hi:
                raise DataError(f"{path}: line {line}: column {name}: {x:g}; allowed: {text}")
            values[name].append(x)
            got += 1
            if name in errors:
                ename, ecell = f"{name}_error", cells[f"{name}_error"]
                if ecell == "":
                    raise DataError(f"{path}: line {line}: column {ename}: empty where {name} = {x:g} is given; "
                                    f"allowed: an error for every {name} given (a positive number, degrees)")
                e = _number(path, line, ename, ecell)
                if not e > 0.0:
                    raise DataError(f"{path}: line {line}: column {ename}: {e:g}; allowed: a positive number "
                                    "(degrees)")
                values[ename].append(e)
        if not got:
            raise DataError(f"{path}: line {line}: no observable: the cells of {', '.join(given)} are all empty; "
                            "allowed: at least one measured value a row")
        if lines is not None:
            lines.append(line)
    out = {"v": np.asarray(values["v"], dtype=float)}
    for name, vals in values.items():
        if name != "v":
            out[name] = np.radians(np.asarray(vals, dtype=float))
    return out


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
    """All points of one or more data files. The errors are all or none: every observable that a
    file gives has its error column in every file, or none has."""
    got, rows = [], []
    for p in paths:
        lines: list[int] = []
        got.append(read_file(p, lines))
        rows += [(str(p), n) for n in lines]
    given = [name for name in OBSERVABLES if any(name in g for g in got)]
    with_err = [[f"{name}_error" in g for name in OBSERVABLES if name in g] for g in got]
    if any(any(w) for w in with_err) and not all(all(w) for w in with_err):
        i = next(i for i, w in enumerate(with_err) if not all(w))
        lacking = [name for name in OBSERVABLES if name in got[i] and f"{name}_error" not in got[i]]
        if given == ["theta"]:
            raise DataError(f"{paths[i]}: no column theta_error, which the other data files have; allowed: "
                            "theta_error in every file or in none")
        raise DataError(f"{paths[i]}: no column {lacking[0]}_error, where the other data files have errors; "
                        "allowed: an error column for every observable given in every file, or for none")
    weighted = all(all(w) for w in with_err)
    n = [g["v"].size for g in got]

    def column(name):
        if not any(name in g for g in got):
            return None
        return np.concatenate([g[name] if name in g else np.full(k, math.nan) for g, k in zip(got, n)])

    v = np.concatenate([g["v"] for g in got])
    cols = {name: column(name) for name in OBSERVABLES}
    errs = {name: column(f"{name}_error") if weighted and name in given else None for name in OBSERVABLES}
    theta = cols["theta"] if cols["theta"] is not None else np.full(v.size, math.nan)
    return Measurements(v, theta, errs["theta"], tuple(str(p) for p in paths), tuple(rows),
                        cols["theta_s"], errs["theta_s"], cols["rotation"], errs["rotation"])
