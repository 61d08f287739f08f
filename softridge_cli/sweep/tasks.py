"""Tasks, the units of work of a sweep, and the cut of a scene's speeds into them: continuation
chains of about equal cost, fixed by the speeds alone so that every scheduler writes the same bits."""

from __future__ import annotations

import functools
import hashlib
import math
from collections import Counter
from dataclasses import dataclass, field, replace

from ..nonlinear.discretisation import ChainWork
from ..results import LINES, line_speed
from ..scene import Scene
from .problems import discretisation_of


LINEAR_CHUNK = 64  # linear speeds per task: each is ~1 ms, so a task amortises the dispatch


@dataclass(frozen=True, eq=False)
class Task:
    """One unit of work: a continuation chain of speeds (``kind = "points"``), one profile
    (``kind = "profile"``), or the static solves of some levels of a domain (``kind = "static"``) that
    the chains on it share. Its numbers depend only on the task, never on where or when it runs, so
    tasks can go to any worker in any order and a sweep can be resumed by task."""

    scene: Scene
    scene_index: int
    kind: str                      # "points", "profile" or "static"
    speeds: tuple[float, ...]      # in the order solved (continuation order for nonlinear chains)
    domain: object = None          # the nonlinear discretisation's domain (None: linear theory)
    levels: tuple[int, ...] = ()   # a static task's levels of the domain
    # the static outcomes of every level of the domain, solved by its static tasks (not part of the
    # task's identity: the same bits as solving them here); None: solved where the task runs
    statics: object = field(default=None, repr=False)
    # where the discretisation solves a drop's lines apart, the line of each speed ("front" or "rear",
    # each a half solved on its own, in order: the front line at v and the rear line at −v are one
    # front-line solve); (): both lines of each
    lines: tuple[str, ...] = ()
    profiles: tuple[float, ...] = ()   # the chain's speeds whose solves also give their profile (or its half)

    @property
    def views(self) -> tuple[tuple[float, str], ...]:
        """(speed, line) of each point or half the task solves, in order ("": both lines)."""
        return tuple(zip(self.speeds, self.lines or ("",) * len(self.speeds)))

    @property
    def line_speeds(self) -> tuple[float, ...]:
        """The front-line solves of a chain of halves, in order, each once: v for a front half, −v for
        a rear one."""
        return tuple(dict.fromkeys(line_speed(v, line) for v, line in self.views))

    @functools.cached_property
    def key(self) -> str:
        """A name that identifies the task's work across runs: scene, kind, domain, speeds (levels)."""
        dom = "" if self.domain is None else f"{self.domain!r}"
        text = f"{self.scene.fingerprint()}|{self.kind}|{dom}|{[float.hex(v) for v in self.speeds]}"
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
        if self.domain is None:
            return 1e-3 * len(self.speeds)
        disc = discretisation_of(self.scene)
        if self.kind == "static":   # grid points, as a chain's speed costs
            sizes = disc.static_sizes(self.domain)
            return float(sum(sizes[k] for k in self.levels))
        if self.lines:   # a front-line solve is half a point's work, whichever halves it gives
            return disc.work(self.domain).cost(self.line_speeds) * 0.5
        return disc.work(self.domain).cost(self.speeds)

    def events(self, cache=None):
        """Run the task, yielding its events as they happen (:func:`~softridge_cli.sweep.solving.run_task`);
        ``cache``: the solvers kept between the tasks a process runs."""
        from .solving import run_task

        return run_task(self, cache)

    def remainder(self, done) -> "Task | None":
        """The task of this chain's (speed, line) views not in ``done`` (a record always holds at least
        one), solved afresh from the static state: what is left when a worker died, hung or raised
        during it. None when nothing is left; a profile or static task has no remainder."""
        rest = [view for view in self.views if view not in done]
        if self.kind != "points" or not rest:
            return None
        return replace(self, speeds=tuple(v for v, _ in rest), lines=tuple(ln for _, ln in rest) if self.lines else ())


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


LINE_CHAIN = 2   # a chain of halves has this many times solver.chain halves: each line solve is half a point's work

STATIC_PARTS = 2   # static tasks per shared domain: its levels in parts of about equal size


def static_parts(scene: Scene, index: int, domain) -> list[Task]:
    """The static solves of a shared domain's levels as STATIC_PARTS tasks of about equal size
    (largest level first, :meth:`Discretisation.static_sizes`), so that workers share them instead of
    each solving every level."""
    sizes = discretisation_of(scene).static_sizes(domain)
    parts: list[list[int]] = [[] for _ in range(min(STATIC_PARTS, len(sizes)))]
    load = [0] * len(parts)
    for k in sorted(range(len(sizes)), key=lambda k: -sizes[k]):
        j = load.index(min(load))
        parts[j].append(k)
        load[j] += sizes[k]
    return [Task(scene, index, "static", (), domain, tuple(sorted(p))) for p in parts if p]


