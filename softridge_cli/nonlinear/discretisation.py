"""The nonlinear solver's discretisations behind one interface, as ``substrate`` puts the half-space
and the layer behind one: the periodic grid's ladders of line pairs (:class:`PeriodicLinePairs`) and
the isolated line on a graded real-space mesh (:class:`GradedIsolatedLine`).

A discretisation is the specification of how a scene's nonlinear problem is solved, separate from
the solvers that consume it: it gives the domain of each speed (a frozen, hashable object that
identifies a task), builds the solver of a domain, solves a point there, says how far a point misses
the tolerance, proposes the next finer domain or says why there is none (:class:`Refinement`), and
estimates the work of a chain (:class:`ChainWork`). One solve's outcome is a :class:`SolveResult`
whichever discretisation made it. Which discretisation a scene takes is decided once, by
``sweep.problems.discretisation_of``; callers use the interface and never ask which one they hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..results import LINES, PointResult, Profile, Status
from ..surfaces import SurfaceEnergy


@dataclass
class SolveResult:
    """One solve of both lines of a drop (or of some of them) at one speed, in the spirit of
    :class:`~softridge_cli.results.PointResult`: ``lines`` maps each line solved to its estimates
    (quantity → :class:`~softridge_cli.nonlinear.estimates.LineEstimate`, the value with its error),
    ``solves`` holds the discretisation's own solves they came from (the ladder's level solves, or
    the graded mesh's per line); a failure has neither, and ``line`` names the line that failed
    where the discretisation knows it."""

    velocity: float
    status: Status = Status.CONVERGED
    message: str = "converged"
    lines: dict = field(default_factory=dict)
    solves: object = None
    line: str = ""

    @property
    def success(self) -> bool:
        """True when the solve converged and its estimates are results."""
        return self.status == Status.CONVERGED


@dataclass(frozen=True)
class ChainWork:
    """The rough relative cost of continuation chains on one domain: a continued speed costs
    ``speed(v)``, the start from the static state ``start`` more, in units of ``unit``. Graded mesh
    (``graded``): ~1 + 0.2 log₁₀(|v|/v*) (clipped to [0.3, 2]), the start (n/1500)² for n unknowns
    (fresh factorisations of each level and sign against a speed's few GMRES iterations: measured 1.5
    at n = 1811 on the working scene, 0.25 … 0.32 at n = 906, the subnormals flushed), a unit ~n².
    With the number of chains fixed, the start moves no cut (each chain pays it once); it orders the
    tasks. Periodic ladder: ~1 + 0.1 log₁₀(1 + |v|/v*), the start 0.25, a unit ~grid points
    (measured on the working scene, 1e-2 … 1e2 v*)."""

    graded: bool   # the graded mesh's cost law (else the periodic ladder's)
    start: float
    unit: float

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


class Refinement(Protocol):
    """One point's refinement towards the tolerance, driven by the sweep's loop
    (``sweep.solving.to_tolerance``): it keeps how far the point misses and why refining stopped."""

    @property
    def misses(self) -> bool:
        """Whether the point taken last misses the tolerance (a finer domain is wanted)."""

    def propose(self, point: PointResult, domain, solver):
        """The next finer domain for ``point`` (solved on ``domain`` by ``solver``), or None, having
        noted why there is none."""

    def no_static(self, failure) -> None:
        """The proposed domain has no static state (``failure``): refining stops."""

    def finer_failed(self, point: PointResult) -> None:
        """The solve on the proposed domain failed (``point``): refining stops."""

    def take(self, point: PointResult, domain, solver) -> bool:
        """Take the finer domain's converged ``point``; whether refining may go on."""

    def close(self, point: PointResult, domain, v: float) -> None:
        """Finish the point kept (solved on ``domain``): its diagnostics of the domain, and its
        not_converged status and message where it still misses the tolerance."""


