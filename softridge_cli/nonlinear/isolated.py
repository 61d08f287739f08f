"""Isolated contact lines from ladders of line pairs on the periodic grid: tail correction, R → ∞
and Δ → 0 extrapolation with error estimates, continuation along a chain of speeds, retries."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ..results import Status
from ..substrate import HalfSpace
from ..surfaces import SurfaceEnergy, neumann_triangle_closes, no_young_angle
from .balance import _sides, line_balance, liquid_angle_refusal
from .estimates import (REGIME_FLOOR, STRAIN_UNRESOLVED, LineEstimate, correction_at_large_r, extrapolate_in_r,
                        regime_issue, resolution_correction, resolution_orders,
                        resolution_separable, resolution_third, strain_resolution_correction)
from .continuation import continuation_branches, solve_with_retries
from .discretisation import SolveResult
from .periodic import NonlinearProblem, NonlinearResult, NonlinearSolver, ShuttleworthSolver, static_by_continuation


# ---------------------------------------------------------------------------
# isolated contact lines: tail correction, then R → ∞ and Δ → 0 extrapolation
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Ladder:
    """The numerical domains of an isolated-line solve (units of γ/G)."""

    half_width: float          # R₀ of the smallest drop
    spacing: float             # grid spacing Δ on every level
    levels: int = 4            # drops R₀, 2R₀, 4R₀, 8R₀
    period_ratio: float = 4.0  # L / R (4: the other line's images lie symmetric about each line)
    refine: int = 2            # solves at R₀ with Δ/2, Δ/4, … for the resolution correction
    cross: bool = True         # solves at 2R₀ with Δ/2 (and Δ/4): how the resolution correction varies with R

    def points(self, half_width: float, spacing: float) -> int:
        """Even grid size for a drop of half-width R at spacing Δ."""
        n = int(round(self.period_ratio * half_width / spacing))
        return n + (n % 2)

    def grids(self) -> list[tuple[float, float]]:
        """(R, Δ) of every level in the solver's order: the drops R₀ … at Δ, the cross levels (2R₀, Δ/2)
        and, with three spacings below Δ at R₀ or more (a point that refines), (2R₀, Δ/4), then the
        refinements (R₀, Δ/2^j), so that the last grid is the finest at R₀."""
        grids = [(self.half_width * 2**k, self.spacing) for k in range(self.levels)]
        if self.cross and self.refine and self.levels >= 2:
            grids += [(2.0 * self.half_width, self.spacing / 2**j) for j in range(1, self.cross_spacings + 1)]
        return grids + [(self.half_width, self.spacing / 2**j) for j in range(1, int(self.refine) + 1)]

    @property
    def cross_spacings(self) -> int:
        """Spacings below Δ at 2R₀: one while R₀ has the default two below Δ, two once it has three or
        more (a point that refines)."""
        return 1 if int(self.refine) <= 2 else 2

    @property
    def largest_half_width(self) -> float:
        """Half-width of the ladder's largest drop, R₀·2^(levels−1)."""
        return self.half_width * 2 ** (self.levels - 1)

    @property
    def largest_points(self) -> int:
        """Grid points of the largest drop, the ladder's biggest grid."""
        return self.points(self.largest_half_width, self.spacing)


def layer_ridge(upsilon: float, thickness: float) -> float:
    """The static ridge's size: max(Υ/2, ½) on a half-space; on a layer of thickness h₀ no more than
    the length (Υh₀³/3)^¼ over which Υq² balances the film's stiffness 3/(q²h₀³), nor less than h₀
    (units of γ/G)."""
    ridge = max(0.5 * upsilon, 0.5)
    if math.isfinite(thickness):
        ridge = min(ridge, max((upsilon * thickness**3 / 3.0) ** 0.25, thickness))
    return ridge


LAYER_RESOLUTION = 8   # grid points per layer thickness at least
LAYER_LEVELS = 3       # drops R₀, 2R₀, 4R₀ on a layer (a fourth moved Δθ by ≤ 5e-8 rad, far below the estimates)


def thinnest_layer(upsilon: float, max_points: int = 2**17) -> float:
    """The thinnest layer (γ/G) whose static ladder resolves the thickness with LAYER_RESOLUTION
    points within ``max_points`` on the largest drop, at tension Υ (bisection in log h₀)."""
    def fits(h):
        lad = auto_ladder(0.5, upsilon, upsilon, 0.0, max_points=2**62, thickness=h)
        return lad.largest_points <= max_points

    lo, hi = 1e-12, 1.0
    if fits(lo):
        return lo
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if fits(mid) else (mid, hi)
    return hi


CROSSOVER_RESOLUTION = 0.2   # the spacing that resolves the dynamic crossover, in units of 1/q_c


def crossover_excess(n: float, upsilon: float, v: float, spacing: float) -> float:
    """log₂ of the spacing over the one that resolves the dynamic crossover at speed v, 0.2/q_c with
    q_c = (2|v|ⁿ/Υ)^{1/(1−n)} (in logs: n → 1): above 0 the crossover lies beyond the grid's Nyquist
    wavenumber, so the tail correction carries the dynamic ridge itself; −inf at rest."""
    if v == 0.0:
        return -math.inf
    log2_qc = (1.0 + n * math.log2(abs(v)) - math.log2(upsilon)) / (1.0 - n)
    return math.log2(spacing / CROSSOVER_RESOLUTION) + log2_qc


