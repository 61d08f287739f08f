"""A study, not used by the solver: the real-space kernel of a tabulated gel for the graded mesh, as the
power law's closed form plus a tabulated remainder, and how well a spline of that remainder can do.

    python benchmarks/table_kernel.py [TABLE.csv]   # default configs/data/pdms-rheometry-synthetic.csv

prints R's largest error against the direct transform in zones of ω_hi|ξ|, for the table as
interpolated today (PCHIP, decision 17) and with its end slopes matched to the extensions (C¹ joins),
each as a plain spline of R and as a spline of R less each knot's ripple series (``RippleRemainder``).
The finding (docs/method.md, "Tabulated rheology"): R ripples at every scale above 1/ω_hi, with
period 2π/p_k from each knot p_k of the table (the interpolant's derivative jumps), so a plain spline
of R in real space stalls near 1e-4 (PCHIP) or 5e-5 (C¹ ends) however its knots are placed in log ξ.
The ripples are the by-parts series of the knots' derivative jumps, known in closed form from the
interpolant's cubics: with them taken out, the spline of the rest reaches ~1e-7 (the table unchanged).
Known limitations of this sketch: ``primitive`` for j ≥ 1 loses digits (the spline's antiderivative
starts at −10⁶/ω_lo, not at 0) and leaves the subtracted ripples out; nothing here integrates the
ripples against a panel wider than their period (the graded mesh's far panels), which a kernel needs.

The graded mesh needs K_v(x) = ∫ μ̂(−qv)/|q| e^{iqx} dq/2π (up to a constant, which the assembly
cancels). For the power-law gel it is closed form (``line``). A table's μ̂ (rheology.TabulatedGel)
is T + (iω)ⁿ exactly above the data's top frequency ω_hi (T real: the table's G″ meets the law there
by construction) and 1 + s(iω)^b below its lowest one ω_lo. So

    K_v(x) = T·E(x) + |v|ⁿ V_±(x) + R(x/v),

with E = −ln|x|/π and V_± the power law's kernels (``line``), whose product integration is exact, and
R the transform of r̂(ω) = μ̂(ω) − T − (iω)ⁿ, which vanishes above ω_hi, so R is smooth (entire) at
ξ = x/v → 0. It depends on x/v alone: one table of R(ξ) serves every speed and both signs of v. In
natural units (ω̂ = ωτ, μ̂ = μ/G), with D = 1 − T = r̂(0) and p > 0,

    π R(ξ) = ∫₀^∞ [Re(conj r̂(p) e^{ipξ}) − D·1(p < ω_lo)]/p dp
           = −D Cin(ω_lo|ξ|) + s Re[e^{−iπb/2} J_b(ξ)] − Re[e^{−iπn/2} J_n(ξ)]
             + ∫_{ω_lo}^{ω_hi} [Re r̂ cos pξ + Im r̂ sin pξ]/p dp,

J_β(ξ) = ∫₀^{ω_lo} p^{β−1} e^{ipξ} dp (series, or Γ(β) less a Fourier tail), Cin(y) = ∫₀^y (1 − cos t)/t
dt, the last integral by QUADPACK's Fourier rule between the table's knots. Beyond |ξ| = 10⁶/ω_lo
R is its asymptote (the low- and high-frequency laws' difference: a logarithm and two power laws)
to O((ω_lo ξ)⁻²); between, a cubic spline through R at 32 points per decade (and a uniform spacing
where the top of the table makes R ripple, period 2π/ω_hi). Its error is measured at the knots'
midpoints against the direct transform (:attr:`TableRemainder.error`). The near panels' product
integration needs the moments ∫₀^u sʲ R(s) ds: exact integrals of the spline's pieces, closed form
beyond.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, special
from scipy.interpolate import CubicSpline, PPoly

# the series and special functions the solver's kernel uses (one copy)
from softridge_cli.nonlinear.graded.table import _cin, _j_unit, _s_mul, _s_piece, _s_power  # noqa: F401
from softridge_cli.nonlinear.graded.table import knot_jumps as _knot_jumps

SERIES_BELOW = 4.0       # J_β by its power series up to ω_lo|ξ| = this (terms below 4⁴/4! · 30: no digits lost)
TAIL_DECADES = 6.0       # the asymptote from |ξ| = 10^TAIL_DECADES/ω_lo (its oscillating rest (ω_lo ξ)⁻² ≤ 1e-12)
HEAD_DECADES = 6.0       # the spline from |ξ| = 10^−HEAD_DECADES/ω_hi (R is linear below, to (ω_hi ξ)² ≤ 1e-12)
KNOTS_PER_DECADE = 32
RIPPLE_SPACING = 0.5     # knots at most this × 1/ω_hi apart where R ripples (|ξ| ≤ RIPPLE_EXTENT/ω_hi)
RIPPLE_EXTENT = 40.0
QUAD_EPS = 1e-13






class TableRemainder:
    """R(ξ) of a :class:`~softridge_cli.rheology.TabulatedGel` (module docstring): ``values`` and the
    moments ``primitive(j, u)`` = ∫₀^u sʲ R(s) ds, for any real ξ, u; ``elastic`` = T, the weight of
    the elastic kernel in the table's high-frequency law; ``error``, the largest difference of the
    spline from the direct transform at the knots' midpoints (absolute, in the kernel's units)."""

    def __init__(self, gel):
        self.gel = gel
        self.n, self.elastic = gel.n, float(gel._top.real)
        self.lo, self.hi = gel._ends
        self.s, self.b = gel.low_frequency_law()
        self.D = 1.0 - self.elastic
        self._edges = np.exp(np.array(gel._knots))
        self.head, self.tail = 10.0**-HEAD_DECADES / self.hi, 10.0**self.tail_decades / self.lo
        side = self._side_knots()
        knots = np.concatenate([-side[::-1], [0.0], side])
        self._spline = CubicSpline(knots, self.direct(knots) - self.subtracted(knots), bc_type="not-a-knot")
        mid = 0.5 * (knots[1:] + knots[:-1])
        sample = mid[::3]
        self.error = float(np.max(np.abs(self._spline(sample) + self.subtracted(sample) - self.direct(sample))))
        self._primitives: dict[int, PPoly] = {}
        self._at_tail = {(j, sgn): float(self._moment_spline(j, np.array([sgn * self.tail]))[0])
                         for j in range(8) for sgn in (-1.0, 1.0)}

    tail_decades = TAIL_DECADES   # the asymptote from |ξ| = 10^tail_decades/ω_lo

    def _side_knots(self) -> np.ndarray:
        """ξ > 0 of the spline's knots: log-spaced, with the ripple's uniform spacing near 1/ω_hi."""
        decades = math.log10(self.tail / self.head)
        log = np.geomspace(self.head, self.tail, int(math.ceil(decades * KNOTS_PER_DECADE)) + 1)
        step = RIPPLE_SPACING / self.hi
        uniform = np.arange(step, RIPPLE_EXTENT / self.hi, step)
        keep = log[(log < step) | (log > RIPPLE_EXTENT / self.hi)]
        return np.sort(np.concatenate([keep, uniform]))

    def subtracted(self, xi) -> np.ndarray:
        """What the spline leaves out of R and :meth:`values` adds back in closed form (here nothing)."""
        return np.zeros_like(np.asarray(xi, dtype=float))

    # -- the direct transform -------------------------------------------------------------
    def _r(self, p: float) -> complex:
        """r̂(p) = μ̂(p) − T − (ip)ⁿ inside the table."""
        return self.gel.modulus_at(p) - self.elastic - (1j * p) ** self.n

    def direct(self, xi) -> np.ndarray:
        """R(ξ) by the transform itself (module docstring), point by point."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        out = np.empty_like(xi)
        for i, x in enumerate(xi):
            out[i] = self._direct_one(float(x))
        return out

    def _direct_one(self, x: float) -> float:
        a, lo, n, b = abs(x), self.lo, self.n, self.b

        def J(beta):
            if a == 0.0:
                return lo**beta / beta
            val = a ** (-beta) * _j_unit(beta, lo * a)
            return val if x > 0.0 else val.conjugate()

        low = (-self.D * float(_cin(np.array([lo * a]))[0])
               + self.s * (complex(math.cos(0.5 * math.pi * b), -math.sin(0.5 * math.pi * b)) * J(b)).real
               - (complex(math.cos(0.5 * math.pi * n), -math.sin(0.5 * math.pi * n)) * J(n)).real)
        mid = 0.0
        re = lambda p: self._r(p).real / p   # noqa: E731
        im = lambda p: self._r(p).imag / p   # noqa: E731
        for p0, p1 in zip(self._edges[:-1], self._edges[1:]):
            if x == 0.0:
                mid += integrate.quad(re, p0, p1, epsabs=QUAD_EPS, epsrel=QUAD_EPS, limit=200)[0]
                continue
            mid += integrate.quad(re, p0, p1, weight="cos", wvar=x, epsabs=QUAD_EPS, epsrel=QUAD_EPS, limit=200)[0]
            mid += integrate.quad(im, p0, p1, weight="sin", wvar=x, epsabs=QUAD_EPS, epsrel=QUAD_EPS, limit=200)[0]
        return (low + mid) / math.pi

    # -- beyond the spline: the asymptote ---------------------------------------------------
    def _laws(self):
        """(coefficient, exponent) of the asymptote's power laws c Γ(β)/π |ξ|^{−β} (w: 1 ahead, cos πβ behind)."""
        return ((self.s, self.b), (-1.0, self.n))

    def asymptote(self, xi) -> np.ndarray:
        """R at |ξ| ≫ 1/ω_lo: −D (γ + ln ω_lo|ξ|)/π + Σ c Γ(β) w(ξ) |ξ|^{−β}/π."""
        xi = np.asarray(xi, dtype=float)
        a = np.abs(xi)
        out = -self.D * (np.euler_gamma + np.log(self.lo * a))
        for c, beta in self._laws():
            w = np.where(xi > 0.0, 1.0, math.cos(math.pi * beta))
            out = out + c * special.gamma(beta) * w * a ** (-beta)
        return out / math.pi

    def _asymptote_moment(self, j: int, u: np.ndarray) -> np.ndarray:
        """∫₀^u sʲ R_asymptote(s) ds (its primitive: differences of it are the asymptote's moments)."""
        a = np.abs(u)
        sgn = np.sign(u)
        # ∫₀^u sʲ ln(ω_lo|s|) ds = u^{j+1} [ln(ω_lo|u|)/(j+1) − 1/(j+1)²]
        out = -self.D * (np.euler_gamma * u ** (j + 1) / (j + 1)
                         + u ** (j + 1) * (np.log(self.lo * a) / (j + 1) - 1.0 / (j + 1) ** 2))
        for c, beta in self._laws():
            w = np.where(u > 0.0, 1.0, math.cos(math.pi * beta))
            out = out + c * special.gamma(beta) * w * sgn ** (j + 1) * a ** (j + 1 - beta) / (j + 1 - beta)
        return out / math.pi

    # -- R and its moments at any ξ ------------------------------------------------------------
    def values(self, xi) -> np.ndarray:
        """R(ξ): the spline within |ξ| ≤ 10⁶/ω_lo, the asymptote beyond."""
        xi = np.asarray(xi, dtype=float)
        inside = np.abs(xi) <= self.tail
        out = np.empty_like(xi)
        out[inside] = self._spline(xi[inside]) + self.subtracted(xi[inside])
        out[~inside] = self.asymptote(xi[~inside]) + self.subtracted(xi[~inside])
        return out

    def _primitive_poly(self, j: int) -> PPoly:
        """The antiderivative of sʲ × the spline, zero at s = 0 (each piece's polynomial times sʲ, exact)."""
        if j not in self._primitives:
            sp = self._spline
            x0 = sp.x[:-1]
            c = sp.c   # (4, pieces), powers 3 … 0 of (s − x₀)
            deg = 3 + j
            out = np.zeros((deg + 1, c.shape[1]))
            # sʲ = Σ_k C(j, k) x₀^{j−k} (s − x₀)^k
            for m in range(4):           # c[m]: power 3 − m
                for k in range(j + 1):
                    power = 3 - m + k
                    out[deg - power] += c[m] * math.comb(j, k) * x0 ** (j - k)
            poly = PPoly(out, sp.x).antiderivative()
            zero = float(poly(0.0))
            poly.c[-1] -= zero   # (a constant shift of every piece)
            self._primitives[j] = poly
        return self._primitives[j]

    def _moment_spline(self, j: int, u: np.ndarray) -> np.ndarray:
        return self._primitive_poly(j)(u)

    def primitive(self, j: int, u) -> np.ndarray:
        """∫₀^u sʲ R(s) ds for any real u."""
        u = np.asarray(u, dtype=float)
        inside = np.abs(u) <= self.tail
        out = np.empty_like(u)
        out[inside] = self._moment_spline(j, u[inside])
        far = u[~inside]
        if far.size:
            edge = np.where(far > 0.0, self.tail, -self.tail)
            start = np.where(far > 0.0, self._at_tail[(j, 1.0)], self._at_tail[(j, -1.0)])
            out[~inside] = start + self._asymptote_moment(j, far) - self._asymptote_moment(j, edge)
        return out


