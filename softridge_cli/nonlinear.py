"""Nonlinear travelling wetting ridge on a periodic half-space (MODEL.md sections 3–6).

The surface angle (and, with a Shuttleworth effect, the strain) is split into
explicit jumps at the contact lines x = ±R and a continuous periodic remainder,

    φ(x) = J_f S(x − R) + J_r S(x + R) + φ_c(x),

with S the zero-mean periodic sawtooth of unit jump. :class:`NonlinearSolver`
has constant tensions: unknowns φ_c, J_f, J_r, θ_f, θ_r; the normal balance at
every node, its mean (the q = 0 traction the half-space cannot carry) replaced by
the gauge mean φ_c = 0,

    (m ⋆ φ)(x) = cos φ · d/dx [Υ sin φ + P_y],   m(q) = −2i sgn(q) μ(−qv),

and the exact Neumann vector balance at both lines. Neumann makes Υt + P
continuous, so the derivative carries no delta function.
:class:`ShuttleworthSolver` adds the strain, its jumps, the tangential balance
and the chemical-potential condition. Both use Newton's method with GMRES,
preconditioned by Fourier-diagonal operators m(q) − iqῩ with an exact Schur
complement for the scalar unknowns. :class:`IsolatedLineSolver` turns solves on
a ladder of drops into isolated-line limits with error estimates.

Grid: x_j = −L/2 + (j + ½)Δ with R an integer multiple of Δ, so the lines sit
midway between nodes at every resolution of a doubling ladder.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from .fftplans import plan
from .results import Status
from .surfaces import SurfaceEnergy, neumann_triangle_closes


@dataclass(frozen=True)
class NonlinearProblem:
    """Specification of one drop: tensions (units of γ), rheology, and the numerical domain (units of γ/G)."""

    n: float
    sv: SurfaceEnergy
    sl: SurfaceEnergy
    half_width: float          # R, drop half-width
    period: float              # L > 2R, the period of the line pair
    points: int                # N, grid points per period (even)
    fft: str = "pyfftw"
    tol: float = 1e-12         # Newton tolerance, relative to the size of the balanced terms
    max_newton: int = 40
    drop_traction: bool = True  # the liquid's pressure and shear inside the drop; False: lines alone

    def __post_init__(self) -> None:
        if not 0.0 < self.n < 1.0:
            raise ValueError(f"n = {self.n} must lie in (0, 1)")
        if not self.period > 2.0 * self.half_width > 0.0:
            raise ValueError("need 0 < 2R < L")


@dataclass
class NonlinearResult:
    """One solve at one speed, scipy-OptimizeResult style."""

    velocity: float
    success: bool
    status: Status
    message: str
    nit: int = 0
    residual: float = math.nan
    gmres_iterations: int = 0
    wall_time: float = 0.0
    theta_f: float = math.nan
    theta_r: float = math.nan
    phi_f: tuple[float, float] = (math.nan, math.nan)   # (φ⁻, φ⁺) at x = +R
    phi_r: tuple[float, float] = (math.nan, math.nan)   # (φ⁻, φ⁺) at x = −R
    eps_f: tuple[float, float] = (math.nan, math.nan)   # (ε⁻, ε⁺) at x = +R, Shuttleworth scenes only
    eps_r: tuple[float, float] = (math.nan, math.nan)
    neumann_residual: float = math.nan
    mean_traction: float = math.nan   # the discarded q = 0 part of the normal force balance
    state: np.ndarray | None = field(default=None, repr=False)

    @property
    def theta_s_f(self) -> float:
        """Solid opening angle at the front tip, π − (φ⁻ − φ⁺)."""
        return math.pi - (self.phi_f[0] - self.phi_f[1])

    @property
    def theta_s_r(self) -> float:
        """Solid opening angle at the rear tip."""
        return math.pi - (self.phi_r[0] - self.phi_r[1])

    @property
    def rotation_f(self) -> float:
        """Front ridge rotation −(φ⁻ + φ⁺)/2."""
        return -0.5 * (self.phi_f[0] + self.phi_f[1])

    @property
    def rotation_r(self) -> float:
        """Rear ridge rotation +(φ⁻ + φ⁺)/2."""
        return 0.5 * (self.phi_r[0] + self.phi_r[1])


def line_balance(line: str, plus: SurfaceEnergy, minus: SurfaceEnergy, phi_minus: float, phi_plus: float,
                 eps_minus: float, eps_plus: float, theta: float) -> np.ndarray:
    """Neumann (x, y) and chemical-potential residuals of one line: Υ₊ t(φ⁺) − Υ₋ t(φ⁻) + γ t_LV and
    μ₊(ε⁺) − μ₋(ε⁻), with t_LV = (−cos θ, sin θ) at the front and (cos θ, sin θ) at the rear."""
    a, b = float(plus.stress(eps_plus)), float(minus.stress(eps_minus))
    sgn = -1.0 if line == "front" else 1.0
    return np.array([a * math.cos(phi_plus) - b * math.cos(phi_minus) + sgn * math.cos(theta),
                     a * math.sin(phi_plus) - b * math.sin(phi_minus) + math.sin(theta),
                     float(plus.chemical_potential(eps_plus) - minus.chemical_potential(eps_minus))])


def _sides(line: str, sv: SurfaceEnergy, sl: SurfaceEnergy) -> tuple[SurfaceEnergy, SurfaceEnergy]:
    """(right, left) surfaces of a line: SV right of the front, SL right of the rear."""
    return (sv, sl) if line == "front" else (sl, sv)


class NonlinearSolver:
    """Newton–Krylov solver of a :class:`NonlinearProblem`; the FFT plan and grid are built once."""

    strain_coupled = False

    def __init__(self, problem: NonlinearProblem):
        self.problem = p = problem
        N = p.points
        if N % 2:
            raise ValueError("points must be even")
        if (p.sv.has_shuttleworth or p.sl.has_shuttleworth) and not self.strain_coupled:
            raise ValueError("the Shuttleworth effect couples the strain: use ShuttleworthSolver")
        k = max(1, round(p.half_width * N / p.period))
        self.dx = dx = p.half_width / k           # R = k Δ exactly
        self.L = L = N * dx
        self.R = R = p.half_width
        self.x = -0.5 * L + (np.arange(N) + 0.5) * dx
        self.fft = plan(N, p.fft)
        self.q = 2.0 * math.pi * np.fft.rfftfreq(N, dx)
        self.iq = 1j * self.q
        self.iq[-1] = 0.0                          # Nyquist mode: no derivative
        self.inside = np.abs(self.x) < R
        self.sv, self.sl = p.sv, p.sl
        self.u_sv, self.u_sl = float(p.sv.stress(0.0)), float(p.sl.stress(0.0))
        self.ups = np.where(self.inside, self.u_sl, self.u_sv)
        self.S_f = self._sawtooth(self.x - R)
        self.S_r = self._sawtooth(self.x + R)
        self.S_f_at_r = float(self._sawtooth(np.array([-2.0 * R]))[0])   # S_f evaluated at x = −R
        self.S_r_at_f = float(self._sawtooth(np.array([2.0 * R]))[0])    # S_r evaluated at x = +R
        # Fourier interpolation weights: φ_c(x0) = Σ w_k c_k
        self._interp_f = self._interp_weights(R)
        self._interp_r = self._interp_weights(-R)
        # the same functionals in real space: φ_c(x0) = r · φ_c (for the preconditioner's Schur rows)
        self._rvec_f, self._rvec_r = (self._real_functional(w) for w in (self._interp_f, self._interp_r))
        self._alt = np.where(np.arange(N) % 2 == 0, 1.0, -1.0)   # the Nyquist mode
        self._no_traction = np.zeros(N)
        self.velocity = None

    # -- building blocks ---------------------------------------------------
    def _sawtooth(self, y):
        """Periodic sawtooth of unit upward jump at y = 0, zero mean, linear elsewhere."""
        L = self.L
        y = (y + 0.5 * L) % L - 0.5 * L
        return np.where(y > 0, 1.0, 0.0) - 0.5 - y / L

    def _interp_weights(self, x0: float) -> np.ndarray:
        N = self.problem.points
        w = np.exp(1j * self.q * (x0 - self.x[0])) * (2.0 / N)
        w[0] = 1.0 / N
        w[-1] = math.cos(self.q[-1] * (x0 - self.x[0])) / N
        return w

    def _real_functional(self, w) -> np.ndarray:
        N = self.problem.points
        pad = np.zeros(N, dtype=complex)
        pad[: w.size] = w
        return np.real(np.fft.fft(pad))

    def _interp(self, c, w) -> float:
        return float(np.real(np.dot(c, w)))

    def set_velocity(self, v: float) -> None:
        """Multiplier m(q) = −2i sgn(q) μ(−qv) on the grid, and the jumps' stress fields m ⋆ S."""
        p = self.problem
        q = self.q
        mu = 1.0 + (-1j * q * v) ** p.n
        m = -2j * mu
        m[0] = 0.0
        m[-1] = 0.0
        self.m = m
        self.velocity = v
        # exact Fourier coefficients of S(x − x0), truncated at the grid's Nyquist
        N, L = p.points, self.L
        with np.errstate(divide="ignore", invalid="ignore"):
            base = np.where(q > 0, 1.0 / (1j * q), 0.0) * (N / L)
        for name, x0 in (("sig_f", R := self.R), ("sig_r", -R)):
            coeff = base * np.exp(-1j * q * (x0 - self.x[0]))
            setattr(self, name, self.fft.backward(m * coeff).copy())

    # -- residual and Jacobian --------------------------------------------
    def unpack(self, u):
        N = self.problem.points
        return u[:N], u[N], u[N + 1], u[N + 2], u[N + 3]

    def _jumped(self, cont, Jf, Jr):
        """A field with jumps J_f, J_r at the lines, from its continuous part on the grid: the field,
        its derivative, m ⋆ field and the continuous part's spectrum. Linear in its arguments, so it
        serves states and their perturbations alike."""
        c = self.fft.forward(cont).copy()
        f = cont + Jf * self.S_f + Jr * self.S_r
        df = self.fft.backward(self.iq * c).copy() - (Jf + Jr) / self.L
        mf = self.fft.backward(self.m * c).copy() + Jf * self.sig_f + Jr * self.sig_r
        return f, df, mf, c

    def fields(self, u):
        """φ, φ', m ⋆ φ on the grid and φ_c's values at the lines, for state u."""
        phic, Jf, Jr, thf, thr = self.unpack(u)
        phi, dphi, mphi, c = self._jumped(phic, Jf, Jr)
        at_f = self._interp(c, self._interp_f)
        at_r = self._interp(c, self._interp_r)
        return phi, dphi, mphi, at_f, at_r, c

    def tips(self, u, at_f, at_r):
        """One-sided limits (φ⁻, φ⁺) at the front and the rear line."""
        _, Jf, Jr, _, _ = self.unpack(u)
        base_f = at_f + Jr * self.S_r_at_f
        base_r = at_r + Jf * self.S_f_at_r
        return (base_f - 0.5 * Jf, base_f + 0.5 * Jf), (base_r - 0.5 * Jr, base_r + 0.5 * Jr)

    def _traction(self, thf, thr):
        """The liquid's traction density (P_y', P_x'): zero outside the drop, uniform inside (Laplace
        pressure and the shear that balances a moving drop). Without the drop's traction it is zero:
        the two lines' net pull is then taken up by the discarded mean (a uniform counter-stress)."""
        if not self.problem.drop_traction:
            return self._no_traction, self._no_traction
        ins = self.inside
        py = np.where(ins, -(math.sin(thf) + math.sin(thr)) / (2.0 * self.R), 0.0)
        px = np.where(ins, (math.cos(thf) - math.cos(thr)) / (2.0 * self.R), 0.0)
        return py, px

    def _traction_lin(self, thf, thr, dthf, dthr):
        """Linearisation of :meth:`_traction` in the liquid angles."""
        if not self.problem.drop_traction:
            return self._no_traction, self._no_traction
        ins = self.inside
        dpy = np.where(ins, -(math.cos(thf) * dthf + math.cos(thr) * dthr) / (2.0 * self.R), 0.0)
        dpx = np.where(ins, (-math.sin(thf) * dthf + math.sin(thr) * dthr) / (2.0 * self.R), 0.0)
        return dpy, dpx

    def _pull_mean(self, thf, thr) -> tuple[float, float]:
        """The means (normal, tangential) that the lines' net pull leaves in the balances' residuals
        when no drop traction balances it: −γ(sin θ_f + sin θ_r)/L, −γ(cos θ_r − cos θ_f)/L. The
        reported discarded means are taken less these, so that they stay O(φ²/L) either way."""
        if self.problem.drop_traction:
            return 0.0, 0.0
        return -(math.sin(thf) + math.sin(thr)) / self.L, -(math.cos(thr) - math.cos(thf)) / self.L

    def _gauge(self, F, phic):
        """Replace the unresolvable modes of the balance (mean, Nyquist) by φ_c's own: gauge and pinning."""
        alt = self._alt
        return F - F.mean() - alt * np.dot(F, alt) / alt.size + phic.mean() + alt * np.dot(phic, alt) / alt.size

    def residual(self, u):
        """Field residual (mean replaced by the gauge) and the four Neumann components."""
        phic, Jf, Jr, thf, thr = self.unpack(u)
        phi, dphi, mphi, at_f, at_r, _ = self.fields(u)
        cp = np.cos(phi)
        F = mphi - cp * (self.ups * cp * dphi + self._traction(thf, thr)[0])
        out = np.empty_like(u)
        N = self.problem.points
        self.mean_traction = float(F.mean()) - self._pull_mean(thf, thr)[0]
        out[:N] = self._gauge(F, phic)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        out[N:N + 2] = line_balance("front", self.sv, self.sl, fm, fp, 0.0, 0.0, thf)[:2]
        out[N + 2:] = line_balance("rear", self.sl, self.sv, rm, rp, 0.0, 0.0, thr)[:2]
        return out

    def jvp(self, u, du, cache=None):
        """Exact Jacobian-vector product of :meth:`residual`."""
        dphic, dJf, dJr, dthf, dthr = self.unpack(du)
        if cache is None:
            cache = self.linearisation(u)
        phi, dphi, cp, sp, press = cache[:5]
        thf, thr = cache[9:]
        dphi_, ddphi_, mdphi, c = self._jumped(dphic, dJf, dJr)
        dpress = self._traction_lin(thf, thr, dthf, dthr)[0]
        ups = self.ups
        dF = (mdphi + dphi_ * (sp * (ups * cp * dphi + press) + ups * cp * sp * dphi)
              - ups * cp * cp * ddphi_ - cp * dpress)
        N = self.problem.points
        out = np.empty_like(du)
        out[:N] = self._gauge(dF, dphic)
        out[N:] = self._lines_lin(cache, (self._interp(c, self._interp_f), self._interp(c, self._interp_r)),
                                  dJf, dJr, dthf, dthr)
        return out

    def _lines_lin(self, cache, ip, dJf, dJr, dthf, dthr):
        """Linearised Neumann rows for the values of δφ_c at the lines, ip = (δφ_c(R), δφ_c(−R))."""
        fm, fp, rm, rp, thf, thr = cache[5:]
        af, ar = ip
        d_fm = af + dJr * self.S_r_at_f - 0.5 * dJf
        d_fp = af + dJr * self.S_r_at_f + 0.5 * dJf
        d_rm = ar + dJf * self.S_f_at_r - 0.5 * dJr
        d_rp = ar + dJf * self.S_f_at_r + 0.5 * dJr
        return np.array([
            -self.u_sv * math.sin(fp) * d_fp + self.u_sl * math.sin(fm) * d_fm + math.sin(thf) * dthf,
            self.u_sv * math.cos(fp) * d_fp - self.u_sl * math.cos(fm) * d_fm + math.cos(thf) * dthf,
            -self.u_sl * math.sin(rp) * d_rp + self.u_sv * math.sin(rm) * d_rm - math.sin(thr) * dthr,
            self.u_sl * math.cos(rp) * d_rp - self.u_sv * math.cos(rm) * d_rm + math.cos(thr) * dthr,
        ])

    def linearisation(self, u):
        """Quantities of state u that the Jacobian reuses."""
        _, _, _, thf, thr = self.unpack(u)
        phi, dphi, _, at_f, at_r, _ = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        return phi, dphi, np.cos(phi), np.sin(phi), self._traction(thf, thr)[0], fm, fp, rm, rp, thf, thr

    # -- preconditioner ----------------------------------------------------
    def preconditioner(self, u, cache):
        """Fourier-diagonal field operator with an exact Schur complement for the four scalars."""
        cp = cache[2]
        A = self._diagonal_operator(self.ups * cp * cp)
        fft = self.fft

        def a_inv(r):
            return fft.backward(fft.forward(r) / A).copy()

        def c_apply(y):   # the Neumann rows act on φ_c through its values at the lines
            return self._lines_lin(cache, (self._rvec_f @ y, self._rvec_r @ y), 0.0, 0.0, 0.0, 0.0)

        return self._schur(u, cache, a_inv, c_apply, 4)

    def _diagonal_operator(self, tension) -> np.ndarray:
        """m(q) − iqῩ for the mean of a tension field; the gauged modes (mean, Nyquist) map to 1."""
        A = self.m - self.iq * float(np.mean(tension))
        A[0] = 1.0
        A[-1] = 1.0
        return A

    def _schur(self, u, cache, a_inv, c_apply, nscalar: int) -> LinearOperator:
        """Block preconditioner [[A, B], [C, D]] with A ≈ a_inv⁻¹ on the fields and the exact Jacobian's
        scalar columns (B, D) and rows (C = c_apply); the scalars by their exact Schur complement."""
        M = u.size - nscalar
        cols = []
        for j in range(nscalar):
            e = np.zeros(u.size)
            e[M + j] = 1.0
            cols.append(self.jvp(u, e, cache))
        B = np.column_stack([col[:M] for col in cols])
        D = np.column_stack([col[M:] for col in cols])
        AiB = np.column_stack([a_inv(B[:, j]) for j in range(nscalar)])
        schur = D - np.column_stack([c_apply(AiB[:, j]) for j in range(nscalar)])

        def apply(r):
            y1 = a_inv(r[:M])
            y2 = np.linalg.solve(schur, r[M:] - c_apply(y1))
            out = np.empty_like(r)
            out[:M] = y1 - AiB @ y2
            out[M:] = y2
            return out

        return LinearOperator((u.size, u.size), matvec=apply, dtype=float)

    # -- Newton ------------------------------------------------------------
    def initial_state(self, theta_guess: float | None = None) -> np.ndarray:
        """Flat ridge with the static Neumann jumps: φ_c = 0, liquid angle at Young's or the guess."""
        p = self.problem
        N = p.points
        u = np.zeros(N + 4)
        theta = theta_guess if theta_guess is not None else math.acos(max(-1.0, min(1.0, p.sv.g0 - p.sl.g0)))
        # Neumann triangle with the liquid pulling at θ: jump from the law of cosines
        a, b = self.u_sv, self.u_sl
        cosj = (a * a + b * b - 1.0) / (2 * a * b)
        J = -math.acos(max(-1.0, min(1.0, cosj)))
        u[N:] = (J, J, theta, theta)
        return u

    def solve(self, v: float, guess: np.ndarray | None = None) -> NonlinearResult:
        """Newton–Krylov solve at speed v, from ``guess`` (a previous state) or a flat ridge."""
        t0 = time.perf_counter()
        p = self.problem
        if not self.strain_coupled and not neumann_triangle_closes(self.u_sv, self.u_sl, 1.0):
            return NonlinearResult(v, False, Status.NO_SOLUTION,
                                   "no Neumann triangle: Upsilon_SV, Upsilon_SL and gamma violate the triangle inequality")
        if self.velocity != v:
            self.set_velocity(v)
        u = self.initial_state() if guess is None else guess.copy()
        r = self.residual(u)
        norm = float(np.abs(r).max())
        total_gmres = 0
        it = 0
        last_step = math.inf
        while True:
            scale = self.residual_scale(u)
            if norm <= p.tol * scale or (last_step <= 1e-13 and norm <= 1e3 * p.tol * scale):
                return self._result(v, u, r, norm, it, total_gmres, t0, Status.CONVERGED, "converged")
            if it >= p.max_newton:
                return self._result(v, u, r, norm, it, total_gmres, t0, Status.NOT_CONVERGED,
                                    f"no convergence in {p.max_newton} Newton iterations "
                                    f"(residual {norm:.2e}, scale {scale:.2e})")
            it += 1
            cache = self.linearisation(u)
            J = LinearOperator((u.size, u.size), matvec=lambda d: self.jvp(u, d, cache), dtype=float)
            M = self.preconditioner(u, cache)
            count = [0]

            def cb(_):
                count[0] += 1

            du, info = gmres(J, -r, M=M, rtol=1e-4, atol=0.0, restart=60, maxiter=5,
                             callback=cb, callback_type="pr_norm")
            total_gmres += count[0]
            # backtracking line search on the max-norm residual
            step = 1.0
            while True:
                trial = u + step * du
                rt = self.residual(trial)
                nt = float(np.abs(rt).max())
                if np.isfinite(nt) and nt < (1.0 - 1e-4 * step) * norm:
                    break
                step *= 0.5
                if step < 1e-4:
                    if norm <= 1e3 * p.tol * scale:  # at the rounding floor of the residual
                        return self._result(v, u, r, norm, it, total_gmres, t0, Status.CONVERGED, "converged")
                    return self._result(v, u, r, norm, it, total_gmres, t0, Status.NOT_CONVERGED,
                                        f"line search failed at Newton iteration {it} (residual {norm:.2e})")
            last_step = float(np.abs(step * du).max())
            u, r, norm = trial, rt, nt

    def surface_fields(self, u) -> dict:
        """φ, ε, h on the grid for state u, with the values at the lines and far from the drop.

        ε is the passive strain of constant tensions, m ⋆ ε = cos φ (−Υ φ' sin φ + P_x); its mean and
        Nyquist parts are gauged to zero and the discarded mean tangential traction is returned.
        h = ∫ tan φ dx with the jump cells split at the line, made periodic, and of zero mean.
        """
        phi, _, _, at_f, at_r, _ = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        eps, mean_tangential = self.strain(u)
        # height: cell averages of tan φ, the two cells holding a line split at the line
        t = np.tan(phi)
        cell = 0.5 * (t + np.roll(t, -1)) * self.dx
        N = self.problem.points
        for x0, lo, hi in ((self.R, fm, fp), (-self.R, rm, rp)):
            j = int(np.floor((x0 - self.x[0]) / self.dx)) % N
            cell[j] = 0.25 * self.dx * (t[j] + math.tan(lo) + math.tan(hi) + t[(j + 1) % N])
        h = np.concatenate([[0.0], np.cumsum(cell[:-1])])
        drift = cell.sum() / self.L
        h -= drift * (self.x - self.x[0])
        h -= h.mean()

        def at_line(x0, lo):
            j = int(np.floor((x0 - self.x[0]) / self.dx)) % N
            return h[j] + 0.25 * self.dx * (t[j] + math.tan(lo)) - drift * 0.5 * self.dx

        far = int(np.argmax(np.abs(self.x)))
        return dict(phi=phi, eps=eps, h=h, phi_f=(fm, fp), phi_r=(rm, rp),
                    h_f=at_line(self.R, fm), h_r=at_line(-self.R, rm), far_phi=float(phi[far]),
                    far_eps=float(eps[far]), mean_tangential=mean_tangential, height_drift=float(drift))

    def strain(self, u) -> tuple[np.ndarray, float]:
        """The passive strain of constant tensions, m ⋆ ε = cos φ (−Υ φ' sin φ + P_x') with its mean and
        Nyquist parts gauged to zero, and the discarded mean tangential traction."""
        _, _, _, thf, thr = self.unpack(u)
        phi, dphi = self.fields(u)[:2]
        rhs = np.cos(phi) * (-self.ups * dphi * np.sin(phi) + self._traction(thf, thr)[1])
        spec = self.fft.forward(rhs).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            spec = np.where(np.abs(self.m) > 0, spec / self.m, 0.0)
        # (the tangential balance's residual is −rhs)
        return self.fft.backward(spec).copy(), float(rhs.mean()) + self._pull_mean(thf, thr)[1]

    def _hat(self, cont, Jf, Jr):
        """Continuous Fourier coefficients ∫ f e^{−iqx} dx of f = cont + Jf S_f + Jr S_r (q ≥ 0)."""
        N, L, q = self.problem.points, self.L, self.q
        x0 = self.x[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(q > 0, 1.0 / (1j * q), 0.0)
        out = self.fft.forward(cont).copy() * (L / N)
        out += step * (Jf * np.exp(-1j * q * (self.R - x0)) + Jr * np.exp(-1j * q * (-self.R - x0)))
        return out

    def eps_hat(self, u):
        """Fourier coefficients of the passive strain."""
        return self.fft.forward(self.strain(u)[0]).copy() * (self.L / self.problem.points)

    def dissipation_angle(self, u, static_u) -> float:
        """Δθ_P = P / (γ v (sin θ_f(0) + sin θ_r(0))), P = 2v ∫ dq/2π sgn(q) G''(qv) (|ε̃|² + |φ̃|²) per
        period, from the solver's own representation (exact jump coefficients, truncated at Nyquist)."""
        v = self.velocity
        if not v:
            return 0.0
        phic, Jf, Jr, _, _ = self.unpack(u)
        q, L = self.q, self.L
        phi_hat = self._hat(phic, Jf, Jr)
        eps_hat = self.eps_hat(u)
        loss = math.sin(0.5 * math.pi * self.problem.n) * (q * abs(v)) ** self.problem.n * math.copysign(1.0, v)
        weight = np.full(q.shape, 2.0)  # ±q halves of the spectrum
        weight[0] = weight[-1] = 0.0
        power = 2.0 * v * np.sum(weight * loss * (np.abs(phi_hat) ** 2 + np.abs(eps_hat) ** 2)) / L
        _, _, _, th0f, th0r = self.unpack(static_u)
        return float(power / (v * (math.sin(th0f) + math.sin(th0r))))

    def residual_scale(self, u) -> float:
        """Size of the terms that the normal force balance equates (for a relative tolerance)."""
        phi, dphi, mphi, *_ = self.fields(u)
        return float(max(np.abs(mphi).max(), np.abs(self.ups * dphi).max(), 1.0))

    def _result(self, v, u, r, norm, it, ngm, t0, status, message) -> NonlinearResult:
        N = self.problem.points
        _, _, _, thf, thr = self.unpack(u)
        _, _, _, at_f, at_r, _ = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        res = NonlinearResult(
            velocity=v, success=status == Status.CONVERGED, status=status, message=message, nit=it,
            residual=norm, gmres_iterations=ngm, wall_time=time.perf_counter() - t0,
            theta_f=thf, theta_r=thr, phi_f=(fm, fp), phi_r=(rm, rp),
            neumann_residual=float(np.abs(r[N:]).max()), mean_traction=self.mean_traction,
            state=u.copy(),
        )
        if not (0.0 < thf < math.pi and 0.0 < thr < math.pi) and res.success:
            res.success, res.status = False, Status.NO_SOLUTION
            res.message = f"no travelling wave: liquid angles {math.degrees(thf):.4g}, {math.degrees(thr):.4g} deg"
        return res


class ShuttleworthSolver(NonlinearSolver):
    """Strain-dependent tensions Υ_α(ε): φ and ε both carry explicit jumps at the lines,

        ε(x) = K_f S(x − R) + K_r S(x + R) + ε_c(x),

    and both force balances hold at every node,

        m ⋆ φ = cos φ [Υ φ' cos φ + Υ_ε ε' sin φ + P_y'],
        m ⋆ ε = cos φ [−Υ φ' sin φ + Υ_ε ε' cos φ + P_x'],

    with the exact Neumann balance (Υ at the strained one-sided limits) and the equality of the
    chemical potentials (1+ε)² γ'(ε) across each line. State: φ_c, ε_c, J_f, J_r, K_f, K_r, θ_f, θ_r.
    """

    strain_coupled = True

    # -- state -------------------------------------------------------------
    def unpack_all(self, u):
        N = self.problem.points
        return u[:N], u[N:2 * N], u[2 * N], u[2 * N + 1], u[2 * N + 2], u[2 * N + 3], u[2 * N + 4], u[2 * N + 5]

    def unpack(self, u):
        """(φ_c, J_f, J_r, θ_f, θ_r), the view the base class's helpers use."""
        phic, _, Jf, Jr, _, _, thf, thr = self.unpack_all(u)
        return phic, Jf, Jr, thf, thr

    def _surf(self, eps):
        """Υ, Υ_ε, Υ_εε on the grid for strain eps (SL inside the drop, SV outside)."""
        ins = self.inside
        sv, sl = self.sv, self.sl
        ups = np.where(ins, sl.stress(eps), sv.stress(eps))
        ups_e = np.where(ins, sl.stress_derivative(eps), sv.stress_derivative(eps))
        ups_ee = np.where(ins, 3.0 * sl.g2, 3.0 * sv.g2)
        return ups, ups_e, ups_ee

    def all_fields(self, u):
        phic, epsc, Jf, Jr, Kf, Kr, thf, thr = self.unpack_all(u)
        phi, dphi, mphi, cphi = self._jumped(phic, Jf, Jr)
        eps, deps, meps, ceps = self._jumped(epsc, Kf, Kr)
        at = (self._interp(cphi, self._interp_f), self._interp(cphi, self._interp_r),
              self._interp(ceps, self._interp_f), self._interp(ceps, self._interp_r))
        return phi, eps, dphi, deps, mphi, meps, at, cphi, ceps

    def tips_all(self, u, at):
        _, _, Jf, Jr, Kf, Kr, _, _ = self.unpack_all(u)
        pf, pr, ef, er = at
        bpf, bpr = pf + Jr * self.S_r_at_f, pr + Jf * self.S_f_at_r
        bef, ber = ef + Kr * self.S_r_at_f, er + Kf * self.S_f_at_r
        return ((bpf - 0.5 * Jf, bpf + 0.5 * Jf), (bpr - 0.5 * Jr, bpr + 0.5 * Jr),
                (bef - 0.5 * Kf, bef + 0.5 * Kf), (ber - 0.5 * Kr, ber + 0.5 * Kr))

    def fields(self, u):
        phi, eps, dphi, deps, mphi, meps, at, cphi, ceps = self.all_fields(u)
        return phi, dphi, mphi, at[0], at[1], cphi

    def tips(self, u, at_f, at_r):
        phi_f, phi_r, _, _ = self.tips_all(u, (at_f, at_r, *self._eps_at(u)))
        return phi_f, phi_r

    def _eps_at(self, u):
        epsc = self.unpack_all(u)[1]
        c = self.fft.forward(epsc).copy()
        return self._interp(c, self._interp_f), self._interp(c, self._interp_r)

    # -- residual ------------------------------------------------------------
    def _lines(self, u, at):
        """Neumann (2 + 2) and chemical-potential (1 + 1) residuals at the front and rear lines."""
        _, _, _, _, _, _, thf, thr = self.unpack_all(u)
        phi_f, phi_r, eps_f, eps_r = self.tips_all(u, at)
        return np.concatenate([line_balance("front", self.sv, self.sl, *phi_f, *eps_f, thf),
                               line_balance("rear", self.sl, self.sv, *phi_r, *eps_r, thr)])

    def _balances(self, u):
        """The normal and tangential balances Fy, Fx on the grid, and the fields they came from."""
        _, _, _, _, _, _, thf, thr = self.unpack_all(u)
        fields = self.all_fields(u)
        phi, eps, dphi, deps, mphi, meps = fields[:6]
        ups, ups_e, _ = self._surf(eps)
        cp, sp = np.cos(phi), np.sin(phi)
        py, px = self._traction(thf, thr)
        Fy = mphi - cp * (ups * dphi * cp + ups_e * deps * sp + py)
        Fx = meps - cp * (-ups * dphi * sp + ups_e * deps * cp + px)
        return Fy, Fx, fields

    def residual(self, u):
        phic, epsc, *_, thf, thr = self.unpack_all(u)
        Fy, Fx, fields = self._balances(u)
        at = fields[6]
        N = self.problem.points
        out = np.empty_like(u)
        self.mean_traction = float(Fy.mean()) - self._pull_mean(thf, thr)[0]
        out[:N] = self._gauge(Fy, phic)
        out[N:2 * N] = self._gauge(Fx, epsc)
        out[2 * N:] = self._lines(u, at)
        return out

    def linearisation(self, u):
        _, _, _, _, _, _, thf, thr = self.unpack_all(u)
        phi, eps, dphi, deps, mphi, meps, at, _, _ = self.all_fields(u)
        ups, ups_e, ups_ee = self._surf(eps)
        cp, sp = np.cos(phi), np.sin(phi)
        py, px = self._traction(thf, thr)
        A = ups * dphi * cp + ups_e * deps * sp + py
        B = -ups * dphi * sp + ups_e * deps * cp + px
        return dict(phi=phi, eps=eps, dphi=dphi, deps=deps, ups=ups, ups_e=ups_e, ups_ee=ups_ee, cp=cp, sp=sp,
                    A=A, B=B, at=at, thf=thf, thr=thr, tips=self.tips_all(u, at))

    def jvp(self, u, du, cache=None):
        if cache is None:
            cache = self.linearisation(u)
        c = cache
        N = self.problem.points
        dphic, depsc, dJf, dJr, dKf, dKr, dthf, dthr = self.unpack_all(du)
        dphi, ddphi, mdphi, cphi = self._jumped(dphic, dJf, dJr)
        deps, ddeps, mdeps, ceps = self._jumped(depsc, dKf, dKr)
        dpy, dpx = self._traction_lin(c["thf"], c["thr"], dthf, dthr)
        ups, ue, uee, cp, sp = c["ups"], c["ups_e"], c["ups_ee"], c["cp"], c["sp"]
        phid, epsd = c["dphi"], c["deps"]
        dA = (ue * deps * phid * cp + ups * ddphi * cp - ups * phid * sp * dphi
              + uee * deps * epsd * sp + ue * ddeps * sp + ue * epsd * cp * dphi + dpy)
        dB = (-ue * deps * phid * sp - ups * ddphi * sp - ups * phid * cp * dphi
              + uee * deps * epsd * cp + ue * ddeps * cp - ue * epsd * sp * dphi + dpx)
        dFy = mdphi + sp * dphi * c["A"] - cp * dA
        dFx = mdeps + sp * dphi * c["B"] - cp * dB
        out = np.empty_like(du)
        out[:N] = self._gauge(dFy, dphic)
        out[N:2 * N] = self._gauge(dFx, depsc)
        ip = (self._interp(cphi, self._interp_f), self._interp(cphi, self._interp_r),
              self._interp(ceps, self._interp_f), self._interp(ceps, self._interp_r))
        out[2 * N:] = self._lines_lin(c, ip, dJf, dJr, dKf, dKr, dthf, dthr)
        return out

    def _lines_lin(self, c, ip, dJf, dJr, dKf, dKr, dthf, dthr):
        """Linearised Neumann and chemical-potential rows for the values of δφ_c, δε_c at the lines."""
        thf, thr = c["thf"], c["thr"]
        d_fm = ip[0] + dJr * self.S_r_at_f - 0.5 * dJf
        d_fp = ip[0] + dJr * self.S_r_at_f + 0.5 * dJf
        d_rm = ip[1] + dJf * self.S_f_at_r - 0.5 * dJr
        d_rp = ip[1] + dJf * self.S_f_at_r + 0.5 * dJr
        d_efm = ip[2] + dKr * self.S_r_at_f - 0.5 * dKf
        d_efp = ip[2] + dKr * self.S_r_at_f + 0.5 * dKf
        d_erm = ip[3] + dKf * self.S_f_at_r - 0.5 * dKr
        d_erp = ip[3] + dKf * self.S_f_at_r + 0.5 * dKr
        (fm, fp), (rm, rp), (efm, efp), (erm, erp) = c["tips"]
        sv, sl = self.sv, self.sl

        def dmu(e, ea):
            return 2 * (1 + ea) * float(e.energy_derivative(ea)) + (1 + ea) ** 2 * e.g2

        a_p, a_m = float(sv.stress(efp)), float(sl.stress(efm))
        a_pe, a_me = float(sv.stress_derivative(efp)), float(sl.stress_derivative(efm))
        b_p, b_m = float(sl.stress(erp)), float(sv.stress(erm))
        b_pe, b_me = float(sl.stress_derivative(erp)), float(sv.stress_derivative(erm))
        return np.array([
            a_pe * d_efp * math.cos(fp) - a_p * math.sin(fp) * d_fp
            - a_me * d_efm * math.cos(fm) + a_m * math.sin(fm) * d_fm + math.sin(thf) * dthf,
            a_pe * d_efp * math.sin(fp) + a_p * math.cos(fp) * d_fp
            - a_me * d_efm * math.sin(fm) - a_m * math.cos(fm) * d_fm + math.cos(thf) * dthf,
            dmu(sv, efp) * d_efp - dmu(sl, efm) * d_efm,
            b_pe * d_erp * math.cos(rp) - b_p * math.sin(rp) * d_rp
            - b_me * d_erm * math.cos(rm) + b_m * math.sin(rm) * d_rm - math.sin(thr) * dthr,
            b_pe * d_erp * math.sin(rp) + b_p * math.cos(rp) * d_rp
            - b_me * d_erm * math.sin(rm) - b_m * math.cos(rm) * d_rm + math.cos(thr) * dthr,
            dmu(sl, erp) * d_erp - dmu(sv, erm) * d_erm,
        ])

    def preconditioner(self, u, cache):
        """Fourier-diagonal blocks m − iqῩ (φ) and m − iqῩ_ε (ε), exact Schur complement for the 6 scalars."""
        N = self.problem.points
        cp2 = cache["cp"] ** 2
        ops = [self._diagonal_operator(cache["ups"] * cp2), self._diagonal_operator(cache["ups_e"] * cp2)]
        fft = self.fft

        def a_inv(r):
            out = np.empty_like(r)
            out[:N] = fft.backward(fft.forward(r[:N]) / ops[0]).copy()
            out[N:] = fft.backward(fft.forward(r[N:]) / ops[1]).copy()
            return out

        rf, rr = self._rvec_f, self._rvec_r

        def c_apply(y):
            yp, ye = y[:N], y[N:]
            return self._lines_lin(cache, (rf @ yp, rr @ yp, rf @ ye, rr @ ye), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

        return self._schur(u, cache, a_inv, c_apply, 6)

    def initial_state(self, theta_guess: float | None = None) -> np.ndarray:
        """Zero strain, the zero-strain Neumann jumps, Young's angle (clipped into (0, π))."""
        N = self.problem.points
        base = super().initial_state(theta_guess)
        u = np.zeros(2 * N + 6)
        u[2 * N:2 * N + 2] = base[N:N + 2]
        u[2 * N + 4:] = np.clip(base[N + 2:], 0.05, math.pi - 0.05)
        return u

    def strain(self, u) -> tuple[np.ndarray, float]:
        """The solved strain on the grid and the discarded mean tangential traction."""
        _, Fx, fields = self._balances(u)
        thf, thr = self.unpack_all(u)[6:]
        return fields[1], float(Fx.mean()) - self._pull_mean(thf, thr)[1]

    def eps_hat(self, u):
        """Continuous Fourier coefficients of ε over one period (exact jump coefficients)."""
        _, epsc, _, _, Kf, Kr, _, _ = self.unpack_all(u)
        return self._hat(epsc, Kf, Kr)

    def residual_scale(self, u) -> float:
        phi, eps, dphi, deps, mphi, meps, *_ = self.all_fields(u)
        ups, ups_e, _ = self._surf(eps)
        return float(max(np.abs(mphi).max(), np.abs(meps).max(), np.abs(ups * dphi).max(),
                         np.abs(ups_e * deps).max(), 1.0))

    def _result(self, v, u, r, norm, it, ngm, t0, status, message) -> NonlinearResult:
        N = self.problem.points
        _, _, _, _, _, _, thf, thr = self.unpack_all(u)
        phi, eps, *_rest = self.all_fields(u)
        at = _rest[4]
        (fm, fp), (rm, rp), ef, er = self.tips_all(u, at)
        res = NonlinearResult(
            velocity=v, success=status == Status.CONVERGED, status=status, message=message, nit=it,
            residual=norm, gmres_iterations=ngm, wall_time=time.perf_counter() - t0,
            theta_f=thf, theta_r=thr, phi_f=(fm, fp), phi_r=(rm, rp), eps_f=ef, eps_r=er,
            neumann_residual=float(np.abs(r[2 * N:]).max()), mean_traction=self.mean_traction,
            state=u.copy(),
        )
        if res.success:
            lowest = float(min(np.min(eps), *ef, *er))
            if not 1.0 + lowest > 0.0:
                res.success, res.status = False, Status.NO_SOLUTION
                res.message = (f"no solution: the surface is compressed to 1 + eps = {1 + lowest:.3g} <= 0 "
                               "(MODEL.md section 9)")
            elif (soft := self.softening(eps, ef, er)) is not None:
                res.success, res.status = False, Status.NO_SOLUTION
                res.message = f"no solution: {soft[0]}: {soft[1]} (docs/model.md)"
            elif not (0.0 < thf < math.pi and 0.0 < thr < math.pi):
                res.success, res.status = False, Status.NO_SOLUTION
                res.message = (f"no travelling wave: liquid angles {math.degrees(thf):.4g}, "
                               f"{math.degrees(thr):.4g} deg, outside (0, 180)")
        elif (soft := self.softening(eps, ef, er)) is not None:
            res.message = f"{message}; the last iterate has {soft[0]}, the surface may wrinkle"
        return res

    def softening(self, eps, eps_f, eps_r) -> tuple[str, str] | None:
        """(what, why) if the strain field makes a surface wrinkle (SurfaceEnergy.instability) anywhere on
        the surface or at a line's one-sided limits, else None: no smooth ridge exists there."""
        sides = ((self.sl, eps[self.inside], "SL"), (self.sv, eps[~self.inside], "SV"),
                 (self.sl, np.array([eps_f[0], eps_r[1]]), "SL"), (self.sv, np.array([eps_f[1], eps_r[0]]), "SV"))
        for surface, e, name in sides:
            found = surface.instability(e)
            if found is None:
                continue
            kind, j = found
            if kind == "stress":
                return (f"Upsilon_{name} = {float(surface.stress(e[j])):.3g} gamma <= 0 at eps = {e[j]:.3g}",
                        "a surface under compression wrinkles")
            return (f"dUpsilon_{name}/deps = {float(surface.stress_derivative(e[j])):.3g} gamma <= 0 at "
                    f"eps = {e[j]:.3g}", "a surface stress that falls with stretching wrinkles")
        return None


# ---------------------------------------------------------------------------
# continuation in the parameters, for a static state Newton cannot reach directly
# ---------------------------------------------------------------------------

HOMOTOPY_MIN_STEP = 1.0 / 64.0   # smallest step of the homotopy parameter before giving up
HOMOTOPY_NEWTON = 15             # Newton iterations allowed per homotopy step
TENSION_SHIFT = 3.0              # γ added to both solid tensions at the start of a constant-tension homotopy


def _homotopy(problem: NonlinearProblem):
    """The start and the path of a continuation in the parameters to `problem` (t = 1).
    With a Shuttleworth effect: γ_α,t(ε) = γ⁰ + t(γ¹ε + ½γ²ε²), from constant tensions γ⁰ (which close a
    triangle whenever Young's angle exists and γ_SV⁰ + γ_SL⁰ ≥ γ), mapped into the strain unknowns with the passive strain
    and no strain jump. With constant tensions: Υ_α + (1 − t)·TENSION_SHIFT, which keeps |Υ_SV − Υ_SL| and
    so the triangle, from a stiffer, flatter ridge."""
    sv, sl = problem.sv, problem.sl
    if sv.has_shuttleworth or sl.has_shuttleworth:
        def at(t):
            return (SurfaceEnergy(sv.g0, t * sv.g1, t * sv.g2), SurfaceEnergy(sl.g0, t * sl.g1, t * sl.g2))
        return at, NonlinearSolver(replace(problem, sv=SurfaceEnergy(sv.g0), sl=SurfaceEnergy(sl.g0)))

    def at(t):
        return (SurfaceEnergy(sv.g0 + (1.0 - t) * TENSION_SHIFT), SurfaceEnergy(sl.g0 + (1.0 - t) * TENSION_SHIFT))
    return at, NonlinearSolver(replace(problem, sv=at(0.0)[0], sl=at(0.0)[1]))


def static_by_continuation(solver: NonlinearSolver) -> tuple[NonlinearResult, float]:
    """The static state of `solver` by continuation in the parameters (see _homotopy), with steps in t
    doubled after a success and halved after a failure; returns the last result and the t reached."""
    p = solver.problem
    at, start = _homotopy(p)
    first = start.solve(0.0)
    if not first.success:
        return first, 0.0
    u = first.state
    if solver.strain_coupled:   # constant tensions → (φ_c, ε_c, J, K = 0, θ)
        N = p.points
        eps, _ = start.strain(u)
        u = np.concatenate([u[:N], eps, u[N:N + 2], [0.0, 0.0], u[N + 2:]])
    t, step, res = 0.0, 0.25, first
    while t < 1.0:
        trial = min(1.0, t + step)
        sv, sl = at(trial)   # at t = 1 the problem's own surfaces
        stage = type(solver)(replace(p, sv=sv, sl=sl, max_newton=min(p.max_newton, HOMOTOPY_NEWTON)))
        got = stage.solve(0.0, u)
        if got.success:
            t, u, res, step = trial, got.state, got, 2.0 * step
        else:
            res, step = got, 0.5 * step
            if step < HOMOTOPY_MIN_STEP:
                break
    return res, t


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
    cross: bool = True         # a solve at 2R₀ with Δ/2: how the resolution correction varies with R

    def points(self, half_width: float, spacing: float) -> int:
        """Even grid size for a drop of half-width R at spacing Δ."""
        n = int(round(self.period_ratio * half_width / spacing))
        return n + (n % 2)

    @property
    def largest_half_width(self) -> float:
        """Half-width of the ladder's largest drop, R₀·2^(levels−1)."""
        return self.half_width * 2 ** (self.levels - 1)

    @property
    def largest_points(self) -> int:
        """Grid points of the largest drop, the ladder's biggest grid."""
        return self.points(self.largest_half_width, self.spacing)


def auto_ladder(n: float, upsilon_sv: float, upsilon_sl: float, v_max: float, max_points: int = 2**17) -> Ladder:
    """A ladder that resolves the static ridge and, within ``max_points`` on the largest drop, the
    dynamic one at speed v_max; what the grid cannot resolve, the tail correction carries. The spacing
    is the static one halved k times, so that nearby speeds share a ladder (and a continuation)."""
    U = max(upsilon_sv, upsilon_sl)
    ridge = max(0.5 * U, 0.5)
    R0 = 20.0 * ridge
    base = ridge / 100.0
    spacing = base
    if v_max > 0.0:   # the dynamic crossover wavenumber q_c = (2vⁿ/Υ)^{1/(1−n)}, in logs (n → 1)
        log2_qc = (1.0 + n * math.log2(v_max) - math.log2(U)) / (1.0 - n)
        log2_ratio = math.log2(base / 0.2) + log2_qc   # log₂(base / needed spacing 0.2/q_c)
        if log2_ratio > 0.0:
            spacing = base / 2.0 ** min(math.ceil(log2_ratio), 60)
    ladder = Ladder(R0, spacing)
    floor = ladder.period_ratio * ladder.largest_half_width / max_points
    if spacing < floor:
        spacing = base / 2.0 ** math.floor(math.log2(base / floor)) if floor < base else base
    return Ladder(R0, spacing)


@dataclass
class LineEstimate:
    """An extrapolated isolated-line quantity with its error estimate."""

    value: float
    error: float


def resolution_orders(n: float) -> tuple[float, float]:
    """Powers of Δ in the tail-corrected resolution error: the tip cusp's 1 − n (what the tail model
    leaves of it) and the next of 2(1 − n) (its square, the nonlinearity) and 1 (the smooth part),
    the smaller one at least a quarter above the first."""
    p1 = 1.0 - n
    p2 = min(x for x in (2.0 * p1, 1.0, 2.0) if x >= 1.25 * p1)
    return p1, p2


POWER_GAP = 0.25   # powers of Δ closer than this: spacings a factor 2 apart do not tell them apart


def resolution_separable(n: float) -> bool:
    """Whether the two powers (p₁, p₂) lie POWER_GAP apart or more (n ≤ ¾), so that the exact
    two-power fit is well conditioned."""
    p1, p2 = resolution_orders(n)
    return p2 - p1 >= POWER_GAP


def resolution_third(n: float) -> tuple[float, bool] | None:
    """The third term of the resolution error, (power, with ln Δ): the next of 2(1 − n), 1, 3(1 − n),
    2 at least a quarter above p₂; where another of them lies within a quarter of p₂ (they coincide
    at n = ½: the cusp's square and the smooth part), the pair acts as Δ^{p₂} ln Δ, and that is the
    term (measured at 100 v*, docs/method.md: with Δ^{3/2} instead the fits drift). None where the
    powers lie closer than ¼ to each other (n > ¾: 1 − n, 2(1 − n), 3(1 − n) → 0), which no fit
    on four spacings a factor 2 apart tells apart."""
    p1, p2 = resolution_orders(n)
    powers = sorted((2.0 * p1, 1.0, 3.0 * p1, 2.0))
    others = list(powers)
    others.remove(min(powers, key=lambda x: abs(x - p2)))   # the one p₂ is
    if any(abs(x - p2) < 0.25 * p2 for x in others):
        third = (p2, True)
    else:
        third = (min(x for x in powers if x >= 1.25 * p2), False)
    if not resolution_separable(n) or (not third[1] and third[0] - p2 < POWER_GAP):
        return None
    return third


def resolution_correction(values, orders, exact: bool = False,
                          third: tuple[float, bool] | None = None) -> tuple[float, float]:
    """Correction Q* − Q(Δ) and its error from Q(Δ), Q(Δ/2)[, Q(Δ/4)[, Q(Δ/8)]] with the known powers
    (p₁, p₂) and, on four spacings, the ``third`` term (:func:`resolution_third`).

    With three spacings Q = Q* + aΔ^{p₁} + bΔ^{p₂} is solved exactly, and the error is the change
    against the one-power fit of the two finest, |b|-sized. That holds only where the expansion does:
    the differences shrinking monotonically with the second power smaller than the first on the
    finest grid. Otherwise (and with two spacings) the first power alone gives the correction, and
    its error is the larger of the step and the last difference. ``exact`` takes the two-power
    solution whatever the checks say: the common ground on which two tail models are compared.
    With four spacings the three terms are solved exactly and the error is the change against the
    two-power fit of the finest three; where that change exceeds the two-power fit's own error, or
    the third term outweighs the first on the finest grid, the two-power fit stands.
    """
    q = [float(x) for x in values]
    if len(q) < 2:
        return 0.0, 0.0
    if len(q) >= 4 and third is not None:
        two, err2 = resolution_correction(q[-3:], orders, exact)
        two += q[-3] - q[0]
        sc = 2.0 ** -np.arange(4.0)   # Δ_j / Δ of the finest four
        t3 = sc ** third[0] * (np.log(sc) if third[1] else 1.0)
        c = np.linalg.solve(np.column_stack([np.ones(4), sc ** orders[0], sc ** orders[1], t3]), q[-4:])
        three = float(c[0]) - q[0]
        first, last = c[1] * sc[-1] ** orders[0], c[3] * t3[-1]
        if exact or (abs(last) < abs(first) and abs(three - two) <= err2):
            return three, abs(three - two)
        return two, err2
    p1, p2 = orders
    r1, r2 = 2.0 ** -p1, 2.0 ** -p2
    d = np.diff(q)
    one = d[-1] / (2.0**p1 - 1.0)          # the first power alone, from the finest two
    if len(q) == 2:
        return q[-1] + one - q[0], abs(one)
    d1, d2 = d[-2], d[-1]
    monotone = d1 != 0.0 and d2 != 0.0 and np.sign(d1) == np.sign(d2) and abs(d2) < abs(d1)
    # differences of aΔ^p₁ + bΔ^p₂ on Δ, Δ/2, Δ/4 (Δ = 1): d_j = a r₁^j (r₁ − 1) + b r₂^j (r₂ − 1)
    A = np.array([[r1 - 1.0, r2 - 1.0], [r1 * (r1 - 1.0), r2 * (r2 - 1.0)]])
    a, b = np.linalg.solve(A, [d1, d2])
    first, second = a * r1**2, b * r2**2   # the two terms on the finest grid
    if exact or (monotone and abs(second) < abs(first)):
        return -first - second + q[-1] - q[0], abs(first + second + one)
    if monotone:
        return q[-1] + one - q[0], max(abs(one), abs(d2))
    return q[-1] - q[0], max(abs(d1), abs(d2))


def correction_at_large_r(corr: float, err: float, d_small: float, d_large: float,
                          power: float) -> tuple[float, float]:
    """The resolution correction C(R₀) carried to R → ∞: C(2R₀) = C(R₀)·D(2R₀)/D(R₀) from the first
    differences D = Q(Δ/2) − Q(Δ) on both drops, then one step in the far field's leading power,
    whose size is added to the error."""
    c_large = corr * d_large / d_small if d_small != 0.0 else corr
    step = (c_large - corr) / (2.0**power - 1.0)
    if not math.isfinite(c_large + step):
        return corr, err
    return c_large + step, err + abs(step)


def far_field_exponents(n: float) -> tuple[float, ...]:
    """Powers of 1/R in the error of a drop without the drop's own traction, at L = 4R: the odd
    (elastic) parts of the other line's field and of the images cancel at each line, which leaves the
    viscoelastic wake's R^{−(1+n)}, R^{−(1+2n)}, … and the lines' dipoles' R^{−2}; powers closer than
    a quarter to the one before are folded into it."""
    out = [1.0 + n]
    for p in sorted((1.0 + 2.0 * n, 2.0, 1.0 + 3.0 * n, 2.0 + n, 3.0)):
        if len(out) < 3 and p >= out[-1] + 0.25:
            out.append(p)
    return tuple(out)


def extrapolate_in_r(radii, values, n: float) -> LineEstimate:
    """Q(R) = Q∞ + Σ c_k R^{−p_k}: fit on all levels; the error is the change against the fit with one
    power fewer on the largest drops."""
    R = np.asarray(radii, dtype=float)
    Q = np.asarray(values, dtype=float)
    exps = far_field_exponents(n)

    def fit(r, q, powers):
        A = np.column_stack([np.ones_like(r)] + [(r / r[0]) ** -p for p in powers])
        return float(np.linalg.solve(A, q)[0]) if A.shape[0] == A.shape[1] else float(
            np.linalg.lstsq(A, q, rcond=None)[0][0])

    m = min(len(R) - 1, len(exps))
    best = fit(R, Q, exps[:m])
    lower = fit(R[1:], Q[1:], exps[: m - 1]) if m >= 2 else Q[-1]
    return LineEstimate(best, abs(best - lower))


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
                 drop_traction: bool = False):
        self.n, self.sv, self.sl, self.ladder = n, sv, sl, ladder
        self.u_sv, self.u_sl = float(sv.stress(0.0)), float(sl.stress(0.0))
        nR = ladder.levels
        grids = [(ladder.half_width * 2**k, ladder.spacing) for k in range(nR)]
        self.cross_level = None   # (2R₀, Δ/2), before the refinements so that the last grid is the finest
        if ladder.cross and ladder.refine and nR >= 2:
            self.cross_level = len(grids)
            grids.append((2.0 * ladder.half_width, 0.5 * ladder.spacing))
        self.refined_levels = list(range(len(grids), len(grids) + int(ladder.refine)))   # (R₀, Δ/2^j)
        for j in range(1, int(ladder.refine) + 1):
            grids.append((ladder.half_width, ladder.spacing / 2**j))
        self.grids = grids
        self.shuttleworth = sv.has_shuttleworth or sl.has_shuttleworth
        cls = ShuttleworthSolver if self.shuttleworth else NonlinearSolver
        self.solvers = [
            cls(NonlinearProblem(n, sv, sl, R, ladder.period_ratio * R, ladder.points(R, dx), fft,
                                 drop_traction=drop_traction))
            for R, dx in grids
        ]
        self.static: list[NonlinearResult] = []
        self.at = 0.0   # the speed of the continuation states
        self.continued_levels = 0
        self._states: list[np.ndarray | None] = [None] * len(grids)

    def _tail(self, v: float, amplitude: float, tension: float, q_cut: float) -> float:
        """Mean shift carried above q_cut by a tip whose cusp is `amplitude` × (the linear theory's
        J/Υ): the linear theory's rotation tail with tension Υ_eff and pull f = −amplitude Υ_eff²."""
        from .linear import LinearProblem, LinearTheory

        theory = LinearTheory(LinearProblem(self.n, tension, 0.5 * math.pi, force=-amplitude * tension**2,
                                            rtol=1e-8))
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
        res = solver.solve(v, self._states[k])
        if not res.success:
            self._explain(res)
            return res
        self._states[k] = res.state
        return self._post(k, v, res, "weighted")

    def _explain(self, res: NonlinearResult) -> None:
        """A Shuttleworth solve that did not converge because the strained tensions close no Neumann
        triangle is a point without solution (MODEL.md section 9): say so."""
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

    def _post(self, k: int, v: float, res: NonlinearResult, model: str) -> LevelSolve:
        """Tail-corrected line quantities of one raw solve; `model` is "weighted" (each cusp by its
        share of the jump's singular stress) or "mean" (the two sides alike), for the model spread."""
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
        t_f = self._tail(v, af, uf, qn)
        t_r = self._tail(-v, ar, ur, qn)
        # strain: the mean of ε± shifts like φ's (front −t, rear +t); nothing to shift without coupling
        s_f = self._tail(v, bf, wf, qn) if self.shuttleworth else 0.0
        s_r = self._tail(-v, br, wr, qn) if self.shuttleworth else 0.0
        dthp = solver.dissipation_angle(res.state, st.state) + 0.5 * (t_f - t_r)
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
        front.update(delta_theta=front["theta"] - st.theta_f, delta_rotation=front["rotation"] - st.rotation_f,
                     delta_theta_s=front["theta_s"] - st.theta_s_f)
        rear = dict(delta_theta_p=-dthp, **lines["rear"])
        rear.update(delta_theta=rear["theta"] - st.theta_r, delta_rotation=rear["rotation"] - st.rotation_r,
                    delta_theta_s=rear["theta_s"] - st.theta_s_r)
        return LevelSolve(res, front, rear)

    def prepare(self) -> NonlinearResult | None:
        """Static solves of every level; returns the first failure, if any."""
        self.static = []
        self.continued_levels = 0   # levels whose static state needed continuation in the parameters
        c = self.sv.g0 - self.sl.g0
        if abs(c) >= 1.0:
            kind = "0" if c > 0 else "180 deg"
            return NonlinearResult(0.0, False, Status.NO_SOLUTION,
                                   f"no travelling wave: Young's angle is {kind} (gamma_SV0 - gamma_SL0 = {c:.6g} gamma): "
                                   "the static line has theta -> " + ("0" if c > 0 else "pi") + ", and a "
                                   + ("receding" if c > 0 else "advancing") + " line would need theta outside (0, pi)")
        for k, solver in enumerate(self.solvers):
            res = solver.solve(0.0)
            if not res.success and res.status != Status.NO_SOLUTION:   # not (yet) proven to have none
                cont, reached = static_by_continuation(solver)
                if cont.success:
                    res = cont
                    self.continued_levels += 1
                else:   # judged on the direct solve's last iterate, once the continuation failed too
                    self._explain(res)
                    what = "Shuttleworth coefficients" if self.shuttleworth else "solid tensions"
                    res.message = (f"{res.message}; continuation in the {what} stopped at t = {reached:.3g} "
                                   f"of 1 ({cont.message})")
            if not res.success:
                return res
            self.static.append(res)
            self._states[k] = res.state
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

    def restart(self) -> None:
        """Start the next continuation from the static solutions."""
        self._states = [s.state for s in self.static]
        self.at = 0.0

    def snapshot(self) -> tuple[list, float]:
        """The current continuation states and their speed, to come back to after a failed solve."""
        return list(self._states), self.at

    def resume(self, snap: tuple[list, float]) -> None:
        """Continue from a snapshot."""
        self._states, self.at = list(snap[0]), snap[1]

    def _extrapolate(self, levels, exact: bool = False) -> dict:
        """R → ∞ fit over the ladder's drops at Δ, plus the resolution correction measured at R₀ and
        carried to R → ∞ with the solve at 2R₀ (:func:`correction_at_large_r`); ``exact``: the
        two-power resolution fit without its fallbacks (:func:`resolution_correction`)."""
        nR = self.ladder.levels
        orders, third = resolution_orders(self.n), resolution_third(self.n)
        p_far = far_field_exponents(self.n)[0]
        lines = {}
        for line in ("front", "rear"):
            est = {}
            for key in getattr(levels[0], line):
                series = [getattr(levels[k], line)[key] for k in range(nR)]
                ext = extrapolate_in_r([g[0] for g in self.grids[:nR]], series, self.n)
                if self.refined_levels:
                    fine = [series[0]] + [getattr(levels[k], line)[key] for k in self.refined_levels]
                    corr, err = resolution_correction(fine, orders, exact, third)
                    if self.cross_level is not None:
                        d_large = getattr(levels[self.cross_level], line)[key] - series[1]
                        corr, err = correction_at_large_r(corr, err, fine[1] - fine[0], d_large, p_far)
                    ext = LineEstimate(ext.value + corr, ext.error + err)
                est[key] = ext
            lines[line] = est
        return lines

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

    def solve(self, v: float):
        """(front, rear) dicts of LineEstimate per quantity, the level solves, or a failed NonlinearResult."""
        levels = []
        for k in range(len(self.solvers)):
            out = self._level(k, v)
            if isinstance(out, NonlinearResult):
                return out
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
        return lines["front"], lines["rear"], levels

    def profile(self, max_period_points: int = 2048):
        """Profiles of the last solve: windows of ±5 ridge sizes around each line at full resolution on
        the largest drop, and its whole period thinned. Errors: the change from the next smaller drop
        plus the rotation the grid cannot carry (the tail), which bounds the near-tip error."""
        from .results import Profile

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


EPS_UNDEFINED_CONSTANT = (
    "without a Shuttleworth effect the strain has no one-sided limits at the line: it diverges "
    "like log^2|x| at v = 0 and jumps for v > 0 (MODEL.md section 5)"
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


def continuation_branches(velocities) -> list[list[float]]:
    """The speeds in continuation order: v >= 0 by growing v, then v < 0 by growing |v|."""
    pos = sorted((float(v) for v in velocities if v >= 0), key=abs)
    neg = sorted((float(v) for v in velocities if v < 0), key=abs)
    return [b for b in (pos, neg) if b]


def solve_chain(solver: IsolatedLineSolver, speeds, failure: NonlinearResult | None = None):
    """PointResults of one continuation chain: from the static state (``solver.prepare()`` done,
    ``failure`` its outcome) through ``speeds`` in the order given, each solve started from the last."""
    if failure is None:
        solver.restart()
    for v in speeds:
        yield solve_point(solver, v, failure)


CONTINUATION_STEPS = 4   # intermediate speeds of a retry by continuation
ABSOLUTE_TOLERANCE = 1e-7   # rad: below this an error estimate meets any relative tolerance
MAX_REFINED_POINTS = 2**19  # largest drop's grid when a point refines to meet its tolerance
DEEP_REFINE = 3             # spacings below Δ at R₀ once a point misses its tolerance (three-term fit)


def error_excess(point, tolerance: float) -> float:
    """How far a converged point's error estimates exceed the tolerance: the largest ratio of
    error to max(tolerance × |value|, 1e-7 rad) over Δθ and θ_S of both lines (≤ 1: met)."""
    worst = 0.0
    for line in (point.front, point.rear):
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


def _attempt(solver: IsolatedLineSolver, v: float):
    try:
        return solver.solve(v)
    except Exception as exc:  # one bad point must not stop a sweep
        return NonlinearResult(v, False, Status.ERROR, f"{type(exc).__name__}: {exc}")


def continuation_speeds(start: float, v: float, steps: int = CONTINUATION_STEPS) -> list[float]:
    """Intermediate speeds from ``start`` (a converged speed) towards v: geometric when both have one
    sign, else v/2^steps … v/2."""
    if start != 0.0 and (start > 0) == (v > 0):
        return [start * (v / start) ** (j / (steps + 1)) for j in range(1, steps + 1)]
    return [v / 2.0 ** (steps - j) for j in range(steps)]


def solve_with_retries(solver: IsolatedLineSolver, v: float):
    """A solve at v from the last converged state; if it fails, again from the static state, then by
    continuation in v from the last converged speed, before giving up. Returns (outcome, the number
    of retries used); after a failure the solver continues from the last converged state."""
    snap = solver.snapshot()
    got = _attempt(solver, v)
    if not isinstance(got, NonlinearResult):
        return got, 0
    first = got
    if snap[1] != 0.0:
        solver.restart()
        got = _attempt(solver, v)
        if not isinstance(got, NonlinearResult):
            return got, 1
    solver.resume(snap)
    for step in continuation_speeds(snap[1], v):
        if isinstance(_attempt(solver, step), NonlinearResult):
            break
    else:
        got = _attempt(solver, v)
        if not isinstance(got, NonlinearResult):
            return got, 2
    solver.resume(snap)
    first.message = (f"{first.message}; also failed from the static state and by continuation from "
                     f"v = {snap[1]:g} v* in {CONTINUATION_STEPS} steps")
    return first, 2


def _root_gap(line: str, sv: SurfaceEnergy, sl: SurfaceEnergy, result) -> float:
    """Distance from ε⁺ to the nearest other strain with the same chemical potential as ε⁻ (the
    cubic μ₊(ε) = μ₋(ε⁻) can have up to three admissible roots); inf if it has no other."""
    plus, minus = _sides(line, sv, sl)
    roots = plus.strains_at_potential(float(minus.chemical_potential(result.eps_minus)))
    others = np.abs(roots - result.eps_plus)
    others = others[others > 1e-9 * (1.0 + abs(result.eps_plus))]
    return float(others.min()) if others.size else math.inf


def solve_point(solver: IsolatedLineSolver, v: float, failure: NonlinearResult | None = None):
    """The PointResult of one speed, started from the solver's current states (the last speed's)."""
    from .results import LineResult, PointResult

    t0 = time.perf_counter()
    point = PointResult(velocity=float(v))
    if failure is not None:
        point.failed(failure.status, failure.message)
    else:
        got, retries = solve_with_retries(solver, float(v))
        if isinstance(got, NonlinearResult):
            point.failed(got.status, f"{got.message} (v = {v:g} v*)")
        else:
            front, rear, levels = got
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
                if solver.shuttleworth:
                    gap = _root_gap(name, solver.sv, solver.sl, line)
                    point.diagnostics[f"root_gap_{name}"] = gap
                    err = est["eps_plus"].error + est["eps_minus"].error
                    if gap < 10.0 * err:
                        point.failed(Status.NOT_CONVERGED,
                                     f"another root of the chemical-potential condition at the {name} line "
                                     f"lies {gap:.2g} from eps+ = {line.eps_plus:.4g}, within ten error "
                                     f"estimates ({err:.2g}): the branch is ambiguous and none "
                                     "is chosen (MODEL.md section 9)")
                        break
                if not 0.0 < line.theta < math.pi:
                    outside = max(-line.theta, line.theta - math.pi)
                    err = est["theta"].error
                    angle = f"{math.degrees(line.theta):.4g} ± {math.degrees(err):.2g} deg"
                    if outside > 3.0 * err:
                        point.failed(Status.NO_SOLUTION,
                                     f"no travelling wave: the {name} liquid angle is {angle}, outside (0, 180)")
                    else:   # an extrapolation gone astray is not evidence against a solution
                        point.failed(Status.NOT_CONVERGED,
                                     f"the {name} liquid angle {angle} is outside (0, 180) by less than three "
                                     "error estimates: not resolved")
                    break
    point.wall_time = time.perf_counter() - t0
    return point