class Discretisation(Protocol):
    """What the sweep, the fit, the convergence study and ``softridge info`` need of a nonlinear
    discretisation. Its capabilities are attributes, so that callers never ask which one it is:

    - ``code``: the ``discretisation`` diagnostic of its points (docs/file-format.md);
    - ``lines_apart``: each line of a drop is a front-line solve of its own (a task may solve one);
    - ``shared_statics``: a domain's static solves are tasks of their own, shared by its chains;
    - ``transforms``: its solvers use FFTs (a worker then loads the FFT library first);
    - ``critical_speeds``: None where its points find the lines' critical speeds, else why not."""

    code: float
    lines_apart: bool
    shared_statics: bool
    transforms: bool
    critical_speeds: str | None

    def domain(self, v: float):
        """The domain a speed v is solved on (frozen and hashable; its repr enters a task's key)."""

    def order(self, domain) -> float:
        """A sort key of domains, coarsest first."""

    def solver(self, domain):
        """A new solver of ``domain``, its static state not solved (``prepare()`` or ``adopt()``)."""

    def work(self, domain) -> ChainWork:
        """The cost model of chains on ``domain``."""

    def static_sizes(self, domain) -> list[int]:
        """The sizes of the domain's levels whose static solves its chains share ([]: none shared)."""

    def static_levels(self, solver, levels) -> list:
        """The static outcomes [(level, outcome), …] of ``levels`` of a shared domain's solver."""

    def solve(self, solver, v: float) -> SolveResult:
        """Both lines at v from the solver's current states: one plain solve, no retries."""

    def point(self, solver, v: float, failure=None, lines: tuple[str, ...] = LINES) -> PointResult:
        """The PointResult of ``lines`` at v on the solver's domain (``failure``: its static failure)."""

    def excess(self, point: PointResult, solver) -> tuple[float, str | None]:
        """How far a converged point's estimates exceed the tolerance (≤ 1: met), and why they cannot
        be judged at all (then inf), or None."""

    def refinement(self, point: PointResult, solver) -> Refinement:
        """The refinement of a converged ``point`` solved by ``solver``."""

    def restart_finer(self, fine, coarse) -> None:
        """Start the finer domain's solver ``fine`` for the speed ``coarse`` has just solved."""

    def profile(self, solver, lines: tuple[str, ...] = LINES) -> Profile:
        """The profile of the solver's last solve (of ``lines``, where lines are solved apart)."""

    def describe(self, v_max: float) -> list[str]:
        """Lines of ``softridge info`` that say how the scene's speeds up to v_max are discretised."""