# -- the knots' ripples in closed form ---------------------------------------------------------
# With f(p) = conj r̂(p)/p, πR(ξ) = Re ∫₀^∞ f e^{ipξ} dp (less the constant the Cin term removes), and f
# is smooth between the table's knots p_k, continuous at them, its derivatives jumping by
# Δ_m = f⁽ᵐ⁾(p_k⁻) − f⁽ᵐ⁾(p_k⁺) (above ω_hi f = 0; below ω_lo the low extension's). Integrating by parts
# piece by piece, each knot adds to πR the ripple Re Σ_m (−1)^m Δ_m e^{ip_kξ}/(iξ)^{m+1}, an asymptotic
# series in 1/(p_k ξ) (f⁽ᵐ⁾ ~ m! f/p_kᵐ): where p_k|ξ| ≥ ONSET its first ORDER terms leave ~ORDER!/ONSET^ORDER
# of f. The spline takes R less these ripples, each faded in by a smooth window over ONSET/2 … ONSET,
# so what it interpolates ripples only where its knots resolve the period 2π/p_k.
ORDER = 6         # terms of each knot's ripple series
ONSET = 40.0      # p_k|ξ| from which a knot's series replaces its ripple in full (faded in from ONSET/2)
DENSE_PER_DECADE = 200   # knots per decade from 0.5/ω_hi to the asymptote (some knot's ripple is in the spline)
RIPPLE_TAIL_DECADES = 2.0   # asymptote plus series from |ξ| = 10^this/ω_lo (its rest (ω_lo ξ)⁻² and ORDER!/(ω_lo ξ)^ORDER)










