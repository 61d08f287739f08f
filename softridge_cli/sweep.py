"""Velocity sweeps: turn a :class:`Scene` into solver problems and run them.

This module knows the physics' entry points but nothing of files or the
terminal; progress is reported through an optional callback.
"""

from __future__ import annotations

import functools
import hashlib
import math
import time
from collections import Counter
from dataclasses import dataclass, field, replace
from typing import Callable, Iterator

import numpy as np

from .linear import LinearProblem, LinearTheory
from .results import LINES, PointResult, Profile, Status, line_speed, merge_lines, merge_profiles
from .scene import Scene
from .substrate import HalfSpace, Layer

Progress = Callable[[PointResult], None]


@dataclass
class SceneRun:
    """The outcome of one scene's sweep: one PointResult per requested speed, and the profiles."""

    scene: Scene
    points: list[PointResult]
    profiles: list[Profile] = field(default_factory=list)
    wall_time: float = 0.0   # the sum of the points' wall times

    @property
    def all_converged(self) -> bool:
        """True when every speed point converged."""
        return all(p.success for p in self.points)

    def critical_speed(self, line: str) -> list[tuple[float, float, str]]:
        """(v_c, error, why) of ``line`` for v > 0 and for v < 0: the drop speed beyond which the line
        has no travelling wave, from the points beyond it; NaN with the reason where none was found."""
        out = []
        for sign in (1.0, -1.0):
            side = sorted((p for p in self.points if p.velocity * sign > 0.0), key=lambda p: abs(p.velocity))
            beyond = [p for p in side if math.isfinite(p.diagnostics.get(f"critical_speed_{line}", math.nan))]
            if beyond:
                p = beyond[0]
                out.append((p.diagnostics[f"critical_speed_{line}"], p.diagnostics[f"critical_speed_{line}_error"],
                            p.message))
                continue
            ok = [abs(p.velocity) for p in side if p.success]
            if self.scene.nonlinear_discretisation != "graded":
                why = "not computed on the periodic grid (the graded mesh computes it, docs/method.md)"
            elif not side:
                why = "no speed of this sign asked"
            else:
                why = (f"none up to the largest converged speed of this sign ({max(ok):g} v*)" if ok
                       else "none found: no speed of this sign converged")
            out.append((math.nan, math.nan, why))
        return out


def substrate_of(scene: Scene) -> HalfSpace | Layer:
    """The substrate model of a scene (natural units)."""
    return HalfSpace() if math.isinf(scene.thickness) else Layer(scene.thickness_hat)


