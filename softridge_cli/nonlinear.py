"""Nonlinear travelling wetting ridge on a periodic half-space (MODEL.md sections 3–6).

Stage 1: constant surface tensions (no Shuttleworth effect). The surface angle is
split into explicit jumps at the contact lines x = ±R and a continuous periodic
remainder,

    φ(x) = J_f S(x − R) + J_r S(x + R) + φ_c(x),

with S the zero-mean periodic sawtooth of unit jump. The unknowns are φ_c on the
grid, the jumps J_f, J_r and the liquid angles θ_f, θ_r. The equations are the
normal force balance at every grid point, with its mean (the q = 0 traction that
the half-space cannot carry) discarded and replaced by the gauge mean φ_c = 0,

    (m ⋆ φ)(x) = cos φ · d/dx [Υ sin φ + P_y],   m(q) = −2i sgn(q) μ(−qv),

and the exact Neumann vector balance at both lines (four equations). Neumann
makes Υt + P continuous, so the derivative carries no delta function. Newton's
method with GMRES; the preconditioner is the Fourier-diagonal operator
m(q) − iqῩ for the field with an exact Schur complement for the four scalars.

Grid: x_j = −L/2 + (j + ½)Δ with R an integer multiple of Δ, so the lines sit
midway between nodes at every resolution of a doubling ladder.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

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

    def __post_init__(self) -> None:
        if not 0.0 < self.n < 1.0:
            raise ValueError(f"n = {self.n} must lie in (0, 1)")
        if self.sv.has_shuttleworth or self.sl.has_shuttleworth:
            raise ValueError("the Shuttleworth effect is not available in this solver stage")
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
    neumann_residual: float = math.nan
    mean_traction: float = math.nan   # the discarded q = 0 part of the normal force balance
    far_phi: float = math.nan         # φ at x = −L/2, farthest from the drop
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


def _t(phi):
    return np.cos(phi), np.sin(phi)


class NonlinearSolver:
    """Newton–Krylov solver of a :class:`NonlinearProblem`; the FFT plan and grid are built once."""

    def __init__(self, problem: NonlinearProblem):
        self.problem = p = problem
        N = p.points
        if N % 2:
            raise ValueError("points must be even")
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
        self.ups = np.where(self.inside, p.sl.g0 + p.sl.g1, p.sv.g0 + p.sv.g1)
        self.u_sv, self.u_sl = float(p.sv.stress(0.0)), float(p.sl.stress(0.0))
        self.S_f = self._sawtooth(self.x - R)
        self.S_r = self._sawtooth(self.x + R)
        self.S_f_at_r = float(self._sawtooth(np.array([-2.0 * R]))[0])   # S_f evaluated at x = −R
        self.S_r_at_f = float(self._sawtooth(np.array([2.0 * R]))[0])    # S_r evaluated at x = +R
        # Fourier interpolation weights: φ_c(x0) = Σ w_k c_k
        self._interp_f = self._interp_weights(R)
        self._interp_r = self._interp_weights(-R)
        self._interp_far = self._interp_weights(-0.5 * L)
        self._alt = np.where(np.arange(N) % 2 == 0, 1.0, -1.0)   # the Nyquist mode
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

    def fields(self, u):
        """φ, φ', m ⋆ φ on the grid and φ_c's values at the lines, for state u."""
        phic, Jf, Jr, thf, thr = self.unpack(u)
        c = self.fft.forward(phic).copy()
        dphic = self.fft.backward(self.iq * c).copy()
        mphic = self.fft.backward(self.m * c).copy()
        phi = phic + Jf * self.S_f + Jr * self.S_r
        dphi = dphic - (Jf + Jr) / self.L
        mphi = mphic + Jf * self.sig_f + Jr * self.sig_r
        at_f = self._interp(c, self._interp_f)
        at_r = self._interp(c, self._interp_r)
        return phi, dphi, mphi, at_f, at_r, c

    def tips(self, u, at_f, at_r):
        """One-sided limits (φ⁻, φ⁺) at the front and the rear line."""
        _, Jf, Jr, _, _ = self.unpack(u)
        base_f = at_f + Jr * self.S_r_at_f
        base_r = at_r + Jf * self.S_f_at_r
        return (base_f - 0.5 * Jf, base_f + 0.5 * Jf), (base_r - 0.5 * Jr, base_r + 0.5 * Jr)

    def pressure(self, thf, thr):
        """Normal component of the liquid's traction density inside the drop (Laplace pressure)."""
        return np.where(self.inside, -(math.sin(thf) + math.sin(thr)) / (2.0 * self.R), 0.0)

    def _gauge(self, F, phic):
        """Replace the unresolvable modes of the balance (mean, Nyquist) by φ_c's own: gauge and pinning."""
        alt = self._alt
        return F - F.mean() - alt * np.dot(F, alt) / alt.size + phic.mean() + alt * np.dot(phic, alt) / alt.size

    def residual(self, u):
        """Field residual (mean replaced by the gauge) and the four Neumann components."""
        phic, Jf, Jr, thf, thr = self.unpack(u)
        phi, dphi, mphi, at_f, at_r, _ = self.fields(u)
        cp, sp = np.cos(phi), np.sin(phi)
        F = mphi - cp * (self.ups * cp * dphi + self.pressure(thf, thr))
        out = np.empty_like(u)
        N = self.problem.points
        self.mean_traction = float(F.mean())
        out[:N] = self._gauge(F, phic)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        nf = (self.u_sv * math.cos(fp) - self.u_sl * math.cos(fm) - math.cos(thf),
              self.u_sv * math.sin(fp) - self.u_sl * math.sin(fm) + math.sin(thf))
        nr = (self.u_sl * math.cos(rp) - self.u_sv * math.cos(rm) + math.cos(thr),
              self.u_sl * math.sin(rp) - self.u_sv * math.sin(rm) + math.sin(thr))
        out[N:] = (*nf, *nr)
        return out

    def jvp(self, u, du, cache=None):
        """Exact Jacobian-vector product of :meth:`residual`."""
        phic, Jf, Jr, thf, thr = self.unpack(u)
        dphic, dJf, dJr, dthf, dthr = self.unpack(du)
        if cache is None:
            cache = self.linearisation(u)
        phi, dphi, cp, sp, press, fm, fp, rm, rp = cache
        c = self.fft.forward(dphic).copy()
        d_dphic = self.fft.backward(self.iq * c).copy()
        m_dphic = self.fft.backward(self.m * c).copy()
        dphi_ = dphic + dJf * self.S_f + dJr * self.S_r
        ddphi_ = d_dphic - (dJf + dJr) / self.L
        mdphi = m_dphic + dJf * self.sig_f + dJr * self.sig_r
        dpress = np.where(self.inside, -(math.cos(thf) * dthf + math.cos(thr) * dthr) / (2.0 * self.R), 0.0)
        ups = self.ups
        dF = (mdphi + dphi_ * (sp * (ups * cp * dphi + press) + ups * cp * sp * dphi)
              - ups * cp * cp * ddphi_ - cp * dpress)
        N = self.problem.points
        out = np.empty_like(du)
        out[:N] = self._gauge(dF, dphic)
        af = self._interp(c, self._interp_f)
        ar = self._interp(c, self._interp_r)
        d_fm = af + dJr * self.S_r_at_f - 0.5 * dJf
        d_fp = af + dJr * self.S_r_at_f + 0.5 * dJf
        d_rm = ar + dJf * self.S_f_at_r - 0.5 * dJr
        d_rp = ar + dJf * self.S_f_at_r + 0.5 * dJr
        out[N:] = (
            -self.u_sv * math.sin(fp) * d_fp + self.u_sl * math.sin(fm) * d_fm + math.sin(thf) * dthf,
            self.u_sv * math.cos(fp) * d_fp - self.u_sl * math.cos(fm) * d_fm + math.cos(thf) * dthf,
            -self.u_sl * math.sin(rp) * d_rp + self.u_sv * math.sin(rm) * d_rm - math.sin(thr) * dthr,
            self.u_sl * math.cos(rp) * d_rp - self.u_sv * math.cos(rm) * d_rm + math.cos(thr) * dthr,
        )
        return out

    def linearisation(self, u):
        """Quantities of state u that the Jacobian reuses."""
        _, _, _, thf, thr = self.unpack(u)
        phi, dphi, _, at_f, at_r, _ = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        return phi, dphi, np.cos(phi), np.sin(phi), self.pressure(thf, thr), fm, fp, rm, rp

    # -- preconditioner ----------------------------------------------------
    def preconditioner(self, u, cache):
        """Fourier-diagonal field operator with an exact Schur complement for the four scalars."""
        N = self.problem.points
        phi, dphi, cp, sp, *_ = cache
        ups_eff = float(np.mean(self.ups * cp * cp))
        A = self.m - self.iq * ups_eff
        A[0] = 1.0
        A[-1] = 1.0 if A[-1] == 0 else A[-1]
        fft = self.fft

        def a_inv(r):
            return fft.backward(fft.forward(r) / A).copy()

        # columns of the scalars, and the rows of the Neumann block, from the exact Jacobian
        B = np.empty((N, 4))
        D = np.empty((4, 4))
        for j in range(4):
            e = np.zeros(N + 4)
            e[N + j] = 1.0
            col = self.jvp(u, e, cache)
            B[:, j] = col[:N]
            D[:, j] = col[N:]
        # C: Neumann rows acting on φ_c through its interpolated values at the lines
        def c_apply(y):
            e = np.zeros(N + 4)
            e[:N] = y
            return self.jvp(u, e, cache)[N:]

        AiB = np.column_stack([a_inv(B[:, j]) for j in range(4)])
        CAiB = np.column_stack([c_apply(AiB[:, j]) for j in range(4)])
        schur = D - CAiB

        def apply(r):
            r1, r2 = r[:N], r[N:]
            y1 = a_inv(r1)
            y2 = np.linalg.solve(schur, r2 - c_apply(y1))
            out = np.empty_like(r)
            out[:N] = y1 - AiB @ y2
            out[N:] = y2
            return out

        return LinearOperator((N + 4, N + 4), matvec=apply, dtype=float)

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
        if not neumann_triangle_closes(self.u_sv, self.u_sl, 1.0):
            return NonlinearResult(v, False, Status.NO_SOLUTION,
                                   "no Neumann triangle: Upsilon_SV, Upsilon_SL and gamma violate the triangle inequality")
        if self.velocity != v:
            self.set_velocity(v)
        u = self.initial_state() if guess is None else guess.copy()
        N = p.points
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
            J = LinearOperator((N + 4, N + 4), matvec=lambda d: self.jvp(u, d, cache), dtype=float)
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
        _, _, _, thf, thr = self.unpack(u)
        phi, dphi, _, at_f, at_r, c = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        cp, sp = np.cos(phi), np.sin(phi)
        px = np.where(self.inside, (math.cos(thf) - math.cos(thr)) / (2.0 * self.R), 0.0)
        rhs = cp * (-self.ups * dphi * sp + px)
        mean_tangential = float(rhs.mean())
        spec = self.fft.forward(rhs).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            spec = np.where(np.abs(self.m) > 0, spec / self.m, 0.0)
        eps = self.fft.backward(spec).copy()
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

    def dissipation_angle(self, u, static_u) -> float:
        """Δθ_P = P / (γ v (sin θ_f(0) + sin θ_r(0))), P = 2v ∫ dq/2π sgn(q) G''(qv) (|ε̃|² + |φ̃|²) per
        period, from the solver's own representation (exact jump coefficients, truncated at Nyquist)."""
        v = self.velocity
        if not v:
            return 0.0
        phic, Jf, Jr, _, _ = self.unpack(u)
        N, L, q = self.problem.points, self.L, self.q
        x0 = self.x[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(q > 0, 1.0 / (1j * q), 0.0)
        # continuous Fourier coefficients ∫ f e^{−iqx} dx over one period
        phi_hat = self.fft.forward(phic).copy() * (L / N)
        phi_hat += step * (Jf * np.exp(-1j * q * (self.R - x0)) + Jr * np.exp(-1j * q * (-self.R - x0)))
        eps = self.surface_fields(u)["eps"]
        eps_hat = self.fft.forward(eps).copy() * (L / N)
        loss = math.sin(0.5 * math.pi * self.problem.n) * (q * abs(v)) ** self.problem.n * math.copysign(1.0, v)
        weight = np.full(q.shape, 2.0)  # ±q halves of the spectrum
        weight[0] = weight[-1] = 0.0
        power = 2.0 * v * np.sum(weight * loss * (np.abs(phi_hat) ** 2 + np.abs(eps_hat) ** 2)) / L ** 2 * L
        _, _, _, th0f, th0r = self.unpack(static_u)
        return float(power / (v * (math.sin(th0f) + math.sin(th0r))))

    def residual_scale(self, u) -> float:
        """Size of the terms that the normal force balance equates (for a relative tolerance)."""
        phi, dphi, mphi, *_ = self.fields(u)
        return float(max(np.abs(mphi).max(), np.abs(self.ups * dphi).max(), 1.0))

    def _result(self, v, u, r, norm, it, ngm, t0, status, message) -> NonlinearResult:
        N = self.problem.points
        _, _, _, thf, thr = self.unpack(u)
        _, _, _, at_f, at_r, c = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        res = NonlinearResult(
            velocity=v, success=status == Status.CONVERGED, status=status, message=message, nit=it,
            residual=norm, gmres_iterations=ngm, wall_time=time.perf_counter() - t0,
            theta_f=thf, theta_r=thr, phi_f=(fm, fp), phi_r=(rm, rp),
            neumann_residual=float(np.abs(r[N:]).max()), mean_traction=self.mean_traction,
            far_phi=self._interp(c, self._interp_far) + u[N] * float(self._sawtooth(np.array([-0.5 * self.L - self.R]))[0])
            + u[N + 1] * float(self._sawtooth(np.array([-0.5 * self.L + self.R]))[0]),
            state=u.copy(),
        )
        if not (0.0 < thf < math.pi and 0.0 < thr < math.pi) and res.success:
            res.success, res.status = False, Status.NO_SOLUTION
            res.message = f"no travelling wave: liquid angles {math.degrees(thf):.4g}, {math.degrees(thr):.4g} deg"
        return res


# ---------------------------------------------------------------------------
# isolated contact lines: tail correction, then R → ∞ and Δ → 0 extrapolation
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Ladder:
    """The numerical domains of an isolated-line solve (units of γ/G)."""

    half_width: float          # R₀ of the smallest drop
    spacing: float             # grid spacing Δ on every level
    levels: int = 4            # drops R₀, 2R₀, 4R₀, 8R₀
    period_ratio: float = 4.0  # L / R
    refine: bool = True        # one more solve at R₀ with Δ/2, for the resolution error

    def points(self, half_width: float, spacing: float) -> int:
        """Even grid size for a drop of half-width R at spacing Δ."""
        n = int(round(self.period_ratio * half_width / spacing))
        return n + (n % 2)


def auto_ladder(n: float, upsilon_sv: float, upsilon_sl: float, v_max: float, max_points: int = 2**17) -> Ladder:
    """A ladder that resolves the static ridge and, within ``max_points`` on the largest drop, the
    dynamic one at the largest speed; what the grid cannot resolve, the tail correction carries."""
    U = max(upsilon_sv, upsilon_sl)
    ridge = max(0.5 * U, 0.5)
    R0 = 20.0 * ridge
    spacing = ridge / 100.0
    if v_max > 0.0:
        qc = (2.0 * v_max**n / U) ** (1.0 / (1.0 - n))   # dynamic crossover wavenumber
        spacing = min(spacing, 0.2 / qc)
    ladder = Ladder(R0, spacing)
    largest = R0 * 2 ** (ladder.levels - 1)
    floor = ladder.period_ratio * largest / max_points
    return Ladder(R0, max(spacing, floor))


@dataclass
class LineEstimate:
    """An extrapolated isolated-line quantity with its error estimate."""

    value: float
    error: float


def far_field_exponents(n: float) -> tuple[float, ...]:
    """Powers of 1/R in the finite-drop error: the other line's and the pressure's elastic field (1/R)
    and the viscoelastic corrections R^{−(1+n)}, R^{−(1+2n)} (a second power 2 for small n)."""
    return (1.0, 1.0 + n, 1.0 + 2.0 * n) if n >= 0.25 else (1.0, 1.0 + n, 2.0)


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


class IsolatedLineSolver:
    """Isolated contact lines from a ladder of drops: each solve tail-corrected with the linear
    theory of its tip beyond the grid's Nyquist wavenumber, then R → ∞ by Richardson extrapolation
    in 1/R, and the remaining resolution error from one solve at half the spacing."""

    def __init__(self, n: float, sv: SurfaceEnergy, sl: SurfaceEnergy, ladder: Ladder, fft: str = "pyfftw"):
        self.n, self.sv, self.sl, self.ladder = n, sv, sl, ladder
        self.u_sv, self.u_sl = float(sv.stress(0.0)), float(sl.stress(0.0))
        grids = [(ladder.half_width * 2**k, ladder.spacing) for k in range(ladder.levels)]
        if ladder.refine:
            grids.append((ladder.half_width, 0.5 * ladder.spacing))
        self.grids = grids
        self.solvers = [
            NonlinearSolver(NonlinearProblem(n, sv, sl, R, ladder.period_ratio * R, ladder.points(R, dx), fft))
            for R, dx in grids
        ]
        self.static: list[NonlinearResult] = []
        self._states: list[np.ndarray | None] = [None] * len(grids)

    def _tail(self, v: float, phis: tuple[float, float], ups: tuple[float, float], q_cut: float) -> float:
        """Rotation carried above q_cut by the tip's linear theory (effective tension and pull)."""
        from .linear import LinearProblem, LinearTheory

        (pm, pp), (um, up) = phis, ups
        u_eff = 0.5 * (um * math.cos(pm) ** 2 + up * math.cos(pp) ** 2)
        f_eff = abs(pp - pm) * u_eff
        theory = LinearTheory(LinearProblem(self.n, u_eff, 0.5 * math.pi, force=f_eff, rtol=1e-8))
        return theory.rotation_tail(v, q_cut).value

    def _level(self, k: int, v: float) -> LevelSolve | NonlinearResult:
        solver = self.solvers[k]
        res = solver.solve(v, self._states[k])
        if not res.success:
            return res
        self._states[k] = res.state
        qn = solver.q[-1]
        st = self.static[k]
        t_f = self._tail(v, res.phi_f, (self.u_sl, self.u_sv), qn)
        t_r = self._tail(-v, res.phi_r, (self.u_sv, self.u_sl), qn)
        dthp = solver.dissipation_angle(res.state, st.state) + 0.5 * (t_f - t_r)
        front = dict(delta_theta_p=dthp, theta=res.theta_f + t_f, delta_theta=res.theta_f - st.theta_f + t_f,
                     rotation=res.rotation_f + t_f, delta_rotation=res.rotation_f - st.rotation_f + t_f,
                     phi_minus=res.phi_f[0] - t_f, phi_plus=res.phi_f[1] - t_f, theta_s=res.theta_s_f,
                     tail=t_f)
        rear = dict(delta_theta_p=-dthp, theta=res.theta_r + t_r, delta_theta=res.theta_r - st.theta_r + t_r,
                    rotation=res.rotation_r + t_r, delta_rotation=res.rotation_r - st.rotation_r + t_r,
                    phi_minus=res.phi_r[0] + t_r, phi_plus=res.phi_r[1] + t_r, theta_s=res.theta_s_r,
                    tail=t_r)
        return LevelSolve(res, front, rear)

    def prepare(self) -> NonlinearResult | None:
        """Static solves of every level; returns the first failure, if any."""
        self.static = []
        for k, solver in enumerate(self.solvers):
            res = solver.solve(0.0)
            if not res.success:
                return res
            self.static.append(res)
            self._states[k] = res.state
        return None

    def solve(self, v: float):
        """(front, rear) dicts of LineEstimate per quantity, the level solves, or a failed NonlinearResult."""
        levels = []
        for k in range(len(self.solvers)):
            out = self._level(k, v)
            if isinstance(out, NonlinearResult):
                return out
            levels.append(out)
        nR = self.ladder.levels
        p = 1.0 - self.n
        lines = {}
        for line in ("front", "rear"):
            est = {}
            for key in levels[0].front:
                series = [getattr(levels[k], line)[key] for k in range(nR)]
                ext = extrapolate_in_r([g[0] for g in self.grids[:nR]], series, self.n)
                if self.ladder.refine:
                    delta = getattr(levels[-1], line)[key] - series[0]
                    corr = delta * 2.0**-p / (1.0 - 2.0**-p)
                    ext = LineEstimate(ext.value + corr, ext.error + abs(corr))
                est[key] = ext
            lines[line] = est
        self.last = (v, levels)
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
    from .results import LineResult, PointResult

    failure = solver.prepare()
    order_pos = sorted((v for v in velocities if v >= 0), key=abs)
    order_neg = sorted((v for v in velocities if v < 0), key=abs)
    static_states = [s.state for s in solver.static] if failure is None else []
    out: dict[float, PointResult] = {}
    for branch in (order_pos, order_neg):
        if failure is None:
            solver._states = list(static_states)
        for v in branch:
            t0 = time.perf_counter()
            point = PointResult(velocity=float(v))
            if failure is not None:
                point.failed(failure.status, failure.message)
            else:
                try:
                    got = solver.solve(float(v))
                except Exception as exc:  # one bad point must not stop a sweep
                    got = NonlinearResult(v, False, Status.ERROR, f"{type(exc).__name__}: {exc}")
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
                    }
                    for name, est, ups in (("front", front, (solver.u_sl, solver.u_sv)),
                                           ("rear", rear, (solver.u_sv, solver.u_sl))):
                        line = LineResult(
                            theta=est["theta"].value, delta_theta=est["delta_theta"].value,
                            delta_theta_error=est["delta_theta"].error + 1e-13,
                            theta_s=est["theta_s"].value, delta_theta_s=0.0,
                            theta_s_error=est["theta_s"].error + 1e-13,
                            rotation=est["rotation"].value, delta_rotation=est["delta_rotation"].value,
                            phi_minus=est["phi_minus"].value, phi_plus=est["phi_plus"].value,
                            upsilon_minus=ups[0], upsilon_plus=ups[1],
                            delta_theta_p=est["delta_theta_p"].value,
                            delta_theta_p_error=est["delta_theta_p"].error + 1e-13,
                        )
                        setattr(point, name, line)
                        if not 0.0 < line.theta < math.pi:
                            point.failed(Status.NO_SOLUTION,
                                         f"no travelling wave: the {name} liquid angle is "
                                         f"{math.degrees(line.theta):.4g} deg, outside (0, 180)")
                            break
            point.wall_time = time.perf_counter() - t0
            out[float(v)] = point
            if progress is not None:
                progress(point)
    return [out[float(v)] for v in velocities]