def knot_jumps(gel, order: int = ORDER) -> list[tuple[float, np.ndarray]]:
    """(p_k, Δ_0 … Δ_{order−1}) at each knot of the table: the jumps of the derivatives of f = conj r̂/p
    (the kernel's own, graded/table.py, as a list of pairs)."""
    knots, jumps = _knot_jumps(gel, order)
    return [(float(p0), d) for p0, d in zip(knots, jumps)]


def _fade(t: np.ndarray, onset: float) -> np.ndarray:
    """0 below onset/2, 1 above onset, a C³ polynomial between."""
    u = np.clip((t - 0.5 * onset) / (0.5 * onset), 0.0, 1.0)
    return u**4 * (35.0 - 84.0 * u + 70.0 * u**2 - 20.0 * u**3)


class RippleRemainder(TableRemainder):
    """:class:`TableRemainder` with each knot's ripple series (above) taken out of the spline and added
    back in closed form; knots at DENSE_PER_DECADE per decade from 0.5/ω_hi on, where some knot's ripple
    is still in the spline (p_k|ξ| < ONSET for some k). Beyond |ξ| = 10^RIPPLE_TAIL_DECADES/ω_lo, R is the asymptote plus
    every knot's series (there it meets the direct transform to 1e-13), no spline."""

    tail_decades = RIPPLE_TAIL_DECADES

    def __init__(self, gel, order: int = ORDER, onset: float = ONSET, dense: int = DENSE_PER_DECADE):
        self.order, self.onset, self.dense = order, onset, dense
        self.jumps = knot_jumps(gel, order)
        super().__init__(gel)

    def _side_knots(self) -> np.ndarray:
        base = super()._side_knots()
        lo, hi = 0.5 / self.hi, self.tail
        fine = np.geomspace(lo, hi, int(math.ceil(self.dense * math.log10(hi / lo))) + 1)
        return np.unique(np.concatenate([base[(base < lo) | (base > hi)], fine,
                                         np.arange(RIPPLE_SPACING, RIPPLE_EXTENT, RIPPLE_SPACING) / self.hi]))

    def subtracted(self, xi) -> np.ndarray:
        """The knots' ripple series, each faded in over ONSET/2 … ONSET of p_k|ξ|."""
        xi = np.asarray(xi, dtype=float)
        out = np.zeros_like(xi)
        safe = np.where(xi == 0.0, 1.0, xi)
        for p0, d in self.jumps:
            series = sum((-1.0) ** m * d[m] / (1j * safe) ** (m + 1) for m in range(d.size))
            out += _fade(p0 * np.abs(xi), self.onset) * (np.exp(1j * p0 * xi) * series).real
        return out / math.pi