def plan_scene(scene: Scene, index: int = 0) -> list[Task]:
    """The tasks of one scene. Nonlinear: speeds on the same domain of the scene's discretisation
    (:func:`~softridge_cli.sweep.problems.discretisation_of`) share it; along each sign of v they form
    continuation chains of ``scene.chain`` neighbouring speeds on average (:func:`chain_cut`), each
    started from the static solution, a profile at a swept speed drawn from its chain's solve; a
    domain whose static solves are shared (the periodic ladder) and that several tasks use has them
    as tasks of their own (:func:`static_parts`). Where the discretisation solves a drop's lines
    apart (the graded mesh) the two lines' solves are independent front-line solves, a speed and its
    opposite sharing theirs: chains of them, each giving the halves it serves (:func:`_line_chains`),
    twice as long (LINE_CHAIN), and a profile at a swept speed from its halves' chains. Linear:
    chunks of independent speeds. One task per other profile."""
    tasks = []
    if scene.method != "nonlinear":
        v = [float(x) for x in scene.velocities]
        for i in range(0, len(v), LINEAR_CHUNK):
            tasks.append(Task(scene, index, "points", tuple(v[i:i + LINEAR_CHUNK])))
        tasks += [Task(scene, index, "profile", (float(p),)) for p in scene.profile_velocities]
        return tasks
    from ..nonlinear import continuation_branches

    disc = discretisation_of(scene)
    profiles = [float(p) for p in scene.profile_velocities]
    groups: dict = {}
    for v in scene.velocities:
        groups.setdefault(disc.domain(float(v)), []).append(float(v))
    for domain in sorted(groups, key=disc.order):
        work = disc.work(domain)
        swept = set(profiles) & set(groups[domain])   # profiles at speeds of the sweep: from those speeds' solves
        if disc.lines_apart:
            tasks += _line_chains(scene, index, groups[domain], domain, work, swept)
            continue
        for branch in continuation_branches(groups[domain]):
            tasks += [Task(scene, index, "points", tuple(speeds), domain, profiles=tuple(sorted(swept & set(speeds))))
                      for speeds in chain_cut(branch, scene.chain, work)]
    in_chains = {p for t in tasks for p in t.profiles}
    tasks += [Task(scene, index, "profile", (p,), disc.domain(p)) for p in profiles if p not in in_chains]
    users = Counter(t.domain for t in tasks)
    shared = [dom for dom, count in users.items() if count > 1 and disc.shared_statics]
    return [t for dom in shared for t in static_parts(scene, index, dom)] + tasks


def _line_chains(scene: Scene, index: int, speeds: list[float], domain, work: ChainWork,
                 profiles=()) -> list[Task]:
    """The chains of a discretisation that solves a drop's lines apart: each line of the drop is a
    front-line solve (the rear line at v is the front line at −v, mirrored), so the halves a sweep
    needs are front-line solves at v (front) and −v (rear); a speed and its opposite share theirs.
    Along each sign of the solves' speeds they form chains of about LINE_CHAIN × solver.chain halves
    (:func:`chain_cut` on the solves' costs), each half in order after the solve it reads. Without
    opposite speeds these are the lines' own chains, a front and a rear task of the same speeds. A
    half at a speed of ``profiles`` also gives its line's half of that profile, from the same solve."""
    from ..nonlinear import continuation_branches

    halves: dict[float, list[tuple[float, str]]] = {}
    for line in scene.lines:   # (both, or the front line alone)
        for v in speeds:
            halves.setdefault(line_speed(v, line), []).append((v, line))
    out = []
    for branch in continuation_branches(list(halves)):
        moving = sum(len(halves[s]) for s in branch if s != 0.0)
        count = math.ceil(moving / (LINE_CHAIN * scene.chain))
        for chain in chain_cut(branch, LINE_CHAIN * scene.chain, work, even=False, count=count):
            views = [view for s in chain for view in halves[s]]
            speeds_ = tuple(v for v, _ in views)
            out.append(Task(scene, index, "points", speeds_, domain, lines=tuple(line for _, line in views),
                            profiles=tuple(sorted({v for v in speeds_ if v in profiles}))))
    return out


def plan(scenes: list[Scene]) -> list[Task]:
    """The tasks of every scene of a sweep."""
    return [t for i, s in enumerate(scenes) for t in plan_scene(s, i)]