def linear_problem(scene: Scene) -> LinearProblem:
    """The linear-theory specification of a scene."""
    return LinearProblem(
        n=scene.n, upsilon=scene.upsilon, theta_eq=scene.theta_eq,
        substrate=substrate_of(scene), rtol=scene.rtol, gel=scene.gel,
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


# ---------------------------------------------------------------------------
# tasks: the units of work of a sweep
# ---------------------------------------------------------------------------

LINEAR_CHUNK = 64  # linear speeds per task: each is ~1 ms, so a task amortises the dispatch


@dataclass(frozen=True, eq=False)
class Task:
    """One unit of work: a continuation chain of speeds (``kind = "points"``), one profile
    (``kind = "profile"``), or the static solves of some levels of a ladder (``kind = "static"``) that
    the chains on it share. Its numbers depend only on the task, never on where or when it runs, so
    tasks can go to any worker in any order and a sweep can be resumed by task."""

    scene: Scene
    scene_index: int
    kind: str                      # "points", "profile" or "static"
    speeds: tuple[float, ...]      # in the order solved (continuation order for nonlinear chains)
    ladder: object = None          # the nonlinear solver's Ladder (None: linear theory)
    levels: tuple[int, ...] = ()   # a static task's levels of the ladder
    # the static outcomes of every level of the ladder, solved by its static tasks (not part of the
    # task's identity: the same bits as solving them here); None: solved where the task runs
    statics: object = field(default=None, repr=False)
    # a graded chain's line of each speed ("front" or "rear", each a half solved on its own, in order:
    # the front line at v and the rear line at −v are one front-line solve); (): both lines of each
    lines: tuple[str, ...] = ()
    profiles: tuple[float, ...] = ()   # a graded chain's speeds whose halves also give their profile's half

    @property
    def views(self) -> tuple[tuple[float, str], ...]:
        """(speed, line) of each point or half the task solves, in order ("": both lines)."""
        return tuple(zip(self.speeds, self.lines or ("",) * len(self.speeds)))

    @property
    def line_speeds(self) -> tuple[float, ...]:
        """The front-line solves of a graded chain, in order, each once: v for a front half, −v for a
        rear one."""
        return tuple(dict.fromkeys(line_speed(v, line) for v, line in self.views))

    @functools.cached_property
    def key(self) -> str:
        """A name that identifies the task's work across runs: scene, kind, grid, speeds (levels)."""
        lad = "" if self.ladder is None else f"{self.ladder!r}"
        text = f"{self.scene.fingerprint()}|{self.kind}|{lad}|{[float.hex(v) for v in self.speeds]}"
        if self.kind == "static":
            text += f"|{list(self.levels)}"
        if self.lines:
            text += f"|{','.join(self.lines)}"
        if self.profiles:
            text += f"|profiles {[float.hex(v) for v in self.profiles]}"
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    @property
    def cost(self) -> float:
        """A rough relative cost, to start the longest tasks first."""
        if self.ladder is None:
            return 1e-3 * len(self.speeds)
        if self.kind == "static":   # grid points, as a chain's speed costs
            grids = self.ladder.grids()
            return float(sum(self.ladder.points(*grids[k]) for k in self.levels))
        if self.lines:   # a front-line solve is half a point's work, whichever halves it gives
            return ChainWork.of(self.scene, self.ladder).cost(self.line_speeds) * 0.5
        return ChainWork.of(self.scene, self.ladder).cost(self.speeds)

    def remainder(self, done) -> "Task | None":
        """The task of this chain's (speed, line) views not in ``done`` (a record always holds at least
        one), solved afresh from the static state: what is left when a worker died, hung or raised
        during it. None when nothing is left; a profile or static task has no remainder."""
        rest = [view for view in self.views if view not in done]
        if self.kind != "points" or not rest:
            return None
        return replace(self, speeds=tuple(v for v, _ in rest), lines=tuple(ln for _, ln in rest) if self.lines else ())


@dataclass
class TaskRecord:
    """What a task produced: its points (in its order), its profiles, the static angles of its grid."""

    key: str
    points: list[PointResult] = field(default_factory=list)
    profiles: list[Profile] = field(default_factory=list)
    static_theta: tuple[float, float] | None = None   # (front, rear) at v = 0 on the task's ladder


def _graded(domain) -> bool:
    """Whether a task's numerical domain is a graded mesh (else a periodic grid's ladder)."""
    from .nonlinear.graded import GradedMesh

    return isinstance(domain, GradedMesh)


def _coarse_first(domain) -> float:
    """Sort key of domains: ladders by decreasing spacing (a scene's graded mesh is its only one)."""
    return 0.0 if _graded(domain) else -domain.spacing


def _ladder_of(scene: Scene, v: float):
    """The numerical domain of speed v: a graded mesh (one per scene, reaching past the largest
    speed's wake) or the periodic grid's ladder for that speed."""
    if scene.nonlinear_discretisation == "graded":
        from .nonlinear.graded import GradedMesh

        return GradedMesh(v_max=float(np.max(np.abs(scene.velocities))))
    from .nonlinear import auto_ladder

    return auto_ladder(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, abs(v), thickness=kernel_thickness(scene))


THICK_LAYER_SHARE = 0.1   # a layer whose effect on the linear Δθ is below this share of the tolerance is a half-space
_KERNEL: dict[str, float] = {}


def kernel_thickness(scene: Scene) -> float:
    """The thickness (γ/G) the nonlinear solver's kernel uses: the scene's layer, or inf where the
    half-space kernel serves, because the linear theory (Υ the mean zero-strain tension, θ Young's
    or θ_eq) puts the layer's effect on Δθ below THICK_LAYER_SHARE × solver.tolerance (relative) at
    every speed of the scene. Thick layers then cost what a half-space costs."""
    h = scene.thickness_hat
    if math.isinf(h) or scene.method != "nonlinear":
        return h
    key = scene.fingerprint()
    if key not in _KERNEL:
        upsilon = 0.5 * (scene.upsilon_sv0 + scene.upsilon_sl0)
        theta = scene.theta_eq if math.isfinite(scene.theta_eq) else 0.5 * math.pi
        layer = LinearTheory(LinearProblem(scene.n, upsilon, theta, substrate_of(scene), rtol=1e-8, gel=scene.gel))
        half = LinearTheory(LinearProblem(scene.n, upsilon, theta, rtol=1e-8, gel=scene.gel))
        speeds = [float(v) for v in np.concatenate([scene.velocities, scene.profile_velocities]) if v != 0.0]
        thick = all(abs(layer.delta_theta(v).value - half.delta_theta(v).value)
                    <= THICK_LAYER_SHARE * scene.tolerance * abs(half.delta_theta(v).value) for v in speeds)
        _KERNEL[key] = math.inf if thick else h
    return _KERNEL[key]


def kernel_substrate(scene: Scene) -> HalfSpace | Layer:
    """The substrate of the nonlinear solver's kernel (:func:`kernel_thickness`)."""
    h = kernel_thickness(scene)
    return Layer(h) if math.isfinite(h) else HalfSpace()


GRADED_START_UNKNOWNS = 1500.0   # unknowns at which a chain's start on the graded mesh costs one more speed


@dataclass(frozen=True)
class ChainWork:
    """The rough relative cost of continuation chains on one domain: a continued speed costs
    ``speed(v)``, the start from the static state ``start`` more, in units of ``unit``. Graded mesh:
    ~1 + 0.2 log₁₀(|v|/v*) (clipped to [0.3, 2]), the start (n/1500)² for n unknowns (fresh
    factorisations of each level and sign against a speed's few GMRES iterations: measured 1.5 at
    n = 1811 on the working scene, 0.25 … 0.32 at n = 906, the subnormals flushed), a unit ~n². With
    the number of chains fixed, the start moves no cut (each chain pays it once); it orders the
    tasks. Periodic ladder:
    ~1 + 0.1 log₁₀(1 + |v|/v*), the start 0.25, a unit ~grid points (measured on the working scene,
    1e-2 … 1e2 v*)."""

    graded: bool
    start: float
    unit: float

    @classmethod
    def of(cls, scene: Scene, domain) -> "ChainWork":
        """The costs of chains of ``scene`` on ``domain`` (a graded mesh or a periodic ladder)."""
        if _graded(domain):
            n = domain.unknowns(scene.n, 1.0, scene.has_shuttleworth)
            return cls(True, (n / GRADED_START_UNKNOWNS) ** 2, n**2 * 1e-3)
        return cls(False, 0.25, domain.period_ratio * domain.half_width / domain.spacing)

    def speed(self, v: float) -> float:
        """A continued moving speed's cost, in units (v = 0, the static state, costs nothing)."""
        v = abs(v)
        if v == 0.0:
            return 0.0
        if self.graded:
            return min(max(1.0 + 0.2 * math.log10(v), 0.3), 2.0)
        return 1.0 + 0.1 * math.log10(1.0 + v)

    def cost(self, speeds) -> float:
        """A chain's (or a profile's) cost, solved from the static state."""
        moving = [v for v in speeds if v != 0.0]
        return (sum(self.speed(v) for v in moving) + self.start * bool(moving) + 0.01) * self.unit


def chain_cut(branch: list[float], chain: int, work: ChainWork, even: bool = True,
              count: int | None = None) -> list[list[float]]:
    """A continuation branch cut into chains of neighbouring moving speeds of about equal cost (the
    largest as small as a cut allows), ``chain`` moving speeds a chain on average: with ``even``
    their count is rounded up to an even number (one chain stays one); ``count`` sets it instead.
    v = 0, the static state,
    costs nothing and rides with the first. Two workers then share a branch evenly, a chain start is
    paid only where a chain is needed, and the cut depends on the speeds alone (docs/method.md)."""
    rest = [v for v in branch if v != 0.0]
    if not rest:
        return [list(branch)]
    count = min(count, len(rest)) if count is not None else math.ceil(len(rest) / chain)
    if even:
        count = min(count + count % 2, len(rest)) if count > 1 else 1
    chains = _balanced([work.speed(v) for v in rest], work.start, count)
    out = [rest[i:j] for i, j in chains]
    out[0] = [v for v in branch if v == 0.0] + out[0]
    return out


def _balanced(weights: list[float], start: float, count: int) -> list[tuple[int, int]]:
    """The cut of items of ``weights`` into ``count`` contiguous non-empty runs (index ranges) whose
    largest cost, ``start`` + the run's weights, is least (to a part in 1e-9): the least cap that the
    greedy cut fits into ``count`` runs, by bisection, then the costliest runs halved until there
    are ``count``."""
    if count <= 1 or len(weights) <= 1:
        return [(0, len(weights))]

    def greedy(cap: float) -> list[tuple[int, int]]:
        runs, i, load = [], 0, start
        for j, w in enumerate(weights):
            if j > i and load + w > cap:
                runs.append((i, j))
                i, load = j, start
            load += w
        return runs + [(i, len(weights))]

    def cost(run):
        return start + sum(weights[run[0]:run[1]])

    lo, hi = start + max(weights), start + sum(weights)
    while hi - lo > 1e-9 * hi:
        mid = 0.5 * (lo + hi)
        if len(greedy(mid)) <= count:
            hi = mid
        else:
            lo = mid
    runs = greedy(hi)
    while len(runs) < count:   # fewer runs than asked: halve the costliest that has two items
        k = max((k for k, (i, j) in enumerate(runs) if j - i > 1), key=lambda k: cost(runs[k]))
        i, j = runs[k]
        c = min(range(i + 1, j), key=lambda c: max(cost((i, c)), cost((c, j))))
        runs[k:k + 1] = [(i, c), (c, j)]
    return runs


LINE_CHAIN = 2   # a graded chain has this many times solver.chain halves: each line solve is half a point's work

STATIC_PARTS = 2   # static tasks per shared ladder: its levels in parts of about equal size


def static_parts(scene: Scene, index: int, ladder) -> list[Task]:
    """The static solves of a ladder's levels as STATIC_PARTS tasks of about equal grid size (largest
    level first), so that workers share them instead of each solving every level."""
    grids = ladder.grids()
    parts: list[list[int]] = [[] for _ in range(min(STATIC_PARTS, len(grids)))]
    load = [0] * len(parts)
    for k in sorted(range(len(grids)), key=lambda k: -ladder.points(*grids[k])):
        j = load.index(min(load))
        parts[j].append(k)
        load[j] += ladder.points(*grids[k])
    return [Task(scene, index, "static", (), ladder, tuple(sorted(p))) for p in parts if p]


def plan_scene(scene: Scene, index: int = 0) -> list[Task]:
    """The tasks of one scene. Nonlinear: speeds that need the same grid share a ladder; along each
    sign of v they form continuation chains of ``scene.chain`` neighbouring speeds on average
    (:func:`chain_cut`), each started from the static solution, a profile at a swept speed drawn from
    its chain's solve; a periodic ladder that several tasks use has its static solves as tasks of their
    own (:func:`static_parts`). On the graded mesh the
    two lines' solves are independent front-line solves, a speed and its opposite sharing theirs:
    chains of them, each giving the halves it serves (:func:`_line_chains`), twice as long
    (LINE_CHAIN), and a profile at a swept speed from its halves' chains. Linear: chunks of
    independent speeds. One task per other profile."""
    tasks = []
    if scene.method != "nonlinear":
        v = [float(x) for x in scene.velocities]
        for i in range(0, len(v), LINEAR_CHUNK):
            tasks.append(Task(scene, index, "points", tuple(v[i:i + LINEAR_CHUNK])))
        tasks += [Task(scene, index, "profile", (float(p),)) for p in scene.profile_velocities]
        return tasks
    from .nonlinear import continuation_branches

    profiles = [float(p) for p in scene.profile_velocities]
    groups: dict = {}
    for v in scene.velocities:
        groups.setdefault(_ladder_of(scene, float(v)), []).append(float(v))
    for ladder in sorted(groups, key=_coarse_first):
        work = ChainWork.of(scene, ladder)
        swept = set(profiles) & set(groups[ladder])   # profiles at speeds of the sweep: from those speeds' solves
        if work.graded:
            tasks += _line_chains(scene, index, groups[ladder], ladder, work, swept)
            continue
        for branch in continuation_branches(groups[ladder]):
            tasks += [Task(scene, index, "points", tuple(speeds), ladder, profiles=tuple(sorted(swept & set(speeds))))
                      for speeds in chain_cut(branch, scene.chain, work)]
    in_chains = {p for t in tasks for p in t.profiles}
    tasks += [Task(scene, index, "profile", (p,), _ladder_of(scene, p)) for p in profiles if p not in in_chains]
    users = Counter(t.ladder for t in tasks)
    shared = [lad for lad, count in users.items() if count > 1 and not _graded(lad)]
    return [t for lad in shared for t in static_parts(scene, index, lad)] + tasks


def _line_chains(scene: Scene, index: int, speeds: list[float], ladder, work: "ChainWork",
                 profiles=()) -> list[Task]:
    """The graded mesh's chains: each line of the drop is a front-line solve (the rear line at v is
    the front line at −v, mirrored), so the halves a sweep needs are front-line solves at v (front)
    and −v (rear); a speed and its opposite share theirs. Along each sign of the solves' speeds they
    form chains of about LINE_CHAIN × solver.chain halves (:func:`chain_cut` on the solves' costs),
    each half in order after the solve it reads. Without opposite speeds these are the lines' own
    chains, a front and a rear task of the same speeds. A half at a speed of ``profiles`` also gives
    its line's half of that profile, from the same solve."""
    from .nonlinear import continuation_branches

    halves: dict[float, list[tuple[float, str]]] = {}
    for line in LINES:
        for v in speeds:
            halves.setdefault(line_speed(v, line), []).append((v, line))
    out = []
    for branch in continuation_branches(list(halves)):
        moving = sum(len(halves[s]) for s in branch if s != 0.0)
        count = math.ceil(moving / (LINE_CHAIN * scene.chain))
        for chain in chain_cut(branch, LINE_CHAIN * scene.chain, work, even=False, count=count):
            views = [view for s in chain for view in halves[s]]
            speeds_ = tuple(v for v, _ in views)
            out.append(Task(scene, index, "points", speeds_, ladder, lines=tuple(line for _, line in views),
                            profiles=tuple(sorted({v for v in speeds_ if v in profiles}))))
    return out


def plan(scenes: list[Scene]) -> list[Task]:
    """The tasks of every scene of a sweep."""
    return [t for i, s in enumerate(scenes) for t in plan_scene(s, i)]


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
        from .nonlinear import IsolatedLineSolver
        from .nonlinear.graded import GradedSolver

        key = (scene.fingerprint(), ladder)
        if key not in self._kept:
            while len(self._kept) >= self.size:
                self._kept.pop(next(iter(self._kept)))
            if _graded(ladder):
                solver = GradedSolver(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, ladder, (scene.sv, scene.sl),
                                      passive_strain=scene.passive_strain)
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
    from .nonlinear.graded import GradedSolver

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
    from .nonlinear import MAX_REFINED_POINTS, deeper, error_excess, finer, regime_problem, solve_point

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
    from .nonlinear import error_excess
    from .nonlinear.graded import graded_point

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
    from .nonlinear import error_excess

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


def record_task(task: Task, events) -> TaskRecord:
    """Collect a task's events into its record."""
    record = TaskRecord(task.key)
    for kind, value in events:
        if kind == "point":
            record.points.append(value)
        elif kind == "profile":
            record.profiles.append(value)
        elif kind == "static":
            record.static_theta = value
    return record


def follow(task: Task, records: dict[str, list[TaskRecord]]) -> tuple[list[TaskRecord], Task | None]:
    """The records of a task and of its remainders (what was solved again after a worker failed in
    it), and what of it is still to run (None: nothing)."""
    found: list[TaskRecord] = []
    while task is not None:
        recs = records.get(task.key)
        if not recs:
            return found, task
        found += recs
        task = task.remainder({(p.velocity, p.line) for r in recs for p in r.points})
    return found, None


def assemble(scene: Scene, tasks: list[Task], records: dict[str, list[TaskRecord]]) -> SceneRun:
    """The SceneRun of one scene from the records of its tasks (each task may have several records:
    what it did before a failure, and its remainder's)."""
    found: dict[float, PointResult] = {}
    halves: dict[float, dict[str, PointResult]] = {}   # a graded speed's lines, solved apart
    profiles: dict[float, Profile] = {}
    profile_halves: dict[float, dict[str, Profile]] = {}   # a graded profile's lines, from their chains
    static: dict = {}
    for task in tasks:
        for rec in follow(task, records)[0]:
            for p in rec.points:
                if p.line:
                    halves.setdefault(p.velocity, {})[p.line] = p
                else:
                    found[p.velocity] = p
            for prof in rec.profiles:
                if prof.line:
                    profile_halves.setdefault(prof.velocity, {})[prof.line] = prof
                else:
                    profiles[prof.velocity] = prof
            if rec.static_theta is not None and task.ladder is not None:
                static[task.ladder] = rec.static_theta
    for v, pair in halves.items():
        found[v] = merge_lines(pair["front"], pair["rear"])
    for v, pair in profile_halves.items():
        if len(pair) == 2:   # a half alone is no drop's profile (the other line's point failed)
            profiles[v] = merge_profiles(pair["front"], pair["rear"])
    points = [found[float(v)] for v in scene.velocities]
    if scene.method == "nonlinear":
        ladders = sorted({t.ladder for t in tasks}, key=_coarse_first)
        ref = _ladder_of(scene, 0.0)
        ref = ref if ref in ladders else (ladders[0] if ladders else None)
        if ref in static:   # the reference law: the linear theory's small-speed asymptote at Υ(0), θ(0)
            upsilon = 0.5 * (scene.upsilon_sv0 + scene.upsilon_sl0)
            law = LinearTheory(LinearProblem(scene.n, upsilon, 0.5 * sum(static[ref]), substrate_of(scene),
                                             gel=scene.gel))
            for p in points:
                p.delta_theta_asymptote = law.delta_theta_asymptote(p.velocity)
    wanted = [float(v) for v in scene.profile_velocities]
    if scene.method == "nonlinear" and not all(v in profiles for v in wanted):
        kept: list[Profile] = []   # no profile without a solution: the points' status says why
    else:
        kept = [profiles[v] for v in wanted]
    return SceneRun(scene, points, kept, wall_time=sum(p.wall_time for p in points))


def run_scene(scene: Scene, progress: Progress | None = None) -> SceneRun:
    """Solve every speed of a scene, then its profiles, in this process."""
    tasks = plan_scene(scene)
    cache = SolverCache()
    records: dict[str, list[TaskRecord]] = {}
    for task in tasks:
        if task.kind == "static":   # in one process the chains' cache solves the static states
            continue
        events = []
        for event in run_task(task, cache):
            events.append(event)
            if event[0] == "point" and progress is not None:
                progress(event[1])
        records[task.key] = [record_task(task, events)]
    return assemble(scene, tasks, records)