def _c1_ends(gel):
    """The same gel with its interpolant's end slopes set to the extensions' (C¹ joins at ω_lo, ω_hi)."""
    from scipy.interpolate import CubicHermiteSpline

    k = np.array(gel._knots)
    hi, lo = math.exp(k[-1]), math.exp(k[0])
    m, dm = gel._top + (1j * hi) ** gel.n, gel.n * (1j * hi) ** gel.n          # μ̂ and dμ̂/d ln ω above
    m0, dm0 = 1 + gel._low * (1j * lo) ** gel.n_low, gel.n_low * gel._low * (1j * lo) ** gel.n_low
    for name, coef, part in (("_ln1", "_c1", lambda z: z.real), ("_ln2", "_c2", lambda z: z.imag)):
        old = getattr(gel, name)
        slope = old.derivative()(k)
        slope[-1], slope[0] = part(dm) / part(m), part(dm0) / part(m0)
        new = CubicHermiteSpline(k, old(k), slope)
        object.__setattr__(gel, name, new)
        object.__setattr__(gel, coef, new.c.T.tolist())
    return gel


def main(argv=None) -> None:
    import sys
    import time
    from pathlib import Path

    from softridge_cli.measurements import read_rheometry
    from softridge_cli.rheology import TabulatedGel

    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else Path(__file__).resolve().parents[1] / "configs/data/pdms-rheometry-synthetic.csv"
    data = np.column_stack(read_rheometry(path))
    zones = {"<1": (0, 1), "1-40": (1, 40), "40-1e3": (40, 1e3), "1e3-1e6": (1e3, 1e6), "1e6-1e8": (1e6, 1e8),
             ">1e8": (1e8, np.inf)}
    print(f"{path.name}: largest |R − direct transform| by zone of ω_hi|ξ| (every third knot midpoint, "
          f"26 points at ω_lo|ξ| = 1e2 … 1e6)")
    table = lambda: TabulatedGel(data[:, 0], data[:, 1], data[:, 2])   # noqa: E731
    for label, make in (("PCHIP (today)", lambda: TableRemainder(table())),
                        ("C1 ends", lambda: TableRemainder(_c1_ends(table()))),
                        ("PCHIP, ripples", lambda: RippleRemainder(table())),
                        ("C1, ripples", lambda: RippleRemainder(_c1_ends(table())))):
        start = time.perf_counter()
        R = make()
        far = np.geomspace(1e2 / R.lo, 1e6 / R.lo, 13)
        mid = np.concatenate([0.5 * (R._spline.x[1:] + R._spline.x[:-1])[::3], far, -1.37 * far])
        err, where = np.abs(R.values(mid) - R.direct(mid)), np.abs(mid) * R.hi
        cells = "  ".join(f"{z}: {err[(where >= a) & (where < b)].max():.1e}" for z, (a, b) in zones.items())
        print(f"  {label:15s} T = {R.elastic:.4f}, {R._spline.x.size} knots, {time.perf_counter() - start:.1f} s   {cells}",
              flush=True)


if __name__ == "__main__":
    main()
