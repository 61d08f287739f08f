"""Tasks, the units of work of a sweep, and the cut of a scene's speeds into them: continuation
chains of about equal cost, fixed by the speeds alone so that every scheduler writes the same bits."""

from __future__ import annotations

import functools
import hashlib
import math
from collections import Counter
from dataclasses import dataclass, field, replace

from ..results import LINES, line_speed
from ..scene import Scene
from .problems import _coarse_first, _graded, _ladder_of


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
    from ..nonlinear import continuation_branches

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
    from ..nonlinear import continuation_branches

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
