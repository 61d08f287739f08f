"""Running one task: the solvers kept between a worker's tasks, each speed refined until its
estimates meet the tolerance, and the profiles drawn from the solves."""

from __future__ import annotations

import math
import time
from typing import Iterator

import numpy as np

from ..linear import LinearTheory
from ..results import LINES, PointResult, Profile, Status
from ..scene import Scene
from .tasks import Task
from .problems import _graded, kernel_substrate, linear_problem, profile_grid


def _safe_solve(solver, v: float) -> PointResult:
    t0 = time.perf_counter()
    try:
        return solver.solve(v)
    except Exception as exc:  # a bad point must not stop the sweep
        point = PointResult(velocity=float(v), wall_time=time.perf_counter() - t0)
        return point.failed(Status.ERROR, f"{type(exc).__name__}: {exc}")


# events a task emits while it runs: ("static", (theta_f, theta_r) | None) once the static state is
# solved, ("start", v) before each speed, ("point", PointResult), ("profile", Profile); a static
# task: ("statics", [(level, (NonlinearResult, continued)), …])
Event = tuple[str, object]


class SolverCache:
    """Nonlinear solvers with their static solutions, kept between the tasks a process runs so
    that chains on one grid solve its static state once. A kept solver restarts from its static
    state, which gives the same bits as a new one."""

    def __init__(self, size: int = 2):
        self.size = size
        self._kept: dict = {}   # (scene, ladder) → [solver, outcome of its static solves, prepared]

    def _entry(self, scene: Scene, ladder) -> list:
        from ..nonlinear import IsolatedLineSolver
        from ..nonlinear.graded import GradedSolver

        key = (scene.fingerprint(), ladder)
        if key not in self._kept:
            while len(self._kept) >= self.size:
                self._kept.pop(next(iter(self._kept)))
            if _graded(ladder):
                solver = GradedSolver(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, ladder, (scene.sv, scene.sl),
                                      passive_strain=scene.passive_strain, gel=scene.gel)
            else:
                solver = IsolatedLineSolver(scene.n, scene.sv, scene.sl, ladder, scene.fft, gel=scene.gel,
                                            substrate=kernel_substrate(scene))
            self._kept[key] = [solver, None, False]
        self._kept[key] = self._kept.pop(key)   # most recently used last
        return self._kept[key]

    def solver(self, scene: Scene, ladder):
        """The solver of (scene, ladder), its static state not necessarily solved (a static task's)."""
        return self._entry(scene, ladder)[0]

    def get(self, scene: Scene, ladder, start=None, statics=None):
        """The solver of (scene, ladder) and the outcome of its static solves (``start``: static states
        at nearby parameters to start them from, see IsolatedLineSolver.prepare; ``statics``: the
        levels' static outcomes, solved by the static tasks)."""
        entry = self._entry(scene, ladder)
        if not entry[2]:
            entry[1] = entry[0].prepare(start) if statics is None else entry[0].adopt(statics)
            entry[2] = True
        return entry[0], entry[1]


def run_task(task: Task, cache: SolverCache | None = None) -> Iterator[Event]:
    """Run one task, yielding its events as they happen."""
    scene = task.scene
    if scene.method != "nonlinear":
        theory = LinearTheory(linear_problem(scene))
        if task.kind == "points":
            for v in task.speeds:
                yield ("start", v)
                yield ("point", _safe_solve(theory, v))
        else:
            yield ("start", task.speeds[0])
            yield ("profile", _linear_profile(scene, theory, task.speeds[0]))
        return
    cache = cache or SolverCache(1)
    if task.kind == "static":
        solver = cache.solver(scene, task.ladder)
        skip = solver.no_young_angle() is not None   # no static state to solve: adopt() says why
        yield ("statics", [] if skip else [(k, solver.static_level(k)) for k in task.levels])
        return
    solver, failure = cache.get(scene, task.ladder, statics=task.statics)
    yield ("static", solver.static_theta if failure is None else None)
    if task.kind == "points":   # one continuation chain from the static state
        if failure is None:
            solver.restart()
        ladder = task.ladder
        for v, line in task.views:
            yield ("start", v)
            point, ladder, solver = _to_tolerance(scene, v, ladder, solver, failure, cache,
                                                  (line,) if line else LINES)
            yield ("point", point)
            if v in task.profiles and solver.solved(v, line):
                # the profile (on the graded mesh its line's half) from the point's solve; a point that is
                # not a result (its estimate above the tolerance) gives its status and message to it
                prof = _profile(scene, solver, (line,) if line else LINES)
                if not point.success:
                    prof.status, prof.message = point.status, point.message
                yield ("profile", prof)
        return
    v = task.speeds[0]
    yield ("start", v)
    if failure is not None:
        return
    solver.restart()
    got = solver.solve(v)
    if isinstance(got, tuple):
        yield ("profile", _profile(scene, solver))