def auto_ladder(n: float, upsilon_sv: float, upsilon_sl: float, v_max: float, max_points: int = 2**17,
                thickness: float = math.inf) -> Ladder:
    """A ladder that resolves the static ridge and, within ``max_points`` on the largest drop, the
    dynamic one at speed v_max; what the grid cannot resolve, the tail correction carries. The spacing
    is the static one halved k times, so that nearby speeds share a ladder (and a continuation). On a
    layer the ridge is the film's (:func:`layer_ridge`), the smallest drop reaches 20 of it and at
    least 4 thicknesses (the layer's far field decays over h₀: R ≫ h₀ is its isolated-line regime),
    the spacing resolves h₀ with LAYER_RESOLUTION points, and LAYER_LEVELS drops suffice, since the
    drops' values converge exponentially in R/h₀ (docs/method.md)."""
    U = max(upsilon_sv, upsilon_sl)
    ridge = layer_ridge(U, thickness)
    R0 = 20.0 * ridge
    base = ridge / 100.0
    if math.isfinite(thickness):
        R0 = max(R0, 4.0 * thickness)
        while base > thickness / LAYER_RESOLUTION:
            base *= 0.5
    spacing = base
    if v_max > 0.0:   # resolve the dynamic crossover (crossover_excess)
        log2_ratio = crossover_excess(n, U, v_max, base)
        if log2_ratio > 0.0:
            spacing = base / 2.0 ** min(math.ceil(log2_ratio), 60)
    ladder = Ladder(R0, spacing, levels=LAYER_LEVELS if math.isfinite(thickness) else 4)
    floor = ladder.period_ratio * ladder.largest_half_width / max_points
    if spacing < floor:
        spacing = base / 2.0 ** math.floor(math.log2(base / floor)) if floor < base else base
    return replace(ladder, spacing=spacing)

@dataclass
class LevelSolve:
    """Raw and tail-corrected outputs of one grid level at one speed."""

    result: NonlinearResult
    front: dict
    rear: dict


LEAD_SHARE_MAX = 3.0   # cap of the tail model's share on the side a line moves into (n → 1)


