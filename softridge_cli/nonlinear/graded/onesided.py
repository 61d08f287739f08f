"""A front line with a Shuttleworth effect on one surface only (docs/model.md, decision 19), at rest and
moving either way."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lu_factor, lu_solve
from scipy.special import gamma

from ...results import Status
from ...surfaces import SurfaceEnergy
from ..balance import inadmissible_strain, wrinkling_hint
from .line import GradedSolve
from .mesh import GradedMesh
from .strain import GradedStrainLine

EPS_UNDEFINED_PASSIVE = (
    "the constant-tension side of a line with a Shuttleworth effect on one surface only has no strain limit at "
    "the line: its strain is singular there, A|x|^(-1/2) at rest, and as constant tensions' when moving "
    "(docs/model.md, decision 19); its tension is gamma0")
MOVING_REFUSAL = ("not solved: a line with a Shuttleworth effect on one surface only, moving away from its "
                  "constant-tension side, is represented for n > 1/2 only (its passive strain's mode x^(n-1/2) "
                  "is bounded there; docs/model.md, decision 19)")
MODE_QUADRATURE = (2.0, 8, 1e-300, 1e30, 1e-12)   # the mode's response: pieces' ratio, Gauss nodes, floor, top,
#                                                   and the half-width (relative) of the piece about the node


def one_sided(sv: SurfaceEnergy, sl: SurfaceEnergy) -> bool:
    """Whether exactly one of the two solid surfaces has a Shuttleworth effect."""
    return sv.has_shuttleworth != sl.has_shuttleworth


def singular_strain(x) -> np.ndarray:
    """The passive side's singular strain mode, ε_b(x) = |x|^{−1/2}/(1 + |x|) (on the passive side; its
    cut-off at |x| ~ γ/G is arbitrary, the regular strain takes up the rest)."""
    t = np.abs(np.asarray(x, dtype=float))
    return 1.0 / (np.sqrt(t) * (1.0 + t))


def singular_response(x, passive_right: bool) -> np.ndarray:
    """2K ⋆ ε_b′ of :func:`singular_strain` on the passive side (x > 0 where ``passive_right``) at the
    static elastic kernel K = −ln|x|/π, in closed form: −(2/π) PV∫ ε_b(s)/(x − s) ds = −2/(1 + x) on the
    passive side and 2/(√t (1 + √t)), t = |x|, on the other (x^{−1/2} on a half-line is annihilated there
    by the Hilbert transform); the mirror image for a passive left side (r_L(x) = −r_R(−x))."""
    x = np.asarray(x, dtype=float)
    u = x if passive_right else -x
    t = np.abs(u)
    r = np.where(u > 0.0, -2.0 / (1.0 + t), 2.0 / (np.sqrt(t) * (1.0 + np.sqrt(t))))
    return r if passive_right else -r


def _geometric(a: float, b: float, ratio: float, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss points and weights on pieces geometric from a > 0 to b."""
    m = max(1, int(math.ceil((math.log(b) - math.log(a)) / math.log(ratio))))
    e = np.exp(math.log(a) + (math.log(b) - math.log(a)) * np.arange(m + 1) / m)
    t, w = np.polynomial.legendre.leggauss(nodes)
    c, h = 0.5 * (e[1:] + e[:-1]), 0.5 * (e[1:] - e[:-1])
    return (c[:, None] + h[:, None] * t).ravel(), (h[:, None] * w).ravel()


def bounded_mode(x, beta: float) -> np.ndarray:
    """The passive side's mode of a line moving away from it, ε_c(x) = x^β/(1 + x)² at x > 0 (β = n − 1/2: the
    half-line's homogeneous strain under the viscous kernel; used at x/|v|, cut off where the elastic kernel
    takes over)."""
    x = np.asarray(x, dtype=float)
    return np.where(x > 0.0, np.abs(x) ** beta / (1.0 + np.abs(x)) ** 2, 0.0)


