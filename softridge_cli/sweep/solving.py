"""Running one task: the solvers kept between a worker's tasks, each speed refined until its
estimates meet the tolerance (one loop for every discretisation, :func:`to_tolerance`), and the
profiles drawn from the solves."""

from __future__ import annotations

import hashlib
import math
import pickle
import time
from typing import Iterator

import numpy as np

from ..linear import LinearTheory
from ..results import LINES, PointResult, Profile, Status
from ..scene import Scene
from .tasks import Task
from .problems import discretisation_of, linear_problem, profile_grid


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
    that chains on one domain solve its static state once. A kept solver restarts from its static
    state, which gives the same bits as a new one; one whose static solves started from given states
    (a fit's next evaluation) is kept for those states only."""

    def __init__(self, size: int = 2):
        self.size = size
        self._kept: dict = {}   # (scene, domain, static start) → [solver, outcome of its static solves, prepared]

    def _entry(self, scene: Scene, domain, start=None) -> list:
        key = (scene.fingerprint(), domain, _digest(start))
        if key not in self._kept:
            while len(self._kept) >= self.size:
                self._kept.pop(next(iter(self._kept)))
            self._kept[key] = [discretisation_of(scene).solver(domain), None, False]
        self._kept[key] = self._kept.pop(key)   # most recently used last
        return self._kept[key]

    def solver(self, scene: Scene, domain):
        """The solver of (scene, domain), its static state not necessarily solved (a static task's)."""
        return self._entry(scene, domain)[0]

    def get(self, scene: Scene, domain, start=None, statics=None):
        """The solver of (scene, domain) and the outcome of its static solves (``start``: static states
        at nearby parameters to start them from, see IsolatedLineSolver.prepare; ``statics``: the
        levels' static outcomes, solved by the static tasks)."""
        entry = self._entry(scene, domain, start)
        if not entry[2]:
            entry[1] = entry[0].prepare(start) if statics is None else entry[0].adopt(statics)
            entry[2] = True
        return entry[0], entry[1]


def _digest(states) -> str | None:
    """A name for static start states (None: none) that tells different ones apart."""
    if states is None:
        return None
    return hashlib.sha256(pickle.dumps(list(states), protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()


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
    disc = discretisation_of(scene)
    if task.kind == "static":
        yield ("statics", disc.static_levels(cache.solver(scene, task.domain), task.levels))
        return
    solver, failure = cache.get(scene, task.domain, statics=task.statics)
    yield ("static", solver.static_theta if failure is None else None)
    if task.kind == "points":   # one continuation chain from the static state
        if failure is None:
            solver.restart()
        domain = task.domain
        for v, line in task.views:
            yield ("start", v)
            lines = (line,) if line else LINES
            point, domain, solver = to_tolerance(scene, v, domain, solver, failure, cache, lines)
            yield ("point", point)
            if v in task.profiles and solver.solved(v, line):
                # the profile (of a line solved apart its half) from the point's solve; a point that is
                # not a result (its estimate above the tolerance) gives its status and message to it
                prof = disc.profile(solver, lines)
                if not point.success:
                    prof.status, prof.message = point.status, point.message
                yield ("profile", prof)
        return
    v = task.speeds[0]
    yield ("start", v)
    if failure is not None:
        return
    solver.restart()
    if disc.solve(solver, v).success:
        yield ("profile", disc.profile(solver))


def to_tolerance(scene: Scene, v: float, domain, solver, failure, cache, lines=LINES):
    """Solve v on ``domain`` (by ``solver``, its static ``failure`` or None), refining until the error
    estimates meet ``scene.tolerance``: the discretisation's point (:meth:`Discretisation.point`), then
    while it misses, the next finer domain its refinement proposes (:class:`Refinement`), solved from
    that domain's static state, until a point meets the tolerance or the refinement says why it
    stops; the point kept is the last one that converged, not_converged with the reason where it still
    misses. Returns the point and the domain and solver the chain goes on with. ``lines``: the lines
    to solve, both or, where the discretisation solves them apart, one."""
    disc = discretisation_of(scene)
    point = disc.point(solver, v, failure, lines)
    if not point.success:
        return point, domain, solver
    refining = disc.refinement(point, solver)
    spent = point.wall_time
    while refining.misses:
        nxt = refining.propose(point, domain, solver)
        if nxt is None:
            break
        fine_solver, fine_failure = cache.get(scene, nxt)
        if fine_failure is not None:
            refining.no_static(fine_failure)
            break
        disc.restart_finer(fine_solver, solver)
        fine = disc.point(fine_solver, v, None, lines)
        spent += fine.wall_time
        if not fine.success:
            refining.finer_failed(fine)
            break
        go_on = refining.take(fine, nxt, fine_solver)
        point, domain, solver = fine, nxt, fine_solver
        if not go_on:
            break
    point.wall_time = spent
    refining.close(point, domain, v)
    return point, domain, solver


def _linear_profile(scene: Scene, theory: LinearTheory, v: float) -> Profile:
    width = scene.profile_window or 6.0 * theory.ridge_size()
    x = profile_grid(width, scene.profile_points)
    check = theory.solve(v)
    if check.status == Status.NO_SOLUTION:
        nan = np.full_like(x, math.nan)
        return Profile(v, x, nan, nan.copy(), nan.copy(), nan.copy(), nan.copy(),
                       status=check.status, message=check.message)
    return theory.profile(v, x)
