"""A tabulated gel's kernel on the graded mesh (docs/method.md, "Tabulated gels on the graded mesh").

K_v(x) = T·E(x) + |v|ⁿ V_±(x) + R(x/v): T + (iω)ⁿ is the table's law above its top frequency ω_hi
(rheology.TabulatedGel, T real), E and V_± the power law's kernels (line.py), R the transform of
r̂(ω) = μ̂(ω) − T − (iω)ⁿ, one function of ξ = x/v for every speed. With f(p) = conj r̂(p)/p,

    π R(ξ) = Re ∫₀^∞ f(p) e^{ipξ} dp   (up to a constant, which the assembly cancels),

computed point by point from closed forms below ω_lo and QUADPACK's Fourier rule between the table's
knots (:meth:`TableKernel.direct`). f is smooth between the knots p_k and continuous at them, its
derivatives jumping by Δ_m (the interpolant's cubics give them exactly, as Taylor series); by parts,
each knot adds the ripple Re[e^{ip_kξ} G_k(ξ)]/π, G_k = Σ_m (−1)^m Δ_m (iξ)^{−(m+1)}, an asymptotic
series in 1/(p_k ξ). Where p_k|ξ| ≥ ONSET that series (ORDER terms) is knot k's ripple in closed form;
the rest, S = R − Σ_k [p_k|ξ| ≥ ONSET] ripple_k, is a cubic spline between those cuts (each piece on
its own: S jumps at the cuts) and beyond TAIL/ω_lo the low- and high-frequency laws' asymptote. The
matrix (:meth:`TableKernel.matrix`) integrates S by Gauss points on pieces of each panel cut at the
cuts and geometrically in |ξ|, and each ripple by Gauss points where its phase changes little over a
piece, else by parts against the piece's polynomial (exact in the polynomial, the envelope's series
to BY_PARTS terms), with no pointwise representation of the ripples on wide panels. The by-parts terms
are a polynomial in 1/ξ per knot, evaluated only at the ends of runs of consecutive pieces (the terms at
an end two pieces share cancel); the Gauss points' sums are moments of the panel's coordinate, turned
into the basis once a piece; R's matrix at −v is the mirrored one at v, so one assembly serves the
front's and the rear's solves at a speed.
"""

from __future__ import annotations

import bisect
import functools
import math
import weakref

import numpy as np
from scipy import integrate, special
from scipy.interpolate import CubicSpline, PPoly

ORDER = 6            # terms of each knot's ripple series
ONSET = 40.0         # p_k|ξ| from which knot k's ripple is its series (its rest ~ORDER!/ONSET^ORDER of f)
TAIL = 100.0         # R is the asymptote plus every knot's series from |ξ| = TAIL/ω_lo (rest (ω_lo ξ)⁻²: 1e-13)
HEAD_DECADES = 6.0   # the spline from |ξ| = 10^−HEAD_DECADES/ω_hi (R is linear below, to (ω_hi ξ)²)
KNOTS_PER_DECADE = 200   # of the spline from 0.5/ω_hi to the asymptote (32 below 0.5/ω_hi)
RIPPLE_SPACING = 0.5     # knots 0.5/ω_hi apart up to ONSET/ω_hi (the top knot's ripple, in the spline there)
SERIES_BELOW = 4.0   # J_β by its power series up to ω_lo|ξ| = this
QUAD_EPS = 1e-13
PIECE_RATIO = 1.2    # a panel's pieces in |ξ| (a resolved ripple's phase changes by ≤ 0.2·ONSET on one)
FAR_RATIO = 4.0      # beyond every cut (S smooth: logarithm, powers, a spline of them)
PIECE_NODES = 12     # Gauss points a piece
RESOLVED_PHASE = 8.0  # a ripple whose phase changes by less than this over a piece: by the Gauss points
BY_PARTS = 8         # terms of a ripple's by-parts series on a piece (the neglected one ~8!/ONSET⁸ ≈ 6e-9)
NEGLIGIBLE = 1e-9    # a ripple whose mean over a piece is below this (kernel units) is left out
ROWS = 32            # rows of the matrix integrated at once
KEPT_BYTES = 64 * 2**20   # of matrices kept per line (kept_matrix)
FINE = 1e-4          # a piece narrower than this × its panel's half-width in ξ has its nodes placed in ξ


