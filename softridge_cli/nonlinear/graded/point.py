"""A speed's result on the graded mesh: the lines' estimates as a point, or the failure and why."""

from __future__ import annotations

import math
import time

from ...results import LINES, Status
from ..continuation import solve_with_retries
from ..balance import _sides
from .critical import critical_speed
from .line import GradedSolve
from .onesided import MOVING_REFUSAL
from .solver import GradedSolver


def graded_point(solver: GradedSolver, v: float, failure: GradedSolve | None = None, tested: bool = False,
                 lines: tuple[str, ...] = LINES):
    """The PointResult of one speed on a graded mesh, from the solver's current states, for ``lines``:
    both (the drop's point), or one, that line's half (:func:`~softridge_cli.results.merge_lines`
    makes the drop's point of two halves solved apart; the lines' solves are independent). ``tested``:
    with the order test of :meth:`GradedSolver.solve`. A speed beyond a line's critical speed (found
    by :func:`critical_speed` once per chain and sign) is no_solution and says so."""
    from ...results import PointResult, merge_lines

    t0 = time.perf_counter()
    point = PointResult(velocity=float(v), line="" if len(lines) > 1 else lines[0])
    if failure is not None:
        point.failed(failure.status, failure.message)
        return point
    refused = [name for name in lines if solver.refused(v, name)]
    if refused:   # (no critical speed to look for: the line is not represented)
        point.failed(Status.NOT_CONVERGED, f"{refused[0]} line: {MOVING_REFUSAL} (v = {v:g} v*)")
        point.wall_time = time.perf_counter() - t0
        return point
    sign = 1.0 if v > 0.0 else -1.0

    def beyond():
        return sorted((c for c in solver.critical.values() if c.value * sign > 0.0 and abs(v) >= abs(c.value)),
                      key=lambda c: abs(c.value))

    known = beyond()
    got, retries = (None, 0) if known else solve_with_retries(solver, float(v), tested=tested,
                                                              lines=lines)
    # where does each line stop? (not asked of the order test's extra solve: the plain point has answered)
    # (a one-sided line moving away from its passive side fails at every speed where it fails: no v_c to seek)
    if not known and not tested and not got.success and got.line and not solver.away(v, got.line):
        for name in lines:
            found = critical_speed(solver, name, float(v))
            if found is not None:
                solver.critical[(name, sign)] = found
        known = beyond()
    if known:
        c = known[0]
        point.failed(Status.NO_SOLUTION, f"beyond the critical speed v_c = {c.value:.6g} ± {c.error:.2g} v* of the "
                     f"{c.line} line: {c.reason} (v = {v:g} v*)")
        point.diagnostics = {"discretisation": 1.0}
        for c in known:
            point.diagnostics.update({f"critical_speed_{c.line}": c.value, f"critical_speed_{c.line}_error": c.error})
        point.wall_time = time.perf_counter() - t0
        return point
    if not got.success:
        point.failed(got.status, f"{got.message} (v = {v:g} v*)")
        point.wall_time = time.perf_counter() - t0
        return point
    halves = [_line_half(solver, v, name, got.lines[name], got.solves, retries) for name in lines]
    point = halves[0] if len(halves) == 1 else merge_lines(*halves)
    point.wall_time = time.perf_counter() - t0
    return point


def _line_half(solver: GradedSolver, v: float, name: str, est: dict, solves: dict, retries: int):
    """One line's half of a point (``line`` = name) from its estimates (quantity → LineEstimate) and
    solves; its delta_theta_p is the line's share of the drop's Δθ_P."""
    from ...results import LineResult, PointResult

    point = PointResult(velocity=float(v), line=name)
    top = solves[name][-1]
    point.nfev = sum(s.nit for s in solves[name])
    if "middle" in solves:
        point.nfev += solves["middle"][name].nit
    point.diagnostics = {
        "newton_iterations": float(point.nfev),
        "residual": top.residual,
        "mean_traction": abs(top.far_stress),
        "far_phi": top.far_phi,
        "retries": float(retries),
        "discretisation": 1.0,
        "per_decade": float(solver.mesh.finest_per_decade),
        "grid_points": float(solver.unknowns),
    }
    if "middle" in solves:
        point.diagnostics["per_decade_middle"] = float(solver.mesh.middle_per_decade)
    point.diagnostics["tip_share"] = est["tip_share"].value   # the part of the estimate the first panels make
    point.diagnostics["tip_digits"] = float(solver.mesh.tip_digits)
    if solver.one_sided:
        point.diagnostics["passive_strain_amplitude"] = top.strain_amplitude
    tension = (solver.u_sl, solver.u_sv) if name == "front" else (solver.u_sv, solver.u_sl)   # (minus, plus)
    strain = {}
    if solver.surfaces is not None:   # Υ at the strained one-sided limits: SL inside the drop, SV outside
        plus, minus = _sides(name, *solver.surfaces)
        # (a one-sided line's passive side has no limit, and its constant Υ = γ⁰: docs/model.md, decision 19)
        em, ep = (est[k].value if k in est else math.nan for k in ("eps_minus", "eps_plus"))
        strain = dict(eps_minus=em, eps_plus=ep,
                      upsilon_minus=float(minus.stress(em)) if minus.has_shuttleworth else minus.g0,
                      upsilon_plus=float(plus.stress(ep)) if plus.has_shuttleworth else plus.g0)
        tension = (strain["upsilon_minus"], strain["upsilon_plus"])
    line = LineResult(
        theta=est["theta"].value, delta_theta=est["delta_theta"].value,
        delta_theta_error=est["delta_theta"].error + 1e-13,
        theta_s=est["theta_s"].value, delta_theta_s=est["delta_theta_s"].value,
        theta_s_error=est["theta_s"].error + 1e-13,
        rotation=est["rotation"].value, delta_rotation=est["delta_rotation"].value,
        delta_theta_p=est["delta_theta_p"].value, delta_theta_p_error=est["delta_theta_p"].error + 1e-13,
        phi_minus=est["phi_minus"].value, phi_plus=est["phi_plus"].value,
        upsilon_minus=tension[0], upsilon_plus=tension[1],
        **{k: strain[k] for k in ("eps_minus", "eps_plus") if k in strain},
    )
    setattr(point, name, line)
    # the chemical-potential condition's other roots: an ambiguous branch is not a result (a one-sided line has none)
    if strain and not solver.one_sided:
        from ..isolated import ambiguous_branch

        ambiguous_branch(point, name, *solver.surfaces, line, est["eps_plus"].error + est["eps_minus"].error)
    return point
