"""A tabulated gel on a layer: what its kernel adds on the graded mesh to the half-space's table kernel
(table.py) and the power law's layer kernels (layer.py) (docs/method.md, "Tabulated gels on layers").

On a layer the kernel is μ̂(−qv)/(|q| K_yy(|q|h)) = (μ̂/|q|)(1 + f(|q|h)), f = 1/K_yy − 1 (layer.py).
With μ̂ = T + (iω)ⁿ + r̂ (table.py), the half-space's part is the table's kernel, and the layer's
T F₀(ξ) + |v|ⁿh⁻ⁿ F_n(±ξ) + W(±ξ), ξ = x/h, a = |v|/h, where W is the transform of conj r̂(Qa) f(Q)/Q.
Below the table's lowest frequency ω_lo the gel is its low-frequency law μ̂ = 1 + s(iω)^b, so that
r̂ = (1 − T) + s(iω)^b − (iω)ⁿ there, and each of these terms is a layer kernel already (F₀, F_b, F_n):

    W(ξ) = (1 − T) F₀(ξ) + s a^b F_b(ξ) − aⁿ F_n(ξ) + W_r(ξ),
    π W_r(ξ) = Re ∫_{Q_lo}^∞ conj d(Qa) f(Q)/Q e^{iQξ} dQ,   d = μ̂ − 1 − s(iω)^b,  Q_lo = ω_lo/a,

the rest's integrand vanishing below Q_lo (d is continuous there) and decaying as e^{−2Q}. W_r is one
function of ξ per speed: Gauss–Legendre in Q (geometric panels from Q_lo, where f/Q grows as Q⁻⁴, cuts at
the table's knots, at most 8 rad of phase a panel at the knots' largest ξ), on knots in ξ to the line's
reach, and a quintic spline through them, its error measured against the quadrature at the knots' midpoints
(:attr:`LayerTable.error`). Assembled as the layer's smooth parts are (GradedLine._assemble_smooth); its
matrix at −v is the one at v mirrored, as the table's is.
"""

from __future__ import annotations

import functools
import math
import weakref

import numpy as np
from scipy.interpolate import make_interp_spline

from .layer import _inv_kyy_less_one, layer_kernels
from .table import kept_matrix

Q_END = 22.0          # f(Q)/Q < 1e-17 beyond
NEGLIGIBLE_FROM = 40.0  # Q_lo beyond which W_r vanishes to rounding (|f| ≈ 4Q e^{−2Q})
NEAR = 32.0           # knots in ξ every NEAR_STEP up to here, every FAR_STEP beyond
NEAR_STEP = 1.0 / 32.0
FAR_STEP = 1.0 / 8.0  # beyond NEAR: W_r's content there is its kinks' ripples, below e^{−2Q}|d| at Q
FAR_Q = 14.0          # (so the far knots' rule ends here: e^{−28} ≈ 7e-13)
PANEL = 0.25
PHASE = 8.0
NODES = 16
DEGREE = 5
KEPT = 8              # (speed, reach) pairs whose W_r is kept (the levels of a point, its lines)
BLOCK = 64            # knots whose phases share one table (_transform)


@functools.lru_cache(maxsize=None)
def _gauss() -> tuple[np.ndarray, np.ndarray]:
    """NODES Gauss–Legendre points and weights on [−1, 1]."""
    return np.polynomial.legendre.leggauss(NODES)