def _cin(y: np.ndarray) -> np.ndarray:
    """Cin(y) = ∫₀^y (1 − cos t)/t dt = γ + ln y − Ci(y) (y ≥ 0; its series below ½, no cancellation)."""
    y = np.asarray(y, dtype=float)
    out = np.empty_like(y)
    small = y < 0.5
    ys = y[small]
    term, acc = np.ones_like(ys), np.zeros_like(ys)
    for k in range(1, 12):
        term = term * ys * ys / ((2 * k - 1) * (2 * k)) if k > 1 else ys * ys / 2.0
        acc += (-1.0) ** (k + 1) * term / (2 * k)
    out[small] = acc
    yl = y[~small]
    out[~small] = np.euler_gamma + np.log(yl) - special.sici(yl)[1]
    return out


def _j_unit(beta: float, y: float) -> complex:
    """∫₀^y t^{β−1} e^{it} dt for y ≥ 0, 0 < β < 1."""
    if y <= SERIES_BELOW:
        if y == 0.0:
            return 0j
        k = np.arange(48)
        terms = (1j) ** k * np.exp((k + beta) * math.log(y) - special.gammaln(k + 1.0)) / (k + beta)
        return complex(np.sum(terms))
    f = lambda t: t ** (beta - 1.0)  # noqa: E731
    c = integrate.quad(f, y, np.inf, weight="cos", wvar=1.0, limlst=200)[0]
    s = integrate.quad(f, y, np.inf, weight="sin", wvar=1.0, limlst=200)[0]
    return special.gamma(beta) * complex(math.cos(0.5 * math.pi * beta), math.sin(0.5 * math.pi * beta)) - complex(c, s)


def _s_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of two truncated Taylor series (coefficients of h⁰ … h^{M−1})."""
    return np.array([np.sum(a[: j + 1] * b[j::-1]) for j in range(a.size)])


def _s_exp(a: np.ndarray) -> np.ndarray:
    """exp of a truncated Taylor series (g′ = a′g, coefficient by coefficient)."""
    g = np.zeros(a.size, dtype=a.dtype)
    g[0] = np.exp(a[0])
    for j in range(1, a.size):
        g[j] = sum(k * a[k] * g[j - k] for k in range(1, j + 1)) / j
    return g


def _s_power(p0: float, beta: float, M: int) -> np.ndarray:
    """(p0 + h)^β as a truncated Taylor series in h."""
    c = np.zeros(M, dtype=complex)
    c[0] = p0**beta
    for j in range(1, M):
        c[j] = c[j - 1] * (beta - j + 1) / (j * p0)
    return c


def _s_piece(gel, i: int, p0: float, M: int) -> np.ndarray:
    """conj(G′ + iG″) of the table interpolant's piece i (cubics in ln ω̂ − knot_i) about ω̂ = p0."""
    t = np.array([math.log(p0) - gel._knots[i]] + [(-1.0) ** (j + 1) / (j * p0**j) for j in range(1, M)])

    def cubic(coef):
        out = np.zeros(M)
        out[0] = coef[0]
        for c in coef[1:]:
            out = _s_mul(out, t)
            out[0] += c
        return out

    return _s_exp(cubic(gel._c1[i])) - 1j * _s_exp(cubic(gel._c2[i]))