# ---------------------------------------------------------------------------
# the periodic grid's ladders of line pairs
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class PeriodicLinePairs:
    """Line pairs (a drop's front and rear lines) on periodic FFT grids, a ladder of drops per speed
    extrapolated to R → ∞ and Δ → 0 (:class:`~softridge_cli.nonlinear.isolated.IsolatedLineSolver`),
    with the tolerance each point is refined to (relative, on Δθ and θ_S). ``upsilon_sv``,
    ``upsilon_sl``: the zero-strain tensions; ``substrate`` and ``thickness``: the kernel's (inf: the
    half-space's); ``layer``: whether the scene's substrate is a layer."""

    n: float
    sv: SurfaceEnergy
    sl: SurfaceEnergy
    upsilon_sv: float
    upsilon_sl: float
    tolerance: float
    fft: str = "pyfftw"
    gel: object = None
    substrate: object = None
    thickness: float = math.inf
    layer: bool = False

    code = 0.0
    lines_apart = False
    shared_statics = True
    transforms = True
    critical_speeds = "not computed on the periodic grid (the graded mesh computes it, docs/method.md)"

    def domain(self, v: float):
        """The ladder of speed v (:func:`~softridge_cli.nonlinear.isolated.auto_ladder`)."""
        from .isolated import auto_ladder

        return auto_ladder(self.n, self.upsilon_sv, self.upsilon_sl, abs(v), thickness=self.thickness)

    def order(self, ladder) -> float:
        """Ladders by decreasing spacing."""
        return -ladder.spacing

    def solver(self, ladder):
        """The ladder's IsolatedLineSolver."""
        from .isolated import IsolatedLineSolver

        return IsolatedLineSolver(self.n, self.sv, self.sl, ladder, self.fft, gel=self.gel, substrate=self.substrate)

    def work(self, ladder) -> ChainWork:
        """A continued speed ~1, the start 0.25, a unit ~grid points (:class:`ChainWork`)."""
        return ChainWork(False, 0.25, ladder.period_ratio * ladder.half_width / ladder.spacing)

    def static_sizes(self, ladder) -> list[int]:
        """The grid points of each level of the ladder."""
        return [ladder.points(*grid) for grid in ladder.grids()]

    def static_levels(self, solver, levels) -> list:
        """The levels' static outcomes (:meth:`IsolatedLineSolver.static_level`); none where the scene
        has no Young angle (the solver's ``adopt()`` then says why)."""
        if solver.no_young_angle() is not None:
            return []
        return [(k, solver.static_level(k)) for k in levels]

    def solve(self, solver, v: float) -> SolveResult:
        """Both lines at v (IsolatedLineSolver.solve: its ``solves`` the ladder's level solves)."""
        return solver.solve(v)

    def point(self, solver, v: float, failure=None, lines: tuple[str, ...] = LINES) -> PointResult:
        """The point at v (:func:`~softridge_cli.nonlinear.isolated.solve_point`; both lines), its
        asymptotic regime judged by :meth:`excess`."""
        from .isolated import solve_point

        return solve_point(solver, v, failure, regime_check=False)

    def excess(self, point: PointResult, solver) -> tuple[float, str | None]:
        """The point's error excess, or inf with the reason where it is outside its asymptotic regime
        (:func:`~softridge_cli.nonlinear.isolated.regime_problem`)."""
        from .isolated import error_excess, regime_problem

        why = regime_problem(solver, point)
        return (math.inf if why else error_excess(point, self.tolerance)), why

    def refinement(self, point: PointResult, solver) -> "LadderRefinement":
        """First one more spacing at R₀, then halvings (:class:`LadderRefinement`)."""
        return LadderRefinement(self, *self.excess(point, solver))

    def restart_finer(self, fine, coarse) -> None:
        """From the finer ladder's static state."""
        fine.restart()

    def profile(self, solver, lines: tuple[str, ...] = LINES) -> Profile:
        """From the last solve's drops (both lines)."""
        return solver.profile()

    def describe(self, v_max: float) -> list[str]:
        """The kernel (on a layer) and the ladder of v_max."""
        lad = self.domain(v_max)
        out = []
        if self.layer:
            h = self.thickness
            out.append("  kernel      " + (f"the layer's 2x2 Green's tensor, h0 = {h:.4g} gamma/G" if math.isfinite(h)
                                         else "the half-space's: the layer changes the linear delta_theta by less "
                                              "than a tenth of the tolerance at every speed"))
        sizes = [lad.points(*grid) for grid in lad.grids()[:lad.levels]]
        out.append(f"  ladder      line pairs R = {lad.half_width:.4g} x 2^k (k < {lad.levels}) gamma/G, spacing "
                   f"{lad.spacing:.4g} gamma/G, grids {sizes} + refinements at R0 and one at 2R0")
        return out