class IsolatedLineSolver:
    """Isolated contact lines from a ladder of line pairs without the drop's traction: each solve
    tail-corrected with the linear theory of its tip beyond the grid's Nyquist wavenumber, then
    R → ∞ by a fit in the far field's powers of 1/R, plus the resolution correction from solves at
    Δ/2 and Δ/4 with the known powers of Δ, carried to R → ∞ by one solve at 2R₀ and Δ/2.

    ``drop_traction=True`` keeps the liquid's pressure and shear inside the drop: the solves are then
    finite drops, whose O(log R / R) pressure field the R → ∞ fit does not model."""

    def __init__(self, n: float, sv: SurfaceEnergy, sl: SurfaceEnergy, ladder: Ladder, fft: str = "pyfftw",
                 drop_traction: bool = False, gel=None, substrate=None):
        self.n, self.sv, self.sl, self.ladder, self.gel = n, sv, sl, ladder, gel
        self.substrate = substrate or HalfSpace()
        self.u_sv, self.u_sl = float(sv.stress(0.0)), float(sl.stress(0.0))
        nR = ladder.levels
        self.grids = grids = ladder.grids()
        self.refined_levels = list(range(len(grids) - int(ladder.refine), len(grids)))   # (R₀, Δ/2^j)
        self.cross_levels = list(range(nR, len(grids) - int(ladder.refine)))                # (2R₀, Δ/2^j)
        self.shuttleworth = sv.has_shuttleworth or sl.has_shuttleworth
        cls = ShuttleworthSolver if self.shuttleworth else NonlinearSolver
        self.solvers = [
            cls(NonlinearProblem(n, sv, sl, R, ladder.period_ratio * R, ladder.points(R, dx), fft,
                                 drop_traction=drop_traction, gel=gel, substrate=self.substrate))
            for R, dx in grids
        ]
        self.static: list[NonlinearResult] = []
        self.at = 0.0   # the speed of the continuation states
        self.last = None   # (v, level solves) of the last converged solve (profile() reads it)
        self.continued_levels = 0
        self._states: list[np.ndarray | None] = [None] * len(grids)

    def _tail(self, v: float, amplitude: float, tension: float, q_cut: float) -> float:
        """Mean shift carried above q_cut by a tip whose cusp is `amplitude` × (the linear theory's
        J/Υ): the linear theory's rotation tail with tension Υ_eff and pull f = −amplitude Υ_eff²."""
        from ..linear import LinearProblem, LinearTheory

        theory = LinearTheory(LinearProblem(self.n, tension, 0.5 * math.pi, force=-amplitude * tension**2, gel=self.gel,
                                            substrate=self.substrate, rtol=1e-8))
        return theory.rotation_tail(v, q_cut).value

    def _line_conditions(self, line: str, phi_mean: float, eps_mean: float, guess) -> tuple[float, float, float]:
        """Re-solve one line's Neumann and chemical-potential conditions for (J, K, θ) with the mean
        values φ̄, ε̄ at the line held fixed: φ± = φ̄ ± J/2, ε± = ε̄ ± K/2."""
        plus, minus = _sides(line, self.sv, self.sl)

        def F(z):
            J, K, th = z
            return line_balance(line, plus, minus, phi_mean - 0.5 * J, phi_mean + 0.5 * J,
                                eps_mean - 0.5 * K, eps_mean + 0.5 * K, th)

        z = np.array(guess, dtype=float)
        for _ in range(20):
            f = F(z)
            if np.abs(f).max() < 1e-14:
                break
            jac = np.empty((3, 3))
            for j in range(3):
                dz = np.zeros(3)
                dz[j] = 1e-7
                jac[:, j] = (F(z + dz) - F(z - dz)) / 2e-7
            z = z - np.linalg.solve(jac, f)
        return float(z[0]), float(z[1]), float(z[2])

    def _side_weights(self, v: float, model: str) -> tuple[float, float]:
        """Shares (left, right) of the tip's two cusps in the rotation tail. The viscous part of the
        jump's stress, −2vⁿ(−iq)ⁿ/|q| = A (iq)^{n−1} + B (−iq)^{n−1}, is A = 1/sin(nπ) times |x|^{−n} on
        the side the line moves into and B = cot(nπ) times |x|^{−n} behind it: shares 1/(1 + cos nπ)
        and cos nπ/(1 + cos nπ). As n → 1 both parts diverge with opposite signs and the split
        amplifies the small difference of the two sides' amplitudes: the lead share is capped at
        LEAD_SHARE_MAX (reached at n ≈ 0.73; measured against the linear theory at n = 0.9 … 0.99
        the capped model is within its error estimate, the uncapped one off by 20×)."""
        n = self.n
        if model == "mean" or n < 0.15:
            return 0.5, 0.5   # (the tail vanishes as n → 0)
        c = math.cos(math.pi * n)
        lead = min(1.0 / (1.0 + c), LEAD_SHARE_MAX)
        trail = 1.0 - lead
        return (trail, lead) if v >= 0 else (lead, trail)

    def _tip_amplitudes(self, v, model, phis, epss, ups, jump_phi, jump_eps):
        """Cusp amplitudes and effective tensions of φ and ε at a tip, from the tip's local balance
        Υcos²φ φ' + Υ_ε sinφ cosφ ε' = J σ_S, −Υ sinφ cosφ φ' + Υ_ε cos²φ ε' = K σ_S:
        φ' ∝ (J − K tanφ)/Υ and ε' ∝ (K + J tanφ)/Υ_ε (constant tensions: φ' ∝ J/(Υ cos²φ)),
        each side weighted by its share of the jump's singular stress."""
        (pm, pp), (um, up) = phis, ups
        wm, wp = self._side_weights(v, model)
        if not self.shuttleworth:
            a_phi = wm * jump_phi / (um * math.cos(pm) ** 2) + wp * jump_phi / (up * math.cos(pp) ** 2)
            return a_phi, 0.5 * (um * math.cos(pm) ** 2 + up * math.cos(pp) ** 2), 0.0, 1.0
        (em, ep), (dm, dp) = epss
        a_phi = wm * (jump_phi - jump_eps * math.tan(pm)) / um + wp * (jump_phi - jump_eps * math.tan(pp)) / up
        a_eps = wm * (jump_eps + jump_phi * math.tan(pm)) / dm + wp * (jump_eps + jump_phi * math.tan(pp)) / dp
        return a_phi, 0.5 * (um + up), a_eps, 0.5 * (dm + dp)

    def _level(self, k: int, v: float) -> LevelSolve | NonlinearResult:
        solver = self.solvers[k]
        if v == 0.0 and k < len(self.static):   # at rest the solve is the static one, so Δθ(0) = 0 exactly
            if solver.velocity != 0.0:
                solver.set_velocity(0.0)
            self._states[k] = self.static[k].state
            return self._post(k, 0.0, self.static[k], "weighted")
        res = solver.solve(v, self._states[k])
        if not res.success:
            self._explain(res)
            return res
        self._states[k] = res.state
        return self._post(k, v, res, "weighted")

    def _explain(self, res: NonlinearResult) -> None:
        """A Shuttleworth solve that did not converge because the strained tensions close no Neumann
        triangle is a point without solution (docs/model.md, "Where the model has no solution"): say so."""
        if not (self.shuttleworth and res.status == Status.NOT_CONVERGED):
            return
        lines = [(name, eps, *_sides(name, self.sv, self.sl)) for name, eps in (("front", res.eps_f),
                                                                                ("rear", res.eps_r))]
        for name, (em, ep), plus, minus in lines:
            a, b = float(minus.stress(em)), float(plus.stress(ep))
            if math.isfinite(a + b) and not neumann_triangle_closes(a, b, 1.0):
                res.status = Status.NO_SOLUTION
                res.message = (f"no Neumann triangle at the {name} line with the strained tensions "
                               f"Upsilon = {a:.4g}, {b:.4g} gamma ({res.message})")
                return
        for name, (em, _), plus, minus in lines:
            mu = float(minus.chemical_potential(em))
            if plus.has_shuttleworth and math.isfinite(mu) and plus.strains_at_potential(mu).size == 0:
                res.message = (f"{res.message}; at the last iterate the {name} line's chemical-potential "
                               f"condition has no root (mu = {mu:.4g} gamma from eps- = {em:.4g})")
                return

    def _post(self, k: int, v: float, res: NonlinearResult, model: str, tail_scale=(1.0, 1.0)) -> LevelSolve:
        """Tail-corrected line quantities of one raw solve; `model` is "weighted" (each cusp by its
        share of the jump's singular stress) or "mean" (the two sides alike), for the model spread;
        ``tail_scale``: the (front, rear) tails multiplied by these (the tail's nonlinear bound)."""
        solver = self.solvers[k]
        qn = solver.q[-1]
        st = self.static[k]
        sv, sl = self.sv, self.sl
        if self.shuttleworth:
            ups_f = (float(sl.stress(res.eps_f[0])), float(sv.stress(res.eps_f[1])))
            ups_r = (float(sv.stress(res.eps_r[0])), float(sl.stress(res.eps_r[1])))
            de_f = (float(sl.stress_derivative(res.eps_f[0])), float(sv.stress_derivative(res.eps_f[1])))
            de_r = (float(sv.stress_derivative(res.eps_r[0])), float(sl.stress_derivative(res.eps_r[1])))
        else:
            ups_f, ups_r = (self.u_sl, self.u_sv), (self.u_sv, self.u_sl)
            de_f = de_r = (1.0, 1.0)
        jf, jr = res.phi_f[1] - res.phi_f[0], res.phi_r[1] - res.phi_r[0]
        kf, kr = res.eps_f[1] - res.eps_f[0], res.eps_r[1] - res.eps_r[0]
        af, uf, bf, wf = self._tip_amplitudes(v, model, res.phi_f, (res.eps_f, de_f), ups_f, jf, kf)
        ar, ur, br, wr = self._tip_amplitudes(v, model, res.phi_r, (res.eps_r, de_r), ups_r, jr, kr)
        t_f = self._tail(v, af, uf, qn) * tail_scale[0]
        t_r = self._tail(-v, ar, ur, qn) * tail_scale[1]
        # strain: the mean of ε± shifts like φ's (front −t, rear +t); nothing to shift without coupling
        s_f = self._tail(v, bf, wf, qn) * tail_scale[0] if self.shuttleworth else 0.0
        s_r = self._tail(-v, br, wr, qn) * tail_scale[1] if self.shuttleworth else 0.0
        slope_p, strain_p = solver.dissipation_angles(res.state, st.state)
        dthp = slope_p + 0.5 * (t_f - t_r) + (strain_p if self.shuttleworth else 0.0)
        lines = {}
        for name, phis, epss, t, sh, theta, sgn, ups_line in (
                ("front", res.phi_f, res.eps_f, t_f, s_f, res.theta_f, -1.0, ups_f),
                ("rear", res.phi_r, res.eps_r, t_r, s_r, res.theta_r, 1.0, ups_r)):
            # the tail shifts the means at the line: front φ̄ − t, ε̄ − s; rear φ̄ + t, ε̄ + s
            pbar = 0.5 * (phis[0] + phis[1]) + sgn * t
            ebar = 0.5 * (epss[0] + epss[1]) + sgn * sh
            if self.shuttleworth:
                J, K, th = self._line_conditions(name, pbar, ebar, (phis[1] - phis[0], epss[1] - epss[0], theta))
                pm, pp, em, ep = pbar - 0.5 * J, pbar + 0.5 * J, ebar - 0.5 * K, ebar + 0.5 * K
                plus, minus = _sides(name, sv, sl)
                ups_line = (float(minus.stress(em)), float(plus.stress(ep)))
            else:   # rigid triangle: the whole triangle rotates with the ridge
                J = phis[1] - phis[0]
                pm, pp, em, ep = pbar - 0.5 * J, pbar + 0.5 * J, math.nan, math.nan
                th = theta + t  # Δθ = Δφ_rot on both lines
            rotation = -pbar if name == "front" else pbar
            lines[name] = dict(theta=th, phi_minus=pm, phi_plus=pp, eps_minus=em, eps_plus=ep,
                               theta_s=math.pi + J, rotation=rotation,
                               upsilon_minus=ups_line[0], upsilon_plus=ups_line[1], tail=t)
        front = dict(delta_theta_p=dthp, **lines["front"])
        if not self.shuttleworth:   # the passive strain's share, extrapolated on its own (_extrapolate)
            front["delta_theta_p_strain"], lines["rear"]["delta_theta_p_strain"] = strain_p, -strain_p
        front.update(delta_theta=front["theta"] - st.theta_f, delta_rotation=front["rotation"] - st.rotation_f,
                     delta_theta_s=front["theta_s"] - st.theta_s_f)
        rear = dict(delta_theta_p=-dthp, **lines["rear"])
        rear.update(delta_theta=rear["theta"] - st.theta_r, delta_rotation=rear["rotation"] - st.rotation_r,
                    delta_theta_s=rear["theta_s"] - st.theta_s_r)
        return LevelSolve(res, front, rear)

    def prepare(self, start=None) -> NonlinearResult | None:
        """Static solves of every level; returns the first failure, if any. ``start``: static states of
        the same ladder at nearby parameters, the Newton starts (a fit's next evaluation)."""
        outcomes = []
        if self.no_young_angle() is None:
            for k in range(len(self.solvers)):
                outcomes.append(self.static_level(k, None if start is None else start[k]))
                if not outcomes[-1][0].success:
                    break
        return self.adopt(outcomes)

    def no_young_angle(self) -> NonlinearResult | None:
        """The failure of a scene whose zero-strain tensions have no Young angle, or that this grid does not
        represent (a Shuttleworth effect on one surface only: :data:`ONE_SIDED_REFUSAL`), else None."""
        if self.sv.has_shuttleworth != self.sl.has_shuttleworth:
            return NonlinearResult(0.0, False, Status.NOT_CONVERGED, ONE_SIDED_REFUSAL)
        why = no_young_angle(self.sv.g0 - self.sl.g0)
        return None if why is None else NonlinearResult(0.0, False, Status.NO_SOLUTION, why)

    def static_level(self, k: int, start=None) -> tuple[NonlinearResult, bool]:
        """The static solve of level k alone, and whether it needed continuation in the parameters. It
        depends on nothing but the level's grid, so levels can be solved anywhere, in any order."""
        solver = self.solvers[k]
        res = solver.solve(0.0, start)
        if not res.success and start is not None:
            res = solver.solve(0.0)
        continued = False
        if not res.success and res.status != Status.NO_SOLUTION:   # not (yet) proven to have none
            cont, reached = static_by_continuation(solver)
            if cont.success:
                res, continued = cont, True
            else:   # judged on the direct solve's last iterate, once the continuation failed too
                self._explain(res)
                what = "Shuttleworth coefficients" if self.shuttleworth else "solid tensions"
                res.message = (f"{res.message}; continuation in the {what} stopped at t = {reached:.3g} "
                               f"of 1 ({cont.message})")
        return res, continued

    def adopt(self, outcomes) -> NonlinearResult | None:
        """Take the static outcomes (:meth:`static_level`) of the levels in order, up to the first
        failure, which is returned (None when every level has its static state)."""
        self.static = []
        self.continued_levels = 0   # levels whose static state needed continuation in the parameters
        failure = self.no_young_angle()
        if failure is not None:
            return failure
        for k, (res, continued) in enumerate(outcomes):
            if not res.success:
                return res
            self.static.append(res)
            self.continued_levels += continued
            self._states[k] = res.state
        if len(self.static) < len(self.solvers):
            raise ValueError(f"static outcomes of {len(self.static)} of {len(self.solvers)} levels")
        self._static_posts = {model: [self._post(k, 0.0, st, model) for k, st in enumerate(self.static)]
                              for model in ("weighted", "mean")}
        self.static_limits = {}
        if self.shuttleworth:   # the isolated-line static angles, the references of Δθ and Δθ_S
            self.solve(0.0)
            self.restart()
        return None

    @property
    def static_theta(self) -> tuple[float, float] | None:
        """(θ_f, θ_r) of the static solve on the finest grid; None until prepare() succeeded."""
        if len(self.static) < len(self.solvers):
            return None
        return (self.static[-1].theta_f, self.static[-1].theta_r)

    def solved(self, v: float, line: str = "") -> bool:
        """Whether the last solve is a converged one at v (what :meth:`profile` then draws; both lines,
        whatever ``line``)."""
        return self.last is not None and self.last[0] == v

    def restart(self) -> None:
        """Start the next continuation from the static solutions (a chain's profiles come from its own
        solves only)."""
        self._states = [s.state for s in self.static]
        self.at = 0.0
        self.last = None

    def snapshot(self) -> tuple[list, float]:
        """The current continuation states and their speed, to come back to after a failed solve."""
        return list(self._states), self.at

    def resume(self, snap: tuple[list, float]) -> None:
        """Continue from a snapshot."""
        self._states, self.at = list(snap[0]), snap[1]

    def reached(self, v: float, **options) -> float:
        """The speed of the converged states the next solve continues from (0: rest)."""
        return self.at

    def _extrapolate(self, levels, exact: bool = False) -> dict:
        """R → ∞ fit over the ladder's drops at Δ, plus the resolution correction measured at R₀ and
        carried to R → ∞ with the solves at 2R₀ (:func:`correction_at_large_r`); ``exact``: the
        two-power resolution fits without their fallbacks (:func:`resolution_correction`)."""
        nR = self.ladder.levels
        third = resolution_third(self.n)
        lines = {}
        for line in ("front", "rear"):
            est = {}
            for key in getattr(levels[0], line):
                series = [getattr(levels[k], line)[key] for k in range(nR)]
                ext = extrapolate_in_r([g[0] for g in self.grids[:nR]], series, self.n)
                if self.refined_levels:
                    fine = [series[0]] + [getattr(levels[k], line)[key] for k in self.refined_levels]
                    corr, err = self._resolution_fit(key, fine, exact, third)
                    if self.cross_levels:   # X_j = Q(2R₀, Δ/2^j) − Q(R₀, Δ/2^j)
                        cross = [series[1] - fine[0]] + [getattr(levels[k], line)[key] - fine[j]
                                                         for j, k in enumerate(self.cross_levels, start=1)]
                        carry, carry_err = correction_at_large_r(self._resolution_fit(key, cross, exact), self.n)
                        corr, err = corr + carry, err + carry_err
                    ext = LineEstimate(ext.value + corr, ext.error + err)
                est[key] = ext
            lines[line] = est
        return lines

    def _resolution_fit(self, key: str, values, exact: bool, third=None) -> tuple[float, float]:
        """The resolution correction Q* − Q(Δ) of one quantity over spacings Δ, Δ/2, … and its error: the
        passive strain's share of Δθ_P by its logarithmic law, everything else by the known powers."""
        if key == "delta_theta_p_strain":
            return strain_resolution_correction(values, self.n)
        return resolution_correction(values, resolution_orders(self.n), exact, third)

    def _limits(self, levels, model: str = "weighted", exact: bool = False) -> dict:
        """Isolated-line limits of the level solves, as the static limit plus the limit of the
        dynamic part (each level less its own static solve), each extrapolated on its own: the two
        parts' resolution errors can have opposite signs, and their sum then follows the expansion
        in Δ only on much finer grids (the measured case, θ and ε̄ at 0.1 v*: docs/method.md)."""
        static = self._static_posts[model]
        dynamic = [LevelSolve(lv.result, {k: x - st.front[k] for k, x in lv.front.items()},
                              {k: x - st.rear[k] for k, x in lv.rear.items()})
                   for lv, st in zip(levels, static)]
        base = self._extrapolate(static, exact)
        moving = self._extrapolate(dynamic, exact)
        return {line: {key: LineEstimate(base[line][key].value + est.value, base[line][key].error + est.error)
                       for key, est in moving[line].items()} for line in moving}

    def solve(self, v: float) -> SolveResult:
        """The SolveResult at v: the front and rear lines' LineEstimate per quantity and the level
        solves; failed, the failing level's status and message."""
        levels = []
        for k in range(len(self.solvers)):
            out = self._level(k, v)
            if isinstance(out, NonlinearResult):
                return SolveResult(float(v), out.status, out.message)
            levels.append(out)
        lines = self._limits(levels)
        # what the tail correction cannot know: the spread between the limits of the two tail models,
        # both by the same (two-power) resolution fit, so that a fallback of one is not counted as
        # model dependence (the fallback's own error is in the estimate already). Where the powers lie
        # closer than ¼ (n > ¾) that fit is ill-conditioned and would extrapolate the models' difference
        # away: there each model keeps its own fallbacks (at n = 0.9, v*, the exact fits agree to 5e-4
        # relative, on a value 1.1 % off the linear theory)
        exact = resolution_separable(self.n)
        ref = self._limits(levels, exact=True) if exact else lines
        alt = self._limits([self._post(k, v, lv.result, "mean") for k, lv in enumerate(levels)], "mean", exact=exact)
        for line in ("front", "rear"):
            for key, est in lines[line].items():
                spread = abs(ref[line][key].value - alt[line][key].value)
                if math.isfinite(spread):
                    lines[line][key] = LineEstimate(est.value, est.error + spread)
        if not self.shuttleworth:   # Δθ_P: the slope's share and the passive strain's, and what the grid misses of it
            for e in lines.values():
                slope, strain = e["delta_theta_p"], e.pop("delta_theta_p_strain")
                e["delta_theta_p"] = LineEstimate(slope.value + strain.value, slope.error + strain.error
                                                  + STRAIN_UNRESOLVED * abs(strain.value))
        if crossover_excess(self.n, max(self.u_sv, self.u_sl), v, self.ladder.spacing) > 0.0:
            self._bound_unresolved_ridge(v, levels, lines)
        if self.shuttleworth:
            # extrapolation is linear, the line conditions are not: re-impose them on the limits
            for name, sgn in (("front", -1.0), ("rear", 1.0)):
                e = lines[name]
                pbar = 0.5 * (e["phi_minus"].value + e["phi_plus"].value)
                ebar = 0.5 * (e["eps_minus"].value + e["eps_plus"].value)
                guess = (e["phi_plus"].value - e["phi_minus"].value, e["eps_plus"].value - e["eps_minus"].value,
                         e["theta"].value)
                J, K, th = self._line_conditions(name, pbar, ebar, guess)
                plus, minus = _sides(name, self.sv, self.sl)
                st = self.static_limits[name] if v != 0.0 else None
                for key, value in (("phi_minus", pbar - 0.5 * J), ("phi_plus", pbar + 0.5 * J),
                                   ("eps_minus", ebar - 0.5 * K), ("eps_plus", ebar + 0.5 * K),
                                   ("theta", th), ("theta_s", math.pi + J),
                                   ("upsilon_minus", float(minus.stress(ebar - 0.5 * K))),
                                   ("upsilon_plus", float(plus.stress(ebar + 0.5 * K)))):
                    e[key] = LineEstimate(value, e[key].error)
                if st is not None:
                    e["delta_theta"] = LineEstimate(th - st["theta"], e["delta_theta"].error)
                    e["delta_theta_s"] = LineEstimate(math.pi + J - st["theta_s"], e["delta_theta_s"].error)
                else:
                    self.static_limits[name] = {"theta": th, "theta_s": math.pi + J}
                    e["delta_theta"] = LineEstimate(0.0, e["delta_theta"].error)
                    e["delta_theta_s"] = LineEstimate(0.0, e["delta_theta_s"].error)
        self.last = (v, levels)
        self.at = v
        return SolveResult(float(v), lines={"front": lines["front"], "rear": lines["rear"]}, solves=levels)

    def _bound_unresolved_ridge(self, v: float, levels, lines) -> None:
        """Where the spacing at R₀ leaves the dynamic crossover unresolved (:func:`crossover_excess`),
        the tail correction carries the dynamic ridge itself, and the expansion in Δ that extrapolates
        it away does not hold yet (the R₀ levels' differences grow). Its error is then bounded by
        its first neglected order: the tail is the linear theory of the tip, whose slopes φ± the
        nonlinear balance carries through cos φ and sin φ, so each line's tail on the finest grid at
        R₀ is taken 1 + φ_max² times larger (φ± with the tail's rotation) and every output's change
        is added to its estimate
        (docs/method.md, "Honesty of the periodic path")."""
        k = self.refined_levels[-1] if self.refined_levels else 0   # the finest grid at R₀
        lv = levels[k]
        # the slopes at the line with the tail's rotation in them (the raw grid's miss it)
        scale = tuple(1.0 + max(abs(d["phi_minus"]), abs(d["phi_plus"])) ** 2 for d in (lv.front, lv.rear))
        bound = self._post(k, v, lv.result, "weighted", tail_scale=scale)
        for name in ("front", "rear"):
            base, wider = getattr(lv, name), getattr(bound, name)
            for key, est in lines[name].items():
                if key in wider and key != "tail":
                    change = abs(wider[key] - base[key])
                    if math.isfinite(change):
                        lines[name][key] = LineEstimate(est.value, est.error + change)

    def profile(self, max_period_points: int = 2048):
        """Profiles of the last solve: windows of ±5 ridge sizes around each line at full resolution on
        the largest drop, and its whole period thinned. Errors: the change from the next smaller drop
        plus the rotation the grid cannot carry (the tail), which bounds the near-tip error."""
        from ..results import Profile

        v, levels = self.last
        nR = self.ladder.levels
        big, small = self.solvers[nR - 1], self.solvers[nR - 2]
        fb = big.surface_fields(levels[nR - 1].result.state)
        fs = small.surface_fields(levels[nR - 2].result.state)
        width = self.ladder.half_width / 4.0

        def window(solver, fields, x0, h0):
            mask = np.abs(solver.x - x0) <= width
            return solver.x[mask] - x0, {k: fields[k][mask] for k in ("phi", "eps", "h")}, h0

        out = {}
        for name, sign in (("front", 1.0), ("rear", -1.0)):
            xb, b, hb = window(big, fb, sign * big.R, fb["h_f" if sign > 0 else "h_r"])
            xs, sm, hs = window(small, fs, sign * small.R, fs["h_f" if sign > 0 else "h_r"])
            n = min(xb.size, xs.size)
            tail = abs(getattr(levels[nR - 1], name)["tail"])
            out[name] = dict(
                x=xb[:n], phi=b["phi"][:n], eps=b["eps"][:n], h=b["h"][:n] - hb,
                phi_error=np.abs(b["phi"][:n] - sm["phi"][:n]) + tail,
                h_error=np.abs((b["h"][:n] - hb) - (sm["h"][:n] - hs)) + tail * np.abs(xb[:n]),
                eps_error=np.abs(b["eps"][:n] - sm["eps"][:n]),
            )
        stride = max(1, math.ceil(big.problem.points / max_period_points))
        period = dict(x=big.x[::stride], phi=fb["phi"][::stride], eps=fb["eps"][::stride], h=fb["h"][::stride])
        f = out["front"]
        prof = Profile(float(v), f["x"], f["phi"], f["h"], f["eps"], f["phi_error"], f["h_error"],
                       phi_minus=fb["phi_f"][0], phi_plus=fb["phi_f"][1])
        prof.extra = {"rear": out["rear"], "period": period, "front_eps_error": f["eps_error"],
                      "attrs": {"half_width": big.R, "period": big.L, "spacing": big.dx,
                                "tip_height_front": fb["h_f"], "tip_height_rear": fb["h_r"]}}
        return prof


