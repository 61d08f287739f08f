"""Convergence studies: error against run time for the nonlinear solver's methods.

Each speed is solved on a ladder of grid spacings Δ_k = Δ·2^{2−k} (k = 0 … levels−1, Δ the
automatic spacing), by three methods that share the solves:

- ``truncated``: the largest drop of the ladder (R = 8R₀) alone, plain spectral truncation, no
  tail, no R → ∞: its error falls like Δ^{1−n} to the finite-drop floor O(1/R);
- ``tail``: the same drop with the tail correction (the linear theory above Nyquist);
- ``isolated``: the full isolated-line solve (tail, four drops extrapolated R → ∞, resolution
  correction), with its own error estimate.

- ``graded``: where the graded mesh applies (the power-law gel, n ≤ 0.95, on a half-space or on a
  layer with constant tensions: what "auto" sweeps there), the isolated line on graded meshes of GRADED_PER_DECADE[k] panels per decade
  (its finest level twice that), with its own error estimate.

The reference of the actual errors is the finest level of the same discretisation: the finest
``isolated`` level for the periodic methods, the finest ``graded`` one for the graded mesh. That cannot
see a bias every level of one discretisation shares, so each row also carries its independent error:
its distance from the *other* discretisation's finest level (NaN where there is no graded mesh). For
``truncated`` and ``tail`` the error estimate is the change from the next coarser level scaled by the
expected order, |Q_k − Q_{k−1}|/(2^p − 1) with p = 1 − n (what a user of plain truncation would
estimate).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .nonlinear import IsolatedLineSolver, Ladder
from .scene import Scene

METHODS = ("truncated", "tail", "isolated")   # on the periodic grid's ladder
GRADED_PER_DECADE = (1, 2, 3, 4)   # the graded method's meshes by level (panels per decade of the coarser of two levels)
ROUNDING = 1e-13   # rad: the floor a sweep adds to every estimate (sums of O(1) angles)


@dataclass
class ConvergeRow:
    """One speed × method × level × line of a convergence study (angles in rad, times in s)."""

    velocity: float
    method: str
    level: int
    line: str
    spacing: float
    grid_points: int
    run_time: float
    delta_theta: float
    theta_s: float
    error_estimate: float = math.nan          # of delta_theta
    theta_s_error_estimate: float = math.nan
    actual_error: float = math.nan            # |delta_theta − reference|; NaN on the reference itself
    theta_s_actual_error: float = math.nan
    order: float = math.nan                   # observed order from three successive levels
    independent_error: float = math.nan       # |delta_theta − the other discretisation's finest level|
    theta_s_independent_error: float = math.nan


@dataclass
class ConvergeStudy:
    """The rows of one scene's study, and what failed (speed, level, message)."""

    scene: Scene
    rows: list[ConvergeRow] = field(default_factory=list)
    failures: list[tuple[float, int, str]] = field(default_factory=list)

    @property
    def methods(self) -> tuple[str, ...]:
        """The methods of the study's rows, in their order."""
        return tuple(dict.fromkeys(r.method for r in self.rows))

    @property
    def expected_order(self) -> float:
        """The order of plain truncation at the tip, 1 − n (docs/model.md, "Linear theory")."""
        return 1.0 - self.scene.n


def _solve_level(scene: Scene, v: float, ladder: Ladder):
    """(rows by method for both lines, or a failure message)."""
    from .sweep import kernel_substrate

    solver = IsolatedLineSolver(scene.n, scene.sv, scene.sl, ladder, scene.fft, gel=scene.gel,
                                substrate=kernel_substrate(scene))
    t0 = time.perf_counter()
    failure = solver.prepare()
    if failure is not None:
        return failure.message
    solver.restart()
    got = solver.solve(v)
    total = time.perf_counter() - t0
    if not isinstance(got, tuple):
        return got.message
    front, rear, levels = got
    top = solver.ladder.levels - 1
    single = solver.static[top].wall_time + levels[top].result.wall_time
    res, st = levels[top].result, solver.static[top]
    n_pts = ladder.largest_points
    out = {}
    for line, est, tail in (("front", front, levels[top].front), ("rear", rear, levels[top].rear)):
        phi = res.phi_f if line == "front" else res.phi_r
        raw_theta = res.theta_f - st.theta_f if line == "front" else res.theta_r - st.theta_r
        out[("truncated", line)] = (single, n_pts, raw_theta, math.pi + phi[1] - phi[0], math.nan, math.nan)
        out[("tail", line)] = (single, n_pts, tail["delta_theta"], tail["theta_s"], math.nan, math.nan)
        out[("isolated", line)] = (total, n_pts, est["delta_theta"].value, est["theta_s"].value,
                                   est["delta_theta"].error + ROUNDING, est["theta_s"].error + ROUNDING)
    return out


