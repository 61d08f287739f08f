"""Velocity sweeps: turn a :class:`Scene` into solver problems and run them.

This module knows the physics' entry points but nothing of files or the
terminal; progress is reported through an optional callback.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .linear import LinearProblem, LinearTheory
from .results import PointResult, Profile, Status
from .scene import Scene
from .substrate import HalfSpace, Layer

Progress = Callable[[PointResult], None]


@dataclass
class SceneRun:
    """The outcome of one scene's sweep: one PointResult per requested speed, and the profiles."""

    scene: Scene
    points: list[PointResult]
    profiles: list[Profile] = field(default_factory=list)
    wall_time: float = 0.0
    started: float = 0.0

    @property
    def all_converged(self) -> bool:
        """True when every speed point converged."""
        return all(p.success for p in self.points)


def substrate_of(scene: Scene) -> HalfSpace | Layer:
    """The substrate model of a scene (natural units)."""
    return HalfSpace() if math.isinf(scene.thickness) else Layer(scene.thickness_hat)


def linear_problem(scene: Scene) -> LinearProblem:
    """The linear-theory specification of a scene."""
    return LinearProblem(
        n=scene.n, upsilon=scene.upsilon, theta_eq=scene.theta_eq,
        substrate=substrate_of(scene), rtol=scene.rtol,
    )


def profile_grid(half_width: float, points: int) -> np.ndarray:
    """Points clustered at the contact line, symmetric, never exactly on it (liquid at x < 0)."""
    m = points + (points % 2)  # an even count keeps x = 0 off the grid
    s = np.linspace(-1.0, 1.0, m)
    beta = 4.0
    return half_width * np.sinh(beta * s) / math.sinh(beta)


def _safe_solve(solver, v: float) -> PointResult:
    t0 = time.perf_counter()
    try:
        return solver.solve(v)
    except Exception as exc:  # a bad point must not stop the sweep
        point = PointResult(velocity=float(v), wall_time=time.perf_counter() - t0)
        return point.failed(Status.ERROR, f"{type(exc).__name__}: {exc}")


def run_scene(scene: Scene, progress: Progress | None = None) -> SceneRun:
    """Solve every speed of a scene, then its profiles."""
    started = time.time()
    t0 = time.perf_counter()
    if scene.method == "nonlinear":
        return _run_nonlinear(scene, progress, started, t0)
    theory = LinearTheory(linear_problem(scene))
    points = []
    for v in scene.velocities:
        point = _safe_solve(theory, float(v))
        points.append(point)
        if progress is not None:
            progress(point)
    profiles = []
    if scene.profile_velocities.size:
        width = scene.profile_window or 6.0 * theory.ridge_size()
        x = profile_grid(width, scene.profile_points)
        for v in scene.profile_velocities:
            check = theory.solve(float(v))
            if check.status == Status.NO_SOLUTION:
                nan = np.full_like(x, math.nan)
                profiles.append(Profile(float(v), x, nan, nan.copy(), nan.copy(), nan.copy(), nan.copy(),
                                        status=check.status, message=check.message))
                continue
            profiles.append(theory.profile(float(v), x))
    return SceneRun(scene, points, profiles, wall_time=time.perf_counter() - t0, started=started)


def _run_nonlinear(scene: Scene, progress, started: float, t0: float) -> SceneRun:
    """The nonlinear isolated-line solver over a scene's speeds. Speeds that need the same grid share
    one ladder and are continued from its static solve; each ladder is one continuation chain."""
    from .nonlinear import IsolatedLineSolver, auto_ladder, solve_points

    speeds = [float(v) for v in scene.velocities]
    ladder_of = lambda v: auto_ladder(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, abs(v))  # noqa: E731
    groups: dict = {}
    for v in speeds + [float(v) for v in scene.profile_velocities]:
        groups.setdefault(ladder_of(v), [])
    for v in speeds:
        groups[ladder_of(v)].append(v)
    solvers, found = {}, {}
    for ladder in sorted(groups, key=lambda lad: -lad.spacing):
        solver = IsolatedLineSolver(scene.n, scene.sv, scene.sl, ladder, scene.fft)
        solvers[ladder] = solver
        for point in solve_points(solver, groups[ladder], progress):
            found[point.velocity] = point
    points = [found[v] for v in speeds]
    reference = solvers.get(ladder_of(0.0)) or next(iter(solvers.values()))
    if reference.static:   # the reference law: the linear theory's small-speed asymptote at Υ(0) and θ(0)
        upsilon = 0.5 * (scene.upsilon_sv0 + scene.upsilon_sl0)
        theta0 = 0.5 * (reference.static[-1].theta_f + reference.static[-1].theta_r)
        law = LinearTheory(LinearProblem(scene.n, upsilon, theta0))
        for p in points:
            p.delta_theta_asymptote = law.delta_theta_asymptote(p.velocity)
    profiles = []
    for v in scene.profile_velocities:
        solver = solvers[ladder_of(float(v))]
        if not solver.static:
            break
        solver.restart()
        got = solver.solve(float(v))
        if not isinstance(got, tuple):
            break
        profiles.append(solver.profile())
    if len(profiles) != scene.profile_velocities.size:
        profiles = []  # no profile without a solution: the points' status says why
    return SceneRun(scene, points, profiles, wall_time=time.perf_counter() - t0, started=started)