ONE_SIDED_REFUSAL = (
    "not solved: the periodic grid does not represent a Shuttleworth effect on one surface only (the passive "
    "side's singular strain at the line, docs/model.md decision 19); on a half-space the graded mesh solves its "
    "static line (solver.discretisation = \"auto\" or \"graded\"), a layer is not solved yet")

EPS_UNDEFINED_CONSTANT = (
    "without a Shuttleworth effect the strain has no one-sided limits at the line: it diverges "
    "like log^2|x| at v = 0 and jumps for v > 0 (docs/model.md, \"Contact-line conditions\")"
)


def solve_points(solver: IsolatedLineSolver, velocities, progress=None):
    """PointResults for every speed, with continuation along each sign of v from the static state."""
    failure = solver.prepare()
    out = {}
    for branch in continuation_branches(velocities):
        for point in solve_chain(solver, branch, failure):
            out[point.velocity] = point
            if progress is not None:
                progress(point)
    return [out[float(v)] for v in velocities]


def solve_chain(solver: IsolatedLineSolver, speeds, failure: NonlinearResult | None = None):
    """PointResults of one continuation chain: from the static state (``solver.prepare()`` done,
    ``failure`` its outcome) through ``speeds`` in the order given, each solve started from the last."""
    if failure is None:
        solver.restart()
    for v in speeds:
        yield solve_point(solver, v, failure)