def _bounded_mode_slope(s, beta: float) -> np.ndarray:
    return beta * s ** (beta - 1.0) / (1.0 + s) ** 2 - 2.0 * s**beta / (1.0 + s) ** 3


def bounded_mode_response(x, beta: float, n: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """2 ∫ (K(x − s) − K(x)) ε_c′(s) ds of :func:`bounded_mode` at the points x (ε_c(0) = 0 for β > 0, so the line
    carries no jump of it): its elastic part (K = −ln|u|/π) and its viscous parts at |v| = 1 for v > 0 and v < 0
    (K = Γ(n)/π w(u)|u|^{−n}, w = 1 on the side the line moves into, cos nπ behind), by Gauss rules on pieces
    geometric about 0 and about x (MODE_QUADRATURE: 1e-11 relative), the piece |s − x| < 1e-12 x in closed form."""
    ratio, nodes, floor, top, rel = MODE_QUADRATURE
    x = np.asarray(x, dtype=float)
    out = np.empty((3, x.size))
    cn, g = math.cos(math.pi * n), gamma(n) / math.pi
    for i, xi in enumerate(x):
        ax = abs(xi)
        if xi > 0.0:
            dl = rel * ax
            s1, w1 = _geometric(floor, 0.5 * ax, ratio, nodes)
            d2, w2 = _geometric(dl, 0.5 * ax, ratio, nodes)
            d3, w3 = _geometric(dl, ax, ratio, nodes)
            s4, w4 = _geometric(2.0 * ax, top, ratio, nodes)
            s, w = np.concatenate([s1, xi - d2, xi + d3, s4]), np.concatenate([w1, w2, w3, w4])
        else:
            s, w = _geometric(floor, top, ratio, nodes)
        u, d = xi - s, _bounded_mode_slope(s, beta) * w
        au, a0 = np.abs(u) ** (-n), ax ** (-n)
        out[0, i] = -(2.0 / math.pi) * ((np.log(np.abs(u)) - math.log(ax)) @ d)
        out[1, i] = 2.0 * g * ((np.where(u > 0.0, 1.0, cn) * au - (1.0 if xi > 0.0 else cn) * a0) @ d)
        out[2, i] = 2.0 * g * ((np.where(u < 0.0, 1.0, cn) * au - (1.0 if xi < 0.0 else cn) * a0) @ d)
        if xi > 0.0:   # |s − x| < dl: the slope at x times the kernels' integrals there
            dx = float(_bounded_mode_slope(np.array([xi]), beta)[0])
            out[0, i] += -(2.0 / math.pi) * dx * 2.0 * dl * (math.log(dl) - 1.0 - math.log(ax))
            near = (1.0 + cn) * dl ** (1.0 - n) / (1.0 - n)
            out[1, i] += 2.0 * g * dx * (near - 2.0 * dl * a0)
            out[2, i] += 2.0 * g * dx * (near - 2.0 * dl * cn * a0)
    return out[0], out[1], out[2]


ZONE_SCAN = 8   # points a decade of the scan for the compressed zone (OneSidedStrainLine.compressed_zone)


class _Dense:
    """A dense Jacobian's LU factors, kept for the steps of one iterate."""

    def __init__(self, matrix: np.ndarray):
        self.lu = lu_factor(matrix, check_finite=False)


class OneSidedStrainLine(GradedStrainLine):
    """A front line where one surface (the active one) has a Shuttleworth effect and the other (the passive
    one) a constant tension (docs/model.md, decision 19). The active side's strain is regular, with a
    finite limit at the line; the passive side's is the regular strain on the panels plus A times a mode the
    panels cannot carry down to the line, one unknown more; what replaces the equality of the chemical
    potentials depends on the motion (the regime, :meth:`regime`):

    - at rest the mode is |x|^{−1/2} (:func:`singular_strain`, its response in closed form), whose energy
      release πA² (units of γ) balances the active surface's chemical potential: π A|A| = μ_active(ε_active);
    - moving into the passive side the viscous tip spends that mismatch: A = 0;
    - moving away from it μ_active(ε_active) = 0, and the mode is the bounded x^{n−1/2} (:func:`bounded_mode`,
      its responses by quadrature, formed at the first such solve), for n > 1/2 (refused below).

    The regular strain's integral over the passive side's first panel, a mode no node outside it sees, is
    gauged to 0. Unknowns: φ′ and ε′ at the nodes, θ, c_y, c_x and A; solved by Newton on the dense exact
    Jacobian."""

    def __init__(self, n: float, liquid: SurfaceEnergy, vapour: SurfaceEnergy, mesh: GradedMesh,
                 per_decade: int | None = None):
        if not one_sided(vapour, liquid):
            raise ValueError("a one-sided line needs a Shuttleworth effect on exactly one surface")
        if mesh.layer:
            raise ValueError("the one-sided line is solved on a half-space only")
        super().__init__(n, liquid, vapour, mesh, per_decade)
        self.passive_right = not vapour.has_shuttleworth   # the front line's SV side is x > 0
        self.active = liquid if self.passive_right else vapour
        self._unscale = np.append(self._unscale, 1.0)
        self._side = ~self.left if self.passive_right else self.left
        self._eps_b = np.where(self._side, singular_strain(self.x), 0.0)
        self._r_b = singular_response(self.x, self.passive_right)
        self._away: dict = {}   # speed → (the bounded mode at the nodes, its response): formed when asked
        p, k = self.mesh.nodes, self.panels // 2
        self._gauge = np.arange(k * p, (k + 1) * p) if self.passive_right else np.arange((k - 1) * p, k * p)

    def regime(self, v: float) -> str:
        """"rest", "into" (moving into the passive side) or "away" (moving away from it)."""
        if v == 0.0:
            return "rest"
        return "into" if (v > 0.0) == self.passive_right else "away"

    def refused(self, v: float) -> bool:
        """Whether the line at speed v is not represented: moving away from its passive side at n ≤ 1/2."""
        return self.regime(v) == "away" and self.n <= 0.5

    def _bounded(self, v: float):
        """(the bounded mode ε_c(x/|v|) of the passive side at the nodes, its tangential response at speed v, the
        viscous part of that at |v| = 1), mirrored for a passive left side (ε_c(−x/|v|); the viscous kernels of
        the two signs exchanged). On the scale |v| the response is the mode's at unit scale, at x/|v|, its
        viscous part |v|ⁿ |v|^{−n} = 1 times the unit speed's (the kernel is homogeneous, the logarithm's scale
        cancels: ε_c vanishes at the line and far away). Formed once per speed (~1 ms a node)."""
        if v not in self._away:
            beta, ell = self.n - 0.5, abs(v)
            u = (self.x if self.passive_right else -self.x) / ell
            el, vp, vm = bounded_mode_response(u, beta, self.n)
            if not self.passive_right:   # r(x) = −r(−x), with the mirrored kernel
                el, vp, vm = -el, -vm, -vp
            vis = vp if v > 0.0 else vm
            self._away = {v: (bounded_mode(u, beta), el + vis, vis * ell ** (-self.n))}
        return self._away[v]

    def _mode(self):
        """(the mode at the nodes, its tangential response at the line's speed) of the current regime."""
        if self.regime(self.v) == "away":
            return self._bounded(self.v)[:2]
        return self._eps_b, self._r_b   # (at rest; moving into the passive side A = 0)

    def amplitude(self, z) -> float:
        """A: the passive side's mode's amplitude."""
        return float(z[2 * self.size + 3])

    def _active_limit(self, h) -> float:
        """The active side's strain at the line."""
        return float((self.row_minus if self.passive_right else self.row_plus) @ h)

    def residual(self, z) -> np.ndarray:
        """The strain line's balances with A's tangential response, Neumann (x, y), the passive side's first-panel
        gauge and the regime's condition at the tip."""
        M = self.size
        out = np.empty(2 * M + 4)
        out[:2 * M + 2] = super().residual(z[:2 * M + 3])[:2 * M + 2]
        A = self.amplitude(z)
        out[M:2 * M] += A * self._mode()[1]
        h = z[M:2 * M]
        out[2 * M + 2] = self.weights[self._gauge] @ h[self._gauge]
        mu = float(self.active.chemical_potential(self._active_limit(h)))
        regime = self.regime(self.v)
        out[2 * M + 3] = math.pi * A * abs(A) - mu if regime == "rest" else (A if regime == "into" else mu)
        return out

    def linearise(self, z, scale=None) -> _Dense:
        """The exact Jacobian of :meth:`residual` (``scale``: its columns multiplied by it), factored."""
        M = self.size
        s = np.ones(2 * M + 4) if scale is None else scale
        base = super().linearise(z[:2 * M + 3], s[:2 * M + 3]).dense()
        D = np.zeros((2 * M + 4, 2 * M + 4))
        D[:2 * M + 2, :2 * M + 3] = base[:2 * M + 2]
        D[M:2 * M, 2 * M + 3] = self._mode()[1] * s[2 * M + 3]
        D[2 * M + 2, M + self._gauge] = self.weights[self._gauge] * s[M + self._gauge]
        row = (self.row_minus if self.passive_right else self.row_plus) * s[M:2 * M]
        mu_e = float(self.active.chemical_potential_derivative(self._active_limit(z[M:2 * M])))
        regime = self.regime(self.v)
        if regime == "rest":
            D[2 * M + 3, M:2 * M] = -mu_e * row
            D[2 * M + 3, 2 * M + 3] = 2.0 * math.pi * abs(self.amplitude(z)) * s[2 * M + 3]
        elif regime == "into":
            D[2 * M + 3, 2 * M + 3] = s[2 * M + 3]
        else:
            D[2 * M + 3, M:2 * M] = mu_e * row
        return _Dense(D)

    def _newton_step(self, jac: _Dense, F, fresh: list):
        if not np.all(np.isfinite(F)):
            return None
        step = lu_solve(jac.lu, -F, check_finite=False) * self._unscale
        return step if np.all(np.isfinite(step)) else None

    def forget_factors(self) -> None:
        self._factors = {}

    def _change(self, step) -> float:
        M = self.size
        return max(super()._change(step[:2 * M + 3]), abs(float(step[2 * M + 3])))

    def initial_state(self) -> np.ndarray:
        """Flat and unstrained, θ at Young's angle, A = 0.1 (the root A > 0: a stretched passive tip)."""
        return np.append(super().initial_state(), 0.1)

    def solve(self, v: float, guess=None, atol=None) -> GradedSolve:
        """:meth:`GradedLine.solve`; a line this class does not represent (:meth:`refused`) is refused."""
        if self.refused(v):
            return GradedSolve(v, False, Status.NOT_CONVERGED, MOVING_REFUSAL)
        return super().solve(v, guess) if atol is None else super().solve(v, guess, atol)

    def _solved(self, v: float, z, it: int, change: float) -> GradedSolve:
        out = super()._solved(v, z, it, change)
        if self.passive_right:
            out.eps_plus = math.nan
        else:
            out.eps_minus = math.nan
        out.strain_amplitude = self.amplitude(z)
        return out

    def strain_at(self, sol: GradedSolve, strain, x) -> np.ndarray:
        """ε at points x ≠ 0: the regular strain and A times the regime's mode on the passive side."""
        x = np.asarray(x, dtype=float)
        u = x if self.passive_right else -x
        A = self.amplitude(sol.state)
        regime = self.regime(sol.velocity)
        mode = (bounded_mode(u / abs(sol.velocity), self.n - 0.5) if regime == "away"
                else np.where(u > 0.0, singular_strain(u), 0.0))
        return self._integral_at(strain, x) + (0.0 if regime == "into" else A * mode)

    def dissipation(self, sol: GradedSolve) -> tuple[float, float]:
        """:meth:`GradedLine.dissipation` with the bounded mode's strain and response in the strain's part
        (moving away from the passive side; A = 0 moving into it)."""
        v = sol.velocity
        if self.regime(v) != "away":
            return super().dissipation(sol)
        M, rate = self.size, 2.0 * v * abs(v) ** self.n
        mode, _, vis = self._bounded(v)
        A = self.amplitude(sol.state)
        g, h = sol.state[:M], sol.state[M:2 * M]
        eps = self.integrate(h) + A * mode
        total = rate * ((self.weights * self.integrate(g)) @ self._viscous_product(v > 0.0, g)
                        + (self.weights * eps) @ (self._viscous_product(v > 0.0, h) + 0.5 * A * vis))
        return float(total), 0.0

    def _strains(self, z):
        """Each surface's strains at the nodes (with the mode on the passive side) and the active side's limit."""
        M = self.size
        h = z[M:2 * M]
        mode = self._mode()[0] if self.regime(self.v) != "into" else 0.0
        eps = self.integrate(h) + self.amplitude(z) * mode
        ea = self._active_limit(h)
        sl = np.append(eps[self.left], ea) if self.passive_right else eps[self.left]
        sv = eps[~self.left] if self.passive_right else np.append(eps[~self.left], ea)
        return ((self.liquid, sl, "SL"), (self.vapour, sv, "SV"))

    def _hint(self, z) -> str:
        return wrinkling_hint(self._strains(z))

    def compressed_zone(self, z) -> float:
        """How far from the line (γ/G) the passive surface is compressed past zero length (1 + ε ≤ 0 from the
        line out): the first distance of a scan at ZONE_SCAN points a decade from 1e-300 γ/G to the mesh's
        end where 1 + ε > 0 (an upper bound within a factor 10^(1/ZONE_SCAN)); 0 where the limit at the line
        is above −1, inf where the compression reaches the mesh's end. A diagnostic of the message: the
        zone can lie far below any molecular length (decision 19)."""
        M = self.size
        h = z[M:2 * M]
        if 1.0 + float((self.row_plus if self.passive_right else self.row_minus) @ h) > 0.0:
            return 0.0
        far = float(np.max(np.abs(self.x)))
        d = np.logspace(-300.0, math.log10(far), int((300.0 + math.log10(far)) * ZONE_SCAN) + 1)
        x = d if self.passive_right else -d
        eps = self._integral_at(h, x)
        if self.regime(self.v) == "away":
            eps = eps + self.amplitude(z) * bounded_mode(d / abs(self.v), self.n - 0.5)
        above = np.flatnonzero(1.0 + eps > 0.0)
        return float(d[above[0]]) if above.size else math.inf

    def _inadmissible(self, z) -> str | None:
        regime = self.regime(self.v)
        if regime != "rest":   # the passive strain's limit at the line, the regular part's (A = 0, or ε_c(0) = 0)
            h = z[self.size:2 * self.size]
            e0 = float((self.row_plus if self.passive_right else self.row_minus) @ h)
            if not 1.0 + e0 > 0.0:
                way = "away from" if regime == "away" else "into"
                zone = self.compressed_zone(z)
                within = "across the mesh" if math.isinf(zone) else f"within {zone:.1g} gamma/G of the tip"
                return (f"no solution: moving {way} its constant-tension side, the passive surface's strain tends to "
                        f"eps = {e0:.4g} at the line (1 + eps <= 0 {within}: compressed past zero length; "
                        "docs/model.md, decision 19)")
        why = inadmissible_strain(self._strains(z))
        if why is None and self.regime(self.v) == "rest" and self.amplitude(z) < 0.0:
            mu = float(self.active.chemical_potential(self._active_limit(z[self.size:2 * self.size])))
            return (f"no solution: the active surface's chemical potential at the line is {mu:.3g} gamma < 0, which "
                    "would compress the passive side's tip without bound (docs/model.md, decision 19)")
        return why
