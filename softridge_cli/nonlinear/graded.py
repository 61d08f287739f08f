"""An isolated contact line solved in real space on a mesh graded towards the line.

The line sits at x = 0 with the liquid at x < 0 (a front line; a rear line at speed v is the
mirror image of a front line at −v). The unknown is the slope of the surface angle off the line,
g = φ′ (x ≠ 0), piecewise polynomial on panels whose size grows geometrically with the distance
from the line, from ``x_min`` to ``x_max`` on each side. φ is its integral from the far end of its
side, so φ(±∞) = 0 and the jump J = φ⁺ − φ⁻ = −∫g hold by construction. The elastic side,

    σ_y = m ⋆ φ = −2 K ⋆ φ′,   K̃(q) = μ(−qv)/|q|,
    K(x) = −(1/π) ln|x| + |v|ⁿ Γ(n)/π · w(x) |x|^{−n},

w = 1 on the side the line moves into and cos nπ behind it, is integrated against the panels'
polynomials exactly (moments of ln|u| and |u|^{−n}) on near panels and by Gauss quadrature on far
ones; the jump's delta function is the kernel centred on the line. The normal balance

    2 (K ⋆ φ′)(x) + Υ(x) cos²φ φ′ = c   (constant tensions)

holds at every collocation node (Gauss points of each panel); c is the uniform stress the truncated
far field leaves (→ 0 as x_max → ∞, reported). The exact Neumann balance at the line closes the
system for θ and c. Nothing is modelled below the mesh: the tip's |x|^{−n} cusp and the ridge at
every scale from x_min to x_max are resolved with the same relative resolution, which is why this
discretisation holds at slopes of order one. Newton's method on the exact Jacobian: GMRES with its
products from the blocks' fields (:class:`Linearisation`), preconditioned by kept single-precision
LU factors of the dense matrix.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import lu_factor, lu_solve, solve_triangular
from scipy.special import comb, gamma

from ..results import LINES, Status
from ..surfaces import SurfaceEnergy, neumann_triangle_closes, no_young_angle
from .continuation import solve_with_retries
from .periodic import (_sides, balance_coefficients, inadmissible_strain, line_balance, surface_stresses,
                       wrinkling_hint)


@dataclass(frozen=True)
class GradedMesh:
    """A mesh graded geometrically away from the line on both sides (lengths in γ/G)."""

    per_decade: int = 2        # panels per decade of distance from the line
    nodes: int = 4             # Gauss collocation nodes per panel (polynomials of degree nodes − 1)
    tip_digits: float = 8.0    # the first panel ends at x_min, where x_min^(1−n) = 10^−tip_digits (≤ 1e-14)
    decades_far: float = 10.0  # the mesh reaches x_max = 10^decades_far · max(1, Υ, v_max)
    levels: int = 2            # per_decade, 2·per_decade, …: the finest is the result, the change the error
    v_max: float = 0.0         # the largest speed solved on it (the wake's extent, |v| γ/G)

    def __post_init__(self) -> None:
        if self.levels < 2:
            raise ValueError(f"levels = {self.levels}: the error estimate needs two levels or more")

    def x_min(self, n: float) -> float:
        """End of the first panel at the line: what lies below it, ∝ x_min^{1−n} of the tip's
        |x|^{−n} cusp, is a part in 10^tip_digits (n = 0.5: 1e-16; 0.75: 1e-32; 0.9: 1e-80)."""
        return min(1e-14, 10.0 ** (-self.tip_digits / (1.0 - n)))

    def x_max(self, upsilon: float) -> float:
        """Outer end of the mesh: far beyond the ridge (Υ) and the viscoelastic wake (v_max)."""
        return 10.0**self.decades_far * max(1.0, upsilon, self.v_max)

    @property
    def finest_per_decade(self) -> int:
        """Panels per decade of the finest level, the one whose values are stored."""
        return self.per_decade * 2 ** (self.levels - 1)

    def unknowns(self, n: float, upsilon: float, strain: bool = False) -> int:
        """Unknowns of the finest level (both sides of the line): φ′ at the nodes, θ and c; with
        ``strain`` (a Shuttleworth effect) ε′ at the nodes and c_x too."""
        pd = self.finest_per_decade
        nodes = 2 * self.nodes * (1 + math.ceil(pd * math.log10(self.x_max(upsilon) / self.x_min(n))))
        return 2 * nodes + 3 if strain else nodes + 2

    @property
    def middle_per_decade(self) -> int | None:
        """Panels per decade of the level between the two finest (¾ of the finest), where the order
        test (:func:`order_bound`) solves a third mesh; None where it is not a whole number."""
        finest = self.finest_per_decade
        return 3 * finest // 4 if finest % 4 == 0 else None

    def finer(self) -> "GradedMesh":
        """The mesh with twice the panels per decade."""
        return replace(self, per_decade=2 * self.per_decade)

    def deeper(self) -> "GradedMesh":
        """The mesh whose first panel ends TIP_DEEPER digits closer to the line (what lies below it
        100× less at n = ½; the same panels above the old x_min, a few more below)."""
        return replace(self, tip_digits=self.tip_digits + TIP_DEEPER)


TIP_DEEPER = 4.0   # digits a deeper mesh adds to tip_digits


def _gmres(A, b, precondition, rtol: float, cap: int) -> np.ndarray | None:
    """x with ‖P⁻¹(b − Ax)‖ ≤ rtol ‖P⁻¹b‖ by GMRES on the left-preconditioned system, or None where
    ``cap`` iterations do not reach it. The preconditioned residual is the error of x in the units of
    the unknowns (P ≈ A): the graded mesh's Jacobian spans panels from 1e-14 to 1e10, its condition
    number is ~1e11, and its plain residual says little about the step."""
    c = precondition(b)
    beta = float(np.linalg.norm(c))
    if not beta > 0.0:
        return np.zeros_like(b) if beta == 0.0 else None
    V = np.empty((cap + 1, b.size))
    R = np.zeros((cap, cap))   # the Hessenberg matrix, turned upper triangular by Givens rotations
    cs, sn = np.zeros(cap), np.zeros(cap)
    g = np.zeros(cap + 1)      # βe₁ under the same rotations: |g[k + 1]| is the least-squares residual
    g[0] = beta
    V[0] = c / beta
    for k in range(cap):
        w = precondition(A @ V[k])
        basis = V[: k + 1]
        h = np.zeros(k + 1)
        for _ in range(2):   # classical Gram–Schmidt, twice (CGS2: orthogonal to rounding, as MGS2)
            d = basis @ w
            h += d
            w -= d @ basis
        below = float(np.linalg.norm(w))
        for i in range(k):   # the earlier rotations, then a new one that zeroes the subdiagonal
            h[i], h[i + 1] = cs[i] * h[i] + sn[i] * h[i + 1], cs[i] * h[i + 1] - sn[i] * h[i]
        r = math.hypot(h[k], below)
        cs[k], sn[k] = (h[k] / r, below / r) if r > 0.0 else (1.0, 0.0)
        h[k] = r
        R[: k + 1, k] = h
        g[k + 1], g[k] = -sn[k] * g[k], cs[k] * g[k]
        if abs(g[k + 1]) <= rtol * beta or not below > 0.0:
            y = solve_triangular(R[: k + 1, : k + 1], g[: k + 1], check_finite=False)
            return V[: k + 1].T @ y
        V[k + 1] = w / below
    return None


ORDER_TEST_SAFETY = 1.25   # Roache's factor of safety for an error bound from three meshes (measured need: ≤ 1.26)
NEWTON_ATOL = 1e-11        # each level's Newton solve stops at steps below this (rad): no bound claims less


def order_ratio(order: float, coarse: int, middle: int, fine: int) -> float:
    """(Q_m − Q_f)/(Q_c − Q_m) for an error ∝ per_decade^(−order) on meshes of coarse < middle < fine
    panels per decade."""
    c, m, f = (float(x) ** -order for x in (coarse, middle, fine))
    return (m - f) / (c - m)


def order_bound(coarse: float, middle: float, fine: float, per_decade: tuple[int, int, int], nodes: int) -> float:
    """The error estimate of the finest of three meshes' values of one quantity. Polynomials of degree
    nodes − 1 on each panel make the error fall at least like per_decade^(−nodes) (and at most like
    the Gauss nodes' per_decade^(−2·nodes)). Where the changes Q_c − Q_m and Q_m − Q_f have one sign
    and their ratio lies between those two orders' (the values are in the asymptotic regime), the
    error is bounded by the slower order's tail, |Q_m − Q_f| / ((f/m)^nodes − 1), times
    ORDER_TEST_SAFETY and no less than NEWTON_ATOL; elsewhere it is the plain change |Q_c − Q_f| from
    the coarsest mesh (an over-estimate once the order is reached)."""
    d1, d2 = coarse - middle, middle - fine
    if d1 * d2 > 0.0:
        c, m, f = per_decade
        slack = 1.0 + 1e-6   # a pure power law of either order is inside, rounding apart
        if order_ratio(2.0 * nodes, c, m, f) / slack <= d2 / d1 <= order_ratio(float(nodes), c, m, f) * slack:
            return max(ORDER_TEST_SAFETY * abs(d2) / ((f / m) ** nodes - 1.0), NEWTON_ATOL)
    return abs(coarse - fine)


def _moment_log(j: int, w, e):
    """∫₀^u s^j ln|s| ds / e^j at u = e·w (scaled so that tiny panels neither underflow nor lose digits)."""
    aw = np.abs(w)
    safe = np.where(aw > 0.0, aw, 1.0)
    val = e * w ** (j + 1) * ((np.log(e) + np.log(safe)) / (j + 1) - 1.0 / (j + 1) ** 2)
    return np.where(aw > 0.0, val, 0.0)


def _side(u, positive: bool):
    """1 where u lies on the given side of 0 (u > 0, or u ≤ 0), else 0."""
    return ((u > 0.0) == positive).astype(float)


def _moment_power(j: int, w, e, n: float, positive: bool):
    """∫₀^u s^j |s|^{−n} ds / e^j at u = e·w, where u lies on the given side of 0 (else 0)."""
    return _side(w, positive) * e ** (1.0 - n) * np.sign(w) ** (j + 1) * np.abs(w) ** (j + 1 - n) / (j + 1 - n)


NEAR = 4.0     # a source panel is near a node closer than NEAR half-widths to its centre: exact moments
FAR_NODES = 12  # Gauss points of a far panel's integral
KRYLOV_RTOL = 1e-4          # forcing term of the inexact Newton steps on kept factors
KRYLOV_PER_ITERATION = 40   # one factorisation costs n/22 … n/42 GMRES iterations (n = 458 … 3594; benchmarks/bench_graded.py)
ASSEMBLY_CHUNK = 2**21   # kernel values evaluated at once while assembling (16 MiB)
EQUILIBRATE_ROWS = 64    # rows of the Jacobian formed at once for its factors (~1 MiB of double: in cache)


@dataclass
class GradedSolve:
    """One solve of a :class:`GradedLine` at one speed."""

    velocity: float
    success: bool
    status: Status
    message: str
    theta: float = math.nan
    phi_minus: float = math.nan
    phi_plus: float = math.nan
    far_stress: float = math.nan     # c: the uniform stress the truncated far field leaves
    far_phi: float = math.nan        # largest |φ| on the outermost panels (domain-size check)
    tip_share: float = math.nan      # what the first panels could miss of the tip's cusp (see solve)
    nit: int = 0
    residual: float = math.nan
    state: np.ndarray | None = field(default=None, repr=False)
    line: str = ""                   # of a GradedSolver's failure: the line that failed
    eps_minus: float = math.nan      # the strain's one-sided limits (a Shuttleworth line; else undefined)
    eps_plus: float = math.nan
    far_tangential: float = math.nan  # c_x: the uniform tangential stress the truncated far field leaves


class Linearisation:
    """The Jacobian of a line's residual at one iterate, its columns scaled: F fields of node unknowns
    (φ′, and ε′ with a Shuttleworth effect), whose balance r responds to field c through C (the
    integral: ``through[r][c]`` δf), at the node (``at[r][c]`` δf′) and, for r = c, by the kernel
    (2A δf′) and subtracts the constant ``constant[r]`` of the tail (θ and the constants); the line's
    conditions are ``border`` (against the node unknowns) and ``corner`` (against the tail). Its
    products take one matrix-vector product with A per field and O(nodes) more (GMRES's iterations
    read A, not the Jacobian, F² times its size); the dense matrix is formed only where it is factored."""

    def __init__(self, line: "GradedLine", through, at, border, corner, constant, scale=None):
        self.line, self.through, self.at = line, through, at
        self.border, self.corner, self.constant = border, corner, constant
        self.scale = scale

    def __matmul__(self, x) -> np.ndarray:
        line, F = self.line, len(self.at)
        M = line.size
        u = x if self.scale is None else x * self.scale
        U = u[:F * M].reshape(F, M)
        CU = line.integrate(U)
        y = np.empty_like(u)
        for r in range(F):   # a matrix-vector product per field: BLAS's product with F columns is 2–3× slower
            yr = y[r * M:(r + 1) * M]
            np.matmul(line.A, U[r], out=yr)
            yr *= 2.0
            yr -= u[F * M + self.constant[r]]
            for c in range(F):
                yr += self.through[r][c] * CU[c] + self.at[r][c] * U[c]
        y[F * M:] = self.border @ u[:F * M] + self.corner @ u[F * M:]
        return y

    @property
    def size(self) -> int:
        """Unknowns: the fields' node values, then the tail."""
        return len(self.at) * self.line.size + self.corner.shape[0]

    def dense(self) -> np.ndarray:
        """The Jacobian as a matrix."""
        out = np.empty((self.size, self.size))
        for lo, hi in self._blocks():
            self._rows(lo, hi, out[lo:hi])
        return out

    def equilibrated(self, dtype=np.float64) -> tuple[np.ndarray, np.ndarray]:
        """The matrix with each row scaled to a largest entry of 1, in ``dtype``, and those scales. Formed
        a block of rows at a time in double precision (the unscaled columns span the panels' weights,
        beyond single precision's range on deep meshes, 1e-80), each block scaled and cast into the
        result while it is in cache: no matrix of double the result's size is formed (column-major, as
        LAPACK factors it in place)."""
        out = np.empty((self.size, self.size), dtype, order="F")   # LAPACK's order: factored in place
        rows, buf = np.empty(self.size), np.empty((EQUILIBRATE_ROWS, self.size))
        for lo, hi in self._blocks():
            block = self._rows(lo, hi, buf[: hi - lo])
            rows[lo:hi] = 1.0 / np.maximum(block.max(axis=1), -block.min(axis=1))
            np.multiply(block, rows[lo:hi, None], out=out[lo:hi], casting="same_kind")
        return out, rows

    def _blocks(self):
        """(lo, hi) of the blocks of rows the matrix is formed in, none across a field's rows."""
        M, F = self.line.size, len(self.at)
        edges = sorted({*range(0, F * M, EQUILIBRATE_ROWS), *(r * M for r in range(F + 1)), self.size})
        return list(zip(edges[:-1], edges[1:]))

    def _rows(self, lo: int, hi: int, out) -> np.ndarray:
        """Rows lo … hi − 1 of the Jacobian, in ``out`` (within one field's rows, or the line's conditions)."""
        line, F = self.line, len(self.at)
        M = line.size
        if lo >= F * M:
            out[:, :F * M] = self.border[lo - F * M:hi - F * M]
            out[:, F * M:] = self.corner[lo - F * M:hi - F * M]
        else:
            r, i = divmod(lo, M)
            local = np.arange(i, i + hi - lo)
            for c in range(F):
                block = out[:, c * M:(c + 1) * M]
                np.multiply(line.C[i:i + hi - lo], self.through[r][c][i:i + hi - lo, None], out=block)
                if r == c:
                    block += line.A[i:i + hi - lo]
                    block += line.A[i:i + hi - lo]
                block[np.arange(hi - lo), local] += self.at[r][c][local]
            out[:, F * M:] = 0.0
            out[:, F * M + self.constant[r]] = -1.0
        if self.scale is not None:
            out *= self.scale[None, :]
        return out


class GradedLine:
    """A front line (liquid at x < 0, tension ``upsilon_liquid`` there, ``upsilon_vapour`` at x > 0)
    on one :class:`GradedMesh` level; kernels are assembled once per sign of v."""

    MAX_NEWTON = 40
    FIELDS = 1   # slope fields of the state (φ′), before its tail (θ, c)

    def __init__(self, n: float, upsilon_liquid: float, upsilon_vapour: float, mesh: GradedMesh,
                 per_decade: int | None = None):
        if not 0.0 < n < 1.0:
            raise ValueError(f"n = {n} must lie in (0, 1)")
        self.n, self.ul, self.uv, self.mesh = n, float(upsilon_liquid), float(upsilon_vapour), mesh
        pd = per_decade or mesh.per_decade
        x_max = mesh.x_max(max(self.ul, self.uv))
        x_min = mesh.x_min(n)
        k = int(math.ceil(pd * math.log10(x_max / x_min)))
        self.ratio = (x_max / x_min) ** (1.0 / k)   # of neighbouring panels' widths beyond the first
        right = np.concatenate([[0.0], x_min * self.ratio ** np.arange(k + 1.0)])
        self.edges = np.concatenate([-right[::-1], right[1:]])
        p = mesh.nodes
        self.centre = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.half = 0.5 * (self.edges[1:] - self.edges[:-1])
        self.panels = self.centre.size
        t, wt = np.polynomial.legendre.leggauss(p)
        self.x = (self.centre[:, None] + self.half[:, None] * t[None, :]).ravel()
        self.size = self.x.size
        self.left = self.x < 0.0
        self.upsilon = np.where(self.left, self.ul, self.uv)
        self._vinv = np.linalg.inv(np.vander(t, p, increasing=True))   # node values → monomials in t
        self._partial = self._primitives(t) @ self._vinv   # ∫_{−1}^{t_i} L_k
        self._t, self._wt = t, wt
        self.weights = np.repeat(self.half, p) * np.tile(wt, self.panels)   # ∫ L_k over its panel
        self.C = self._integration()
        self._panel_left = self.centre < 0.0
        self._unscale = np.concatenate([1.0 / self.weights, [1.0, 1.0]])   # scaled unknowns → (g, θ, c)
        self.row_minus = np.where(self.left, self.weights, 0.0)     # φ⁻ = ∫_{x<0} g
        self.row_plus = np.where(~self.left, -self.weights, 0.0)    # φ⁺ = −∫_{x>0} g
        self._elastic = -(1.0 / math.pi) * self._assemble(_moment_log, lambda u: np.log(np.abs(u)))
        self._viscous: dict[bool, np.ndarray] = {}   # the viscous kernel's parts from x − s > 0 and < 0
        self._kernels: dict[bool, np.ndarray] = {}   # per sign of v: weight 1 ahead of the line, cos nπ behind
        self.forget_factors()
        self.v = 0.0
        self.A = self._elastic

    def _integration(self) -> np.ndarray:
        """C with φ(x_i) = (C g)_i: the integral of g from the far end of x_i's side."""
        p, P, W, partial = self.mesh.nodes, self.panels, self.weights, self._partial
        C = np.zeros((self.size, self.size))
        full = np.tile(self._wt, (p, 1))
        for i in range(P):
            rows = slice(i * p, (i + 1) * p)
            if self.centre[i] < 0.0:
                C[rows, : i * p] = W[None, : i * p]
                C[rows, rows] = self.half[i] * partial
            else:
                C[rows, (i + 1) * p:] = -W[None, (i + 1) * p:]
                C[rows, rows] = -self.half[i] * (full - partial)
        return C

    def integrate(self, g) -> np.ndarray:
        """C g for g of shape (…, nodes): φ from φ′ (ε from ε′), the integral from the far end of each
        node's side; the panels' integrals summed along each side, in O(nodes) instead of C's dense
        product."""
        G = self._panels(g)
        whole = self._panel_integrals(G)
        part = G @ self._partial.T * self.half[:, None]     # from each panel's left end to its nodes
        before = np.cumsum(whole, axis=-1) - whole           # the panels to the left (x < 0: all of them)
        after = np.cumsum(whole[..., ::-1], axis=-1)[..., ::-1] - whole
        out = np.where(self._panel_left[:, None], before[..., None] + part,
                       -(after[..., None] + whole[..., None] - part))
        return out.reshape(g.shape)

    def _panels(self, g) -> np.ndarray:
        """Node values g of shape (…, nodes) as (…, panels, nodes per panel)."""
        return g.reshape(*g.shape[:-1], self.panels, self.mesh.nodes)

    def _panel_integrals(self, G) -> np.ndarray:
        """Each panel's integral of the polynomial through its node values G (…, panels, nodes)."""
        return (G @ self._wt) * self.half

    def _locate(self, x) -> tuple[np.ndarray, np.ndarray]:
        """The panel of each point x and the point's place in it, t ∈ [−1, 1]."""
        i = np.clip(np.searchsorted(self.edges, x) - 1, 0, self.panels - 1)
        return i, (x - self.centre[i]) / self.half[i]

    def _primitives(self, t) -> np.ndarray:
        """∫_{−1}^{t} τᵏ dτ at the points t (points, nodes per panel): the panel polynomials' integrals
        from the panel's left end, from their monomial coefficients."""
        k = np.arange(self.mesh.nodes)
        return (t[:, None] ** (k + 1) - (-1.0) ** (k + 1)) / (k + 1)

    def _monomials(self, g) -> np.ndarray:
        """Each panel's polynomial through the node values g, as coefficients of tᵏ (panels, nodes)."""
        return self._panels(g) @ self._vinv.T

    def _integrals(self, x, centre, half, moment, kernel) -> np.ndarray:
        """out[i, b, k] = ∫ K(x_i − s) L_k(s) ds over the panels b of centres ``centre`` and half-widths
        ``half`` (L_k: the Lagrange polynomial of node k of the panel): Gauss quadrature where the
        panel is far from x_i, the kernel's exact moments where it is near."""
        p = self.mesh.nodes
        d = x[:, None] - centre[None, :]
        eta = np.broadcast_to(half[None, :], d.shape)
        tq, wq = np.polynomial.legendre.leggauss(FAR_NODES)
        basis_q = np.vander(tq, p, increasing=True) @ self._vinv
        out = np.empty((x.size, centre.size, p))
        rows = max(1, ASSEMBLY_CHUNK // (centre.size * FAR_NODES))   # a block of rows at a time
        for i in range(0, x.size, rows):
            u = d[i:i + rows, :, None] - eta[i:i + rows, :, None] * tq
            out[i:i + rows] = (kernel(u) * (wq * eta[i:i + rows, :, None])) @ basis_q
        ii, jj = np.nonzero(np.abs(d) < NEAR * eta)
        en = half[jj]
        r = d[ii, jj] / en   # the node's offset from the panel centre, in half-widths
        mono = np.zeros((ii.size, p))   # ∫_{−1}^{1} K(d − η t) tᵏ η dt from the moments of K (t = r − u/η)
        moments = [moment(j, r + 1.0, en) - moment(j, r - 1.0, en) for j in range(p)]
        for k in range(p):
            mono[:, k] = sum(comb(k, j) * r ** (k - j) * (-1.0) ** j * moments[j] for j in range(k + 1))
        out[ii, jj, :] = mono @ self._vinv
        return out

    def _assemble(self, moment, kernel, power: float | None = None) -> np.ndarray:
        """A[i, k] = ∫ (K(x_i − s) − K(x_i)) L_k(s) ds: the response at node i to the basis function k
        together with the jump it implies at the line (∫ g + J = 0). K is homogeneous, K(S u) =
        S^(−power) K(u) (``power`` = n), or logarithmic, K(S u) = K(u) + ln S (``power`` None), and the
        panels beyond the first ones are geometric on each side, S·[1, q] with S = x_min·q^(j−1); so
        an entry between two of them is a power of the node's scale times the entry between a
        reference panel of its side, [1, q] or [−q, −1], and the source panel scaled to the same index
        offset (the logarithm's ln S cancels in K(x_i − s) − K(x_i)). Only the rows and columns of the
        first panels, at the line, are integrated directly."""
        p, P, M = self.mesh.nodes, self.panels, self.size
        k = P // 2 - 1                     # geometric panels per side
        first = np.array([k, k + 1])       # the panels at the line, [−x_min, 0] and [0, x_min]
        first_rows = np.arange(k * p, (k + 2) * p)
        first_cols = first_rows            # (the basis functions of those panels)
        out = np.empty((M, P, p))
        out[first_rows] = self._integrals(self.x[first_rows], self.centre, self.half, moment, kernel)
        out[:, first] = self._integrals(self.x, self.centre[first], self.half[first], moment, kernel)
        A = out.reshape(M, M)
        A[first_rows] -= kernel(self.x[first_rows])[:, None] * self.weights[None, :]
        rest = np.setdiff1d(np.arange(M), first_rows)
        A[rest[:, None], first_cols[None, :]] -= kernel(self.x[rest])[:, None] * self.weights[None, first_cols]
        if k == 0:
            return A
        q, t, wt = self.ratio, self._t, self._wt
        c_ref, h_ref = 0.5 * (q + 1.0), 0.5 * (q - 1.0)
        scales = q ** np.arange(-(k - 1), k, dtype=float)      # the offsets −(k − 1) … k − 1
        ref_c = np.concatenate([-c_ref * scales, c_ref * scales])   # source side: left, then right
        ref_h = np.concatenate([h_ref * scales, h_ref * scales])
        weights = (ref_h[:, None] * wt[None, :]).ravel()           # ∫ L_k over each reference panel
        ref = []
        for side in (-1.0, 1.0):                                   # the reference node panel's side
            x = side * c_ref + h_ref * t
            raw = self._integrals(x, ref_c, ref_h, moment, kernel).reshape(p, -1)
            ref.append(raw - kernel(x)[:, None] * weights[None, :])
        ref = np.stack(ref).reshape(2, p, 2, 2 * k - 1, p)     # [node side, node, source side, offset, basis]
        geo = np.concatenate([np.arange(k), np.arange(k + 2, P)])  # every geometric panel:
        side = (geo > k).astype(int)                               # its side (0 left, 1 right),
        j = np.where(side == 1, geo - k - 1, k - geo)              # its index (scale x_min·q^(j−1))
        factor = (self.edges[k + 2] * q ** (j - 1.0)) ** (1.0 if power is None else 1.0 - power)
        nodes = np.arange(p)
        per = max(1, ASSEMBLY_CHUNK // (geo.size * p * p))        # row panels at a time
        for a0 in range(0, geo.size, per):
            a = np.arange(a0, min(a0 + per, geo.size))
            offset = j[None, :] - j[a, None] + (k - 1)              # [row panel, source panel]
            block = ref[side[a, None, None], nodes[None, :, None], side[None, None, :], offset[:, None, :]]
            block *= factor[a, None, None, None]                    # [row panel, node, source panel, basis]
            rows = (geo[a, None] * p + nodes[None, :]).ravel()
            out[rows[:, None], geo[None, :]] = block.reshape(rows.size, geo.size, p)
        return A

    def set_velocity(self, v: float) -> None:
        """The kernel of speed v: elastic plus |v|ⁿ times the viscous part of the sign of v."""
        self.v = float(v)
        if v == 0.0:
            self.A = self._elastic
            return
        n, key = self.n, v > 0.0
        if not self._viscous:   # the kernel's two sides, assembled once; each sign of v weights them
            for side in (True, False):   # the part from x − s > 0, then from x − s < 0
                self._viscous[side] = (gamma(n) / math.pi) * self._assemble(
                    lambda j, w, e: _moment_power(j, w, e, n, side), lambda u: _side(u, side) * np.abs(u) ** (-n), n)
        if key not in self._kernels:
            c = math.cos(math.pi * n)
            ahead, behind = (self._viscous[True], self._viscous[False])[:: 1 if key else -1]
            self._kernels[key] = ahead + c * behind
        self.A = self._elastic + abs(v) ** n * self._kernels[key]

    def unpack(self, z):
        """(g, θ, c) of a state vector."""
        return z[: self.size], z[self.size], z[self.size + 1]

    def residual(self, z) -> np.ndarray:
        """Normal balance at every node, then the Neumann balance (x, y) at the line."""
        g, theta, c = self.unpack(z)
        phi = self.integrate(g)
        pm, pp = self.row_minus @ g, self.row_plus @ g
        out = np.empty(self.size + 2)
        out[: self.size] = 2.0 * (self.A @ g) + self.upsilon * np.cos(phi) ** 2 * g - c
        out[self.size] = self.uv * math.cos(pp) - self.ul * math.cos(pm) - math.cos(theta)
        out[self.size + 1] = self.uv * math.sin(pp) - self.ul * math.sin(pm) + math.sin(theta)
        return out

    def linearise(self, z, scale=None) -> "Linearisation":
        """The exact Jacobian of :meth:`residual` at z (``scale``: its columns multiplied by it)."""
        g, theta, _ = self.unpack(z)
        phi = self.integrate(g)
        pm, pp = self.row_minus @ g, self.row_plus @ g
        border = np.stack([-self.uv * math.sin(pp) * self.row_plus + self.ul * math.sin(pm) * self.row_minus,
                           self.uv * math.cos(pp) * self.row_plus - self.ul * math.cos(pm) * self.row_minus])
        corner = np.array([[math.sin(theta), 0.0], [math.cos(theta), 0.0]])
        return Linearisation(self, [[-self.upsilon * np.sin(2.0 * phi) * g]], [[self.upsilon * np.cos(phi) ** 2]],
                             border, corner, (1,), scale)

    def jacobian(self, z, scale=None) -> np.ndarray:
        """The exact Jacobian of :meth:`residual` as a dense matrix (``scale``: its columns multiplied by it)."""
        return self.linearise(z, scale).dense()

    def forget_factors(self) -> None:
        """Drop the kept Jacobian factors, so that the next solves depend on their own states alone."""
        self._factors: dict[int, tuple] = {}

    def _factor(self, jac: Linearisation, dtype=np.float32) -> tuple:
        """LU factors of the column-scaled Jacobian with its rows equilibrated, kept for v's sign. In
        single precision by default: they serve only as GMRES's preconditioner, the equilibrated
        Jacobian's condition number is ~1e4 (so one or two iterations reach KRYLOV_RTOL), and they
        take half the time and memory of double ones (less traffic when workers share a cache)."""
        matrix, rows = jac.equilibrated(dtype)
        factors = (lu_factor(matrix, overwrite_a=True, check_finite=False), rows)
        self._factors[int(np.sign(self.v))] = factors
        return factors

    @staticmethod
    def _preconditioner(factors):
        """x ↦ P⁻¹x for kept factors (in their precision, the result in double)."""
        lu, rows = factors
        dtype = lu[0].dtype
        return lambda x: lu_solve(lu, (rows * x).astype(dtype, copy=False), check_finite=False).astype(float)

    def _krylov_cap(self) -> int:
        """GMRES iterations worth one factorisation (n³/3 against ~n² work an iteration; measured
        break-even on this mesh's sizes): beyond them the Jacobian is factored afresh."""
        return int(np.clip(self._unscale.size // KRYLOV_PER_ITERATION, 4, 100))

    def _newton_step(self, jac: Linearisation, F, fresh: list) -> np.ndarray | None:
        """−J⁻¹F for the column-scaled Jacobian ``jac`` by GMRES preconditioned with the kept factors,
        refactoring where GMRES needs more than :meth:`_krylov_cap` iterations (``fresh[0]``: the kept
        factors are jac's own), in double precision and directly where even fresh single-precision
        factors do not reach the forcing term; None where it is not finite. The Newton steps are
        inexact to KRYLOV_RTOL (:func:`_gmres`), which keeps the convergence superlinear (Dembo,
        Eisenstat and Steihaug) while a factorisation serves several iterates and speeds."""
        if not np.all(np.isfinite(F)):
            return None
        factors = self._factors.get(int(np.sign(self.v)))
        step = None
        if factors is not None:
            step = _gmres(jac, -F, self._preconditioner(factors), KRYLOV_RTOL, self._krylov_cap())
        if step is None and not fresh[0]:
            factors = self._factor(jac)
            fresh[0] = True
            step = _gmres(jac, -F, self._preconditioner(factors), KRYLOV_RTOL, self._krylov_cap())
        if step is None:   # kept as GMRES's preconditioner from here on
            step = self._preconditioner(self._factor(jac, np.float64))(-F)
        step = step * self._unscale
        return step if np.all(np.isfinite(step)) else None

    def _change(self, step) -> float:
        """The largest change of φ (at the nodes) and θ that a step makes, in rad."""
        return float(max(np.max(np.abs(self.integrate(step[: self.size]))), abs(step[self.size])))

    def initial_state(self) -> np.ndarray:
        """Flat surface, θ = 90°."""
        z = np.zeros(self.size + 2)
        z[self.size] = 0.5 * math.pi
        return z

    def solve_from(self, v: float, starts) -> GradedSolve:
        """:meth:`solve` from the first of ``starts`` (Newton starts; None: flat) that converges; the
        last failure where none does."""
        for z in starts:
            got = self.solve(v, z)
            if got.success:
                break
        return got

    def solve(self, v: float, guess: np.ndarray | None = None, atol: float = NEWTON_ATOL) -> GradedSolve:
        """Newton's method with a backtracking line search from ``guess`` (default: flat), until a
        full step changes φ and θ by less than ``atol`` rad (quadratic convergence: the error left is
        far smaller)."""
        self.set_velocity(v)
        z = self.initial_state() if guess is None else np.array(guess, dtype=float)
        F = self.residual(z)
        it, change = 0, math.inf
        while it < self.MAX_NEWTON:
            it += 1
            jac = self.linearise(z, self._unscale)   # in the scaled unknowns: what φ′ adds to φ
            fresh = [False]   # whether the kept factors are this iterate's Jacobian's
            try:
                step = self._newton_step(jac, F, fresh)
            except (ValueError, np.linalg.LinAlgError) as exc:
                return GradedSolve(v, False, Status.NOT_CONVERGED, f"singular Jacobian ({exc})", nit=it)
            if step is None:
                return GradedSolve(v, False, Status.NOT_CONVERGED, f"Newton step not finite after {it} iterations",
                                   nit=it)
            # the change of φ and θ a full step makes: Newton's error once it converges quadratically
            change = self._change(step)
            if change < atol:
                z = z + step
                break
            # natural monotonicity (Deuflhard): the next step, with this Jacobian, must be shorter
            lam = 1.0
            while True:
                trial = z + lam * step
                Ft = self.residual(trial)
                try:
                    probe = self._newton_step(jac, Ft, fresh)
                except (ValueError, np.linalg.LinAlgError) as exc:
                    return GradedSolve(v, False, Status.NOT_CONVERGED, f"singular Jacobian ({exc})", nit=it)
                nxt = math.inf if probe is None else self._change(probe)
                if nxt <= (1.0 - 0.25 * lam) * change:
                    break
                lam *= 0.5
                if lam < 1e-6:
                    return GradedSolve(v, False, Status.NOT_CONVERGED,
                                       f"no Newton step shortens the next one (steps of {change:.3g} rad) after "
                                       f"{it} iterations{self._hint(z)}", nit=it, residual=change)
            z, F = trial, Ft
            if lam == 1.0 and nxt < atol:   # the simplified correction is Newton's error now (Deuflhard's NLEQ-ERR)
                z, change = z + probe, nxt
                break
        else:
            return GradedSolve(v, False, Status.NOT_CONVERGED,
                               f"Newton stopped after {it} iterations with steps of {change:.3g} rad{self._hint(z)}",
                               nit=it, residual=change)
        out = self._solved(v, z, it, change)
        theta = out.theta
        tip = max(abs(out.phi_minus), abs(out.phi_plus))
        if (why := self._inadmissible(z)) is not None:
            out.success, out.status, out.message = False, Status.NO_SOLUTION, why
        elif not 0.0 < theta < math.pi:
            out.success, out.status = False, Status.NO_SOLUTION
            out.message = f"no travelling wave: the liquid angle is {math.degrees(theta):.4g} deg, outside (0, 180)"
        elif tip >= 0.5 * math.pi:
            out.success, out.status = False, Status.NO_SOLUTION
            out.message = (f"no travelling wave: the solid surface at the line would turn past vertical (|phi| = "
                           f"{math.degrees(tip):.4g} deg), where the normal balance loses its capillary term "
                           "(docs/model.md)")
        return out

    def _hint(self, z) -> str:
        """What a failed solve's last iterate says about why (appended to its message)."""
        return ""

    def _inadmissible(self, z) -> str | None:
        """Why a converged state is no solution of the model, or None."""
        return None

    def _solved(self, v: float, z, it: int, change: float) -> GradedSolve:
        """The converged solve's outputs: the line's angles, the far field's stress and slope, what
        the mesh ends could miss."""
        g, theta, c = self.unpack(z)
        return GradedSolve(v, True, Status.CONVERGED, "converged", float(theta), float(self.row_minus @ g),
                           float(self.row_plus @ g), float(c), self._far(g), self._tip_share(g), it, change, z)

    def _far(self, g) -> float:
        """The largest |φ| (of g = φ′; ε of ε′) on the outermost panels: what the mesh's ends leave."""
        p = self.mesh.nodes
        phi = self.integrate(g)
        return float(max(np.abs(phi[:p]).max(), np.abs(phi[-p:]).max()))

    def _tip_share(self, g) -> float:
        """What the panels at the line could miss, both sides: the first panel's integral of φ′ and
        what a pure cusp c|x|^{−n} fitted to the second panel's integral I₂ puts below x_min,
        I₂/(r^{1−n} − 1) with r the panels' ratio (n → 1: the cusp's content below x_min grows)."""
        mid = self.panels // 2   # panels mid − 1 and mid touch the line
        panel = self._panel_integrals(self._panels(g))
        below = (abs(panel[mid - 2]) + abs(panel[mid + 1])) / (self.ratio ** (1.0 - self.n) - 1.0)
        return float(abs(panel[mid - 1]) + abs(panel[mid]) + below)

    def transfer(self, other: "GradedLine", z) -> np.ndarray:
        """A state of ``other`` (the same line on another mesh of the same ends) as a state of this
        mesh: its slope fields' panel polynomials at this mesh's nodes, the tail as it is. A start for
        Newton on this mesh as close as the two meshes' discretisations (a coarser level solved at the
        same speed is far closer than this level's last speed)."""
        F, M = self.FIELDS, other.size
        i, t = other._locate(self.x)
        powers = t[:, None] ** np.arange(self.mesh.nodes)[None, :]
        out = np.empty(F * self.size + z.size - F * M)
        for f in range(F):
            coef = other._monomials(z[f * M:(f + 1) * M])[i]   # of the panel each node lies in
            out[f * self.size:(f + 1) * self.size] = np.einsum("ij,ij->i", coef, powers)
        out[F * self.size:] = z[F * M:]
        return out

    def phi_at(self, z, x) -> np.ndarray:
        """φ at arbitrary points x ≠ 0 (exact integral of the panels' polynomials)."""
        return self._integral_at(self.unpack(z)[0], x)

    def _integral_at(self, g, x) -> np.ndarray:
        """The field whose slope is g (from the far end of each side) at points x ≠ 0."""
        x = np.asarray(x, dtype=float)
        coef = self._monomials(g)
        i, t = self._locate(x)
        part = (self._primitives(t) * coef[i]).sum(axis=1) * self.half[i]
        cum = np.concatenate([[0.0], np.cumsum(self._panel_integrals(self._panels(g)))])
        left = x < 0.0
        # left: ∫ from −∞ to x; right: −∫ from x to ∞
        return np.where(left, cum[i] + part, -(cum[-1] - cum[i] - part))


class GradedStrainLine(GradedLine):
    """A front line with strain-dependent tensions (the Shuttleworth effect) on one mesh level: the
    strain ε = ∫ε′ from the far end of its side, as φ, with ε(±∞) = 0 and its jump K = −∫ε′ exact; the
    normal and tangential balances

        2 K ⋆ φ′ + cos φ (Υ φ′ cos φ + Υ_ε ε′ sin φ) = c_y,
        2 K ⋆ ε′ + cos φ (−Υ φ′ sin φ + Υ_ε ε′ cos φ) = c_x

    at every node (on a half-space the strain's stiffness is the slope's, so one kernel serves both),
    Υ(ε) of the side (SL at x < 0, SV at x > 0), and at the line the exact Neumann balance with Υ at
    the strained one-sided limits and the equality of the chemical potentials μ(ε⁻) = μ(ε⁺)
    (MODEL sections 4–6). Unknowns: φ′ and ε′ at the nodes, θ, c_y, c_x."""

    FIELDS = 2   # φ′ and ε′, before the tail (θ, c_y, c_x)

    def __init__(self, n: float, liquid: SurfaceEnergy, vapour: SurfaceEnergy, mesh: GradedMesh,
                 per_decade: int | None = None):
        super().__init__(n, float(liquid.stress(0.0)), float(vapour.stress(0.0)), mesh, per_decade)
        self.liquid, self.vapour = liquid, vapour
        self._unscale = np.concatenate([1.0 / self.weights, 1.0 / self.weights, [1.0, 1.0, 1.0]])

    def _surf(self, eps):
        """Υ, Υ_ε, Υ_εε at the nodes for strain eps (SL at x < 0, SV at x > 0)."""
        return surface_stresses(self.left, self.liquid, self.vapour, eps)

    def unpack(self, z):
        """(φ′, θ, c_y): the view the slope's helpers (profiles, tip share) use."""
        M = self.size
        return z[:M], z[2 * M], z[2 * M + 1]

    def unpack_all(self, z):
        """(φ′, ε′, θ, c_y, c_x) of a state vector."""
        M = self.size
        return z[:M], z[M:2 * M], z[2 * M], z[2 * M + 1], z[2 * M + 2]

    def _limits(self, g, h) -> tuple[float, float, float, float]:
        """φ⁻, φ⁺, ε⁻, ε⁺ at the line."""
        return (float(self.row_minus @ g), float(self.row_plus @ g), float(self.row_minus @ h),
                float(self.row_plus @ h))

    def residual(self, z) -> np.ndarray:
        """Normal and tangential balances at every node, then Neumann (x, y) and the chemical
        potentials at the line."""
        g, h, theta, cy, cx = self.unpack_all(z)
        M = self.size
        phi, eps = self.integrate(np.stack([g, h]))
        ups, ups_e, _ = self._surf(eps)
        cp, sp = np.cos(phi), np.sin(phi)
        out = np.empty(2 * M + 3)
        out[:M] = 2.0 * (self.A @ g) + cp * (ups * g * cp + ups_e * h * sp) - cy
        out[M:2 * M] = 2.0 * (self.A @ h) + cp * (-ups * g * sp + ups_e * h * cp) - cx
        out[2 * M:] = line_balance("front", self.vapour, self.liquid, *self._limits(g, h), theta)
        return out

    def linearise(self, z, scale=None) -> "Linearisation":
        """The exact Jacobian of :meth:`residual` at z (``scale``: its columns multiplied by it)."""
        g, h, theta, _, _ = self.unpack_all(z)
        phi, eps = self.integrate(np.stack([g, h]))
        ups, ups_e, ups_ee = self._surf(eps)
        cp, sp = np.cos(phi), np.sin(phi)
        # each balance's local part as coefficients of δφ, δε (through C) and δφ′, δε′ (at the node): the
        # periodic path's, with the sign of these balances (2K ⋆ φ′ = −m ⋆ φ)
        _, _, gy, gx = balance_coefficients(ups, ups_e, ups_ee, cp, sp, g, h)
        local = (tuple(-c for c in gy), tuple(-c for c in gx))
        pm, pp, em, ep = self._limits(g, h)
        a, b = float(self.vapour.stress(ep)), float(self.liquid.stress(em))
        da, db = float(self.vapour.stress_derivative(ep)), float(self.liquid.stress_derivative(em))
        rm, rp = self.row_minus, self.row_plus
        border = np.stack([np.concatenate([-a * math.sin(pp) * rp + b * math.sin(pm) * rm,
                                           da * math.cos(pp) * rp - db * math.cos(pm) * rm]),
                           np.concatenate([a * math.cos(pp) * rp - b * math.cos(pm) * rm,
                                           da * math.sin(pp) * rp - db * math.sin(pm) * rm]),
                           np.concatenate([0.0 * rp, float(self.vapour.chemical_potential_derivative(ep)) * rp
                                           - float(self.liquid.chemical_potential_derivative(em)) * rm])])
        corner = np.zeros((3, 3))
        corner[0, 0], corner[1, 0] = math.sin(theta), math.cos(theta)
        return Linearisation(self, [list(r[:2]) for r in local], [list(r[2:]) for r in local], border, corner,
                             (1, 2), scale)

    def _change(self, step) -> float:
        """The largest change of φ, ε (at the nodes) and θ that a step makes."""
        M = self.size
        return float(max(np.abs(self.integrate(step[:2 * M].reshape(2, M))).max(), abs(step[2 * M])))

    def initial_state(self) -> np.ndarray:
        """Flat and unstrained, θ at Young's angle of the zero-strain energies (90° where it has none)."""
        z = np.zeros(2 * self.size + 3)
        c = self.vapour.g0 - self.liquid.g0
        z[2 * self.size] = math.acos(c) if abs(c) < 1.0 else 0.5 * math.pi
        return z

    def _solved(self, v: float, z, it: int, change: float) -> GradedSolve:
        g, h, theta, cy, cx = self.unpack_all(z)
        pm, pp, em, ep = self._limits(g, h)
        return GradedSolve(v, True, Status.CONVERGED, "converged", float(theta), pm, pp, float(cy),
                           max(self._far(g), self._far(h)), self._tip_share(g) + self._tip_share(h), it, change, z,
                           eps_minus=em, eps_plus=ep, far_tangential=float(cx))

    def dissipation(self, sol: GradedSolve) -> float:
        """P = ∫ σ·u̇ dx with u̇ = −v (ε, φ) (MODEL section 7), the power the solid dissipates at this
        line in a converged solve: per field f (φ and ε, one kernel serving both), 2v|v|ⁿ ∫ f (K_v ⋆
        f′_tot) dx, the viscous part of the kernel's response at the nodes against f by the panels' Gauss
        weights (the elastic part stores, dissipating nothing)."""
        v = sol.velocity
        if v == 0.0:
            return 0.0
        viscous = self._kernels[v > 0.0]
        g, h, *_ = self.unpack_all(sol.state)
        return float(sum(2.0 * v * abs(v) ** self.n * (self.weights * self.integrate(f)) @ (viscous @ f)
                         for f in (g, h)))

    def _strains(self, z):
        """Each surface with its strains at the nodes and at the line (for the checks of the periodic path)."""
        g, h, *_ = self.unpack_all(z)
        eps = self.integrate(h)
        _, _, em, ep = self._limits(g, h)
        return ((self.liquid, np.append(eps[self.left], em), "SL"), (self.vapour, np.append(eps[~self.left], ep), "SV"))

    def _hint(self, z) -> str:
        return wrinkling_hint(self._strains(z))

    def _inadmissible(self, z) -> str | None:
        """1 + ε ≤ 0 anywhere or a surface that wrinkles: no smooth ridge, as on the periodic path."""
        return inadmissible_strain(self._strains(z))

    def eps_at(self, z, x) -> np.ndarray:
        """ε at arbitrary points x ≠ 0 (exact integral of the panels' polynomials of ε′)."""
        return self._integral_at(self.unpack_all(z)[1], x)


def _line_values(sol: GradedSolve, line: str) -> dict:
    """Line outputs of a front-line solve; ``line = "rear"`` reads it as the mirror image of the rear
    line (x → −x, v → −v: φ∓ → −φ±, ε∓ → ε±, the same θ, θ_S and rotation)."""
    pm, pp = (sol.phi_minus, sol.phi_plus) if line == "front" else (-sol.phi_plus, -sol.phi_minus)
    em, ep = (sol.eps_minus, sol.eps_plus) if line == "front" else (sol.eps_plus, sol.eps_minus)
    rotation = -0.5 * (pm + pp) if line == "front" else 0.5 * (pm + pp)
    out = dict(theta=sol.theta, phi_minus=pm, phi_plus=pp, theta_s=math.pi - (pm - pp), rotation=rotation)
    if math.isfinite(em):
        out.update(eps_minus=em, eps_plus=ep)
    return out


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

    def __init__(self, n: float, upsilon_sv: float, upsilon_sl: float, mesh: GradedMesh, surfaces=None):
        self.n, self.mesh = n, mesh
        self.u_sv, self.u_sl = float(upsilon_sv), float(upsilon_sl)
        self.surfaces = surfaces if surfaces is not None and any(x.has_shuttleworth for x in surfaces) else None
        self.lines = [self._line(mesh.per_decade * 2**k) for k in range(mesh.levels)]
        self.middle: GradedLine | None = None     # the order test's mesh, built and solved at rest when first used
        self.static: list[GradedSolve] = []
        self.middle_static: GradedSolve | None = None
        self._states: dict = {}
        self._solves: dict = {}   # (level, sign of v) → its last converged solve (reused at the same speed)
        self.at = 0.0
        self.critical: dict = {}   # (line, sign of v) → CriticalSpeed found in this chain

    def _line(self, per_decade: int) -> GradedLine:
        """The line of one mesh level."""
        if self.surfaces is None:
            return GradedLine(self.n, self.u_sl, self.u_sv, self.mesh, per_decade)
        sv, sl = self.surfaces
        return GradedStrainLine(self.n, sl, sv, self.mesh, per_decade)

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
                               f"{self.u_sl:.4g} gamma and gamma cannot balance at the line (MODEL.md section 9)")
        why = None if self.surfaces is not None else no_young_angle(self.u_sv - self.u_sl)   # constant: Υ = γ⁰
        if why is not None:
            return GradedSolve(0.0, False, Status.NO_SOLUTION, why)
        for k, line in enumerate(self.lines):
            if start is not None:   # the nearby parameters' static state
                starts = [start[k], None]
            else:   # the coarser level's static state carried here (two iterates instead of four)
                starts = [None] if k == 0 else [self._carry(k, self.static[k - 1]), None]
            got = line.solve_from(0.0, starts)   # flat where that fails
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
            got = self.middle.solve_from(0.0, [self._carry("middle", self.static[-1]), None])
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
        self.critical: dict = {}

    def snapshot(self):
        """The continuation states and their speed."""
        return dict(self._states), self.at

    def resume(self, snap) -> None:
        """Continue from a snapshot (of this solver, or of one at nearby parameters: a fit's next
        evaluation); its states are Newton starts, so no solve is reused."""
        self._states, self.at, self._solves = dict(snap[0]), snap[1], {}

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
        got = self._line_of(k).solve_from(v, starts)
        if got.success:
            self._states[key] = got.state
            self._solves[key] = got
        return got

    def solve(self, v: float, tested: bool = False, lines: tuple[str, ...] = LINES):
        """({line: dict of name → (value, error)}, solves) at speed v for each of ``lines`` (front,
        rear or both: their solves are independent); or the failed GradedSolve. ``tested``: with the
        order test on the middle mesh (:func:`order_bound`), where the mesh has one. A line's
        "delta_theta_p" is its share of the drop's Δθ_P (:meth:`_delta_theta_p`); its "tip_share" the
        part of each estimate that bounds what the first panels could miss."""
        tested = tested and self.prepare_middle()
        meshes = self._meshes(tested)
        got = {}   # (mesh, line) → its solve; the rear line is the front line at −v
        for line in lines:
            sv = v if line == "front" else -v
            for k in meshes:
                sol = self._rest(k) if sv == 0.0 else self._solve_level(k, sv)
                if not sol.success:
                    sol.message, sol.line = f"{line} line: {sol.message}", line
                    return sol
                got[(k, line)] = sol
        solves = {line: [got[(k, line)] for k in range(len(self.lines))] for line in lines}
        if tested:
            solves["middle"] = {line: got[("middle", line)] for line in lines}
        L, finest = len(self.lines), self.mesh.finest_per_decade
        out = {}
        for line in lines:
            vals = {}
            for k in meshes:
                d, st = _line_values(got[(k, line)], line), _line_values(self._rest(k), line)
                d["delta_theta"] = d["theta"] - st["theta"]
                d["delta_theta_s"] = d["theta_s"] - st["theta_s"]
                d["delta_rotation"] = d["rotation"] - st["rotation"]
                d["delta_theta_p"] = self._delta_theta_p(v, k, got[(k, line)])
                vals[k] = d
            fine, coarse = vals[L - 1], vals[L - 2]
            top = got[(L - 1, line)]
            # what the mesh's ends could miss, moving and static solves: the first panels' share of the
            # tip's cusp (the mesh refines deeper where it is most of the estimate) and the far slope
            tip = top.tip_share + self.static[-1].tip_share
            ends = tip + top.far_phi + self.static[-1].far_phi
            est = {}
            for key, value in fine.items():
                if v == 0.0 and key.startswith("delta_"):   # zero by definition at rest
                    est[key] = (value, 0.0)
                    continue
                if tested:
                    change = order_bound(coarse[key], vals["middle"][key], value,
                                         (finest // 2, self.mesh.middle_per_decade, finest), self.mesh.nodes)
                else:
                    change = abs(value - coarse[key])
                est[key] = (value, change + ends)
            est["tip_share"] = (tip, 0.0)
            out[line] = est
        self.at = v
        self.last = (v, solves)
        return out, solves

    def _delta_theta_p(self, v: float, k, sol: GradedSolve) -> float:
        """One line's share of the drop's Δθ_P on mesh k: its dissipation over v (sin θ_f(0) + sin θ_r(0))
        (MODEL section 6; the front and rear shares add up to the front line's Δθ_P); NaN with constant
        tensions, whose passive strain (part of P) is not solved here."""
        if self.surfaces is None:
            return math.nan
        if v == 0.0:
            return 0.0
        return self._line_of(k).dissipation(sol) / (2.0 * v * math.sin(self._rest(k).theta))

    def profile(self, x):
        """φ(x), h(x) (h(0±) = 0) and, with a Shuttleworth effect, ε(x) about each line of the last solve
        at the points x ≠ 0 (measured from the line, liquid at x < 0), on the finest mesh, their errors
        the change from the next coarser mesh; with constant tensions ε is NaN (their passive strain is
        not solved on this mesh)."""
        from ..results import Profile

        v, solves = self.last
        x = np.asarray(x, dtype=float)
        out = {}
        for line, sign in (("front", 1.0), ("rear", -1.0)):   # the rear line is the mirrored front line
            fields_ = []
            for k in (-1, -2):
                phi = sign * self.lines[k].phi_at(solves[line][k].state, sign * x)
                eps = (self.lines[k].eps_at(solves[line][k].state, sign * x) if self.surfaces is not None
                       else np.full_like(x, np.nan))   # ε is even under the mirror, φ odd
                fields_.append((phi, _height(x, phi), eps))
            (phi, h, eps), (phi_c, h_c, eps_c) = fields_
            out[line] = dict(x=x, phi=phi, h=h, eps=eps, phi_error=np.abs(phi - phi_c),
                             h_error=np.abs(h - h_c), eps_error=np.abs(eps - eps_c))
        f = out["front"]
        fs = solves["front"][-1]
        prof = Profile(float(v), f["x"], f["phi"], f["h"], f["eps"], f["phi_error"], f["h_error"],
                       phi_minus=fs.phi_minus, phi_plus=fs.phi_plus)
        prof.extra = {"rear": out["rear"], "front_eps_error": f["eps_error"],
                      "attrs": {"discretisation": "graded",
                                "per_decade": self.mesh.finest_per_decade}}
        return prof


def _height(x, phi) -> np.ndarray:
    """h(x) = ∫ tan φ dx from the line (h(0±) = 0 on each side: the tip height has no isolated-line
    limit, MODEL.md section 3), by the trapezoidal rule on the profile's own points."""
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


@dataclass
class CriticalSpeed:
    """The drop speed v_c (signed, v*) beyond which one line has no travelling wave, with its error
    (the bracket's width plus the change from the coarser mesh) and what happens there."""

    line: str
    value: float
    error: float
    reason: str


CRITICAL_RTOL = 1e-4    # relative width of the bisection bracket of a critical speed
CRITICAL_HALVINGS = 40  # a failure from rest is bracketed down to v/2^40 before giving up
CRITICAL_MARCH = 2.0**0.25   # ratio of the continuation steps towards a critical speed


def _margin(sol: GradedSolve) -> tuple[float, str]:
    """How far a line's state is from the end of its travelling waves: the smallest of the tip's
    distance from vertical and the liquid angle's from 0 and π (rad), and which one it is."""
    tip = 0.5 * math.pi - max(abs(sol.phi_minus), abs(sol.phi_plus))
    return min((tip, "the solid surface at the line turns vertical (docs/model.md decision 16)"),
               (sol.theta, "the liquid angle reaches 0"), (math.pi - sol.theta, "the liquid angle reaches 180 deg"))


def _bracket(mesh_line: GradedLine, s_line: float, lo: float, z, v_bad: float):
    """The end of the line's travelling waves between lo (where it has one, state z) and v_bad:
    (v_c, error, what happens there), or None where the waves do not end there. Continuation in
    steps of CRITICAL_MARCH up to the first failure, bisection in log v to a relative CRITICAL_RTOL,
    each trial from the nearest converged state below; a failure at the top that a solve from the
    bracket's bottom does not confirm (Newton lost on a long step) sends the march on. The end is
    proven where the top has no solution, or where the margin (:func:`_margin`) of the last two
    converged speeds runs out, extrapolated, within the bracket: v_c is then that crossing."""
    below: list = []   # (v, margin, what) of the converged speeds, the last two kept
    for _ in range(100):
        hi = min(lo * CRITICAL_MARCH, v_bad)
        got = mesh_line.solve(s_line * hi, z)
        if got.success:
            if hi >= v_bad:
                return None   # (v_bad was solved after all)
            lo, z = hi, got.state
            below = (below + [(hi, *_margin(got))])[-2:]
            continue
        while hi > lo * (1.0 + CRITICAL_RTOL):
            mid = math.sqrt(lo * hi)
            trial = mesh_line.solve(s_line * mid, z)
            if trial.success:
                lo, z = mid, trial.state
                below = (below + [(mid, *_margin(trial))])[-2:]
            else:
                hi = mid
        top = mesh_line.solve(s_line * hi, z)
        if top.success:
            lo, z = hi, top.state
            below = (below + [(hi, *_margin(top))])[-2:]
            continue
        centre = math.sqrt(lo * hi)
        if len(below) == 2:
            (v1, m1, _), (v2, m2, what) = below
            crossing = v2 - m2 * (v2 - v1) / (m2 - m1) if m2 != m1 else math.inf
            if lo <= crossing <= hi * (1.0 + 10.0 * CRITICAL_RTOL):
                return crossing, (hi - lo) + abs(crossing - centre), f"no travelling wave beyond: {what}"
        if top.status == Status.NO_SOLUTION:
            return centre, hi - lo, top.message
        return None
    return None


def critical_speed(solver: GradedSolver, line: str, v_bad: float) -> CriticalSpeed | None:
    """Where ``line`` stops having a travelling wave between the solver's last converged speed
    (solver.at, or rest) and ``v_bad``, where it has none, on each mesh level (:func:`_bracket`);
    the error adds the change from the coarser level. None where no level proves an end."""
    sign = 1.0 if v_bad > 0.0 else -1.0
    s_line = sign if line == "front" else -sign   # the speed of the front-line solve (rear: mirrored)
    start = abs(solver.at) if solver.at * sign > 0.0 else 0.0
    found = []
    for k, mesh_line in enumerate(solver.lines):
        lo, z = start, (solver._states[(k, s_line)] if start > 0.0 else solver.static[k].state)
        if lo == 0.0:   # from rest: the largest v/2^j that converges from the static state
            for j in range(1, CRITICAL_HALVINGS + 1):
                got = mesh_line.solve(s_line * abs(v_bad) * 2.0**-j, z)
                if got.success:
                    lo, z = abs(v_bad) * 2.0**-j, got.state
                    break
            else:
                return None
        got = _bracket(mesh_line, s_line, lo, z, abs(v_bad))
        if got is None:
            return None
        found.append(got)
    (value, err, why), (coarse, _, _) = found[-1], found[-2]
    return CriticalSpeed(line, sign * value, err + abs(value - coarse), why)


def graded_point(solver: GradedSolver, v: float, failure: GradedSolve | None = None, tested: bool = False,
                 lines: tuple[str, ...] = LINES):
    """The PointResult of one speed on a graded mesh, from the solver's current states, for ``lines``:
    both (the drop's point), or one, that line's half (:func:`~softridge_cli.results.merge_lines`
    makes the drop's point of two halves solved apart; the lines' solves are independent). ``tested``:
    with the order test of :meth:`GradedSolver.solve`. A speed beyond a line's critical speed (found
    by :func:`critical_speed` once per chain and sign) is no_solution and says so."""
    from ..results import PointResult, merge_lines

    t0 = time.perf_counter()
    point = PointResult(velocity=float(v), line="" if len(lines) > 1 else lines[0])
    if failure is not None:
        point.failed(failure.status, failure.message)
        return point
    sign = 1.0 if v > 0.0 else -1.0

    def beyond():
        return sorted((c for c in solver.critical.values() if c.value * sign > 0.0 and abs(v) >= abs(c.value)),
                      key=lambda c: abs(c.value))

    known = beyond()
    got, retries = (None, 0) if known else solve_with_retries(solver, float(v), tested=tested, lines=lines)
    # where does each line stop? (not asked of the order test's extra solve: the plain point has answered)
    if not known and not tested and not isinstance(got, tuple) and getattr(got, "line", ""):
        for name in lines:
            found = critical_speed(solver, name, float(v))
            if found is not None:
                solver.critical[(name, sign)] = found
        known = beyond()
    if known:
        c = known[0]
        point.failed(Status.NO_SOLUTION, f"beyond the critical speed v_c = {c.value:.6g} ± {c.error:.2g} v* of the "
                     f"{c.line} line: {c.reason} (v = {v:g} v*)")
        point.diagnostics = {"discretisation": 1.0}
        for c in known:
            point.diagnostics.update({f"critical_speed_{c.line}": c.value, f"critical_speed_{c.line}_error": c.error})
        point.wall_time = time.perf_counter() - t0
        return point
    if not isinstance(got, tuple):
        point.failed(got.status, f"{got.message} (v = {v:g} v*)")
        point.wall_time = time.perf_counter() - t0
        return point
    ests, solves = got
    halves = [_line_half(solver, v, name, ests[name], solves, retries) for name in lines]
    point = halves[0] if len(halves) == 1 else merge_lines(*halves)
    point.wall_time = time.perf_counter() - t0
    return point


def _line_half(solver: GradedSolver, v: float, name: str, est: dict, solves: dict, retries: int):
    """One line's half of a point (``line`` = name) from its estimates and solves; its delta_theta_p
    is the line's share of the drop's Δθ_P."""
    from ..results import LineResult, PointResult

    point = PointResult(velocity=float(v), line=name)
    top = solves[name][-1]
    point.nfev = sum(s.nit for s in solves[name])
    if "middle" in solves:
        point.nfev += solves["middle"][name].nit
    point.diagnostics = {
        "newton_iterations": float(point.nfev),
        "residual": top.residual,
        "mean_traction": abs(top.far_stress),
        "far_phi": top.far_phi,
        "retries": float(retries),
        "discretisation": 1.0,
        "per_decade": float(solver.mesh.finest_per_decade),
        "grid_points": float(solver.unknowns),
    }
    if "middle" in solves:
        point.diagnostics["per_decade_middle"] = float(solver.mesh.middle_per_decade)
    point.diagnostics["tip_share"] = est["tip_share"][0]   # the part of the estimate the first panels make
    point.diagnostics["tip_digits"] = float(solver.mesh.tip_digits)
    tension = (solver.u_sl, solver.u_sv) if name == "front" else (solver.u_sv, solver.u_sl)   # (minus, plus)
    strain = {}
    if solver.surfaces is not None:   # Υ at the strained one-sided limits: SL inside the drop, SV outside
        plus, minus = _sides(name, *solver.surfaces)
        em, ep = est["eps_minus"][0], est["eps_plus"][0]
        strain = dict(eps_minus=em, eps_plus=ep, upsilon_minus=float(minus.stress(em)),
                      upsilon_plus=float(plus.stress(ep)))
        tension = (strain["upsilon_minus"], strain["upsilon_plus"])
    line = LineResult(
        theta=est["theta"][0], delta_theta=est["delta_theta"][0],
        delta_theta_error=est["delta_theta"][1] + 1e-13,
        theta_s=est["theta_s"][0], delta_theta_s=est["delta_theta_s"][0],
        theta_s_error=est["theta_s"][1] + 1e-13,
        rotation=est["rotation"][0], delta_rotation=est["delta_rotation"][0],
        delta_theta_p=est["delta_theta_p"][0], delta_theta_p_error=est["delta_theta_p"][1] + 1e-13,
        phi_minus=est["phi_minus"][0], phi_plus=est["phi_plus"][0],
        upsilon_minus=tension[0], upsilon_plus=tension[1],
        **{k: strain[k] for k in ("eps_minus", "eps_plus") if k in strain},
    )
    setattr(point, name, line)
    if strain:   # the chemical-potential condition's other roots: an ambiguous branch is not a result
        from .isolated import ambiguous_branch

        ambiguous_branch(point, name, *solver.surfaces, line, est["eps_plus"][1] + est["eps_minus"][1])
    return point