def _solve_graded(scene: Scene, v: float, per_decade: int):
    """(rows of the graded method for both lines, or a failure message) on the mesh a sweep of v would
    use, with ``per_decade`` panels per decade."""
    from .nonlinear.graded import GradedMesh, GradedSolver, graded_point

    from .sweep import kernel_thickness

    mesh = GradedMesh(v_max=abs(v), per_decade=per_decade, thickness=kernel_thickness(scene))
    t0 = time.perf_counter()
    solver = GradedSolver(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, mesh, (scene.sv, scene.sl),
                          passive_strain=False, gel=scene.gel)
    failure = solver.prepare()
    if failure is not None:
        return failure.message
    point = graded_point(solver, v)
    if not point.success:
        return point.message
    total = time.perf_counter() - t0
    return {("graded", line): (total, solver.unknowns, est.delta_theta, est.theta_s,
                               est.delta_theta_error + ROUNDING, est.theta_s_error + ROUNDING)
            for line, est in (("front", point.front), ("rear", point.rear))}


def converge_scene(scene: Scene, speeds, levels: int = 4, progress=None) -> ConvergeStudy:
    """Solve each speed at ``levels`` spacings by every method and measure the errors."""
    study = ConvergeStudy(scene)
    p = 1.0 - scene.n
    from .sweep import _ladder_of

    for v in (float(x) for x in speeds):
        base = _ladder_of(replace(scene, discretisation="periodic"), v)
        found: dict = {}
        for k in range(levels):
            ladder = replace(base, spacing=base.spacing * 2.0 ** (2 - k))
            got = _solve_level(scene, v, ladder)
            if isinstance(got, str):
                study.failures.append((v, k, got))
            else:
                found[k] = (ladder.spacing, got)
            if progress is not None:
                progress(v, k)
        graded: dict = {}
        if scene.graded_mesh_applies:
            for k in range(min(levels, len(GRADED_PER_DECADE))):
                got = _solve_graded(scene, v, GRADED_PER_DECADE[k])
                if isinstance(got, str):
                    study.failures.append((v, k, f"graded: {got}"))
                else:
                    graded[k] = (math.nan, got)   # (no spacing: panels per decade)
        finest = {}   # method family → its finest level's values by line
        if found:
            finest["periodic"] = found[max(found)][1]
        if graded:
            finest["graded"] = graded[max(graded)][1]
        for method in METHODS + ("graded",):
            family, own = ("graded", "graded") if method == "graded" else ("periodic", "isolated")
            other = finest.get("periodic" if family == "graded" else "graded")
            levels_of = graded if method == "graded" else found
            for line in ("front", "rear"):
                series = []
                for k in sorted(levels_of):
                    spacing, got = levels_of[k]
                    t, size, dth, ts, e_dth, e_ts = got[(method, line)]
                    row = ConvergeRow(v, method, k, line, spacing, size, t, dth, ts, e_dth, e_ts)
                    if k != max(levels_of) or method != own:
                        r = finest[family][(own, line)]
                        row.actual_error, row.theta_s_actual_error = abs(dth - r[2]), abs(ts - r[3])
                    if other is not None:
                        r = other[("graded" if family == "periodic" else "isolated", line)]
                        row.independent_error, row.theta_s_independent_error = abs(dth - r[2]), abs(ts - r[3])
                    if method not in ("isolated", "graded") and series and series[-1].level == k - 1:
                        row.error_estimate = abs(dth - series[-1].delta_theta) / (2.0**p - 1.0)
                        row.theta_s_error_estimate = abs(ts - series[-1].theta_s) / (2.0**p - 1.0)
                    if len(series) >= 2 and series[-1].level == k - 1 and series[-2].level == k - 2:
                        d1 = series[-1].delta_theta - series[-2].delta_theta
                        d2 = dth - series[-1].delta_theta
                        if d1 != 0.0 and d2 != 0.0:
                            row.order = math.log2(abs(d1 / d2))
                    series.append(row)
                    study.rows.append(row)
    return study


def table(study: ConvergeStudy) -> str:
    """The study as a text table (front line)."""
    head = (f"{'v/v*':>9} {'method':>9} {'lvl':>3} {'spacing':>9} {'points':>7} {'time/s':>7} "
            f"{'dtheta':>13} {'estimate':>9} {'actual':>9} {'other':>9} {'order':>6}")
    lines = [f"scene {study.scene.name}: error against run time (front line; actual: against the finest level "
             f"of the same discretisation, other: against the other one's finest; expected order of plain "
             f"truncation 1 - n = {study.expected_order:g}; graded level k: {', '.join(map(str, GRADED_PER_DECADE))} "
             f"panels per decade)", head]
    for r in study.rows:
        if r.line != "front":
            continue
        lines.append(f"{r.velocity:>9.3g} {r.method:>9} {r.level:>3} {r.spacing:>9.3g} {r.grid_points:>7} "
                     f"{r.run_time:>7.2f} {r.delta_theta:>13.6e} {r.error_estimate:>9.1e} "
                     f"{r.actual_error:>9.1e} {r.independent_error:>9.1e} {r.order:>6.2f}")
    for v, k, msg in study.failures:
        lines.append(f"{v:>9.3g} level {k}: failed: {msg}")
    return "\n".join(lines).replace(" nan", "   -")


def as_columns(study: ConvergeStudy) -> dict[str, np.ndarray]:
    """The rows as named columns."""
    names = [f for f in ConvergeRow.__dataclass_fields__]
    return {n: np.array([getattr(r, n) for r in study.rows]) for n in names}
