"""A scene's run from the records of its tasks: each task's events collected, the two lines' halves
merged, the small-speed reference law added; and the whole sweep of a scene in one process."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..linear import LinearProblem, LinearTheory
from ..results import PointResult, Profile, front_alone, merge_lines, merge_profiles
from ..scene import Scene
from .tasks import Task, plan_scene
from .problems import discretisation_of, substrate_of
from .solving import SolverCache, run_task

Progress = Callable[[PointResult], None]


LINEAR_SLOPE_LIMIT = 0.5   # rad: a tip slope or tip angle above this is not small (softridge info's static test)


def linear_range(tips, speeds) -> tuple[float, float, int] | None:
    """Where a linear scene's answer leaves the linear theory's range, from each solved speed's largest
    tip slope or tip angle (|φ±|, |π − θ_S|, rad): (the largest of them, the slowest |v| where one
    exceeds LINEAR_SLOPE_LIMIT, how many speeds do), or None where none does."""
    tips, speeds = np.asarray(tips, dtype=float), np.asarray(speeds, dtype=float)
    beyond = tips > LINEAR_SLOPE_LIMIT
    if not beyond.any():
        return None
    return float(tips[beyond].max()), float(np.min(np.abs(speeds[beyond]))), int(beyond.sum())


def linear_range_text(found: tuple[float, float, int], total: int, slowest: str) -> str:
    """The warning for :func:`linear_range`'s ``found`` among ``total`` speeds, the slowest as a person
    reads it (the scene's units)."""
    worst, _, count = found
    return (f"the linear theory is outside its range (small slopes) at {count} of {total} speeds "
            f"(the slowest {slowest}): tip angles up to {worst:.3g} rad; "
            'solver.method = "nonlinear" holds at any slope')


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

    def linear_range_issue(self) -> str | None:
        """Where the linear theory's own answer leaves its range (small slopes): the speeds whose tip
        slope |φ±| or tip angle π − θ_S exceeds LINEAR_SLOPE_LIMIT rad, or None (and None for the
        nonlinear solver, which holds at any slope)."""
        if self.scene.method != "linear":
            return None
        solved = [p for p in self.points if p.success]
        tips = [max(max(abs(ln.phi_minus), abs(ln.phi_plus), abs(math.pi - ln.theta_s)) for ln in (p.front, p.rear))
                for p in solved]
        found = linear_range(tips, [p.velocity for p in solved])
        return None if found is None else linear_range_text(found, len(self.points), self.scene.speed_text(found[1]))

    def critical_speed(self, line: str) -> list[tuple[float, float, str]]:
        """(v_c, error, why) of ``line`` for v > 0 and for v < 0: the drop speed beyond which the line
        has no travelling wave, from the points beyond it; NaN with the reason where none was found."""
        out = []
        for sign in (1.0, -1.0):
            side = sorted((p for p in self.points if p.velocity * sign > 0.0), key=lambda p: abs(p.velocity))
            beyond = [p for p in side if math.isfinite(p.diagnostics.get(f"critical_speed_{line}", math.nan))]
            if beyond:   # the reason in this line's own numbers (the point's message quotes whichever line stopped)
                p = beyond[0]
                value, error = p.diagnostics[f"critical_speed_{line}"], p.diagnostics[f"critical_speed_{line}_error"]
                role = "advancing" if (line == "front") == (sign > 0.0) else "receding"
                why = (f"the {line} line ({role} for v {'>' if sign > 0 else '<'} 0) has no travelling wave beyond "
                       f"|v| = {abs(value):.6g} ± {error:.2g} v*, found from the speed {p.velocity:g} v*")
                out.append((value, error, why))
                continue
            ok = [abs(p.velocity) for p in side if p.success]
            unknown = discretisation_of(self.scene).critical_speeds   # why its points cannot find one, or None
            if unknown is not None:
                why = unknown
            elif not side:
                why = "no speed of this sign asked"
            else:
                why = (f"none up to the largest converged speed of this sign ({max(ok):g} v*)" if ok
                       else "none found: no speed of this sign converged")
            out.append((math.nan, math.nan, why))
        return out


@dataclass
class TaskRecord:
    """What a task produced: its points (in its order), its profiles, the static angles of its grid."""

    key: str
    points: list[PointResult] = field(default_factory=list)
    profiles: list[Profile] = field(default_factory=list)
    static_theta: tuple[float, float] | None = None   # (front, rear) at v = 0 on the task's domain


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
    halves: dict[float, dict[str, PointResult]] = {}   # a speed's lines, where solved apart
    profiles: dict[float, Profile] = {}
    profile_halves: dict[float, dict[str, Profile]] = {}   # a profile's lines solved apart, from their chains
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
            if rec.static_theta is not None and task.domain is not None:
                static[task.domain] = rec.static_theta
    for v, pair in halves.items():
        found[v] = front_alone(pair["front"]) if scene.lines == ("front",) else merge_lines(pair["front"], pair["rear"])
    for v, pair in profile_halves.items():
        if len(pair) == 2:   # a half alone is no drop's profile (the other line's point failed)
            profiles[v] = merge_profiles(pair["front"], pair["rear"])
    points = [found[float(v)] for v in scene.velocities]
    if scene.method == "nonlinear":
        disc = discretisation_of(scene)
        domains = sorted({t.domain for t in tasks}, key=disc.order)
        ref = disc.domain(0.0)
        ref = ref if ref in domains else (domains[0] if domains else None)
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
