"""One front line on one graded mesh level: the kernel's product integration, the residual, its
Jacobian and Newton's method with kept factors."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lu_factor, lu_solve
from scipy.special import gamma

from ...floatenv import flush_subnormals_for
from ...results import Status
from ..balance import liquid_angle_refusal_of, neumann_coefficients, neumann_residual
from .krylov import _gmres, refined_solve
from .mesh import GradedMesh
from .orders import NEWTON_ATOL
from .twogrid import TWO_GRID_CAP, TwoGrid


@functools.lru_cache(maxsize=None)
def _gauss(nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points and weights on [−1, 1], computed once per count (each level's assembly
    asks for them ~10 times)."""
    t, w = np.polynomial.legendre.leggauss(nodes)
    t.flags.writeable = w.flags.writeable = False
    return t, w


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
SMOOTH_FAR_NODES = 6   # of a layer's smooth kernels on panels beyond SMOOTH_NEAR half-widths (FAR_NODES nearer)
SMOOTH_NEAR = 12.0
TIP_PIECE_RATIO = 1.25   # an enriched tip's quadrature pieces (GradedLine._tip_columns): their ratio,
TIP_PIECE_NODES = 8      # and Gauss nodes each (the interpolated density's error ~1e-10)
KRYLOV_RTOL = 1e-4          # forcing term of the inexact Newton steps on kept factors
CHORD_CONTRACTION = 1e-2    # the weakest contraction at which Newton keeps its Jacobian (the chord method, GradedLine.solve)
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
    strain: np.ndarray | None = field(default=None, repr=False)   # ε′ at the nodes: constant tensions' passive strain
    strain_amplitude: float = math.nan   # a one-sided line's passive strain mode's amplitude (onesided.py)


class Linearisation:
    """The Jacobian of a line's residual at one iterate, its columns scaled: F fields of node unknowns
    (φ′, and ε′ with a Shuttleworth effect), whose balance r responds to field c through C (the
    integral: ``through[r][c]`` δf), at the node (``at[r][c]`` δf′) and, for r = c, by the kernel
    (2A δf′) and subtracts the constant ``constant[r]`` of the tail (θ and the constants); the line's
    conditions are ``border`` (against the node unknowns) and ``corner`` (against the tail). Its
    products take one matrix-vector product with A per field and O(nodes) more (GMRES's iterations
    read A, not the Jacobian, F² times its size); the dense matrix is formed only where it is factored."""

    def __init__(self, line: "GradedLine", through, at, border, corner, constant, scale=None, coupling=None,
                 kernels=None, cross=()):
        self.line, self.through, self.at = line, through, at
        self.border, self.corner, self.constant = border, corner, constant
        self.scale = scale
        # a layer's: the first balance gains B (through_b δφ + at_b δφ′), B the line's coupling matrix
        self.coupling = coupling
        # each balance's kernel (None: the line's A for every one); ``cross``: (r, X, s), balance r gains X
        # times balance s's local part (a layer's strain line: the tractions' couplings B and E)
        self.kernels = kernels
        self.cross = tuple(cross)
        self.c_rows = None   # the rows' factors of the constants (None: 1; GradedLine._tip_nodes)
        self._smoother = None

    def __matmul__(self, x) -> np.ndarray:
        line, F = self.line, len(self.at)
        M = line.size
        u = x if self.scale is None else x * self.scale
        U = u[:F * M].reshape(F, M)
        CU = line.integrate(U)
        y = np.empty_like(u)
        for r in range(F):   # a matrix-vector product per field: BLAS's product with F columns is 2–3× slower
            yr = y[r * M:(r + 1) * M]
            np.matmul(line.A if self.kernels is None else self.kernels[r], U[r], out=yr)
            yr *= 2.0
            if self.c_rows is None:
                yr -= u[F * M + self.constant[r]]
            else:
                yr -= self.c_rows * u[F * M + self.constant[r]]
            for c in range(F):
                yr += self.through[r][c] * CU[c] + self.at[r][c] * U[c]
        for r, X, src in self.cross:
            y[r * M:(r + 1) * M] += X @ sum(self.through[src][c] * CU[c] + self.at[src][c] * U[c] for c in range(F))
        if self.coupling is not None:
            through_b, at_b = self.coupling
            y[:M] += line.B @ (through_b * CU[0] + at_b * U[0])
        y[F * M:] = self.border @ u[:F * M] + self.corner @ u[F * M:]
        return y

    def panel_smoother(self):
        """x ↦ the node unknowns' solution of each panel's own block (its nodes, every field; the
        line's unknowns left at 0): the block-Jacobi sweep of a two-grid cycle, formed once."""
        if self._smoother is None:
            line, F = self.line, len(self.at)
            M, p = line.size, line.mesh.nodes
            nodes = np.arange(M).reshape(-1, p)
            pairs = (nodes[:, :, None], nodes[:, None, :])
            C = line.C[pairs]
            blocks = np.empty((nodes.shape[0], F * p, F * p))
            diagonal = np.arange(p)
            for r in range(F):
                for c in range(F):
                    b = C * self.through[r][c][nodes][:, :, None]
                    if r == c:
                        b += 2.0 * (line.A if self.kernels is None else self.kernels[r])[pairs]
                    b[:, diagonal, diagonal] += self.at[r][c][nodes]
                    if self.scale is not None:
                        b *= self.scale[c * M + nodes][:, None, :]
                    blocks[:, r * p:(r + 1) * p, c * p:(c + 1) * p] = b
            inverse = np.linalg.inv(blocks)
            index = np.concatenate([nodes + f * M for f in range(F)], axis=1)

            def smooth(r):
                x = np.zeros_like(r)
                x[index] = np.einsum("bij,bj->bi", inverse, r[index])
                return x
            self._smoother = smooth
        return self._smoother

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
            kernel = line.A if self.kernels is None else self.kernels[r]
            for c in range(F):
                block = out[:, c * M:(c + 1) * M]
                np.multiply(line.C[i:i + hi - lo], self.through[r][c][i:i + hi - lo, None], out=block)
                if r == c:
                    block += kernel[i:i + hi - lo]
                    block += kernel[i:i + hi - lo]
                block[np.arange(hi - lo), local] += self.at[r][c][local]
            for target, X, src in self.cross:
                if target == r:
                    rows_x = X[i:i + hi - lo]
                    for c in range(F):
                        out[:, c * M:(c + 1) * M] += (line.integrate_rows(rows_x * self.through[src][c][None, :])
                                                      + rows_x * self.at[src][c][None, :])
            if self.coupling is not None and r == 0:
                through_b, at_b = self.coupling
                rows_b = line.B[i:i + hi - lo]
                out[:, :M] += line.integrate_rows(rows_b * through_b[None, :]) + rows_b * at_b[None, :]
            out[:, F * M:] = 0.0
            out[:, F * M + self.constant[r]] = -1.0 if self.c_rows is None else -self.c_rows[i:i + hi - lo]
        if self.scale is not None:
            out *= self.scale[None, :]
        return out