ABSOLUTE_TOLERANCE = 1e-7   # rad: below this an error estimate meets any relative tolerance
MAX_REFINED_POINTS = 2**19  # largest drop's grid when a point refines to meet its tolerance
DEEP_REFINE = 3             # spacings below Δ at R₀ once a point misses its tolerance (three-term fit)


def error_excess(point, tolerance: float) -> float:
    """How far a converged point's error estimates exceed the tolerance: the largest ratio of
    error to max(tolerance × |value|, 1e-7 rad) over Δθ and θ_S of its lines (≤ 1: met)."""
    worst = 0.0
    for line in point.line_results:
        for value, err in ((line.delta_theta, line.delta_theta_error), (line.theta_s, line.theta_s_error)):
            worst = max(worst, err / max(tolerance * abs(value), ABSOLUTE_TOLERANCE))
    return worst


def finer(ladder: Ladder, halvings: int = 1) -> Ladder | None:
    """The ladder with the spacing halved `halvings` times, or None beyond MAX_REFINED_POINTS on the
    largest drop."""
    nxt = replace(ladder, spacing=ladder.spacing / 2.0**halvings)
    return nxt if nxt.largest_points <= MAX_REFINED_POINTS else None


def deeper(ladder: Ladder, n: float) -> Ladder | None:
    """The ladder with DEEP_REFINE spacings at R₀ (the three-term resolution fit), or None where it
    has them already or the powers of n have no third term to fit (:func:`resolution_third`)."""
    if ladder.refine >= DEEP_REFINE or resolution_third(n) is None:
        return None
    return replace(ladder, refine=DEEP_REFINE)