def _profile(scene: Scene, solver, lines=LINES) -> Profile:
    """The profile of the solver's last solve: on the graded mesh at the linear theory's points (of
    ``lines``: one line gives its half), on the periodic grid from its drops (both lines)."""
    from ..nonlinear.graded import GradedSolver

    if isinstance(solver, GradedSolver):
        return solver.profile(_graded_profile_grid(scene), lines)
    return solver.profile()


def _graded_profile_grid(scene: Scene) -> np.ndarray:
    """The points a graded profile is evaluated at: the linear theory's window and points."""
    width = scene.profile_window or 6.0 * max(0.5 * max(scene.upsilon_sv0, scene.upsilon_sl0), 0.5)
    return profile_grid(width, scene.profile_points)


def _to_tolerance(scene: Scene, v: float, ladder, solver, failure, cache, lines=LINES):
    """Solve v, refining until the error estimates meet ``scene.tolerance``: first one more spacing
    at R₀ (Δ/8, and the three-term resolution fit, where n has one), then half the spacing each
    time; stop when a halving shrinks them by less than half the order 1 − n expects (the tail
    model, not the grid, then limits), or when, at the rate measured, meeting it would exceed
    MAX_REFINED_POINTS. Returns the point and the ladder and solver the chain goes on with. ``lines``:
    the graded mesh's lines to solve (a periodic grid solves both)."""
    from ..nonlinear import MAX_REFINED_POINTS, deeper, error_excess, finer, regime_problem, solve_point

    if _graded(ladder):
        return _graded_to_tolerance(scene, v, ladder, solver, failure, cache, lines)

    def excess_of(pt, s):   # a point outside its asymptotic regime has no estimate to meet the tolerance with
        why = regime_problem(s, pt)
        return (math.inf if why else error_excess(pt, scene.tolerance)), why

    point = solve_point(solver, v, failure, regime_check=False)
    if not point.success:
        return point, ladder, solver
    excess, issue = excess_of(point, solver)
    spent = point.wall_time
    why = ""
    while excess > 1.0:
        nxt = deeper(ladder, scene.n)
        deepen = nxt is not None
        if not deepen:
            nxt = finer(ladder)
        if nxt is None:
            why = f"the finest grid allowed ({MAX_REFINED_POINTS} points on the largest drop)"
            break
        fine_solver, fine_failure = cache.get(scene, nxt)
        if fine_failure is not None:
            why = f"a finer grid has no static solution ({fine_failure.message})"
            break
        fine_solver.restart()
        fine = solve_point(fine_solver, v, regime_check=False)
        spent += fine.wall_time
        if not fine.success:
            why = f"the solve on a finer grid failed ({fine.message})"
            break
        fine_excess, issue = excess_of(fine, fine_solver)
        if issue:   # refining further cannot be judged by a rate
            point, ladder, solver, excess = fine, nxt, fine_solver, fine_excess
            if not deepen:
                break
            continue
        shrink = excess / fine_excess if fine_excess > 0.0 else math.inf
        point, ladder, solver, excess = fine, nxt, fine_solver, fine_excess
        if excess <= 1.0 or deepen:   # the rate per halving is measured from the deepened ladder on
            continue
        expected = 2.0 ** (1.0 - scene.n)   # the tip's truncation order 1 − n, per halving of Δ
        if shrink < math.sqrt(expected):
            why = (f"refining the grid shrank the estimate only {shrink:.3g}x, against {expected:.3g}x expected "
                   "at order 1 - n (the tail model limits it)")
            break
        halvings = math.ceil(math.log(excess) / math.log(shrink))
        if finer(ladder, halvings) is None:
            why = (f"at {shrink:.3g}x per halving of the spacing it would take {halvings} more halvings, beyond "
                   f"the finest grid allowed ({MAX_REFINED_POINTS} points on the largest drop)")
            break
    point.wall_time = spent
    point.diagnostics.update(_resolution(ladder))
    if issue:
        point.failed(Status.NOT_CONVERGED, f"{issue}, at spacing {ladder.spacing:.3g} gamma/G after "
                     f"refining (v = {v:g} v*)")
    elif excess > 1.0:
        worst = max((point.front, point.rear), key=lambda ln: ln.delta_theta_error)
        point.failed(Status.NOT_CONVERGED,
                     f"error estimate {worst.delta_theta_error:.2g} rad on delta_theta, {excess:.3g} times "
                     f"solver.tolerance = {scene.tolerance:g} (relative), at spacing {ladder.spacing:.3g} "
                     f"gamma/G: {why}; raise solver.tolerance to accept it (v = {v:g} v*)")
    return point, ladder, solver


GRADED_MAX_PER_DECADE = 16     # panels per decade on the finest graded mesh a point may refine to
GRADED_MAX_TIP_DIGITS = 12.0   # the deepest first panel a point may move to (n = 0.95: x_min = 1e-240)
GRADED_MAX_BYTES = 4 * 2**30   # the most memory a refined mesh's solver may take (a worker keeps two solvers)


