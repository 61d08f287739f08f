"""Both lines of a drop on the levels of a graded mesh: static states, continuation, estimates."""

from __future__ import annotations

import math

import numpy as np

from ...results import LINES, Status, line_speed
from ...surfaces import neumann_triangle_closes, no_young_angle
from ..discretisation import SolveResult
from ..estimates import LineEstimate
from .line import GradedLine, GradedSolve
from .mesh import GradedMesh
from .onesided import OneSidedStrainLine, one_sided
from .orders import order_bound
from .strain import GradedStrainLine


def _line_values(sol: GradedSolve, line: str) -> dict:
    """Line outputs of a front-line solve; ``line = "rear"`` reads it as the mirror image of the rear
    line (x → −x, v → −v: φ∓ → −φ±, ε∓ → ε±, the same θ, θ_S and rotation)."""
    pm, pp = (sol.phi_minus, sol.phi_plus) if line == "front" else (-sol.phi_plus, -sol.phi_minus)
    em, ep = (sol.eps_minus, sol.eps_plus) if line == "front" else (sol.eps_plus, sol.eps_minus)
    rotation = -0.5 * (pm + pp) if line == "front" else 0.5 * (pm + pp)
    out = dict(theta=sol.theta, phi_minus=pm, phi_plus=pp, theta_s=math.pi - (pm - pp), rotation=rotation)
    # (a one-sided line's passive side has none: its strain is singular there, docs/model.md decision 19)
    out.update({name: e for name, e in (("eps_minus", em), ("eps_plus", ep)) if math.isfinite(e)})
    return out


PASSIVE_N_MAX = 0.9   # the passive strain's bordered system is nonsingular on every mesh scanned up to here; at
#                      n = 0.95 one of the coarser level's is singular (docs/method.md)