def knot_jumps(gel, order: int = ORDER) -> tuple[np.ndarray, np.ndarray]:
    """(p_k, Δ[k, m]) at the table's knots: the jumps f⁽ᵐ⁾(p_k⁻) − f⁽ᵐ⁾(p_k⁺) of f = conj r̂/p, m < order
    (below ω_lo f is the low extension's, above ω_hi it is 0)."""
    knots = np.exp(np.array(gel._knots))
    K, M = knots.size, order
    T, n = float(gel._top.real), gel.n
    s, b = gel.low_frequency_law()
    factorial = np.array([math.factorial(m) for m in range(M)], dtype=float)
    out = np.empty((K, M), dtype=complex)
    for k, p0 in enumerate(knots):
        if k == 0:          # the low extension 1 + s(iω)^b against the first piece (T, (iω)ⁿ cancel)
            d = s * np.conj(1j**b) * _s_power(p0, b, M) - _s_piece(gel, 0, p0, M)
            d[0] += 1.0
        elif k == K - 1:    # the last piece less T + (iω)ⁿ against 0
            d = _s_piece(gel, K - 2, p0, M) - np.conj(1j**n) * _s_power(p0, n, M)
            d[0] -= T
        else:
            d = _s_piece(gel, k - 1, p0, M) - _s_piece(gel, k, p0, M)
        inverse = np.array([(-1.0) ** j / p0 ** (j + 1) for j in range(M)], dtype=complex)   # 1/(p0 + h)
        out[k] = _s_mul(d, inverse) * factorial
    return knots, out


