"""A fit's nonlinear model at the data's speeds: each evaluation (the scene at new parameter values)
starts every speed from the last kept state there, and its speeds go in groups to this process or
to a pool of worker processes, with the same bits either way.

A group's numbers depend on the group alone (the scene, its speeds, their last states, the last
static states), never on where or after what it runs: its solvers restart as it begins, as a sweep's
chain does (docs/method.md, "Fits"). The cut into groups depends on the speeds and on how many
evaluations run together, never on the workers."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .results import LINES
from .scene import Scene


class NoResult(Exception):
    """The nonlinear solver has no converged result at one of the speeds."""


def speed_groups(scene: Scene, speeds, count: int) -> list[tuple[float, ...]]:
    """The distinct speeds (v*) in ``count`` groups (1 or 2) of continuation order: one, or two: the
    two signs, or one sign cut in two runs of about equal cost (:func:`~softridge_cli.sweep.chain_cut`)."""
    from .nonlinear import continuation_branches
    from .sweep import chain_cut, discretisation_of

    branches = continuation_branches(np.unique(np.asarray(speeds, dtype=float)))
    if count == 1:
        return [tuple(v for b in branches for v in b)]
    if len(branches) > 1:
        return [tuple(b) for b in branches]
    disc = discretisation_of(scene)
    (branch,) = branches
    work = disc.work(disc.domain(max(branch, key=abs)))
    return [tuple(chain) for chain in chain_cut(branch, 1, work, even=False, count=count)]


@dataclass
class GroupOutcome:
    """What a group found: θ, θ_S and the rotation of the front line at each speed, each speed's state
    for the next evaluation, the static states of the domains it prepared, how many speeds started
    warm and cold; ``failure``: why a speed has no result (the group stops there)."""

    lines: dict = field(default_factory=dict)    # v -> (theta, theta_s, rotation), rad
    memo: dict = field(default_factory=dict)     # v -> (domain, the solver's snapshot)
    static: dict = field(default_factory=dict)   # domain -> static states
    warm: int = 0
    cold: int = 0
    failure: str | None = None


@dataclass(frozen=True, eq=False)
class SpeedGroup:
    """One group of a fit evaluation's speeds, a task a worker runs: the scene at the evaluation's
    parameters, its speeds in continuation order, each one's last (domain, solver snapshot) or None
    (not solved yet), and the last evaluation's static states by domain (the static solves' starts)."""

    scene: Scene
    speeds: tuple[float, ...]
    memo: tuple = ()
    static: dict = field(default_factory=dict, repr=False)

    kind: ClassVar[str] = "fit"

    @property
    def cost(self) -> float:
        """A rough relative cost, to start the longest groups first."""
        from .sweep import discretisation_of

        disc = discretisation_of(self.scene)
        return disc.work(disc.domain(max(self.speeds, key=abs))).cost(self.speeds)

    def events(self, cache):
        """Solve the group's front lines (at v < 0 the receding line; where the discretisation solves
        a drop's lines apart, that line alone): ("start", v) before each speed, then ("outcome",
        GroupOutcome). A speed solved before resumes from its last state; a warm point on the graded
        mesh whose plain estimate misses takes the mesh's order test, as a sweep's point does; one
        that still misses or fails, and a speed met for the first time, is solved as a sweep's chain
        solves it (continuing from the group's previous speed on the same domain, else from the
        static state), refining to the tolerance. ``cache``: the SolverCache of the process."""
        from .sweep import discretisation_of, to_tolerance

        scene = self.scene
        disc = discretisation_of(scene)
        lines = ("front",) if disc.lines_apart else LINES   # the front line is all a fit reads
        solvers = _GroupSolvers(cache, self.static)
        out = GroupOutcome()
        solver = domain = failure = None
        before = 0.0
        for v, last in zip(self.speeds, self.memo or (None,) * len(self.speeds)):
            yield ("start", v)
            turned = (v < 0.0) != (before < 0.0)   # the next sign's branch: its chain starts at rest
            before = v
            point = None
            if last is not None:
                domain, snap = last
                solver, failure = solvers.get(scene, domain)
                if failure is None:
                    solver.resume(snap)
                    point = disc.point(solver, v, None, lines)   # as a sweep's (the graded mesh's order test where needed)
                    if point.success and disc.excess(point, solver)[0] <= 1.0:
                        out.warm += 1
                    else:
                        point = None
            if point is None:   # first time at v, or the warm point missed: as a sweep's chain would
                start = disc.domain(v)
                if solver is None or start != domain or turned:
                    domain = start
                    solver, failure = solvers.get(scene, domain)
                    if failure is None:
                        solver.restart()
                point, domain, solver = to_tolerance(scene, v, domain, solver, failure, solvers, lines)
                out.cold += 1
            if not point.success:
                out.failure = f"the nonlinear solver has no result at v = {v:g} v*: {point.message}"
                break
            out.memo[v] = (domain, solver.snapshot())
            out.lines[v] = (point.front.theta, point.front.theta_s, point.front.rotation)
        out.static = solvers.prepared
        yield ("outcome", out)


class _GroupSolvers:
    """The process's SolverCache as one group sees it: static solves started from the last
    evaluation's, and each solver restarted when the group first takes it (its continuation states and
    preconditioners then come from this group only)."""

    def __init__(self, cache, static: dict):
        self._cache, self._static = cache, static
        self._taken: set = set()
        self.prepared: dict = {}   # domain -> the static states of this evaluation

    def get(self, scene: Scene, domain):
        """The solver of (scene, domain) and its static outcome (None: solved)."""
        solver, failure = self._cache.get(scene, domain, self._static.get(domain))
        if failure is None and domain not in self._taken:
            solver.restart()
            self.prepared[domain] = [st.state for st in solver.static]
        self._taken.add(domain)
        return solver, failure


class WarmSpeeds:
    """θ, θ_S and the rotation of the front line at given speeds by the nonlinear solver, each
    evaluation reusing what the previous ones learnt at the same speed: its grid, chosen once to meet
    solver.tolerance (so that the model is one smooth function of the parameters and finite
    differences never straddle a change of grid), and its converged state, the next evaluation's
    Newton start (a few iterations instead of a continuation from the static state). The speeds run as
    :class:`SpeedGroup` tasks on ``executor`` (executors.SerialExecutor: here; ProcessExecutor: a pool)."""

    def __init__(self, executor):
        self.executor = executor
        self.memo: dict[float, tuple] = {}   # speed -> (its domain, the solver's states there)
        self.static: dict = {}                # domain -> its static states
        self.warm = 0                         # points solved from a previous evaluation's state
        self.cold = 0                         # points solved from the static state

    def lines(self, scenes: list[Scene], speeds: list, keep: bool = True) -> list:
        """θ, θ_S and the rotation of the front line (rad; a dict of arrays) of each scene at its
        speeds (v*), or the NoResult where the solver has none, all scenes at once: one alone in two
        groups, several in one group each (a Jacobian's finite differences: one worker each).
        ``keep``: the next evaluation starts from these states (a fit's step); else from the
        states before (finite differences, every one from the same point)."""
        from .executors import outcomes

        count = 2 if len(scenes) == 1 else 1
        tasks, owner = [], []
        for i, (scene, vhat) in enumerate(zip(scenes, speeds)):
            for g in speed_groups(scene, vhat, count):
                tasks.append(SpeedGroup(scene, g, tuple(self.memo.get(v) for v in g), self.static))
                owner.append(i)
        found = outcomes(self.executor, tasks)
        got: list[dict] = [{} for _ in scenes]
        failed: list[str | None] = [None] * len(scenes)
        memo, static = {}, {}
        for i, (out, why) in zip(owner, found):
            if why is not None:
                failed[i] = failed[i] or f"the solver's worker failed: {why}"
                continue
            if out.failure is not None:
                failed[i] = failed[i] or out.failure
            got[i].update(out.lines)
            memo.update(out.memo)
            for domain, states in out.static.items():
                static.setdefault(domain, states)   # every group on a domain prepares the same states
            self.warm += out.warm
            self.cold += out.cold
        if keep:
            self.memo.update(memo)
            self.static.update(static)
        results = []
        for i, vhat in enumerate(speeds):
            if failed[i] is not None:
                results.append(NoResult(failed[i]))
                continue
            values = np.array([got[i][float(w)] for w in vhat]).reshape(-1, 3)
            results.append({"theta": values[:, 0].copy(), "theta_s": values[:, 1].copy(),
                            "rotation": values[:, 2].copy()})
        return results

    def close(self) -> None:
        """Let the executor's workers exit."""
        self.executor.close()