class LadderRefinement:
    """A point's refinement on the periodic ladder: first one more spacing at R₀ (Δ/8, and the
    three-term resolution fit, where n has one), then half the spacing each time; it stops when a
    halving shrinks the estimates by less than half the order 1 − n expects (the tail model, not the
    grid, then limits), or when, at the rate measured, meeting the tolerance would exceed
    MAX_REFINED_POINTS. A point outside its asymptotic regime keeps refining while it deepens."""

    def __init__(self, owner: PeriodicLinePairs, excess: float, issue: str | None):
        self.owner, self.excess, self.issue = owner, excess, issue
        self.why = ""          # why refining stopped short of the tolerance
        self.deepen = False    # whether the domain proposed last deepens (rather than halves) the ladder

    @property
    def misses(self) -> bool:
        """Whether the point misses the tolerance (or cannot be judged)."""
        return self.excess > 1.0

    def propose(self, point, ladder, solver):
        """The deeper ladder where it has no third spacing yet, else the finer one; None at the finest
        allowed."""
        from .isolated import MAX_REFINED_POINTS, deeper, finer

        nxt = deeper(ladder, self.owner.n)
        self.deepen = nxt is not None
        if not self.deepen:
            nxt = finer(ladder)
        if nxt is None:
            self.why = f"the finest grid allowed ({MAX_REFINED_POINTS} points on the largest drop)"
        return nxt

    def no_static(self, failure) -> None:
        """Say that the finer ladder has no static state."""
        self.why = f"a finer grid has no static solution ({failure.message})"

    def finer_failed(self, point) -> None:
        """Say that the solve on the finer ladder failed."""
        self.why = f"the solve on a finer grid failed ({point.message})"

    def take(self, point, ladder, solver) -> bool:
        """Take the finer ladder's point; stop where the rate per halving says refining cannot meet
        the tolerance (measured from the deepened ladder on)."""
        from .isolated import MAX_REFINED_POINTS, finer

        fine_excess, self.issue = self.owner.excess(point, solver)
        if self.issue:   # refining further cannot be judged by a rate
            self.excess = fine_excess
            return self.deepen
        shrink = self.excess / fine_excess if fine_excess > 0.0 else math.inf
        self.excess = fine_excess
        if self.excess <= 1.0 or self.deepen:
            return True
        expected = 2.0 ** (1.0 - self.owner.n)   # the tip's truncation order 1 − n, per halving of Δ
        if shrink < math.sqrt(expected):
            self.why = (f"refining the grid shrank the estimate only {shrink:.3g}x, against {expected:.3g}x expected "
                        "at order 1 - n (the tail model limits it)")
            return False
        halvings = math.ceil(math.log(self.excess) / math.log(shrink))
        if finer(ladder, halvings) is None:
            self.why = (f"at {shrink:.3g}x per halving of the spacing it would take {halvings} more halvings, beyond "
                        f"the finest grid allowed ({MAX_REFINED_POINTS} points on the largest drop)")
            return False
        return True

    def close(self, point, ladder, v: float) -> None:
        """The ladder's resolution among the diagnostics; not_converged where the point is outside its
        regime or misses the tolerance, saying why refining stopped."""
        point.diagnostics.update({"spacing": ladder.spacing, "half_width": ladder.half_width,
                                  "grid_points": float(ladder.largest_points), "refined_spacings": float(ladder.refine)})
        tolerance = self.owner.tolerance
        if self.issue:
            point.failed(Status.NOT_CONVERGED, f"{self.issue}, at spacing {ladder.spacing:.3g} gamma/G after "
                         f"refining (v = {v:g} v*)")
        elif self.excess > 1.0:
            worst = max((point.front, point.rear), key=lambda ln: ln.delta_theta_error)
            point.failed(Status.NOT_CONVERGED,
                         f"error estimate {worst.delta_theta_error:.2g} rad on delta_theta, {self.excess:.3g} times "
                         f"solver.tolerance = {tolerance:g} (relative), at spacing {ladder.spacing:.3g} "
                         f"gamma/G: {self.why}; raise solver.tolerance to accept it (v = {v:g} v*)")


# ---------------------------------------------------------------------------
# the isolated line on a graded mesh
# ---------------------------------------------------------------------------

GRADED_MAX_PER_DECADE = 16     # panels per decade on the finest graded mesh a point may refine to
GRADED_MAX_TIP_DIGITS = 12.0   # the deepest first panel a point may move to (n = 0.95: x_min = 1e-240)
GRADED_MAX_BYTES = 4 * 2**30   # the most memory a refined mesh's solver may take (a worker keeps two solvers)
GRADED_START_UNKNOWNS = 1500.0   # unknowns at which a chain's start on the graded mesh costs one more speed