def past_vertical(solver: IsolatedLineSolver, levels) -> str | None:
    """Why a solve has no travelling wave because a side of the tip turns past vertical (docs/model.md
    decision 16), or None: on the finest grid at R₀ a one-sided limit |φ±| ≥ 90°, reached with |φ±|
    growing over the spacings Δ, Δ/2, …, so that the limit Δ → 0 lies beyond it too."""
    seq = [levels[0]] + [levels[k] for k in solver.refined_levels]
    for name, attr in (("front", "phi_f"), ("rear", "phi_r")):
        for side, label in ((0, "minus"), (1, "plus")):
            x = [abs(getattr(lv.result, attr)[side]) for lv in seq]
            if x[-1] >= 0.5 * math.pi and all(b >= a for a, b in zip(x, x[1:])):
                return (f"no travelling wave: the solid turns past vertical at the {name} line (phi_{label} = "
                        f"{math.degrees(getattr(seq[-1].result, attr)[side]):.4g} deg on the finest grid, growing "
                        "with refinement; docs/model.md decision 16)")
    return None


def _root_gap(line: str, sv: SurfaceEnergy, sl: SurfaceEnergy, result) -> float:
    """Distance from ε⁺ to the nearest other strain with the same chemical potential as ε⁻ (the
    cubic μ₊(ε) = μ₋(ε⁻) can have up to three admissible roots); inf if it has no other."""
    plus, minus = _sides(line, sv, sl)
    roots = plus.strains_at_potential(float(minus.chemical_potential(result.eps_minus)))
    others = np.abs(roots - result.eps_plus)
    others = others[others > 1e-9 * (1.0 + abs(result.eps_plus))]
    return float(others.min()) if others.size else math.inf


