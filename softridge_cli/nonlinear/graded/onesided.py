"""A front line with a Shuttleworth effect on one surface only (docs/model.md, decision 19): at rest, and
moving into its constant-tension side."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from ...results import Status
from ...surfaces import SurfaceEnergy
from ..balance import inadmissible_strain, wrinkling_hint
from .line import GradedSolve
from .mesh import GradedMesh
from .strain import GradedStrainLine

EPS_UNDEFINED_PASSIVE = (
    "the constant-tension side of a line with a Shuttleworth effect on one surface only has no strain limit at "
    "the line: its strain is singular there, A|x|^(-1/2) at rest (docs/model.md, decision 19); its tension is gamma0")
MOVING_REFUSAL = ("not solved: a line with a Shuttleworth effect on one surface only, moving away from its "
                  "constant-tension side, is not represented (there the two-sided limit pins the strain at the "
                  "line to a root of gamma' and needs the passive side's bounded singular strain; docs/model.md, "
                  "decision 19)")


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


class _Dense:
    """A dense Jacobian's LU factors, kept for the steps of one iterate."""

    def __init__(self, matrix: np.ndarray):
        self.lu = lu_factor(matrix, check_finite=False)


class OneSidedStrainLine(GradedStrainLine):
    """A front line where one surface (the active one) has a Shuttleworth effect and the other (the passive
    one) a constant tension (docs/model.md, decision 19). The active side's strain is regular, with a
    finite limit at the line; the passive side's is the regular strain on the panels plus A ε_b, the
    half-line's singular mode |x|^{−1/2} (:func:`singular_strain`, its static response in closed form).
    At rest its energy release πA² (units of γ) balances the chemical potential the active surface brings
    to the line, π A|A| = μ_active(ε_active); moving into the passive side, the viscous tip spends that
    mismatch and A = 0. That condition replaces the equality of the chemical potentials, and the regular
    strain's integral over the passive side's first panel (a mode no node outside it sees) is gauged to 0.
    Unknowns: φ′ and ε′ at the nodes, θ, c_y, c_x and A; solved by Newton on the dense exact Jacobian. A
    line moving away from its passive side is refused (:data:`MOVING_REFUSAL`)."""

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
        side = ~self.left if self.passive_right else self.left
        self._eps_b = np.where(side, singular_strain(self.x), 0.0)
        self._r_b = singular_response(self.x, self.passive_right)
        p, k = self.mesh.nodes, self.panels // 2
        self._gauge = np.arange(k * p, (k + 1) * p) if self.passive_right else np.arange((k - 1) * p, k * p)

    def refused(self, v: float) -> bool:
        """Whether the line at speed v moves away from its passive side (not represented)."""
        return v != 0.0 and (v > 0.0) != self.passive_right

    def amplitude(self, z) -> float:
        """A: the passive side's singular strain amplitude."""
        return float(z[2 * self.size + 3])

    def _active_limit(self, h) -> float:
        """The active side's strain at the line."""
        return float((self.row_minus if self.passive_right else self.row_plus) @ h)

    def residual(self, z) -> np.ndarray:
        """The strain line's balances with A ε_b's tangential response, Neumann (x, y), the passive side's
        first-panel gauge and the tip's energy balance π A|A| = μ_active."""
        M = self.size
        out = np.empty(2 * M + 4)
        out[:2 * M + 2] = super().residual(z[:2 * M + 3])[:2 * M + 2]
        A = self.amplitude(z)
        out[M:2 * M] += A * self._r_b
        h = z[M:2 * M]
        out[2 * M + 2] = self.weights[self._gauge] @ h[self._gauge]
        if self.v == 0.0:
            out[2 * M + 3] = math.pi * A * abs(A) - float(self.active.chemical_potential(self._active_limit(h)))
        else:   # moving into the passive side: no singular strain at the elastic scales
            out[2 * M + 3] = A
        return out

    def linearise(self, z, scale=None) -> _Dense:
        """The exact Jacobian of :meth:`residual` (``scale``: its columns multiplied by it), factored."""
        M = self.size
        s = np.ones(2 * M + 4) if scale is None else scale
        base = super().linearise(z[:2 * M + 3], s[:2 * M + 3]).dense()
        D = np.zeros((2 * M + 4, 2 * M + 4))
        D[:2 * M + 2, :2 * M + 3] = base[:2 * M + 2]
        D[M:2 * M, 2 * M + 3] = self._r_b * s[2 * M + 3]
        D[2 * M + 2, M + self._gauge] = self.weights[self._gauge] * s[M + self._gauge]
        if self.v == 0.0:
            h = z[M:2 * M]
            row = self.row_minus if self.passive_right else self.row_plus
            mu_e = float(self.active.chemical_potential_derivative(self._active_limit(h)))
            D[2 * M + 3, M:2 * M] = -mu_e * row * s[M:2 * M]
            D[2 * M + 3, 2 * M + 3] = 2.0 * math.pi * abs(self.amplitude(z)) * s[2 * M + 3]
        else:
            D[2 * M + 3, 2 * M + 3] = s[2 * M + 3]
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
        """:meth:`GradedLine.solve`; a line moving away from its passive side is refused."""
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
        """ε at points x ≠ 0: the regular strain and A ε_b on the passive side."""
        x = np.asarray(x, dtype=float)
        side = x > 0.0 if self.passive_right else x < 0.0
        return self._integral_at(strain, x) + np.where(side, self.amplitude(sol.state) * singular_strain(x), 0.0)

    def _strains(self, z):
        """Each surface's strains at the nodes (A ε_b on the passive side) and the active side's limit."""
        M = self.size
        h = z[M:2 * M]
        eps = self.integrate(h) + self.amplitude(z) * self._eps_b
        ea = self._active_limit(h)
        sl = np.append(eps[self.left], ea) if self.passive_right else eps[self.left]
        sv = eps[~self.left] if self.passive_right else np.append(eps[~self.left], ea)
        return ((self.liquid, sl, "SL"), (self.vapour, sv, "SV"))

    def _hint(self, z) -> str:
        return wrinkling_hint(self._strains(z))

    def _inadmissible(self, z) -> str | None:
        why = inadmissible_strain(self._strains(z))
        if why is None and self.amplitude(z) < 0.0:
            mu = float(self.active.chemical_potential(self._active_limit(z[self.size:2 * self.size])))
            return (f"no solution: the active surface's chemical potential at the line is {mu:.3g} gamma < 0, which "
                    "would compress the passive side's tip without bound (docs/model.md, decision 19)")
        return why