@dataclass(frozen=True)
class GradedIsolatedLine:
    """Each line of a drop as an isolated line on one graded real-space mesh per scene, reaching past
    the largest speed ``v_max``'s wake (:class:`~softridge_cli.nonlinear.graded.GradedSolver`), with
    the tolerance each point is refined to. ``upsilon_sv``, ``upsilon_sl``: the zero-strain tensions;
    ``thickness``: the kernel's (inf: the half-space's); ``layer``: whether the scene's substrate is a
    layer; ``strained``: whether a surface has a Shuttleworth effect; ``passive_strain``: constant
    tensions' passive strain solved; ``profile_x``: the points its profiles are drawn at; ``gel``: a
    tabulated gel (rheology.TabulatedGel; None: the power law of exponent n)."""

    n: float
    sv: SurfaceEnergy
    sl: SurfaceEnergy
    upsilon_sv: float
    upsilon_sl: float
    tolerance: float
    v_max: float = 0.0
    thickness: float = math.inf
    layer: bool = False
    strained: bool = False
    passive_strain: bool = True
    profile_x: tuple = ()
    gel: object = None

    code = 1.0
    lines_apart = True
    shared_statics = False
    transforms = False
    critical_speeds = None

    def domain(self, v: float = 0.0):
        """The scene's one mesh, whatever the speed."""
        from .graded import GradedMesh

        return GradedMesh(v_max=self.v_max, thickness=self.thickness)

    def order(self, mesh) -> float:
        """A scene's graded mesh is its only one."""
        return 0.0

    def solver(self, mesh):
        """The mesh's GradedSolver."""
        from .graded import GradedSolver

        return GradedSolver(self.n, self.upsilon_sv, self.upsilon_sl, mesh, (self.sv, self.sl),
                            passive_strain=self.passive_strain, gel=self.gel)

    def work(self, mesh) -> ChainWork:
        """A continued speed ~1 + 0.2 log₁₀|v|, the start (n/1500)², a unit ~n² (:class:`ChainWork`)."""
        n = mesh.unknowns(self.n, 1.0, self.strained)
        return ChainWork(True, (n / GRADED_START_UNKNOWNS) ** 2, n**2 * 1e-3)

    def static_sizes(self, mesh) -> list[int]:
        """None shared: each solver solves its own static states."""
        return []

    def static_levels(self, solver, levels) -> list:
        """None shared (:meth:`static_sizes`)."""
        return []

    def solve(self, solver, v: float) -> SolveResult:
        """Both lines at v, without the order test (GradedSolver.solve: its ``solves`` the mesh's per line)."""
        return solver.solve(v)

    def point(self, solver, v: float, failure=None, lines: tuple[str, ...] = LINES) -> PointResult:
        """The point of ``lines`` at v (:func:`~softridge_cli.nonlinear.graded.graded_point`), solved
        plainly or, where that estimate misses the tolerance, again with the mesh's order test
        (``tested``: the levels' solves reused, one more mesh solved) if that converges; the wall time
        of both. The order test's static solve is the solver's, once, not the point's."""
        from .graded import graded_point
        from .isolated import error_excess

        point = graded_point(solver, v, failure, lines=lines)
        if not (point.success and error_excess(point, self.tolerance) > 1.0 and solver.prepare_middle()):
            return point
        sharp = graded_point(solver, v, tested=True, lines=lines)
        kept = sharp if sharp.success else point
        kept.wall_time = point.wall_time + sharp.wall_time
        return kept

    def excess(self, point: PointResult, solver) -> tuple[float, str | None]:
        """The point's error excess (every converged point can be judged)."""
        from .isolated import error_excess

        return error_excess(point, self.tolerance), None

    def refinement(self, point: PointResult, solver) -> "MeshRefinement":
        """Deeper first panels or twice the panels per decade (:class:`MeshRefinement`)."""
        return MeshRefinement(self, self.excess(point, solver)[0])

    def restart_finer(self, fine, coarse) -> None:
        """From the finer mesh's static state, with the level the two meshes share solved at the speed
        already (:meth:`GradedSolver.seed`)."""
        fine.restart()
        fine.seed(coarse)

    def profile(self, solver, lines: tuple[str, ...] = LINES) -> Profile:
        """At the linear theory's points, of ``lines`` (one line gives its half)."""
        return solver.profile(np.asarray(self.profile_x), lines)

    def describe(self, v_max: float) -> list[str]:
        """The mesh's reach, panels and unknowns, and the kernel on a layer."""
        from .graded import GradedMesh

        mesh = GradedMesh(v_max=v_max, thickness=self.thickness)
        upsilon = max(self.upsilon_sv, self.upsilon_sl)
        return [f"  mesh        graded, isolated lines: {mesh.x_min(self.n):.0e} ... {mesh.x_max(upsilon):.0e} gamma/G "
                f"from the line, {mesh.per_decade} and {mesh.finest_per_decade} panels per decade, "
                f"{mesh.unknowns(self.n, upsilon, self.strained)} unknowns"
                + (f"; the layer's kernels, h0 = {mesh.thickness:.4g} gamma/G" if mesh.layer else
                   "" if not self.layer else "; the half-space's kernel: the layer changes the linear "
                   "delta_theta by less than a tenth of the tolerance at every speed")]