def ambiguous_branch(point, name: str, sv: SurfaceEnergy, sl: SurfaceEnergy, line, err: float) -> bool:
    """Whether another root of the chemical-potential condition at ``name``'s line lies within ten error
    estimates ``err`` of ε⁺ (the branch is then ambiguous: ``point`` is failed, none is chosen); the
    distance is recorded in its diagnostics either way."""
    gap = _root_gap(name, sv, sl, line)
    point.diagnostics[f"root_gap_{name}"] = gap
    if gap >= 10.0 * err:
        return False
    point.failed(Status.NOT_CONVERGED,
                 f"another root of the chemical-potential condition at the {name} line "
                 f"lies {gap:.2g} from eps+ = {line.eps_plus:.4g}, within ten error "
                 f"estimates ({err:.2g}): the branch is ambiguous and none "
                 "is chosen (docs/model.md, \"Where the model has no solution\")")
    return True


def solve_point(solver: IsolatedLineSolver, v: float, failure: NonlinearResult | None = None,
                regime_check: bool = True):
    """The PointResult of one speed, started from the solver's current states (the last speed's).
    A point outside its asymptotic regime (:func:`regime_problem`) is not_converged; with
    ``regime_check=False`` it keeps its numbers, for a caller that refines first and asks then."""
    from ..results import LineResult, PointResult

    t0 = time.perf_counter()
    point = PointResult(velocity=float(v))
    if failure is not None:
        point.failed(failure.status, failure.message)
    else:
        got, retries = solve_with_retries(solver, float(v))
        if not got.success:
            point.failed(got.status, f"{got.message} (v = {v:g} v*)")
        elif vertical := past_vertical(solver, got.solves):
            point.failed(Status.NO_SOLUTION, f"{vertical} (v = {v:g} v*)")
        else:
            front, rear, levels = got.lines["front"], got.lines["rear"], got.solves
            point.nfev = sum(l.result.nit for l in levels)
            top = levels[solver.ladder.levels - 1]
            fields = solver.solvers[solver.ladder.levels - 1].surface_fields(top.result.state)
            point.diagnostics = {
                "newton_iterations": float(point.nfev),
                "gmres_iterations": float(sum(l.result.gmres_iterations for l in levels)),
                "residual": max(l.result.residual for l in levels),
                "mean_traction": top.result.mean_traction,
                "mean_tangential_traction": fields["mean_tangential"],
                "far_phi": fields["far_phi"], "far_eps": fields["far_eps"],
                "tip_height_front": fields["h_f"], "tip_height_rear": fields["h_r"],
                "tail_front": front["tail"].value, "tail_rear": rear["tail"].value,
                "retries": float(retries),
                "static_continued": float(solver.continued_levels),
                "discretisation": 0.0,
            }
            for name, est in (("front", front), ("rear", rear)):
                line = LineResult(
                    theta=est["theta"].value, delta_theta=est["delta_theta"].value,
                    delta_theta_error=est["delta_theta"].error + 1e-13,
                    theta_s=est["theta_s"].value, delta_theta_s=est["delta_theta_s"].value,
                    theta_s_error=est["theta_s"].error + 1e-13,
                    rotation=est["rotation"].value, delta_rotation=est["delta_rotation"].value,
                    phi_minus=est["phi_minus"].value, phi_plus=est["phi_plus"].value,
                    eps_minus=est["eps_minus"].value, eps_plus=est["eps_plus"].value,
                    upsilon_minus=est["upsilon_minus"].value, upsilon_plus=est["upsilon_plus"].value,
                    delta_theta_p=est["delta_theta_p"].value,
                    delta_theta_p_error=est["delta_theta_p"].error + 1e-13,
                )
                setattr(point, name, line)
                if solver.shuttleworth and ambiguous_branch(point, name, solver.sv, solver.sl, line,
                                                            est["eps_plus"].error + est["eps_minus"].error):
                    break
                if (refusal := liquid_angle_refusal(name, line.theta, est["theta"].error)) is not None:
                    point.failed(*refusal)
                    break
    why = regime_problem(solver, point) if regime_check else None
    if why:
        point.failed(Status.NOT_CONVERGED, f"{why} (v = {v:g} v*)")
    point.wall_time = time.perf_counter() - t0
    return point