class LayerTable:
    """W of the module docstring for a :class:`~.table.TableKernel` on a layer of thickness h, and its
    share of the matrix on a graded line (:meth:`correction`, added to the table's)."""

    def __init__(self, table, thickness: float):
        self.table, self.h = table, float(thickness)
        self.s, self.b, self.n, self.T = table.s, table.b, table.n, table.elastic
        self.power, self.low = layer_kernels(self.n), layer_kernels(self.b)
        self.error = table.error   # the half-space table's (W's is per speed: error_at)
        self._rest: dict = {}   # (|v|, reach) → (spline or None, its error), the last KEPT of them
        self._errors: dict = {}   # |v| → {line size: W's error there (kernel units)}, every speed assembled
        self._kept = weakref.WeakKeyDictionary()   # line → {|v|: R's and W's matrix at |v|} (correction)
        self._law_matrices = weakref.WeakKeyDictionary()   # line → its F₀, F_b, F_n matrices (_laws)

    # -- W_r -------------------------------------------------------------------------------------
    def _rule(self, q_lo: float, q_hi: float, xi_max: float) -> tuple[np.ndarray, np.ndarray]:
        """Gauss nodes and weights on [q_lo, q_hi]: geometric panels (ratio 2) from q_lo to 1, cuts at the
        table's knots, panels of at most PANEL and PHASE rad at xi_max."""
        width = min(PANEL, PHASE / max(xi_max, 1e-300))
        cuts = [q_lo * 2.0**k for k in range(int(math.ceil(math.log2(max(1.0, 1.0 / q_lo)))) + 1)]
        knots = np.exp(np.array(self.table.gel._knots)) / self._a   # the table's knots in Q = ω/a
        edges = np.unique(np.concatenate([cuts, knots, np.arange(0.0, q_hi + width, width), [q_hi]]))
        edges = edges[(edges >= q_lo) & (edges <= q_hi)]
        # panels no wider than the cap, nor than the distance to q_lo (where f/Q changes on that scale)
        pieces = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = int(math.ceil((hi - lo) / min(width, max(lo, 1e-300))))
            pieces.append(np.linspace(lo, hi, max(m, 1) + 1)[:-1])
        edges = np.concatenate(pieces + [[edges[-1]]])
        t, w = _gauss()
        lo, hi = edges[:-1], edges[1:]
        Q = (0.5 * (lo + hi))[:, None] + (0.5 * (hi - lo))[:, None] * t[None, :]
        W = (0.5 * (hi - lo))[:, None] * w[None, :]
        return Q.ravel(), W.ravel()

    def _integrand(self, Q: np.ndarray) -> np.ndarray:
        """conj d(Qa) f(Q)/Q (complex)."""
        w = Q * self._a
        d = self.table.gel.modulus(w) - 1.0 - self.s * (1j * w) ** self.b
        return np.conj(d) * _inv_kyy_less_one(Q) / Q

    def _transform(self, start: float, step: float, count: int, q_hi: float) -> np.ndarray:
        """W_r at ξ_j = start + j·step ≥ 0, j < count (rows: ξ, −ξ), by the rule for the largest ξ: the
        phases e^{iQξ} of BLOCK consecutive knots are one kept table times the block's first phases."""
        q_lo = self.table.lo / self._a
        out = np.zeros((2, count))
        if q_lo >= q_hi or count == 0:
            return out
        Q, w = self._rule(q_lo, q_hi, start + step * (count - 1))
        g = w * self._integrand(Q)
        both = np.stack([g, np.conj(g)], axis=1)                 # Re Σ g e^{iQξ} and Re Σ ḡ e^{iQξ} (at −ξ)
        table = np.exp(1j * np.outer(step * np.arange(min(BLOCK, count)), Q))
        for j in range(0, count, BLOCK):
            rows = min(BLOCK, count - j)
            got = table[:rows] @ (np.exp(1j * (start + j * step) * Q)[:, None] * both)
            out[:, j:j + rows] = got.real.T
        return out / math.pi

    def rest(self, v: float, reach: float):
        """(W_r as a function of ξ, or None where it vanishes; its error) at speed |v|, on |ξ| ≤ reach at
        least: on knots to the power of 2 at or above reach, so that a line's W_r depends on its speed and
        reach alone (not on which line asked first)."""
        v = abs(float(v))
        reach = 2.0 ** math.ceil(math.log2(max(reach, 1.0)))
        kept = self._rest.get((v, reach))
        if kept is not None:
            return kept
        self._a = v / self.h   # a = |v|/h, the rule's and integrand's
        if self.table.lo / self._a >= NEGLIGIBLE_FROM:
            self._keep(self._rest, (v, reach), (None, 0.0))
            return None, 0.0
        n_near = int(math.ceil(min(NEAR, reach) / NEAR_STEP)) + 1
        n_far = int(math.ceil((reach - NEAR) / FAR_STEP)) + 1 if reach > NEAR else 0
        top = (n_near - 1) * NEAR_STEP
        zones = [(0.0, NEAR_STEP, n_near, Q_END), (top + FAR_STEP, FAR_STEP, n_far, FAR_Q)]
        values = np.concatenate([self._transform(*z) for z in zones], axis=1)
        knots = np.concatenate([z[0] + z[1] * np.arange(z[2]) for z in zones])
        xs = np.concatenate([-knots[:0:-1], knots])
        ys = np.concatenate([values[1, :0:-1], values[0]])
        spline = make_interp_spline(xs, ys, k=DEGREE)
        # its error at every third midpoint of each zone, both signs, by the zone's quadrature
        err = 0.0
        for x0, dx, count, q_hi in zones:
            mid = (x0 + 0.5 * dx, 3.0 * dx, (count - 1 + 2) // 3, q_hi)
            direct = self._transform(*mid)
            pts = mid[0] + mid[1] * np.arange(mid[2])
            if pts.size:
                err = max(err, float(np.max(np.abs(spline(pts) - direct[0]))), float(np.max(np.abs(spline(-pts) - direct[1]))))
        self._keep(self._rest, (v, reach), (spline, err))
        return spline, err

    @staticmethod
    def _keep(store: dict, v: float, value) -> None:
        store[v] = value
        while len(store) > KEPT:
            del store[next(iter(store))]

    # -- W and its matrix --------------------------------------------------------------------------
    def error_at(self, v: float) -> float:
        """The kernel's error at speed v (kernel units): the table's plus W's, the largest of the lines' at |v|."""
        return self.error + max(self._errors.get(abs(float(v)), {0: 0.0}).values())

    def _laws(self, line) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The matrices of F₀, F_b and F_n (x/h) on ``line``, the same at every speed: assembled once."""
        kept = self._law_matrices.get(line)
        if kept is None:
            h = self.h
            kept = tuple(line._assemble_smooth(lambda u, f=f: f(u / h), jump=True, scale=h)
                         for f in (self.power.elastic, self.low.viscous, self.power.viscous))
            self._law_matrices[line] = kept
        return kept

    def matrix(self, line, v: float) -> np.ndarray:
        """W's matrix at |v| on ``line`` (its jump's share taken off, as the layer's smooth parts'):
        (1 − T) F₀ + s a^b F_b − aⁿ F_n from the kept matrices, W_r's assembled at this speed."""
        h, v = self.h, abs(float(v))
        a = v / h
        sab, an = self.s * a**self.b, a**self.n
        rest, err = self.rest(v, float(line.edges[-1] - line.edges[0]) / h)
        self._errors.setdefault(v, {})[line.size] = (err + abs(1.0 - self.T) * self.power.error
                                                     + sab * self.low.error + an * self.power.error)
        F0, Fb, Fn = self._laws(line)
        out = (1.0 - self.T) * F0
        out += sab * Fb
        out -= an * Fn
        if rest is not None:
            out += line._assemble_smooth(lambda u: rest(u / h), jump=True, scale=h)
        return out

    def correction(self, line, v: float) -> np.ndarray:
        """The table's correction (table.py) plus W's matrix at v ≠ 0: R's and W's matrices at |v|, summed and
        kept (table.kept_matrix), v < 0's the mirrored ones, less (1 − T) times the elastic one."""
        A = kept_matrix(self._kept, line, v, lambda a: self.table.matrix(line, a) + self.matrix(line, a))
        return (A if v > 0.0 else A[::-1, ::-1]) - self.table.D * line._elastic