class MeshRefinement:
    """A point's refinement on the graded mesh: on each mesh first its two levels, then the order test
    on a third (:meth:`GradedIsolatedLine.point`), then the next mesh: a deeper first panel where what
    it could miss is most of the estimate (up to GRADED_MAX_TIP_DIGITS), else twice the panels per
    decade (at most GRADED_MAX_PER_DECADE on the finest level, and none whose solver would take more
    than GRADED_MAX_BYTES: :meth:`GradedMesh.solver_bytes`)."""

    def __init__(self, owner: GradedIsolatedLine, excess: float):
        self.owner, self.excess = owner, excess
        self.memory = ""   # why the next mesh was not built, where its memory stopped it

    @property
    def misses(self) -> bool:
        """Whether the point misses the tolerance."""
        return self.excess > 1.0

    def propose(self, point, mesh, solver):
        """The deeper or the finer mesh; None beyond the caps."""
        largest = max(ln.delta_theta_error for ln in point.line_results)
        deeper = mesh.deeper()   # where what the first panels could miss is most of the estimate
        tip_bound = (2.0 * point.diagnostics.get("tip_share", 0.0) > largest
                     and deeper.tip_digits <= GRADED_MAX_TIP_DIGITS)
        nxt = deeper if tip_bound else mesh.finer()
        if nxt.finest_per_decade > GRADED_MAX_PER_DECADE:
            return None
        owner = self.owner
        need = nxt.solver_bytes(owner.n, max(owner.upsilon_sv, owner.upsilon_sl), solver.surfaces is not None)
        if need > GRADED_MAX_BYTES:
            self.memory = (f"the next one would take {need / 2**30:.1f} GiB, beyond the "
                           f"{GRADED_MAX_BYTES / 2**30:g} GiB a solver may")
            return None
        return nxt

    def no_static(self, failure) -> None:
        """Refining stops (the message names the mesh reached)."""

    def finer_failed(self, point) -> None:
        """Refining stops (the message names the mesh reached)."""

    def take(self, point, mesh, solver) -> bool:
        """Take the finer mesh's point."""
        self.excess = self.owner.excess(point, solver)[0]
        return True

    def close(self, point, mesh, v: float) -> None:
        """Not_converged where the point still misses the tolerance, naming the mesh and its limit."""
        if self.excess <= 1.0:
            return
        tolerance = self.owner.tolerance
        limit = (f"on the graded mesh with {mesh.finest_per_decade} panels per decade: {self.memory}" if self.memory else
                 f"on the graded mesh with {mesh.finest_per_decade} panels per decade (the finest allowed: "
                 f"{GRADED_MAX_PER_DECADE})")
        worst = max(point.line_results, key=lambda ln: ln.delta_theta_error)
        point.failed(Status.NOT_CONVERGED,
                     f"error estimate {worst.delta_theta_error:.2g} rad on delta_theta, {self.excess:.3g} times "
                     f"solver.tolerance = {tolerance:g} (relative), {limit}; raise solver.tolerance "
                     f"to accept it (v = {v:g} v*)")


__all__ = ["GRADED_MAX_BYTES", "GRADED_MAX_PER_DECADE", "GRADED_MAX_TIP_DIGITS", "GRADED_START_UNKNOWNS", "ChainWork",
           "Discretisation", "GradedIsolatedLine", "LadderRefinement", "MeshRefinement", "PeriodicLinePairs", "Refinement", "SolveResult"]
