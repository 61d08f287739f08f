"""Continuation in the speed: the order in which a sweep's speeds are solved, and the retries of a
speed that fails from the last converged state (from the static state, then by continuation in v).
Shared by every nonlinear discretisation."""

from __future__ import annotations

from ..results import Status
from .discretisation import SolveResult

CONTINUATION_STEPS = 4   # intermediate speeds of a retry by continuation


def continuation_branches(velocities) -> list[list[float]]:
    """The speeds in continuation order: v >= 0 by growing v, then v < 0 by growing |v|."""
    pos = sorted((float(v) for v in velocities if v >= 0), key=abs)
    neg = sorted((float(v) for v in velocities if v < 0), key=abs)
    return [b for b in (pos, neg) if b]


def _attempt(solver, v: float, options: dict) -> SolveResult:
    """solver.solve(v, **options); an exception becomes a failed result with its text."""
    try:
        return solver.solve(v, **options)
    except Exception as exc:  # one bad point must not stop a sweep
        return SolveResult(v, Status.ERROR, f"{type(exc).__name__}: {exc}")


def continuation_speeds(start: float, v: float, steps: int = CONTINUATION_STEPS) -> list[float]:
    """Intermediate speeds from ``start`` (a converged speed) towards v: geometric when both have one
    sign, else v/2^steps … v/2."""
    if start != 0.0 and (start > 0) == (v > 0):
        return [start * (v / start) ** (j / (steps + 1)) for j in range(1, steps + 1)]
    return [v / 2.0 ** (steps - j) for j in range(steps)]


def solve_with_retries(solver, v: float, **options) -> tuple[SolveResult, int]:
    """A solve at v from the last converged state; if it fails, again from the static state, then by
    continuation in v from the last converged speed, before giving up. Returns (the SolveResult, the
    number of retries used); after a failure the solver continues from the last converged state.
    ``solver.solve(v, **options)`` is one attempt as a SolveResult (the periodic ladder's
    IsolatedLineSolver and the graded mesh's GradedSolver alike); the solver also has snapshot(),
    resume(), restart() and reached(v, **options), the speed it continues from."""
    snap = solver.snapshot()
    start = solver.reached(v, **options)
    got = _attempt(solver, v, options)
    if got.success:
        return got, 0
    first = got
    if start != 0.0:
        solver.restart()
        got = _attempt(solver, v, options)
        if got.success:
            return got, 1
    solver.resume(snap)
    for step in continuation_speeds(start, v):
        if not _attempt(solver, step, options).success:
            break
    else:
        got = _attempt(solver, v, options)
        if got.success:
            return got, 2
    solver.resume(snap)
    first.message = (f"{first.message}; also failed from the static state and by continuation from "
                     f"v = {start:g} v* in {CONTINUATION_STEPS} steps")
    return first, 2