class TableKernel:
    """R(ξ) of a :class:`~softridge_cli.rheology.TabulatedGel` (module docstring) and its matrix on a
    graded line: ``elastic`` = T, ``values`` (R anywhere), ``direct`` (the transform point by point),
    ``matrix(line, v)``; ``error``, the largest |values − direct| at every third knot midpoint of the
    spline (absolute, in the kernel's units)."""

    def __init__(self, gel):
        self.gel = gel
        self.n, self.elastic = gel.n, float(gel._top.real)
        self.lo, self.hi = gel._ends
        self.s, self.b = gel.low_frequency_law()
        self.D = 1.0 - self.elastic
        self._edges = np.exp(np.array(gel._knots))
        self.p, jumps = knot_jumps(gel)
        m = np.arange(ORDER)
        self.a = jumps * (-1.0) ** m / (1j) ** (m + 1)       # G_k(ξ) = Σ_m a[k, m] ξ^{−(m+1)}
        self.cut = ONSET / self.p
        self.tail = TAIL / self.lo
        side = self._side_knots()
        values, neg = self.direct_pair(side)
        at_zero = self._direct_pair(0.0)[0]
        xs, cs = [], []
        bounds = np.concatenate([[0.0], np.sort(self.cut), [self.tail]])
        for sign, vals in ((-1.0, neg), (1.0, values)):
            for a, b in zip(bounds[:-1], bounds[1:]):
                inside = (side >= a) & (side <= b)
                u = np.concatenate([[0.0], side[inside]]) if a == 0.0 else side[inside]
                r = np.concatenate([[at_zero], vals[inside]]) if a == 0.0 else vals[inside]
                r = r - self._ripples(sign * u, a)
                if sign < 0.0:
                    sp = CubicSpline(-u[::-1], r[::-1], bc_type="not-a-knot")
                else:
                    sp = CubicSpline(u, r, bc_type="not-a-knot")
                xs.append(sp.x)
                cs.append(sp.c)
        order = np.argsort([x[0] for x in xs])
        x = np.concatenate([xs[order[0]]] + [xs[i][1:] for i in order[1:]])
        c = np.concatenate([cs[i] for i in order], axis=1)
        self._smooth = PPoly(c, x)
        mid = 0.5 * (x[1:] + x[:-1])[::3]
        self.error = float(np.max(np.abs(self.values(mid) - self.direct(mid))))
        top = self.cut.max()       # beyond it S has no ripple left: pieces FAR_RATIO apart
        geo = 0.5 / self.hi * PIECE_RATIO ** np.arange(0.0, math.log(2.0 * top * self.hi) / math.log(PIECE_RATIO))
        far = top * FAR_RATIO ** np.arange(1.0, math.log(1e300 / top) / math.log(FAR_RATIO))
        pos = np.unique(np.concatenate([geo, self.cut, [self.tail], far]))
        self._breaks = np.concatenate([-pos[::-1], [0.0], pos])
        self._kept = weakref.WeakKeyDictionary()   # line → {|v|: R's matrix at |v|}: :meth:`correction`

    def error_at(self, v: float) -> float:
        """The kernel's error at speed v (kernel units): :attr:`error`, the same at every speed."""
        return self.error

    def _side_knots(self) -> np.ndarray:
        """ξ > 0 of the spline's knots: log-spaced, uniform near 1/ω_hi, and every cut."""
        head = 10.0**-HEAD_DECADES / self.hi
        low = np.geomspace(head, 0.5 / self.hi, int(math.ceil(32 * HEAD_DECADES)) + 1)
        dense = np.geomspace(0.5 / self.hi, self.tail,
                             int(math.ceil(KNOTS_PER_DECADE * math.log10(2.0 * self.tail * self.hi))) + 1)
        uniform = np.arange(RIPPLE_SPACING, ONSET, RIPPLE_SPACING) / self.hi
        return np.unique(np.concatenate([low, dense, uniform, self.cut, [self.tail]]))

    # -- the direct transform -------------------------------------------------------------
    def _r(self, p: float) -> complex:
        """r̂(p) = μ̂(p) − T − (ip)ⁿ inside the table."""
        return self.gel.modulus_at(p) - self.elastic - (1j * p) ** self.n

    @functools.cached_property
    def _integrands(self):
        """(Re r̂(p)/p, Im r̂(p)/p) as scalar functions for QUADPACK: :meth:`_r` with TabulatedGel.modulus_at
        written out (the same operations, so the same numbers), each part computing only its own."""
        gel, T, n = self.gel, self.elastic, self.n
        (lo, hi), knots, c1s, c2s = gel._ends, gel._knots, gel._c1, gel._c2
        low, n_low, top, last = gel._low, gel.n_low, gel._top, len(gel._knots) - 2
        exp, log, bisect_right = math.exp, math.log, bisect.bisect_right

        def part(p: float, real: bool) -> float:
            z = (1j * p) ** n
            if p < lo:
                m = 1.0 + low * (1j * p) ** n_low
                return ((m.real - T) - z.real) / p if real else (m.imag - z.imag) / p
            if p > hi:
                m = top + z
                return ((m.real - T) - z.real) / p if real else (m.imag - z.imag) / p
            lx = log(p)
            i = min(max(bisect_right(knots, lx) - 1, 0), last)
            d = lx - knots[i]
            c = c1s[i] if real else c2s[i]
            m = exp(((c[0] * d + c[1]) * d + c[2]) * d + c[3])
            return ((m - T) - z.real) / p if real else (m - z.imag) / p

        return (lambda p: part(p, True)), (lambda p: part(p, False))

    def direct(self, xi) -> np.ndarray:
        """R(ξ) by the transform itself, point by point (module docstring)."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        return np.array([self._direct_pair(abs(float(x)))[0 if x >= 0.0 else 1] for x in xi])

    def direct_pair(self, a) -> tuple[np.ndarray, np.ndarray]:
        """(R(a), R(−a)) at a ≥ 0 (the cosine and sine transforms serve both signs)."""
        got = np.array([self._direct_pair(float(x)) for x in np.atleast_1d(a)])
        return got[:, 0], got[:, 1]

    def _direct_pair(self, a: float) -> tuple[float, float]:
        """(R(a), R(−a)): closed forms below ω_lo; between the knots Gauss–Legendre (32 points) on the
        intervals over which the phase changes by at most 20, QUADPACK's Fourier rule on the others."""
        lo, n, b = self.lo, self.n, self.b

        def J(beta):
            return lo**beta / beta if a == 0.0 else a ** (-beta) * _j_unit(beta, lo * a)

        cin = -self.D * float(_cin(np.array([lo * a]))[0])
        jb, jn = J(b), J(n)
        eb = complex(math.cos(0.5 * math.pi * b), -math.sin(0.5 * math.pi * b))
        en = complex(math.cos(0.5 * math.pi * n), -math.sin(0.5 * math.pi * n))
        ahead = cin + self.s * (eb * jb).real - (en * jn).real
        behind = cin + self.s * (eb * jb.conjugate()).real - (en * jn.conjugate()).real
        p0, p1 = self._edges[:-1], self._edges[1:]
        short = a * (p1 - p0) <= 20.0
        tq, wq = _gauss_32()
        pm, ph = 0.5 * (p0[short] + p1[short]), 0.5 * (p1[short] - p0[short])
        pq = (pm[:, None] + ph[:, None] * tq[None, :]).ravel()
        r = self.gel.modulus(pq) - self.elastic - (1j * pq) ** n
        w = (ph[:, None] * wq[None, :]).ravel() / pq
        even = float(np.sum(w * r.real * np.cos(a * pq)))
        odd = float(np.sum(w * r.imag * np.sin(a * pq)))
        re, im = self._integrands
        for q0, q1 in zip(p0[~short], p1[~short]):
            even += integrate.quad(re, q0, q1, weight="cos", wvar=a, epsabs=QUAD_EPS, epsrel=QUAD_EPS, limit=200)[0]
            odd += integrate.quad(im, q0, q1, weight="sin", wvar=a, epsabs=QUAD_EPS, epsrel=QUAD_EPS, limit=200)[0]
        return (ahead + even + odd) / math.pi, (behind + even - odd) / math.pi

    # -- R anywhere ------------------------------------------------------------------------
    def asymptote(self, xi) -> np.ndarray:
        """R less the knots' ripples at |ξ| ≫ 1/ω_lo: −D (γ + ln ω_lo|ξ|)/π + Σ c Γ(β) w(ξ) |ξ|^{−β}/π
        (c, β) = (s, b), (−1, n); w = 1 for ξ > 0, cos πβ for ξ < 0."""
        xi = np.asarray(xi, dtype=float)
        a = np.abs(xi)
        out = -self.D * (np.euler_gamma + np.log(self.lo * a))
        for c, beta in ((self.s, self.b), (-1.0, self.n)):
            w = np.where(xi > 0.0, 1.0, math.cos(math.pi * beta))
            out = out + c * special.gamma(beta) * w * a ** (-beta)
        return out / math.pi

    def _ripples(self, xi, beyond: float) -> np.ndarray:
        """Σ of the ripples of the knots whose cut lies at or below ``beyond`` (in |ξ|), at ξ."""
        xi = np.asarray(xi, dtype=float)
        out = np.zeros_like(xi)
        safe = np.where(xi == 0.0, 1.0, xi)
        for k in np.nonzero(self.cut <= beyond)[0]:
            out += self._ripple(k, safe)
        return out

    def _ripple(self, k: int, xi: np.ndarray) -> np.ndarray:
        """Knot k's ripple series Re[e^{ip_kξ} G_k(ξ)]/π at ξ ≠ 0."""
        inv = 1.0 / xi
        g = np.zeros(xi.shape, dtype=complex)
        for m in range(ORDER - 1, -1, -1):
            g = (g + self.a[k, m]) * inv
        return (np.exp(1j * self.p[k] * xi) * g).real / math.pi

    def smooth(self, xi) -> np.ndarray:
        """S(ξ) = R less the ripples of the knots with p_k|ξ| ≥ ONSET."""
        xi = np.asarray(xi, dtype=float)
        inside = np.abs(xi) <= self.tail
        out = np.empty_like(xi)
        out[inside] = self._smooth(xi[inside])
        out[~inside] = self.asymptote(xi[~inside])
        return out

    def values(self, xi) -> np.ndarray:
        """R(ξ): S plus every knot's ripple series where p_k|ξ| ≥ ONSET."""
        xi = np.asarray(xi, dtype=float)
        out = self.smooth(xi)
        a = np.abs(xi)
        for k in range(self.p.size):
            sel = a >= self.cut[k]
            out[sel] += self._ripple(k, xi[sel])
        return out

    # -- the matrix ------------------------------------------------------------------------
    def matrix(self, line, v: float) -> np.ndarray:
        """A[i, k] = ∫ (R((x_i − s)/v) − R(x_i/v)) L_k(s) ds on ``line`` (a GradedLine) at speed v ≠ 0:
        R's part of the kernel's matrix, the jump's share taken off as in GradedLine._assemble."""
        M = line.size
        out = np.empty((M, line.panels, line.mesh.nodes))
        for i in range(0, M, ROWS):
            out[i:i + ROWS] = self._rows(line, line.x[i:i + ROWS], v)
        A = out.reshape(M, M)
        A -= self.values(line.x / v)[:, None] * line.weights[None, :]
        return A

    def correction(self, line, v: float) -> np.ndarray:
        """What the table's kernel at speed v ≠ 0 adds to the power law's matrix on ``line`` (elastic plus
        |v|ⁿ viscous): R's matrix less (1 − T) times the elastic one. R's matrix at −v is the one at v with
        rows and columns reversed (x → −x takes node i to node M − 1 − i and each panel's polynomial to the
        mirrored one's, as in GradedLine._viscous), so the front's and the rear's solves at ±v share one
        assembly, kept per line for its last speeds (:func:`kept_matrix`)."""
        A = kept_matrix(self._kept, line, v, lambda a: self.matrix(line, a))
        return (A if v > 0.0 else A[::-1, ::-1]) - self.D * line._elastic

    def _rows(self, line, x: np.ndarray, v: float) -> np.ndarray:
        """The entries of the rows at nodes x: (rows, panels, nodes per panel). A pair's pieces are cut in
        ξ = ξ₀ − βt and integrated in the panel's own coordinate t (a tiny panel far from the node spans
        a range of ξ below the rounding of ξ itself: t from ξ would lose every digit)."""
        p, vinv = line.mesh.nodes, line._vinv
        c, h = line.centre, line.half
        xi0 = ((x[:, None] - c[None, :]) / v).ravel()       # ξ at each pair's panel centre
        beta = np.broadcast_to(h[None, :] / v, (x.size, c.size)).ravel()   # ξ(t) = xi0 − β t
        lo, hi = np.minimum(xi0 - beta, xi0 + beta), np.maximum(xi0 - beta, xi0 + beta)
        t_lo, t_hi = np.where(beta > 0.0, 1.0, -1.0), np.where(beta > 0.0, -1.0, 1.0)   # t at lo and hi
        br = self._breaks
        i0 = np.searchsorted(br, lo, "right")
        count = np.searchsorted(br, hi, "left") - i0 + 1        # pieces of each pair
        pair = np.repeat(np.arange(lo.size), count)
        start = np.cumsum(count) - count
        r = np.arange(pair.size) - start[pair]
        first, last = r == 0, r == count[pair] - 1
        left = np.where(first, lo[pair], br[np.minimum(i0[pair] + r - 1, br.size - 1)])
        right = np.where(last, hi[pair], br[np.minimum(i0[pair] + r, br.size - 1)])
        b_p, x0 = beta[pair], xi0[pair]
        ta = np.where(first, t_lo[pair], (x0 - left) / b_p)       # t at the piece's ends, ξ = left and right
        tb = np.where(last, t_hi[pair], (x0 - right) / b_p)
        tq, wq = _gauss_pieces()
        tm, th = 0.5 * (ta + tb), 0.5 * np.abs(tb - ta)
        t = tm[:, None] + th[:, None] * tq[None, :]                # (pieces, nodes): panel coordinates
        xq = x0[:, None] - b_p[:, None] * t
        # a piece narrower than ξ's rounding in t, of a wide panel about its own node (at small v, the
        # pieces at ξ ≈ 0): its nodes placed in ξ, t from them
        fine = np.nonzero((right - left < FINE * b_p) & (np.abs(x0) <= 2.0 * b_p))[0]
        if fine.size:
            xq[fine] = 0.5 * (left[fine] + right[fine])[:, None] - 0.5 * (right[fine] - left[fine])[:, None] * tq[None, :]
            t[fine] = (x0[fine, None] - xq[fine]) / b_p[fine, None]
            th[fine] = 0.5 * (right[fine] - left[fine]) / b_p[fine]
        f = self.smooth(xq)
        width, amin = right - left, np.minimum(np.abs(left), np.abs(right))
        by_parts = []
        for k in range(self.p.size):
            on = np.nonzero(amin >= self.cut[k] * (1.0 - 1e-12))[0]   # the pieces beyond knot k's cut
            if not on.size:
                continue
            inv = 1.0 / amin[on]
            envelope = np.zeros(on.size)
            for m in range(ORDER - 1, -1, -1):                     # Σ_m |a_km| |ξ|^{−(m+1)}, by Horner
                envelope = (envelope + abs(self.a[k, m])) * inv
            envelope /= math.pi
            phase = self.p[k] * width[on]
            keep = envelope * np.minimum(1.0, 4.0 / np.maximum(phase, 1e-300)) > NEGLIGIBLE
            gauss = on[keep & (phase <= RESOLVED_PHASE)]
            if gauss.size:
                f[gauss] += self._ripple(k, xq[gauss])
            parts = on[keep & (phase > RESOLVED_PHASE)]
            if parts.size:   # by parts: the ends' terms, less those two consecutive pieces share (they cancel)
                pp = pair[parts]
                chained = (parts[1:] == parts[:-1] + 1) & (pp[1:] == pp[:-1])
                r_end, l_end = parts[np.append(~chained, True)], parts[np.insert(~chained, 0, True)]
                by_parts.append((np.full(r_end.size + l_end.size, k), np.concatenate([r_end, l_end]),
                                 np.concatenate([right[r_end], left[l_end]]), np.concatenate([tb[r_end], ta[l_end]]),
                                 np.repeat([1.0, -1.0], [r_end.size, l_end.size])))
        # Σ_n f w t^j over each piece's nodes, then monomials → the panel's basis: ∫ f L_k
        fw = f * (h[pair % c.size] * th)[:, None] * wq[None, :]
        moments = np.empty((fw.shape[0], p))
        for j in range(p):
            moments[:, j] = fw.sum(axis=1)
            if j + 1 < p:
                fw *= t
        vals = moments @ vinv
        if by_parts:   # (in ξ, from left to right: ∫ dx = |v| ∫ dξ)
            ks, pieces, ends, t_ends, sign = (np.concatenate(z) for z in zip(*by_parts))
            got = self._by_parts(ks, ends, t_ends, b_p[pieces], vinv)
            np.add.at(vals, pieces, (abs(v) * sign)[:, None] * got)
        out = np.zeros((lo.size, p))
        for k in range(p):
            out[:, k] = np.bincount(pair, weights=vals[:, k], minlength=lo.size)
        return out.reshape(x.size, c.size, p)

    @functools.cached_property
    def _by_parts_poly(self) -> np.ndarray:
        """h[k, l, e]: H_l of knot k (:meth:`_by_parts`) as a polynomial Σ_e h[k, l, e] ξ^{−e}, from
        G^{(q)}/(ip)^q = Σ_m a_m (m+1)_q (−1/(ip))^q ξ^{−(m+1+q)} (l, q < BY_PARTS; e < ORDER + BY_PARTS)."""
        h = np.zeros((self.p.size, BY_PARTS, ORDER + BY_PARTS), dtype=complex)
        for l_ in range(BY_PARTS):
            for q in range(BY_PARTS - l_):
                for m in range(ORDER):
                    h[:, l_, m + 1 + q] += ((-1.0) ** (q + l_) * math.comb(q + l_, l_) * math.perm(m + q, q)
                                            * self.a[:, m] * (-1.0 / (1j * self.p)) ** q)
        return h

    def _by_parts(self, ks, end, t, beta, vinv) -> np.ndarray:
        """The end terms of ∫ ripple_k(ξ) L(t(ξ)) dξ by parts at ξ = ``end`` (pieces beyond the cut of their
        knot ks; t the panel coordinate there, dt/dξ = −1/β) for each basis polynomial L:
        Σ_j (−1)^j (G L)^{(j)} e^{ipξ}/(ip)^{j+1}, Re, /π (a piece's integral: its right end's less its
        left end's); L's derivatives end at the third, G's are its series' (the neglected term
        ~BY_PARTS!/(p_k ξ)^BY_PARTS of the first). Summed as Σ_l L^{(l)}/(ip)^l H_l,
        H_l = Σ_{j≥l} (−1)^j C(j, l) G^{(j−l)}/(ip)^{j−l}, a polynomial in 1/ξ per knot
        (:attr:`_by_parts_poly`), by Horner in real arithmetic, all ends at once."""
        nodes = vinv.shape[0]
        pk = self.p[ks]
        inv = 1.0 / end
        poly = self._by_parts_poly   # (knots, l, e): each end's coefficients by gathers
        H_re, H_im = np.empty((nodes, end.size)), np.empty((nodes, end.size))
        for l_ in range(nodes):
            c_re, c_im = poly[:, l_].real, poly[:, l_].imag
            re, im = c_re[ks, -1], c_im[ks, -1]
            for e in range(poly.shape[2] - 2, -1, -1):
                re *= inv
                re += c_re[ks, e]
                im *= inv
                im += c_im[ks, e]
            H_re[l_], H_im[l_] = re, im
        H = H_re + 1j * H_im
        scale = -1.0 / (beta * 1j * pk)   # d/dξ = −(1/β) d/dt, over ip
        # L^{(l)}/(ip)^l = Σ_r t^r Q_l[r] · scale^l, Q_l[r, k] = V[r + l, k] (r + l)!/r!
        acc = np.zeros((end.size, nodes), dtype=complex)
        factor = np.ones(end.size, dtype=complex)
        for l_ in range(nodes):
            Tq = np.ones(end.size)
            Lq = np.zeros((end.size, nodes))
            for r_ in range(nodes - l_):
                Lq += Tq[:, None] * (vinv[r_ + l_] * math.perm(r_ + l_, l_))[None, :]
                Tq = Tq * t
            acc += (H[l_] * factor)[:, None] * Lq
            factor = factor * scale
        acc *= (np.exp(1j * pk * end) / (1j * pk))[:, None]
        return acc.real / math.pi


