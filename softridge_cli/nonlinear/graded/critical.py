"""The speed beyond which a line has no travelling wave, bracketed on each level."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ...results import Status, line_speed
from ..balance import liquid_angle_margin
from .line import GradedLine, GradedSolve
from .solver import GradedSolver


@dataclass
class CriticalSpeed:
    """The drop speed v_c (signed, v*) beyond which one line has no travelling wave, with its error
    (the bracket's width plus the change from the coarser mesh) and what happens there."""

    line: str
    value: float
    error: float
    reason: str


CRITICAL_RTOL = 1e-4    # relative width of the bisection bracket of a critical speed
CRITICAL_HALVINGS = 40  # a failure from rest is bracketed down to v/2^40 before giving up
CRITICAL_MARCH = 2.0**0.25   # ratio of the continuation steps towards a critical speed


def _margin(sol: GradedSolve) -> tuple[float, str]:
    """How far a line's state is from the end of its travelling waves: the smallest of the tip's
    distance from vertical and the liquid angle's from 0 and π (rad), and which one it is."""
    tip = 0.5 * math.pi - max(abs(sol.phi_minus), abs(sol.phi_plus))
    return min((tip, "the solid surface at the line turns vertical (docs/model.md decision 16)"),
               liquid_angle_margin(sol.theta))


def _bracket(mesh_line: GradedLine, s_line: float, lo: float, z, v_bad: float):
    """The end of the line's travelling waves between lo (where it has one, state z) and v_bad:
    (v_c, error, what happens there), or None where the waves do not end there. Continuation in
    steps of CRITICAL_MARCH up to the first failure, bisection in log v to a relative CRITICAL_RTOL,
    each trial from the nearest converged state below; a failure at the top that a solve from the
    bracket's bottom does not confirm (Newton lost on a long step) sends the march on. The end is
    proven where the top has no solution, or where the margin (:func:`_margin`) of the last two
    converged speeds runs out, extrapolated, within the bracket: v_c is then that crossing."""
    below: list = []   # (v, margin, what) of the converged speeds, the last two kept
    for _ in range(100):
        hi = min(lo * CRITICAL_MARCH, v_bad)
        got = mesh_line.solve(s_line * hi, z)
        if got.success:
            if hi >= v_bad:
                return None   # (v_bad was solved after all)
            lo, z = hi, got.state
            below = (below + [(hi, *_margin(got))])[-2:]
            continue
        while hi > lo * (1.0 + CRITICAL_RTOL):
            mid = math.sqrt(lo * hi)
            trial = mesh_line.solve(s_line * mid, z)
            if trial.success:
                lo, z = mid, trial.state
                below = (below + [(mid, *_margin(trial))])[-2:]
            else:
                hi = mid
        top = mesh_line.solve(s_line * hi, z)
        if top.success:
            lo, z = hi, top.state
            below = (below + [(hi, *_margin(top))])[-2:]
            continue
        centre = math.sqrt(lo * hi)
        if len(below) == 2:
            (v1, m1, _), (v2, m2, what) = below
            crossing = v2 - m2 * (v2 - v1) / (m2 - m1) if m2 != m1 else math.inf
            if lo <= crossing <= hi * (1.0 + 10.0 * CRITICAL_RTOL):
                return crossing, (hi - lo) + abs(crossing - centre), f"no travelling wave beyond: {what}"
        if top.status == Status.NO_SOLUTION:
            return centre, hi - lo, top.message
        return None
    return None


def critical_speed(solver: GradedSolver, line: str, v_bad: float) -> CriticalSpeed | None:
    """Where ``line`` stops having a travelling wave between the solver's last converged speed
    (:meth:`GradedSolver.reached`, or rest) and ``v_bad``, where it has none, on each mesh level (:func:`_bracket`);
    the error adds the change from the coarser level. None where no level proves an end."""
    sign = 1.0 if v_bad > 0.0 else -1.0
    s_line = line_speed(sign, line)   # the sign of the front-line solve (rear: mirrored)
    start = abs(solver.reached(v_bad, lines=(line,)))
    found = []
    for k, mesh_line in enumerate(solver.lines):
        lo, z = start, (solver._states[(k, s_line)] if start > 0.0 else solver.static[k].state)
        if lo == 0.0:   # from rest: the largest v/2^j that converges from the static state
            for j in range(1, CRITICAL_HALVINGS + 1):
                got = mesh_line.solve(s_line * abs(v_bad) * 2.0**-j, z)
                if got.success:
                    lo, z = abs(v_bad) * 2.0**-j, got.state
                    break
            else:
                return None
        got = _bracket(mesh_line, s_line, lo, z, abs(v_bad))
        if got is None:
            return None
        found.append(got)
    (value, err, why), (coarse, _, _) = found[-1], found[-2]
    return CriticalSpeed(line, sign * value, err + abs(value - coarse), why)