class GradedSolver:
    """Isolated front and rear lines on ``mesh.levels`` graded meshes (panels per decade doubled each
    level), with constant tensions Υ_SV, Υ_SL or, given ``surfaces = (sv, sl)`` with a Shuttleworth
    effect, strain-dependent ones (:class:`GradedStrainLine`). The finest level is the result; the error
    estimate is its change from the next coarser level (an over-estimate once the order is reached: the
    error falls by 2⁵–2⁸ per doubling, docs/method.md) plus what the mesh ends could miss, the tip
    panels' share of ∫φ′ (and ∫ε′) and the slope (strain) left at x_max. ``solve(v, tested=True)``
    also solves a third mesh between the two finest and, where the three meshes show the order, bounds
    the error by the order's tail instead (:func:`order_bound`). Rear lines are solved as mirrored
    front lines at −v."""

    def __init__(self, n: float, upsilon_sv: float, upsilon_sl: float, mesh: GradedMesh, surfaces=None,
                 passive_strain: bool = True, gel=None):
        self.n, self.mesh = n, mesh
        # a tabulated gel (rheology.TabulatedGel): its kernel's correction to the power law's (table.py; on a
        # layer with the layer's share, table_layer.py)
        self.table = None
        if gel is not None:
            from .table import table_kernel

            if surfaces is not None and any(x.has_shuttleworth for x in surfaces):
                raise ValueError("the graded mesh takes a tabulated gel with constant tensions only")
            self.table = table_kernel(gel)
            if mesh.layer:
                from .table_layer import LayerTable

                self.table = LayerTable(self.table, mesh.thickness)
            passive_strain = False   # (P needs the table's loss part, not the power law's viscous kernel)
        self.u_sv, self.u_sl = float(upsilon_sv), float(upsilon_sl)
        self.surfaces = surfaces if surfaces is not None and any(x.has_shuttleworth for x in surfaces) else None
        # constant tensions: solve their passive strain (ε, its share of P), where its closure is checked
        # (on a layer with the tangential balance's own layer kernels, GradedLine._tangential)
        self.passive_strain = passive_strain and self.surfaces is None and n <= PASSIVE_N_MAX
        # a Shuttleworth effect on one surface only: its static line (OneSidedStrainLine); moving lines refused
        self.one_sided = self.surfaces is not None and one_sided(*self.surfaces)
        if mesh.layer and self.one_sided:
            raise ValueError("the graded mesh solves a Shuttleworth effect on one surface only on a half-space")
        # a layer's tabulated kernels: their largest error relative to the kernel, carried into the estimates
        # to first order (δΔθ/Δθ ≲ δK/K)
        self._kernel_error = 0.0
        if mesh.layer:
            from .layer import layer_kernels

            self._kernel_error = layer_kernels(n).error
        # (a table's: its own, per speed on a layer, added in solve: TableKernel.error_at)
        # and the tangential kernels' (layer.py), carried into ε's and Δθ_P's estimates alike
        self._strain_kernel_error = self._kernel_error
        if mesh.layer and (self.passive_strain or self.surfaces is not None):
            from .layer import tangential_kernels

            self._strain_kernel_error = max(self._kernel_error, tangential_kernels(n).error)
            if self.surfaces is not None:   # (a strain line's balances couple both kernels: every estimate)
                self._kernel_error = self._strain_kernel_error
        self.lines = [self._line(pd) for pd in mesh.level_per_decades]
        for coarse, fine in zip(self.lines, self.lines[1:]):
            fine.coarser = coarse
        self.middle: GradedLine | None = None     # the order test's mesh, built and solved at rest when first used
        self.static: list[GradedSolve] = []
        self.middle_static: GradedSolve | None = None
        self._states: dict = {}
        self._solves: dict = {}   # (level, sign of v) → its last converged solve (reused at the same speed)
        self.at = 0.0
        self._reached: dict[float, float] = {}   # sign of a front-line solve's speed → |its last converged one|
        self.last = None   # (v, solves) of the last converged solve (profile() reads it)
        self.critical: dict = {}   # (line, sign of v) → CriticalSpeed found in this chain

    def _line(self, per_decade: int) -> GradedLine:
        """The line of one mesh level."""
        if self.surfaces is None:
            line = GradedLine(self.n, self.u_sl, self.u_sv, self.mesh, per_decade)
            line.table = self.table
            return line
        sv, sl = self.surfaces
        if self.one_sided:
            return OneSidedStrainLine(self.n, sl, sv, self.mesh, per_decade)
        return GradedStrainLine(self.n, sl, sv, self.mesh, per_decade)

    def away(self, v: float, line: str) -> bool:
        """Whether ``line`` at drop speed v is a one-sided line moving away from its passive side."""
        return self.one_sided and self.lines[-1].regime(line_speed(v, line)) == "away"

    def refused(self, v: float, line: str) -> bool:
        """Whether ``line`` at drop speed v is a one-sided line moving away from its passive side, which
        is not represented (docs/model.md, decision 19)."""
        return self.one_sided and self.lines[-1].refused(line_speed(v, line))

    @property
    def unknowns(self) -> int:
        """Unknowns of the finest level."""
        return self.lines[-1]._unscale.size

    def prepare(self, start=None) -> GradedSolve | None:
        """Static solves of every level; returns the first failure, if any. ``start``: static states of
        the same mesh at nearby parameters, the Newton starts (a fit's next evaluation)."""
        self.static, self.middle_static = [], None
        for line in self.lines:
            line.forget_factors()
        if self.surfaces is not None:   # strained tensions: the zero-strain energies' Young angle must exist
            why = no_young_angle(self.surfaces[0].g0 - self.surfaces[1].g0)
            if why is not None:
                return GradedSolve(0.0, False, Status.NO_SOLUTION, why)
        elif not neumann_triangle_closes(self.u_sv, self.u_sl, 1.0):
            return GradedSolve(0.0, False, Status.NO_SOLUTION,
                               f"no Neumann triangle: the solid tensions Upsilon_SV = {self.u_sv:.4g}, Upsilon_SL = "
                               f"{self.u_sl:.4g} gamma and gamma cannot balance at the line (docs/model.md, 'Where the model has no solution')")
        why = None if self.surfaces is not None else no_young_angle(self.u_sv - self.u_sl)   # constant: Υ = γ⁰
        if why is not None:
            return GradedSolve(0.0, False, Status.NO_SOLUTION, why)
        for k, line in enumerate(self.lines):
            if start is not None:   # the nearby parameters' static state
                starts = [start[k], None]
            else:   # the coarser level's static state carried here (two iterates instead of four)
                starts = [None] if k == 0 else [self._carry(k, self.static[k - 1]), None]
            got = line.solve_from(0.0, starts)   # flat where that fails (its passive strain: _strain_of)
            if not got.success:
                got.message = f"static state: {got.message}"
                return got
            self.static.append(got)
        self.restart()
        return None

    def prepare_middle(self) -> bool:
        """Whether the order test's mesh is there with its static state (built and solved at the first
        call, like a level's in :meth:`prepare`; False where the mesh has no middle level or its static
        solve fails)."""
        if self.middle_static is None:
            pd = self.mesh.middle_per_decade
            if pd is None or len(self.static) < len(self.lines):
                return False
            if self.middle is None:
                self.middle = self._line(pd)
            start = [self._carry("middle", self.static[-1]), None]
            got = self.middle.solve_from(0.0, start)
            if not got.success:
                return False
            self.middle_static = got
        return True

    @property
    def static_theta(self) -> tuple[float, float] | None:
        """(θ_f, θ_r) of the static solve on the finest mesh; None until prepare() succeeded."""
        if len(self.static) < len(self.lines):
            return None
        return (self.static[-1].theta, self.static[-1].theta)

    def restart(self) -> None:
        """Start the next continuation from the static solutions (and forget the critical speeds
        found on the way, so that a chain's numbers depend on the chain alone)."""
        meshes = self._meshes(self.middle_static is not None)
        self._states = {(k, s): self._rest(k).state for k in meshes for s in (1.0, -1.0)}
        self._solves = {}
        for k in self._meshes(self.middle is not None):
            self._line_of(k).forget_factors()
        self.at = 0.0
        self._reached = {}
        self.critical: dict = {}

    def seed(self, other: "GradedSolver") -> None:
        """Take ``other``'s last converged solves (a coarser mesh's, just solved at the speed this solver
        solves next) on the meshes the two share: the next finer mesh's level 0 is the old level 1, so
        its solve at that speed is the old one, not solved again. Call after :meth:`restart`; a
        chain's seeds come from its own solves, so its numbers still depend on the chain alone."""
        if other.last is None:
            return
        v, solves = other.last
        speeds = {line_speed(v, line) for line in LINES if line in solves}
        for k, line in enumerate(self.lines):
            twin = next((j for j in other._meshes(other.middle_static is not None)
                         if line.same_mesh(other._line_of(j))), None)
            if twin is None:
                continue
            for sign in (1.0, -1.0):
                sol = other._solves.get((twin, sign))
                if sol is not None and sol.velocity in speeds:
                    self._solves[(k, sign)], self._states[(k, sign)] = sol, sol.state

    def snapshot(self):
        """The continuation states and their speed (and how far each sign's front-line solves reached)."""
        return dict(self._states), self.at, dict(self._reached)

    def resume(self, snap) -> None:
        """Continue from a snapshot (of this solver, or of one at nearby parameters: a fit's next
        evaluation); its states are Newton starts, so no solve is reused."""
        self._states, self.at, self._solves = dict(snap[0]), snap[1], {}
        self._reached = dict(snap[2])

    def reached(self, v: float, tested: bool = False, lines: tuple[str, ...] = LINES) -> float:
        """The drop speed of the converged states a solve of ``lines`` at v continues from (0: rest):
        with both lines the last speed solved; with one, the last front-line solve of that line's sign
        (the rear line at v is the front-line solve at −v), read as a speed of that line. A chain that
        solves both lines' halves of mirrored speeds (the front at s, the rear at −s: one front-line
        solve) continues each from its own sign's last solve."""
        if len(lines) > 1:
            return self.at
        sign = 1.0 if v > 0.0 else -1.0
        return sign * self._reached.get(line_speed(sign, lines[0]), 0.0)

    def solved(self, v: float, line: str) -> bool:
        """Whether the last converged solve is ``line``'s at v (what :meth:`profile` then draws)."""
        return self.last is not None and self.last[0] == v and line in self.last[1]

    def _meshes(self, middle: bool) -> list:
        """The keys of the meshes: the levels 0 … L−1, and "middle" (the order test's) if asked."""
        return list(range(len(self.lines))) + (["middle"] if middle else [])

    def _line_of(self, k) -> GradedLine:
        """The line of mesh k (a level, or "middle")."""
        return self.middle if k == "middle" else self.lines[k]

    def _rest(self, k) -> GradedSolve:
        """The static solve of mesh k (a level, or "middle")."""
        return self.middle_static if k == "middle" else self.static[k]

    def _source(self, k):
        """The mesh whose solve at the same speed starts mesh k's Newton: level k − 1, the finest level
        for the middle mesh (None for level 0)."""
        if k == "middle":
            return len(self.lines) - 1
        return k - 1 if k > 0 else None

    def _carry(self, k, sol: GradedSolve) -> np.ndarray:
        """A solve on mesh k's source mesh (:meth:`_source`) carried to mesh k, a Newton start."""
        return self._line_of(k).transfer(self._line_of(self._source(k)), sol.state)

    def _with_strain(self, line: GradedLine, got: GradedSolve) -> GradedSolve:
        """A converged solve of constant tensions with its passive strain (:meth:`GradedLine.passive_strain`,
        at the line's speed: a moving solve's just after it, for its dissipation; a static one's when
        :meth:`_strain_of` asks); any other solve as it is."""
        if got.success and self.passive_strain:
            got.strain, got.far_tangential = line.passive_strain(got.state)
        return got

    def _strain_of(self, k, sol: GradedSolve) -> np.ndarray | None:
        """ε′ at mesh k's nodes of one of its solves (:meth:`GradedLine.strain_of`). A static solve's
        passive strain is solved at the first call: only the profile at rest draws it (nothing
        dissipates at rest), so a worker's one-time work leaves it out (~20 ms on the finer level)."""
        line = self._line_of(k)
        if sol.strain is None and sol.velocity == 0.0:
            line.set_velocity(0.0)   # (the elastic kernel: no copy; the next solve sets its own speed)
            self._with_strain(line, sol)
        return line.strain_of(sol)

    def _solve_level(self, k, v: float) -> GradedSolve:
        """Level k's (or the middle mesh's, k = "middle") front line at v ≠ 0, from the next coarser
        mesh's solve at v (level k − 1; the finest level for the middle mesh) where there is one, else
        (or where that start fails) from this mesh's last state of v's sign; a mesh solved at v already
        gives that solve."""
        sign = 1.0 if v > 0.0 else -1.0
        key = (k, sign)
        done = self._solves.get(key)
        if done is not None and done.velocity == v:
            return done
        start = self._states.get(key)   # None: the middle mesh, first used in this chain (from rest)
        starts = [self._rest(k).state if start is None else start]
        coarser = self._solves.get((self._source(k), sign))
        if coarser is not None and coarser.velocity == v:
            starts.insert(0, self._carry(k, coarser))
        got = self._with_strain(self._line_of(k), self._line_of(k).solve_from(v, starts))
        if got.success:
            self._states[key] = got.state
            self._solves[key] = got
        return got

    def solve(self, v: float, tested: bool = False, lines: tuple[str, ...] = LINES) -> SolveResult:
        """The SolveResult at speed v of each of ``lines`` (front, rear or both: their solves are
        independent): per line, name → LineEstimate (value, error), and the mesh's solves per line;
        failed, the first failing line's status, message and name. ``tested``: with the
        order test on the middle mesh (:func:`order_bound`), where the mesh has one. A line's
        "delta_theta_p" is its share of the drop's Δθ_P (:meth:`_delta_theta_p`); its "tip_share" the
        part of each estimate that bounds what the first panels could miss."""
        tested = tested and self.prepare_middle()
        meshes = self._meshes(tested)
        got = {}   # (mesh, line) → its solve; the rear line is the front line at −v
        for line in lines:
            sv = line_speed(v, line)
            for k in meshes:
                sol = self._rest(k) if sv == 0.0 else self._solve_level(k, sv)
                if not sol.success:
                    return SolveResult(float(v), sol.status, f"{line} line: {sol.message}", line=line)
                got[(k, line)] = sol
        solves = {line: [got[(k, line)] for k in range(len(self.lines))] for line in lines}
        if tested:
            solves["middle"] = {line: got[("middle", line)] for line in lines}
        L, finest = len(self.lines), self.mesh.finest_per_decade
        out = {}
        for line in lines:
            vals, strain_tip = {}, {}
            for k in meshes:
                d, st = _line_values(got[(k, line)], line), _line_values(self._rest(k), line)
                d["delta_theta"] = d["theta"] - st["theta"]
                d["delta_theta_s"] = d["theta_s"] - st["theta_s"]
                d["delta_rotation"] = d["rotation"] - st["rotation"]
                d["delta_theta_p"], strain_tip[k] = self._delta_theta_p(v, k, got[(k, line)])
                vals[k] = d
            fine, coarse = vals[L - 1], vals[L - 2]
            top = got[(L - 1, line)]
            # what the mesh's ends could miss, moving and static solves: the first panels' share of the
            # tip's cusp (the mesh refines deeper where it is most of the estimate) and the far slope
            tip = top.tip_share + self.static[-1].tip_share
            # (on a layer each level reaches farther than the coarser one, so their difference measures the
            # truncation: the slope left at the end, mostly the gel's decaying wake, over-states it ~100×)
            ends = tip if self.mesh.layer else tip + top.far_phi + self.static[-1].far_phi
            est = {}
            for key, value in fine.items():
                if v == 0.0 and key.startswith("delta_"):   # zero by definition at rest
                    est[key] = LineEstimate(value, 0.0)
                    continue
                if tested:
                    change = order_bound(coarse[key], vals["middle"][key], value,
                                         (finest // 2, self.mesh.middle_per_decade, finest), self.mesh.nodes)
                else:
                    change = abs(value - coarse[key])
                kernel = self._strain_kernel_error if key == "delta_theta_p" else self._kernel_error
                if self.table is not None:
                    kernel += self.table.error_at(v)
                est[key] = LineEstimate(value, change + ends + kernel * abs(value))
            if v != 0.0:   # and what the passive strain's first panels could add to the dissipation (0: resolved)
                est["delta_theta_p"] = LineEstimate(est["delta_theta_p"][0],
                                                    est["delta_theta_p"][1] + abs(strain_tip[L - 1]))
            est["tip_share"] = LineEstimate(tip, 0.0)
            out[line] = est
        self.at = v
        for line in lines:   # how far each sign's front-line solves reached
            sv = line_speed(v, line)
            if sv != 0.0:
                self._reached[1.0 if sv > 0.0 else -1.0] = abs(sv)
        self.last = (v, solves)
        return SolveResult(float(v), lines=out, solves=solves)

    def _delta_theta_p(self, v: float, k, sol: GradedSolve) -> tuple[float, float]:
        """One line's share of the drop's Δθ_P on mesh k: its dissipation over v (sin θ_f(0) + sin θ_r(0))
        (docs/model.md, "Outputs"; the front and rear shares add up to the front line's Δθ_P), with constant
        tensions their passive strain's included; and, in the same units, the first panels' share of
        that strain's dissipation (for the estimate)."""
        if self.surfaces is None and not self.passive_strain:
            return math.nan, 0.0   # (not asked: P without the strain's share would be no Δθ_P)
        if v == 0.0:
            return 0.0, 0.0
        scale = 2.0 * v * math.sin(self._rest(k).theta)
        power, tip = self._line_of(k).dissipation(sol)
        return power / scale, tip / scale

    def profile(self, x, lines: tuple[str, ...] = LINES):
        """φ(x), h(x) (h(0±) = 0) and ε(x) (with constant tensions their passive strain) about each line
        of the last solve at the points x ≠ 0 (measured from the line, liquid at x < 0), on the finest
        mesh, their errors the change from the next coarser mesh. With one of ``lines``, that line's
        half (:func:`~softridge_cli.results.merge_profiles` joins two), from a solve of that line."""
        from ...results import Profile

        v, solves = self.last
        x = np.asarray(x, dtype=float)
        out = {}
        for line, sign in (("front", 1.0), ("rear", -1.0)):   # the rear line is the mirrored front line
            if line not in lines:
                continue
            fields_ = []
            for k in (-1, -2):
                phi = sign * self.lines[k].phi_at(solves[line][k].state, sign * x)
                mesh_line, sol = self.lines[k], solves[line][k]   # ε is even under the mirror, φ odd
                strain = self._strain_of(k, sol)
                eps = np.full_like(x, np.nan) if strain is None else mesh_line.strain_at(sol, strain, sign * x)
                fields_.append((phi, _height(x, phi), eps))
            (phi, h, eps), (phi_c, h_c, eps_c) = fields_
            out[line] = dict(x=x, phi=phi, h=h, eps=eps, phi_error=np.abs(phi - phi_c),
                             h_error=np.abs(h - h_c), eps_error=np.abs(eps - eps_c))
        attrs = {"discretisation": "graded", "per_decade": self.mesh.finest_per_decade}
        if len(lines) == 1:
            (line,) = lines
            d, limits = out[line], _line_values(solves[line][-1], line)
            return Profile(float(v), d["x"], d["phi"], d["h"], d["eps"], d["phi_error"], d["h_error"],
                           phi_minus=limits["phi_minus"], phi_plus=limits["phi_plus"], line=line,
                           extra={"eps_error": d["eps_error"], "attrs": attrs})
        f = out["front"]
        fs = solves["front"][-1]
        prof = Profile(float(v), f["x"], f["phi"], f["h"], f["eps"], f["phi_error"], f["h_error"],
                       phi_minus=fs.phi_minus, phi_plus=fs.phi_plus)
        prof.extra = {"rear": out["rear"], "front_eps_error": f["eps_error"], "attrs": attrs}
        return prof


def _height(x, phi) -> np.ndarray:
    """h(x) = ∫ tan φ dx from the line (h(0±) = 0 on each side: the tip height has no isolated-line
    limit, docs/model.md, "Geometry and frame"), by the trapezoidal rule on the profile's own points."""
    t = np.tan(phi)
    h = np.zeros_like(x)
    right = x > 0.0
    for side in (right, ~right):
        xs, ts = x[side], t[side]
        order = np.argsort(np.abs(xs))
        xo, to = xs[order], ts[order]
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (to[1:] + to[:-1]) * np.diff(xo))])
        cum += to[0] * xo[0]
        hs = np.empty_like(cum)
        hs[order] = cum
        h[side] = hs
    return h