def with_order_test(scene: Scene, solver, v: float, failure=None, lines=LINES) -> PointResult:
    """The point of ``lines`` at v on the solver's graded mesh
    (:func:`~softridge_cli.nonlinear.graded.graded_point`), solved plainly or, where that estimate
    misses ``scene.tolerance``, again with the mesh's order test (:meth:`GradedSolver.solve`,
    ``tested``: the levels' solves reused, one more mesh solved) if that converges; the wall time of
    both. The order test's static solve is the solver's, once, not the point's."""
    from ..nonlinear import error_excess
    from ..nonlinear.graded import graded_point

    point = graded_point(solver, v, failure, lines=lines)
    if not (point.success and error_excess(point, scene.tolerance) > 1.0 and solver.prepare_middle()):
        return point
    sharp = graded_point(solver, v, tested=True, lines=lines)
    kept = sharp if sharp.success else point
    kept.wall_time = point.wall_time + sharp.wall_time
    return kept


def _graded_to_tolerance(scene: Scene, v: float, mesh, solver, failure, cache, lines=LINES):
    """Solve v on a graded mesh until the error estimates meet ``scene.tolerance``: on each mesh first
    its two levels, then the order test on a third (:func:`with_order_test`), then the next mesh: a
    deeper first panel where what it could miss is most of the estimate (up to GRADED_MAX_TIP_DIGITS),
    else twice the panels per decade (at most GRADED_MAX_PER_DECADE on the finest level, and none whose
    solver would take more than GRADED_MAX_BYTES: :meth:`GradedMesh.solver_bytes`). ``lines``: both, or
    the one line of a half (:func:`~softridge_cli.nonlinear.graded.graded_point`)."""
    from ..nonlinear import error_excess

    point = with_order_test(scene, solver, v, failure, lines)
    spent = point.wall_time
    excess = error_excess(point, scene.tolerance) if point.success else 0.0
    memory = ""   # why the next mesh was not built, where its memory stopped it
    while excess > 1.0:
        largest = max(ln.delta_theta_error for ln in point.line_results)
        deeper = mesh.deeper()   # where what the first panels could miss is most of the estimate
        tip_bound = (2.0 * point.diagnostics.get("tip_share", 0.0) > largest
                     and deeper.tip_digits <= GRADED_MAX_TIP_DIGITS)
        nxt = deeper if tip_bound else mesh.finer()
        if nxt.finest_per_decade > GRADED_MAX_PER_DECADE:
            break
        need = nxt.solver_bytes(scene.n, max(scene.upsilon_sv0, scene.upsilon_sl0), solver.surfaces is not None)
        if need > GRADED_MAX_BYTES:
            memory = f"the next one would take {need / 2**30:.1f} GiB, beyond the {GRADED_MAX_BYTES / 2**30:g} GiB a solver may"
            break
        fine_solver, fine_failure = cache.get(scene, nxt)
        if fine_failure is not None:
            break
        fine_solver.restart()
        fine_solver.seed(solver)   # the level the two meshes share is solved at v already
        fine = with_order_test(scene, fine_solver, v, lines=lines)
        spent += fine.wall_time
        if not fine.success:
            break
        point, mesh, solver = fine, nxt, fine_solver
        excess = error_excess(point, scene.tolerance)
    point.wall_time = spent
    if excess > 1.0:
        limit = (f"on the graded mesh with {mesh.finest_per_decade} panels per decade: {memory}" if memory else
                 f"on the graded mesh with {mesh.finest_per_decade} panels per decade (the finest allowed: "
                 f"{GRADED_MAX_PER_DECADE})")
        worst = max(point.line_results, key=lambda ln: ln.delta_theta_error)
        point.failed(Status.NOT_CONVERGED,
                     f"error estimate {worst.delta_theta_error:.2g} rad on delta_theta, {excess:.3g} times "
                     f"solver.tolerance = {scene.tolerance:g} (relative), {limit}; raise solver.tolerance "
                     f"to accept it (v = {v:g} v*)")
    return point, mesh, solver


def _resolution(ladder) -> dict:
    return {"spacing": ladder.spacing, "half_width": ladder.half_width, "grid_points": float(ladder.largest_points),
            "refined_spacings": float(ladder.refine)}


def _linear_profile(scene: Scene, theory: LinearTheory, v: float) -> Profile:
    width = scene.profile_window or 6.0 * theory.ridge_size()
    x = profile_grid(width, scene.profile_points)
    check = theory.solve(v)
    if check.status == Status.NO_SOLUTION:
        nan = np.full_like(x, math.nan)
        return Profile(v, x, nan, nan.copy(), nan.copy(), nan.copy(), nan.copy(),
                       status=check.status, message=check.message)
    return theory.profile(v, x)