class StrainSystem:
    """The passive strain's bordered matrix at a line's speed (:meth:`GradedLine.passive_strain`: 2A
    in the scaled unknowns, weight × ε′ at the nodes, bordered with c_x and the first panels' gauge),
    each row scaled to a largest entry of 1, as :func:`~.krylov.refined_solve` uses it, not formed
    in double precision: its product in double precision from the kernel A (one matrix-vector
    product), and its row-major copy in single precision for the factors, formed with the row scales
    in one pass over A, a block of rows at a time in cache (instead of forming, scaling and
    converting a double matrix)."""

    def __init__(self, line: "GradedLine", kernel: np.ndarray | None = None):
        M = line.size
        # the tangential balance's kernel at the line's speed: the normal one's on a half-space (given on a layer)
        self.A, self.first, self.size = line.A if kernel is None else kernel, line._first_nodes, M
        self.columns = 2.0 * line._unscale[:M]   # 2A in the scaled unknowns (weight × ε′)
        self.rows, self._single = self._formed(np.float32)

    def _formed(self, dtype) -> tuple[np.ndarray, np.ndarray]:
        """(the row scales, the equilibrated matrix in ``dtype``, row-major)."""
        M = self.size
        out = np.empty((M + 1, M + 1), dtype)
        rows = np.empty(M + 1)
        buf = np.empty((EQUILIBRATE_ROWS, M))
        for lo in range(0, M, EQUILIBRATE_ROWS):
            hi = min(lo + EQUILIBRATE_ROWS, M)
            block = np.multiply(self.A[lo:hi], self.columns, out=buf[: hi - lo])
            largest = np.maximum(np.maximum(block.max(axis=1), -block.min(axis=1)), 1.0)   # (the border's −1)
            rows[lo:hi] = 1.0 / largest
            block *= rows[lo:hi, None]
            out[lo:hi, :M] = block
        rows[M] = 1.0   # the last row: 1 at the first panels' nodes
        out[:M, M] = -rows[:M]
        out[M] = 0.0
        out[M, self.first] = 1.0
        return rows, out

    def __matmul__(self, x) -> np.ndarray:
        M = self.size
        y = np.empty(M + 1)
        np.matmul(self.A, self.columns * x[:M], out=y[:M])
        y[:M] -= x[M]
        y[M] = x[self.first].sum()
        y *= self.rows
        return y

    def astype(self, dtype) -> np.ndarray:
        """The matrix in ``dtype``, row-major, a new array the caller may overwrite (in single precision
        first the copy formed with the row scales)."""
        single, self._single = self._single, None
        if single is not None and np.dtype(dtype) == np.float32:
            return single
        return self._formed(dtype)[1]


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
        self.coarser: GradedLine | None = None   # the next coarser level: its factors serve the static solve (TwoGrid)
        self._two_grid: TwoGrid | None = None
        pd = per_decade or mesh.per_decade
        x_max = mesh.x_max(max(self.ul, self.uv))
        # first panels carrying the tip's cusp (_enrich_tip; a strain line's stay polynomial)
        self.enriched = mesh.enriched(n) and self.FIELDS == 1
        x_min = mesh.x_min(n, max(self.ul, self.uv), self.enriched)
        right = np.concatenate([[0.0], mesh.edges(pd, n, max(self.ul, self.uv), self.enriched)])
        # of neighbouring panels' widths beyond the first (near the line; mesh.edges)
        self.ratio = 10.0 ** (1.0 / pd) if mesh.layer else (x_max / x_min) ** (1.0 / (right.size - 2))
        self.edges = np.concatenate([-right[::-1], right[1:]])
        # a layer: its kernels' smooth parts (layer.py) and the tangential traction's coupling B (None: half-space)
        self.thickness = mesh.thickness
        self.B: np.ndarray | None = None
        p = mesh.nodes
        self.centre = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.half = 0.5 * (self.edges[1:] - self.edges[:-1])
        self.panels = self.centre.size
        t, wt = _gauss(p)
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
        self._c_rows = None   # the balance rows' factors of c (None: all 1; an enriched tip's rows: dx/dξ)
        if self.enriched:
            self._tip_nodes()
        if math.isfinite(self.thickness):
            self._layer_kernels()
        else:
            self._elastic = -(1.0 / math.pi) * self._assemble(_moment_log, lambda u: np.log(np.abs(u)))
        self._kernel: np.ndarray | None = None      # v > 0's viscous part: weight 1 ahead of the line, cos nπ behind
        self.table = None   # a tabulated gel's kernel (table.py): its correction is added at each speed
        self._moving: np.ndarray | None = None       # A at the line's speed v ≠ 0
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

    def integrate_rows(self, X) -> np.ndarray:
        """X @ C for X of shape (rows, nodes) in O(rows × nodes), C's structure (:meth:`_integration`):
        a column k of a left panel q gathers W_k × the rows' values at the left panels beyond q and its own
        panel's partial integrals; of a right panel, −W_k × those at the right panels before q and its own."""
        R, p, P = X.shape[0], self.mesh.nodes, self.panels
        Xp = X.reshape(R, P, p)
        sums = Xp.sum(axis=-1)                                   # (rows, panels)
        left = self._panel_left
        beyond = np.cumsum(np.where(left, sums, 0.0)[:, ::-1], axis=1)[:, ::-1] - np.where(left, sums, 0.0)
        before = np.cumsum(np.where(left, 0.0, sums), axis=1) - np.where(left, 0.0, sums)
        full = np.tile(self._wt, (p, 1))
        own_left = np.einsum("rqi,ik->rqk", Xp, self._partial) * self.half[None, :, None]
        own_right = -np.einsum("rqi,ik->rqk", Xp, full - self._partial) * self.half[None, :, None]
        W = self.weights.reshape(P, p)[None]
        out = np.where(left[None, :, None], W * beyond[..., None] + own_left, -W * before[..., None] + own_right)
        return out.reshape(R, P * p)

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

    def _integrals(self, x, centre, half, moment, kernel, nodes: int | None = None) -> np.ndarray:
        """out[i, b, k] = ∫ K(x_i − s) L_k(s) ds over the panels b of centres ``centre`` and half-widths
        ``half`` (L_k: the Lagrange polynomial of node k of the panel; ``nodes`` Gauss nodes a panel,
        default the mesh's): Gauss quadrature where the panel is far from x_i, the kernel's exact
        moments where it is near."""
        p = self.mesh.nodes if nodes is None else nodes
        vinv = self._vinv if nodes is None else np.linalg.inv(np.vander(_gauss(p)[0], p, increasing=True))
        d = x[:, None] - centre[None, :]
        eta = np.broadcast_to(half[None, :], d.shape)
        tq, wq = _gauss(FAR_NODES)
        basis_q = np.vander(tq, p, increasing=True) @ vinv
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
            mono[:, k] = sum(math.comb(k, j) * r ** (k - j) * (-1.0) ** j * moments[j] for j in range(k + 1))
        out[ii, jj, :] = mono @ vinv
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
        first_rows = self._first_nodes
        first_cols = first_rows            # (the basis functions of those panels)
        out = np.empty((M, P, p))
        out[first_rows] = self._integrals(self.x[first_rows], self.centre, self.half, moment, kernel)
        out[:, first] = self._integrals(self.x, self.centre[first], self.half[first], moment, kernel)
        A = out.reshape(M, M)
        A[first_rows] -= kernel(self.x[first_rows])[:, None] * self.weights[None, :]
        rest = np.delete(np.arange(M), first_rows)
        A[rest[:, None], first_cols[None, :]] -= kernel(self.x[rest])[:, None] * self.weights[None, first_cols]
        if k == 0:
            return self._enrich_tip(A, moment, kernel) if self.enriched else A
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
        # a row panel of index j_a on side s_a meets the source panels of side s_b at the offsets
        # j_b − j_a + k − 1: a run of k consecutive offsets of the reference, reversed for the left
        # side's sources (their index falls from k to 1 along the mesh)
        sources = (ref[:, :, 0, ::-1], ref[:, :, 1])   # [node side, node, offset run, basis]
        spans = (slice(0, k), slice(k + 2, P))         # the two sides' source panels
        geo = np.concatenate([np.arange(k), np.arange(k + 2, P)])  # every geometric panel:
        side = (geo > k).astype(int)                               # its side (0 left, 1 right),
        j = np.where(side == 1, geo - k - 1, k - geo)              # its index (scale x_min·q^(j−1))
        factor = (self.edges[k + 2] * q ** (j - 1.0)) ** (1.0 if power is None else 1.0 - power)
        for g, s_a, j_a, f in zip(geo.tolist(), side.tolist(), j.tolist(), factor):   # each row panel
            rows = out[g * p:(g + 1) * p]
            np.multiply(sources[0][s_a, :, j_a - 1:j_a - 1 + k], f, out=rows[:, spans[0]])
            np.multiply(sources[1][s_a, :, k - j_a:2 * k - j_a], f, out=rows[:, spans[1]])
        return self._enrich_tip(A, moment, kernel) if self.enriched else A

    def _tip_nodes(self) -> None:
        """An enriched tip's first panels: on [0, x_min] (and its mirror image) the panel's coordinate
        is ξ = x_min (x/x_min)^{1−n} and the unknown dφ/dξ, a polynomial in ξ: φ′ = (1−n)(x_min/x)ⁿ dφ/dξ
        is the tip's cusp |x|^{−n} times a power series in x^{1−n} (docs/method.md), so the panel holds
        all of it down to the line. ``x`` keeps the nodes' ξ (what the integration, the levels' transfer
        and the panel polynomials use); ``_tip_x`` holds where they are, the collocation points, and
        ``_c_rows`` their balance rows' factor dx/dξ (the rows are multiplied by it: in dφ/dξ the
        capillary term is Υ cos²φ × the unknown, as on every other node)."""
        first, x_min = self._first_nodes, self.edges[self.panels // 2 + 1]
        xi = self.x[first]
        self._tip_x = np.sign(xi) * x_min * (np.abs(xi) / x_min) ** (1.0 / (1.0 - self.n))
        self._c_rows = np.ones(self.size)
        self._c_rows[first] = (np.abs(self._tip_x) / x_min) ** self.n / (1.0 - self.n)

    def _enrich_tip(self, A: np.ndarray, moment, kernel) -> np.ndarray:
        """A with the enriched first panels' rows and columns (:meth:`_tip_nodes`): their rows at the
        nodes' true places, against every other panel as in :meth:`_integrals`, multiplied by dx/dξ;
        every row against their basis functions by :meth:`_tip_columns`."""
        first, p = self._first_nodes, self.mesh.nodes
        k = self.panels // 2 - 1
        X = self.x.copy()
        X[first] = self._tip_x
        others = np.delete(np.arange(self.panels), [k, k + 1])
        columns = np.delete(np.arange(self.size), first)
        rows = self._integrals(X[first], self.centre[others], self.half[others], moment, kernel).reshape(2 * p, -1)
        A[first[:, None], columns[None, :]] = rows - kernel(X[first])[:, None] * self.weights[None, columns]
        A[:, first] = self._tip_columns(X, moment, kernel)
        A[first] *= self._c_rows[first, None]
        return A

    def _tip_columns(self, X, moment, kernel) -> np.ndarray:
        """∫ (K(X_i − s) − K(X_i)) f_k(s) ds for the enriched first panels' basis functions, f_k = L_k(ξ(s))
        dξ/ds their densities in x (left panel's, then right's): f_k interpolated on pieces geometric in
        |s| (ratio TIP_PIECE_RATIO, TIP_PIECE_NODES Gauss nodes each; |s|^{−n} times a polynomial in
        |s|^{1−n} is analytic in each) from 1e-16 of the deepest node to x_min, and integrated against
        K exactly where near as in :meth:`_integrals`; the interpolant's own integral is what K(X_i)
        multiplies, so the entry vanishes with the kernel's variation; below the pieces the entries' part
        is below 1e-16 × |K′(X_i)| of theirs."""
        n, p, P = self.n, self.mesh.nodes, TIP_PIECE_NODES
        x_min = self.edges[self.panels // 2 + 1]
        low = np.abs(self._tip_x).min() * 1e-16
        pieces = int(math.ceil(math.log(x_min / low) / math.log(TIP_PIECE_RATIO)))
        e = x_min * (low / x_min) ** (np.arange(pieces, -1.0, -1.0) / pieces)
        e[-1] = x_min
        centre, half = 0.5 * (e[1:] + e[:-1]), 0.5 * (e[1:] - e[:-1])
        ts, ws = _gauss(P)
        s = (centre[:, None] + half[:, None] * ts[None, :]).ravel()
        lagrange = np.vander(2.0 * (s / x_min) ** (1.0 - n) - 1.0, p, increasing=True) @ self._vinv
        f = lagrange * ((1.0 - n) * (x_min / s) ** n)[:, None]          # (sub-nodes, p): the right panel's
        f_left = f.reshape(pieces, P, p)[:, ::-1, ::-1].reshape(-1, p)   # the mirror image's, at −s
        weight = (half[:, None] * ws[None, :]).ravel()
        mass = weight @ f                                                # ∫ f_k of the interpolants
        out = np.empty((X.size, 2 * p))
        near = np.flatnonzero(np.abs(X) < NEAR * x_min)   # rows some piece is near: exact moments
        for i in range(0, near.size, max(1, ASSEMBLY_CHUNK // (s.size * FAR_NODES))):
            rows = near[i:i + max(1, ASSEMBLY_CHUNK // (s.size * FAR_NODES))]
            for side, cols, dens in ((-1.0, slice(0, p), f_left), (1.0, slice(p, 2 * p), f)):
                raw = self._integrals(X[rows], side * centre, half, moment, kernel, P).reshape(rows.size, -1)
                out[rows, cols] = raw @ dens
        out[near] -= kernel(X[near])[:, None] * np.concatenate([mass[::-1], mass])[None, :]
        # the other rows: every piece ≥ 3 x_min away, ≥ 30 of its half-widths, by its own Gauss nodes; those
        # below 1e-13 x_min left out (K(X − s) − K(X) ~ s K′(X) there: < 1e-13 × |X K′(X)| of the entry)
        far = np.flatnonzero(np.abs(X) >= NEAR * x_min)
        keep = s >= 1e-13 * x_min
        s, weight, f = s[keep], weight[keep], f[keep]
        mass = weight @ f
        for i in range(0, far.size, max(1, ASSEMBLY_CHUNK // s.size)):
            rows = far[i:i + max(1, ASSEMBLY_CHUNK // s.size)]
            x = X[rows, None]
            out[rows, :p] = (kernel(x + s[None, :]) * weight) @ f[:, ::-1]   # (at −s: the mirrored basis)
            out[rows, p:] = (kernel(x - s[None, :]) * weight) @ f
            out[rows] -= kernel(X[rows])[:, None] * np.concatenate([mass[::-1], mass])[None, :]
        return out

    def _assemble_direct(self, moment, kernel, power=None) -> np.ndarray:
        """:meth:`_assemble`'s matrix with every entry integrated directly (a mesh whose panels are not
        geometric throughout: a layer's)."""
        M = self.size
        A = self._integrals(self.x, self.centre, self.half, moment, kernel).reshape(M, M)
        A -= kernel(self.x)[:, None] * self.weights[None, :]
        return A

    def _assemble_smooth(self, kernel, jump: bool, scale: float) -> np.ndarray:
        """∫ K(x_i − s) L_k(s) ds for a kernel analytic within ~2 ``scale`` of the real axis (a layer's
        smooth parts, scale h₀), by Gauss points on every panel: SMOOTH_FAR_NODES beyond SMOOTH_NEAR
        half-widths, FAR_NODES nearer; a near panel wider than ``scale`` is cut at ±scale·2^m about the
        node (FAR_NODES points on each piece): there the kernel changes on scales down to ``scale`` (its
        far-field polynomial's kink at 0, the logarithm's smoothing). With ``jump`` less K(x_i) ∫L_k, the
        jump's share as in :meth:`_assemble`."""
        p, M = self.mesh.nodes, self.size
        out = np.empty((M, self.panels, p))
        tq, wq = _gauss(SMOOTH_FAR_NODES)
        basis = np.vander(tq, p, increasing=True) @ self._vinv
        s = self.centre[:, None] + self.half[:, None] * tq[None, :]     # (panels, nodes)
        w = self.half[:, None] * wq[None, :]
        rows = max(1, ASSEMBLY_CHUNK // s.size)
        for i in range(0, M, rows):
            u = self.x[i:i + rows, None, None] - s[None]
            out[i:i + rows] = (kernel(u) * w[None]) @ basis
        d = self.x[:, None] - self.centre[None, :]
        ii, jj = np.nonzero(np.abs(d) < SMOOTH_NEAR * self.half[None, :])
        tq, wq = _gauss(FAR_NODES)
        basis = np.vander(tq, p, increasing=True) @ self._vinv
        for lo in range(0, ii.size, ASSEMBLY_CHUNK // FAR_NODES):
            a, b = ii[lo:lo + ASSEMBLY_CHUNK // FAR_NODES], jj[lo:lo + ASSEMBLY_CHUNK // FAR_NODES]
            u = self.x[a, None] - (self.centre[b, None] + self.half[b, None] * tq[None, :])
            out[a, b, :] = (kernel(u) * (self.half[b, None] * wq[None, :])) @ basis
        ii, jj = np.nonzero((np.abs(d) < NEAR * self.half[None, :]) & (self.half[None, :] > scale))
        if ii.size:
            top = int(math.ceil(math.log2(2.0 * (NEAR + 1.0) * self.half[jj].max() / scale)))
            cuts = scale * 2.0 ** np.arange(-1.0, top + 1.0)
            template = np.concatenate([-cuts[::-1], [0.0], cuts])       # offsets s − x_i of the pieces' ends
            lo = (self.centre[jj] - self.half[jj] - self.x[ii])[:, None]
            hi = (self.centre[jj] + self.half[jj] - self.x[ii])[:, None]
            ends = np.clip(template[None, :], lo, hi)                   # (pairs, pieces + 1): empty pieces vanish
            a, b = ends[:, :-1], ends[:, 1:]
            mid, half = 0.5 * (a + b), 0.5 * (b - a)
            offset = mid[:, :, None] + half[:, :, None] * tq[None, None, :]   # s − x_i at the pieces' nodes
            weight = half[:, :, None] * wq[None, None, :]
            t = (self.x[ii][:, None, None] + offset - self.centre[jj][:, None, None]) / self.half[jj][:, None, None]
            lagrange = (t[..., None] ** np.arange(p)) @ self._vinv           # (pairs, pieces, nodes, basis)
            values = kernel(-offset) * weight                                 # K(x_i − s)
            out[ii, jj, :] = np.einsum("apq,apqk->ak", values, lagrange)
        A = out.reshape(M, M)
        if jump:
            A -= kernel(self.x)[:, None] * self.weights[None, :]
        return A

    def _layer_kernels(self) -> None:
        """A layer's elastic kernel (the half-space's plus F₀(x/h)) and the coupling B of the tangential
        traction into the normal balance, C(x) = F_c(x/h)/h (layer.py), assembled once per level."""
        from .layer import layer_kernels

        h, lk = self.thickness, layer_kernels(self.n)
        self._elastic = -(1.0 / math.pi) * self._assemble_direct(_moment_log, lambda u: np.log(np.abs(u)))
        self._elastic += self._assemble_smooth(lambda u: lk.elastic(u / h), jump=True, scale=h)
        self.B = self._assemble_smooth(lambda u: lk.coupling(u / h) / h, jump=False, scale=h)

    def set_velocity(self, v: float) -> None:
        """The kernel of speed v: elastic plus |v|ⁿ times the viscous part of the sign of v (formed in
        one kept array, once per change of speed)."""
        v = float(v)
        if v == self.v:
            return
        self.v = v
        if v == 0.0:
            self.A = self._elastic
            return
        if self._moving is None:
            self._moving = np.empty_like(self._elastic)
        np.multiply(self._viscous(v > 0.0), abs(v) ** self.n, out=self._moving)
        self._moving += self._elastic
        if self.table is not None:
            self._moving += self.table.correction(self, v)
        self.A = self._moving

    def _viscous(self, positive: bool) -> np.ndarray:
        """The viscous kernel of v's sign (``positive``: v > 0), assembled at the first call: weight 1 on
        the part from x − s > 0 (ahead of the line at v > 0) and cos nπ on the part from x − s < 0. The
        mesh is its own mirror image (x → −x takes node i to node M − 1 − i and each panel polynomial
        to the mirrored one's), so the part from x − s < 0 is the other part with rows and columns
        reversed, and so is v < 0's kernel v > 0's: one assembly and one array serve both, v < 0's
        the reversed view (products with it: :meth:`_viscous_product`)."""
        if self._kernel is None:
            n = self.n
            assemble = self._assemble if self.B is None else self._assemble_direct
            kernel = assemble(lambda j, w, e: _moment_power(j, w, e, n, True),
                              lambda u: _side(u, True) * np.abs(u) ** (-n), n)
            kernel *= gamma(n) / math.pi   # (in place: the part ahead)
            self._kernel = kernel[::-1, ::-1] * math.cos(math.pi * n)
            self._kernel += kernel
            if self.B is not None:   # the layer's viscous part less the half-space's, at |v| = 1: h⁻ⁿ F_n(x/h)
                from .layer import layer_kernels

                h = self.thickness
                smooth = layer_kernels(n).viscous
                self._kernel += h ** (-n) * self._assemble_smooth(lambda u: smooth(u / h), jump=True, scale=h)
        return self._kernel if positive else self._kernel[::-1, ::-1]

    def _viscous_product(self, positive: bool, f, tangential: bool = False) -> np.ndarray:
        """The viscous kernel of v's sign times the node values f (v < 0: v > 0's product with the
        mirrored f, mirrored back); ``tangential``: a layer's tangential one (:meth:`_tangential`)."""
        kernel = self._tangential()[1] if tangential else self._viscous(True)
        if positive:
            return kernel @ f
        return (kernel @ np.ascontiguousarray(f[::-1]))[::-1]

    def _tangential(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A layer's tangential balance (layer.py's TangentialKernels), assembled at the first call: the
        elastic kernel K_X at rest and its viscous part at v > 0 (|v| = 1), each the normal one's plus
        the smooth difference of the two layer kernels (the half-space's singular parts are common),
        and E, the normal traction's share, E(x) = −F_ε(x/h)/h. The viscous part mirrors as the normal
        one's (:meth:`_viscous`)."""
        if getattr(self, "_tangential_kernels", None) is None:
            from .layer import layer_kernels, tangential_kernels

            h, n = self.thickness, self.n
            lk, tk = layer_kernels(n), tangential_kernels(n)
            elastic = self._elastic + self._assemble_smooth(lambda u: tk.elastic(u / h) - lk.elastic(u / h),
                                                            jump=True, scale=h)
            viscous = self._viscous(True) + h ** (-n) * self._assemble_smooth(
                lambda u: tk.viscous(u / h) - lk.viscous(u / h), jump=True, scale=h)
            E = self._assemble_smooth(lambda u: -tk.coupling(u / h) / h, jump=False, scale=h)
            self._tangential_kernels = (elastic, viscous, E)
            self._tangential_speed = (None, None)
        return self._tangential_kernels

    def _tangential_at(self) -> np.ndarray:
        """A layer's tangential kernel at the line's speed, elastic plus |v|ⁿ × the viscous part of v's
        sign (formed once per speed, as :meth:`set_velocity` forms the normal one)."""
        elastic, viscous, _ = self._tangential()
        v, kept = self._tangential_speed
        if v == self.v:
            return kept
        if self.v == 0.0:
            kept = elastic
        else:
            part = viscous if self.v > 0.0 else viscous[::-1, ::-1]
            kept = elastic + abs(self.v) ** self.n * part
        self._tangential_speed = (self.v, kept)
        return kept

    def same_mesh(self, other: "GradedLine") -> bool:
        """Whether ``other`` is this line on the same mesh level (the same equations and nodes): its
        solves are this line's."""
        return (type(other) is type(self) and (other.n, other.ul, other.uv) == (self.n, self.ul, self.uv)
                and other.mesh.nodes == self.mesh.nodes and np.array_equal(other.edges, self.edges)
                and other.thickness == self.thickness
                and all(getattr(other, a, None) == getattr(self, a, None) for a in ("liquid", "vapour")))

    def unpack(self, z):
        """(g, θ, c) of a state vector."""
        return z[: self.size], z[self.size], z[self.size + 1]

    def residual(self, z) -> np.ndarray:
        """Normal balance at every node, then the Neumann balance (x, y) at the line."""
        g, theta, c = self.unpack(z)
        phi = self.integrate(g)
        pm, pp = self.row_minus @ g, self.row_plus @ g
        out = np.empty(self.size + 2)
        out[: self.size] = 2.0 * (self.A @ g) + self.upsilon * np.cos(phi) ** 2 * g - (
            c if self._c_rows is None else c * self._c_rows)
        if self.B is not None:   # a layer: the tangential traction σ_x = −Υ cos φ sin φ φ′ moves the surface normally
            out[: self.size] -= self.B @ (self.upsilon * np.cos(phi) * np.sin(phi) * g)
        out[self.size:] = neumann_residual("front", self.uv, self.ul, pm, pp, theta)
        return out

    def linearise(self, z, scale=None) -> "Linearisation":
        """The exact Jacobian of :meth:`residual` at z (``scale``: its columns multiplied by it)."""
        g, theta, _ = self.unpack(z)
        phi = self.integrate(g)
        pm, pp = self.row_minus @ g, self.row_plus @ g
        rows = neumann_coefficients("front", self.uv, self.ul, pm, pp, theta)
        border = np.stack([r[1] * self.row_plus + r[0] * self.row_minus for r in rows])
        corner = np.array([[r[4], 0.0] for r in rows])
        coupling = None
        if self.B is not None:   # δσ_x = −Υ (cos 2φ φ′ δφ + cos φ sin φ δφ′)
            coupling = (-self.upsilon * np.cos(2.0 * phi) * g, -self.upsilon * np.cos(phi) * np.sin(phi))
        jac = Linearisation(self, [[-self.upsilon * np.sin(2.0 * phi) * g]], [[self.upsilon * np.cos(phi) ** 2]],
                            border, corner, (1,), scale, coupling)
        jac.c_rows = self._c_rows
        return jac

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
        take half the time and memory of double ones (less traffic when workers share a cache). Their
        subnormal numbers are flushed to zero as they form (:mod:`softridge_cli.floatenv`: half the time
        on the finer levels, the same preconditioner to 1e-29)."""
        matrix, rows = jac.equilibrated(dtype)
        with flush_subnormals_for(matrix.dtype):
            lu = lu_factor(matrix, overwrite_a=True, check_finite=False)
        factors = (lu, rows)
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
        Eisenstat and Steihaug) while a factorisation serves several iterates and speeds. At rest, with
        no factors of its own, a level takes the coarser level's in a two-grid cycle (:class:`TwoGrid`)
        first: its static solve starts from the coarser one's and ends in a few iterates, which would
        not repay a factorisation no moving speed reuses."""
        if not np.all(np.isfinite(F)):
            return None
        factors = self._factors.get(int(np.sign(self.v)))
        step = None
        # (not on a layer: the cycle's block Jacobi leaves the coupling out, and its steps stall there)
        at_rest = factors is None and self.v == 0.0 and self.coarser is not None and self.B is None
        coarse = self.coarser._factors.get(0) if at_rest else None
        if coarse is not None:   # at rest: the coarser level's factors, no factorisation of this level's
            if self._two_grid is None:
                self._two_grid = TwoGrid(self, self.coarser)
            step = _gmres(jac, -F, self._two_grid.cycle(jac, coarse), KRYLOV_RTOL, TWO_GRID_CAP)
        if step is None and factors is not None:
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
        far smaller). Where a full step's simplified correction contracted it by CHORD_CONTRACTION or
        more, and enough that at that rate two more would fall below ``atol``, the Jacobian is kept
        and that correction is the next step (the chord method: one solve an iteration instead of
        two, converging at that rate; the error left then below CHORD_CONTRACTION × atol)."""
        self.set_velocity(v)
        z = self.initial_state() if guess is None else np.array(guess, dtype=float)
        F = self.residual(z)
        it, change = 0, math.inf
        chord = None   # (the last simplified correction, its change): the next step, on the kept Jacobian
        while it < self.MAX_NEWTON:
            it += 1
            if chord is None:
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
            else:
                step, change = chord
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
                if nxt <= (1.0 - 0.25 * lam) * change or chord is not None:   # (a chord step: full length only)
                    break
                lam *= 0.5
                if lam < 1e-6:
                    return GradedSolve(v, False, Status.NOT_CONVERGED,
                                       f"no Newton step shortens the next one (steps of {change:.3g} rad) after "
                                       f"{it} iterations{self._hint(z)}", nit=it, residual=change)
            if chord is not None and not nxt <= 0.75 * change:   # the kept Jacobian no longer contracts:
                chord = None                                       # this iterate again, with its own
                continue
            z, F = trial, Ft
            if lam == 1.0 and nxt < atol:   # the simplified correction is Newton's error now (Deuflhard's NLEQ-ERR)
                z, change = z + probe, nxt
                break
            # keep this Jacobian where, at the contraction just measured, the simplified corrections
            # reach atol within two more solves (what one Newton iteration costs)
            theta = nxt / change
            chord = (probe, nxt) if lam == 1.0 and theta <= CHORD_CONTRACTION and nxt * theta * theta < atol else None
        else:
            return GradedSolve(v, False, Status.NOT_CONVERGED,
                               f"Newton stopped after {it} iterations with steps of {change:.3g} rad{self._hint(z)}",
                               nit=it, residual=change)
        out = self._solved(v, z, it, change)
        theta = out.theta
        tip = max(abs(out.phi_minus), abs(out.phi_plus))
        if (why := self._inadmissible(z)) is not None:
            out.success, out.status, out.message = False, Status.NO_SOLUTION, why
        elif (why := liquid_angle_refusal_of(theta)) is not None:
            out.success, out.status, out.message = False, Status.NO_SOLUTION, why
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
        if self.enriched:
            return self._enriched_share(g)
        panel = self._panel_integrals(self._panels(g))
        below = (abs(panel[mid - 2]) + abs(panel[mid + 1])) / (self.ratio ** (1.0 - self.n) - 1.0)
        return float(abs(panel[mid - 1]) + abs(panel[mid]) + below)

    def _enriched_share(self, g) -> float:
        """What an enriched tip's first panels could miss, both sides: the top Legendre coefficient of
        dφ/dξ on each times its width in ξ, the size of its last mode (the power series in x^{1−n} that
        the cubic truncates falls by ε per term: the bound is ~1/ε of the error)."""
        mid, p = self.panels // 2, self.mesh.nodes
        G = self._panels(g)[..., [mid - 1, mid], :]
        top = np.polynomial.legendre.legvander(self._t, p - 1)[:, -1] * self._wt * (p - 0.5)
        return float(np.sum(np.abs(G @ top) * 2.0 * self.half[[mid - 1, mid]]))

    def passive_strain(self, z) -> tuple[np.ndarray, float]:
        """(ε′ at the nodes, c_x) of constant tensions at state z and the line's speed: their strain is
        passive (docs/model.md, "Contact-line conditions"), the tangential balance 2 K ⋆ ε′ − Υ φ′ sin φ cos φ = c_x with the
        kernel of the normal one on a half-space; on a layer 2 K_X ⋆ ε′ − Υ φ′ sin φ cos φ + E ⋆ (Υ cos²φ φ′) = c_x,
        the tangential kernel K_X of m/K_xx and E of the normal traction's share c_ε (:meth:`_tangential`). That system alone is singular to rounding on every mesh: a mode of ε′
        inside the first panels, which no node outside them sees, pairs with a uniform stress at the far
        ends. So c_x is an unknown, as c is in the normal balance, and ε′ carries no net integral over
        the first panels, below the resolved scales (ε has no one-sided limits at the line). Solved
        directly to double precision (:func:`~.krylov.refined_solve`), its rows equilibrated: ε falls
        like 1/x far out, and a Krylov solve to a normwise tolerance leaves the far nodes' few digits
        to rounding, which the dissipation then integrates over decades (docs/method.md)."""
        M = self.size
        g = z[:M]
        phi = self.integrate(g)
        rhs = self.upsilon * g * np.sin(phi) * np.cos(phi)
        if self.B is None:
            system = StrainSystem(self)
        else:   # a layer: the tangential kernel at this speed, and the normal traction's share
            system = StrainSystem(self, self._tangential_at())
            rhs -= self._tangential()[2] @ (self.upsilon * np.cos(phi) ** 2 * g)
        b = np.append(rhs, 0.0) * system.rows
        y = refined_solve(system, b)
        return y[:M] * self._unscale[:M], float(y[M])

    def strain_of(self, sol: GradedSolve) -> np.ndarray | None:
        """ε′ at the nodes of a solve: the passive strain of constant tensions (None where not solved)."""
        return sol.strain

    def strain_at(self, sol: GradedSolve, strain, x) -> np.ndarray:
        """ε at points x ≠ 0 of a solve whose ε′ at the nodes is ``strain`` (:meth:`strain_of`)."""
        return self._integral_at(strain, x)

    def dissipation(self, sol: GradedSolve) -> tuple[float, float]:
        """(P, its passive strain's share on the first panels). P = ∫ σ·u̇ dx with u̇ = −v (ε, φ) (docs/model.md,
        "Linear theory"), the power the solid dissipates at this line in a converged solve: per field f (φ and
        ε, one kernel serving both), 2v|v|ⁿ ∫ f (K_v ⋆ f′_tot) dx, the viscous part of the kernel's
        response at the nodes against f by the panels' Gauss weights (the elastic part stores,
        dissipating nothing). On a layer P = −v ∫ (σ_x ε + σ_y φ) dx with σ_y = −2K_L ⋆ φ′ − C ⋆ σ_x and
        σ_x = −2K_X ⋆ ε′ − E ⋆ σ_y (the two balances), so the strain's viscous response is K_X's and the
        couplings add v ∫ (φ C ⋆ σ_x + ε E ⋆ σ_y) dx with the capillary tractions σ_x = −Υ cos φ sin φ φ′,
        σ_y = Υ cos²φ φ′ (the uniform stresses c, c_x that the truncated far field leaves are left out: on a
        layer they fall as the mesh reaches farther, like 1/x_max and 1/x_max², and P with them, by 2e-9 of
        itself from 24 to 48 ridges); these are zero at rest in the continuum, and dissipate at v ≠ 0. The first panels' share bounds what the passive strain's unresolved tip
        could add (see :meth:`passive_strain`); with a Shuttleworth effect the strain is resolved
        there and the share is 0."""
        v = sol.velocity
        if v == 0.0:
            return 0.0, 0.0
        rate = 2.0 * v * abs(v) ** self.n
        g, strain = sol.state[: self.size], self.strain_of(sol)
        # per field: f against its viscous response at the nodes, by the panels' weights
        parts = [(rate * (self.weights * self.integrate(g)), self._viscous_product(v > 0.0, g)),
                 (rate * (self.weights * self.integrate(strain)),
                  self._viscous_product(v > 0.0, strain, tangential=self.B is not None))]
        total = float(sum(a @ b for a, b in parts))
        if self.B is not None:   # a layer's couplings: v ∫ φ C ⋆ σ_x + v ∫ ε E ⋆ σ_y (see the docstring)
            phi = self.integrate(g)
            sx, sy = self._tractions(sol.state)
            total += v * float((self.weights * phi) @ (self.B @ sx)
                               + (self.weights * self.integrate(strain)) @ (self._tangential()[2] @ sy))
        tip = 0.0
        if sol.strain is not None:
            a, b = parts[1]
            tip = float(a[self._first_nodes] @ b[self._first_nodes])
        return total, tip

    def _tractions(self, z) -> tuple[np.ndarray, np.ndarray]:
        """The capillary tractions (σ_x, σ_y) at the nodes of state z: −Υ cos φ sin φ φ′, Υ cos²φ φ′."""
        g = z[: self.size]
        phi = self.integrate(g)
        return -self.upsilon * np.cos(phi) * np.sin(phi) * g, self.upsilon * np.cos(phi) ** 2 * g

    @property
    def _first_nodes(self) -> np.ndarray:
        """The nodes of the two panels at the line."""
        p, k = self.mesh.nodes, self.panels // 2 - 1
        return np.arange(k * p, (k + 2) * p)

    def transfer(self, other: "GradedLine", z) -> np.ndarray:
        """A state of ``other`` (the same line on another mesh of the same ends) as a state of this
        mesh: its slope fields' panel polynomials at this mesh's nodes, the tail as it is. A start for
        Newton on this mesh as close as the two meshes' discretisations (a coarser level solved at the
        same speed is far closer than this level's last speed)."""
        F, M = self.FIELDS, other.size
        i, t = other._locate(self.x)
        powers = t[:, None] ** np.arange(self.mesh.nodes)[None, :]
        beyond = np.abs(self.x) > other.edges[-1]   # (a layer's finer level reaches farther: the slope is 0 there)
        out = np.empty(F * self.size + z.size - F * M)
        for f in range(F):
            coef = other._monomials(z[f * M:(f + 1) * M])[i]   # of the panel each node lies in
            out[f * self.size:(f + 1) * self.size] = np.where(beyond, 0.0, np.einsum("ij,ij->i", coef, powers))
        out[F * self.size:] = z[F * M:]
        return out

    def phi_at(self, z, x) -> np.ndarray:
        """φ at arbitrary points x ≠ 0 (exact integral of the panels' polynomials)."""
        return self._integral_at(self.unpack(z)[0], x)

    def _integral_at(self, g, x) -> np.ndarray:
        """The field whose slope is g (from the far end of each side) at points x ≠ 0."""
        x = np.asarray(x, dtype=float)
        if self.enriched:   # an enriched tip's panels: at ξ (_tip_nodes)
            x_min = self.edges[self.panels // 2 + 1]
            x = np.where(np.abs(x) < x_min, np.sign(x) * x_min * (np.abs(x) / x_min) ** (1.0 - self.n), x)
        coef = self._monomials(g)
        i, t = self._locate(x)
        part = (self._primitives(t) * coef[i]).sum(axis=1) * self.half[i]
        cum = np.concatenate([[0.0], np.cumsum(self._panel_integrals(self._panels(g)))])
        left = x < 0.0
        # left: ∫ from −∞ to x; right: −∫ from x to ∞
        return np.where(left, cum[i] + part, -(cum[-1] - cum[i] - part))