LARGE_SLOPE_JUMP = 0.25      # rad: static jumps of φ from here on are order-one slopes (Υ ≲ 4γ): the tail limit is checked
TAIL_LIMIT_ESTIMATES = 3.0   # a tail limit within this many estimates of Δθ is no evidence (Υ = 10γ, v*: 1.3, honest)


def regime_problem(solver: IsolatedLineSolver, point) -> str | None:
    """Why the estimates of ``point``, the solver's last solve, cannot be trusted, or None (also for a
    point without results): the tail-corrected Δθ or θ_S over the spacings at R₀ not in their
    asymptotic regime (:func:`regime_issue`; the static and dynamic parts apart, as they are
    extrapolated), at any slope; or, at order-one slopes, the tail correction not vanishing as Δ → 0
    (its extrapolated limit larger than three error estimates of Δθ: the tail model then adds
    rotation the grid is not missing; the tip's tail model is the linear theory's). Found at small
    slopes: n = 0.7, Υ = 10γ, 0.1 and 10 v* (2.1 and 4.9 estimates off) and where the crossover is
    unresolved (docs/method.md)."""
    if not (point.success and solver.refined_levels):
        return None
    st = solver.static[0]
    large = max(abs(st.phi_f[1] - st.phi_f[0]), abs(st.phi_r[1] - st.phi_r[0])) >= LARGE_SLOPE_JUMP
    ks = [0] + list(solver.refined_levels)
    static, levels = solver._static_posts["weighted"], solver.last[1]
    for name, line in (("front", point.front), ("rear", point.rear)):
        for key, part in (("delta_theta", None), ("delta_theta_s", None), ("delta_theta_p", None), ("theta_s", "static")):
            src = static if part else levels
            seq = [getattr(src[k], name)[key] for k in ks]
            why = regime_issue(seq)
            if why:
                what = f"the {name} line's {key}" + (" at v = 0" if part else "")
                return (f"not in the asymptotic regime: {what} over the spacings Δ, Δ/2, … at R0 is not converging "
                        f"as the tail-corrected expansion in Δ must: {why}")
        tail, err = point.diagnostics[f"tail_{name}"], line.delta_theta_error
        if large and abs(tail) > max(TAIL_LIMIT_ESTIMATES * err, REGIME_FLOOR):
            return (f"not in the asymptotic regime: the {name} line's tail correction extrapolated to Δ → 0 is "
                    f"{tail:.3g} rad, more than {TAIL_LIMIT_ESTIMATES:g} error estimates ({err:.2g}) of delta_theta (it must "
                    "vanish): the tail model of the tip does not hold (large slopes; discretisation = \"graded\" "
                    "resolves the tip)")
    return None