def kept_matrix(store, line, v: float, build) -> np.ndarray:
    """The matrix at |v| on ``line`` from ``store`` (line → {|v|: matrix}), built by ``build(|v|)`` and kept
    if absent: a line's last speeds, at most KEPT_BYTES of them (the oldest dropped first), so that the
    rear line's chain finds the matrices of the front line's (a mirrored matrix is the same assembly)."""
    speeds = store.get(line)
    if speeds is None:
        speeds = store[line] = {}
    a = abs(float(v))
    A = speeds.get(a)
    if A is None:
        A = build(a)
        while speeds and len(speeds) >= max(1, KEPT_BYTES // A.nbytes):
            del speeds[next(iter(speeds))]
        speeds[a] = A
    return A


@functools.lru_cache(maxsize=None)
def _gauss_pieces() -> tuple[np.ndarray, np.ndarray]:
    """PIECE_NODES Gauss–Legendre points and weights on [−1, 1]."""
    return np.polynomial.legendre.leggauss(PIECE_NODES)


@functools.lru_cache(maxsize=None)
def _gauss_32() -> tuple[np.ndarray, np.ndarray]:
    """32 Gauss–Legendre points and weights on [−1, 1]."""
    return np.polynomial.legendre.leggauss(32)


@functools.lru_cache(maxsize=8)
def table_kernel(gel) -> TableKernel:
    """The kernel of a gel, built once per process (its direct transforms take seconds)."""
    return TableKernel(gel)
