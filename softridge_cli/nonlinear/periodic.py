"""Nonlinear travelling wetting ridge on a periodic half-space (docs/model.md, "The model").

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
complement for the scalar unknowns. ``isolated`` turns solves on a ladder of
drops into isolated-line limits with error estimates.

Grid: x_j = −L/2 + (j + ½)Δ with R an integer multiple of Δ, so the lines sit
midway between nodes at every resolution of a doubling ladder.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from ..fftplans import plan
from ..results import Status
from ..surfaces import SurfaceEnergy, neumann_triangle_closes
from .balance import (balance_coefficients, inadmissible_strain, line_balance, line_balance_linearised,
                      liquid_angles_refusal, surface_stresses, wrinkling_hint)


PRECONDITIONER_REUSE = 2.0   # a Newton solve rebuilds its preconditioner once GMRES needs this many times more iterations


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
    gel: object = None          # a tabulated μ(ω) (rheology.TabulatedGel, exponent n at high frequency); None: power law
    substrate: object = None    # substrate.Layer (its 2×2 Green's tensor); None: the half-space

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


def _combination(coefficients, fields, into: np.ndarray | None = None) -> np.ndarray:
    """Σ coefficient × field, pointwise, term by term into ``into`` (or a new array): a
    Jacobian-vector product's local part."""
    terms = list(zip(coefficients, fields))
    acc = terms[0][0] * terms[0][1] if into is None else into
    for a, f in terms[1:] if into is None else terms:
        acc += a * f
    return acc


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
        self._last = None   # (state, fields) of the last state asked (_once)
        # a layer: the φ balance's stiffness m/K_yy and the tangential traction's share K_yx/K_yy of
        # it, the strain's m/K_xx and K_xy/K_xx (substrate.py); None on the half-space
        sub = p.substrate
        self.layer = sub if sub is not None and math.isfinite(sub.thickness) else None
        if self.layer is not None:
            kxx, kyy, kc = sub.tensor(self.q)
            kxx[0] = kyy[0] = 1.0   # the mean is gauged, never used
            self._kxx, self._kyy, self._kc = kxx, kyy, kc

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
        mu = 1.0 + (-1j * q * v) ** p.n if p.gel is None else p.gel.modulus(-q * v)
        m = -2j * mu
        m[0] = 0.0
        m[-1] = 0.0
        if self.layer is not None:
            self.m_eps = m / self._kxx
            m = m / self._kyy
            self.c_phi = -1j * self._kc / self._kyy
            self.c_eps = 1j * self._kc / self._kxx
            for c in (self.c_phi, self.c_eps):
                c[0] = c[-1] = 0.0
        else:
            self.m_eps = m
        self.m = m
        self.velocity = v
        self._last = None   # fields depend on the velocity too
        # exact Fourier coefficients of S(x − x0), truncated at the grid's Nyquist
        N, L = p.points, self.L
        with np.errstate(divide="ignore", invalid="ignore"):
            base = np.where(q > 0, 1.0 / (1j * q), 0.0) * (N / L)
        for line, x0 in (("f", self.R), ("r", -self.R)):
            coeff = base * np.exp(-1j * q * (x0 - self.x[0]))
            sig = self.fft.backward(m * coeff).copy()
            setattr(self, f"sig_{line}", sig)   # the strain's jumps answer to m/K_xx (m on a half-space)
            setattr(self, f"sig_eps_{line}", sig if self.layer is None else self.fft.backward(self.m_eps * coeff).copy())

    # -- residual and Jacobian --------------------------------------------
    def unpack(self, u):
        N = self.problem.points
        return u[:N], u[N], u[N + 1], u[N + 2], u[N + 3]

    def _jumped(self, cont, Jf, Jr, strain: bool = False):
        """A field with jumps J_f, J_r at the lines, from its continuous part on the grid: the field,
        its derivative, m ⋆ field and the continuous part's spectrum. Linear in its arguments, so it
        serves states and their perturbations alike. ``strain``: ε's stiffness (m/K_xx on a layer)."""
        sig_f, sig_r = (self.sig_eps_f, self.sig_eps_r) if strain else (self.sig_f, self.sig_r)
        f = cont + Jf * self.S_f
        f += Jr * self.S_r
        mf = Jf * sig_f
        mf += Jr * sig_r
        if not cont.any():   # a perturbation of the jumps alone (the preconditioner's scalar columns)
            return f, np.full_like(cont, -(Jf + Jr) / self.L), mf, np.zeros(self.q.size, dtype=complex)
        c = self.fft.forward(cont).copy()
        df = self.fft.backward(self.iq * c).copy()
        df -= (Jf + Jr) / self.L
        mf += self.fft.backward((self.m_eps if strain else self.m) * c)
        return f, df, mf, c

    def _once(self, u, build):
        """build(u), kept for the last state asked: a Newton iterate's residual, its scale, its
        linearisation and its result all need the same fields (read-only: callers copy what they change)."""
        last = self._last
        if last is not None and last[0].shape == u.shape and np.array_equal(last[0], u):
            return last[1]
        out = build(u)
        self._last = (u.copy(), out)
        return out

    def fields(self, u):
        """φ, φ', m ⋆ φ on the grid and φ_c's values at the lines, for state u."""
        return self._once(u, self._fields)

    def _fields(self, u):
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

    def _coupled(self, c, field):
        """c ⋆ field for a layer's coupling multiplier c(q) (it decays as e^{−2qh₀}: smooth)."""
        return self.fft.backward(c * self.fft.forward(field)).copy()

    def _gauge(self, F, phic, out=None):
        """Replace the unresolvable modes of the balance (mean, Nyquist) by φ_c's own: gauge and pinning."""
        alt = self._alt
        out = np.empty_like(F) if out is None else out
        np.multiply(alt, (np.dot(phic, alt) - np.dot(F, alt)) / alt.size, out=out)
        out += F
        out += phic.mean() - F.mean()
        return out

    def residual(self, u):
        """Field residual (mean replaced by the gauge) and the four Neumann components."""
        phic, Jf, Jr, thf, thr = self.unpack(u)
        phi, dphi, mphi, at_f, at_r, _ = self.fields(u)
        cp = np.cos(phi)
        py, px = self._traction(thf, thr)
        F = mphi - cp * (self.ups * cp * dphi + py)
        if self.layer is not None:   # the tangential traction's pull on the normal displacement
            F -= self._coupled(self.c_phi, cp * (px - self.ups * np.sin(phi) * dphi))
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
        cp = cache[2]
        thf, thr = cache[9:11]
        p1, p2, q1, q2 = cache[11]   # the balances' coefficients of δφ and δφ' (linearisation)
        dphi_, ddphi_, dF, c = self._jumped(dphic, dJf, dJr)
        _combination((p1, p2), (dphi_, ddphi_), into=dF)
        dpy, dpx = self._traction_lin(thf, thr, dthf, dthr) if self.problem.drop_traction else (None, None)
        if dpy is not None:
            dF -= cp * dpy
        if self.layer is not None:
            dFx = _combination((q1, q2), (dphi_, ddphi_))
            if dpx is not None:
                dFx += cp * dpx
            dF -= self._coupled(self.c_phi, dFx)
        N = self.problem.points
        out = np.empty_like(du)
        self._gauge(dF, dphic, out[:N])
        out[N:] = self._lines_lin(cache, (self._interp(c, self._interp_f), self._interp(c, self._interp_r)),
                                  dJf, dJr, dthf, dthr)
        return out

    def _lines_lin(self, cache, ip, dJf, dJr, dthf, dthr):
        """Linearised Neumann rows for the values of δφ_c at the lines, ip = (δφ_c(R), δφ_c(−R))."""
        fm, fp, rm, rp, thf, thr = cache[5:11]
        af, ar = ip
        d_fm = af + dJr * self.S_r_at_f - 0.5 * dJf
        d_fp = af + dJr * self.S_r_at_f + 0.5 * dJf
        d_rm = ar + dJf * self.S_f_at_r - 0.5 * dJr
        d_rp = ar + dJf * self.S_f_at_r + 0.5 * dJr
        front = line_balance_linearised("front", self.u_sv, self.u_sl, fm, fp, thf, d_fm, d_fp, dthf)
        rear = line_balance_linearised("rear", self.u_sl, self.u_sv, rm, rp, thr, d_rm, d_rp, dthr)
        return np.array([front[0], front[1], rear[0], rear[1]])

    def linearisation(self, u):
        """Quantities of state u that the Jacobian reuses."""
        _, _, _, thf, thr = self.unpack(u)
        phi, dphi, _, at_f, at_r, _ = self.fields(u)
        (fm, fp), (rm, rp) = self.tips(u, at_f, at_r)
        cp, sp = np.cos(phi), np.sin(phi)
        py, px = self._traction(thf, thr)
        ups = self.ups
        # δF = m ⋆ δφ + p1 δφ + p2 δφ' (− cos φ δP_y'); on a layer the tangential balance's q1 δφ + q2 δφ'
        p1 = sp * (ups * cp * dphi + py) + ups * cp * sp * dphi
        p2 = -ups * cp * cp
        q = (None, None) if self.layer is None else (-sp * (px - ups * sp * dphi) - ups * cp * cp * dphi, -ups * cp * sp)
        return phi, dphi, cp, sp, py, fm, fp, rm, rp, thf, thr, (p1, p2, *q)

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

    def _diagonal_operator(self, tension, strain: bool = False) -> np.ndarray:
        """m(q) − iqῩ for the mean of a tension field (``strain``: ε's stiffness); the gauged modes
        (mean, Nyquist) map to 1."""
        A = (self.m_eps if strain else self.m) - self.iq * float(np.mean(tension))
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
        M, first = None, None   # the preconditioner, and GMRES's iterations with it when fresh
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
            if M is None:   # built at the solve's first iterate, kept while GMRES converges as fast
                M = self.preconditioner(u, cache)
            count = [0]

            def cb(_):
                count[0] += 1

            du, info = gmres(J, -r, M=M, rtol=1e-4, atol=0.0, restart=60, maxiter=5,
                             callback=cb, callback_type="pr_norm")
            total_gmres += count[0]
            first = count[0] if first is None else first
            if count[0] > max(PRECONDITIONER_REUSE * first, first + 4):
                M, first = None, None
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
        py, px = self._traction(thf, thr)
        rhs = np.cos(phi) * (-self.ups * dphi * np.sin(phi) + px)
        spec = self.fft.forward(rhs).copy()
        if self.layer is not None:   # (m/K_xx) ε̃ = σ̃_x + (K_xy/K_xx) σ̃_y
            spec += self.c_eps * self.fft.forward(np.cos(phi) * (self.ups * np.cos(phi) * dphi + py))
        with np.errstate(divide="ignore", invalid="ignore"):
            spec = np.where(np.abs(self.m_eps) > 0, spec / self.m_eps, 0.0)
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

    def dissipation_angles(self, u, static_u) -> tuple[float, float]:
        """Δθ_P = P / (γ v (sin θ_f(0) + sin θ_r(0))), P = 2v ∫ dq/2π sgn(q) G''(qv) (|ε̃|² + |φ̃|²) per
        period, from the solver's own representation (exact jump coefficients, truncated at Nyquist), as
        (slope's share, strain's share): the slope's is the form with ε̃ = 0, the strain's the rest. They
        converge differently in Δ (the strain's like Δ^{1−n} ln Δ, docs/method.md), so they are
        extrapolated apart."""
        v = self.velocity
        if not v:
            return 0.0, 0.0
        phic, Jf, Jr, _, _ = self.unpack(u)
        q = self.q
        phi_hat = self._hat(phic, Jf, Jr)
        eps_hat = self.eps_hat(u)
        if self.problem.gel is None:
            loss = math.sin(0.5 * math.pi * self.problem.n) * (q * abs(v)) ** self.problem.n * math.copysign(1.0, v)
        else:
            loss = self.problem.gel.loss(q * v)
        weight = np.full(q.shape, 2.0)  # ±q halves of the spectrum
        weight[0] = weight[-1] = 0.0
        if self.layer is None:
            slope, strain = np.abs(phi_hat) ** 2, np.abs(eps_hat) ** 2
        else:   # w^H 𝒦⁻¹ w, w = (ε̃, φ̃): the layer's stored-energy form
            kxx, kyy, kc = self._kxx, self._kyy, self._kc
            det = kxx * kyy - kc * kc
            slope = kxx * np.abs(phi_hat) ** 2 / det
            strain = (kyy * np.abs(eps_hat) ** 2 + 2.0 * kc * np.imag(np.conj(eps_hat) * phi_hat)) / det
        _, _, _, th0f, th0r = self.unpack(static_u)
        scale = 2.0 / (self.L * (math.sin(th0f) + math.sin(th0r)))   # P / v, per angle
        return (float(scale * np.sum(weight * loss * slope)), float(scale * np.sum(weight * loss * strain)))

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
        if res.success and (why := liquid_angles_refusal(thf, thr)) is not None:
            res.success, res.status, res.message = False, Status.NO_SOLUTION, why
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
        return surface_stresses(self.inside, self.sl, self.sv, eps)

    def all_fields(self, u):
        """φ, ε, φ', ε', m ⋆ φ, m_ε ⋆ ε, the continuous parts' values at the lines and their spectra."""
        return self._once(u, self._all_fields)

    def _all_fields(self, u):
        phic, epsc, Jf, Jr, Kf, Kr, thf, thr = self.unpack_all(u)
        phi, dphi, mphi, cphi = self._jumped(phic, Jf, Jr)
        eps, deps, meps, ceps = self._jumped(epsc, Kf, Kr, strain=True)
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
        capy = cp * (ups * dphi * cp + ups_e * deps * sp + py)
        capx = cp * (-ups * dphi * sp + ups_e * deps * cp + px)
        Fy, Fx = mphi - capy, meps - capx
        if self.layer is not None:   # each traction's share in the other gradient (substrate.py)
            Fy = Fy - self._coupled(self.c_phi, capx)
            Fx = Fx - self._coupled(self.c_eps, capy)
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
        A, B, gy, gx = balance_coefficients(ups, ups_e, ups_ee, cp, sp, dphi, deps, py, px)
        return dict(phi=phi, eps=eps, dphi=dphi, deps=deps, ups=ups, ups_e=ups_e, ups_ee=ups_ee, cp=cp, sp=sp,
                    A=A, B=B, gy=gy, gx=gx, at=at, thf=thf, thr=thr, tips=self.tips_all(u, at))

    def jvp(self, u, du, cache=None):
        if cache is None:
            cache = self.linearisation(u)
        c = cache
        N = self.problem.points
        dphic, depsc, dJf, dJr, dKf, dKr, dthf, dthr = self.unpack_all(du)
        dphi, ddphi, mdphi, cphi = self._jumped(dphic, dJf, dJr)
        deps, ddeps, mdeps, ceps = self._jumped(depsc, dKf, dKr, strain=True)
        gy, gx = (_combination(c[g], (dphi, deps, ddphi, ddeps)) for g in ("gy", "gx"))
        if self.problem.drop_traction:
            dpy, dpx = self._traction_lin(c["thf"], c["thr"], dthf, dthr)
            gy -= c["cp"] * dpy
            gx -= c["cp"] * dpx
        if self.layer is not None:
            mdphi += self._coupled(self.c_phi, gx)
            mdeps += self._coupled(self.c_eps, gy)
        mdphi += gy
        mdeps += gx
        out = np.empty_like(du)
        self._gauge(mdphi, dphic, out[:N])
        self._gauge(mdeps, depsc, out[N:2 * N])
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

        front = line_balance_linearised(
            "front", float(sv.stress(efp)), float(sl.stress(efm)), fm, fp, thf, d_fm, d_fp, dthf,
            float(sv.stress_derivative(efp)), float(sl.stress_derivative(efm)), d_efm, d_efp,
            float(sv.chemical_potential_derivative(efp)), float(sl.chemical_potential_derivative(efm)))
        rear = line_balance_linearised(
            "rear", float(sl.stress(erp)), float(sv.stress(erm)), rm, rp, thr, d_rm, d_rp, dthr,
            float(sl.stress_derivative(erp)), float(sv.stress_derivative(erm)), d_erm, d_erp,
            float(sl.chemical_potential_derivative(erp)), float(sv.chemical_potential_derivative(erm)))
        return np.array([*front, *rear])

    def preconditioner(self, u, cache):
        """Fourier-diagonal blocks m − iqῩ (φ) and m − iqῩ_ε (ε), exact Schur complement for the 6 scalars."""
        N = self.problem.points
        cp2 = cache["cp"] ** 2
        ops = [self._diagonal_operator(cache["ups"] * cp2), self._diagonal_operator(cache["ups_e"] * cp2, strain=True)]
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
        return fields[1].copy(), float(Fx.mean()) - self._pull_mean(thf, thr)[1]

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
        sides = ((self.sl, eps[self.inside], "SL"), (self.sv, eps[~self.inside], "SV"),
                 (self.sl, np.array([ef[0], er[1]]), "SL"), (self.sv, np.array([ef[1], er[0]]), "SV"))
        if res.success:
            if (why := inadmissible_strain(sides)) is not None:
                res.success, res.status, res.message = False, Status.NO_SOLUTION, why
            elif (why := liquid_angles_refusal(thf, thr)) is not None:
                res.success, res.status, res.message = False, Status.NO_SOLUTION, why
        else:
            res.message = f"{message}{wrinkling_hint(sides)}"
        return res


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
