"""A front line with strain-dependent tensions (the Shuttleworth effect) on one graded mesh level."""

from __future__ import annotations

import math

import numpy as np

from ...results import Status
from ...surfaces import SurfaceEnergy
from ..balance import (balance_coefficients, inadmissible_strain, line_balance, neumann_coefficients, surface_stresses,
                       wrinkling_hint)
from .line import GradedLine, GradedSolve, Linearisation
from .mesh import GradedMesh


class GradedStrainLine(GradedLine):
    """A front line with strain-dependent tensions (the Shuttleworth effect) on one mesh level: the
    strain ε = ∫ε′ from the far end of its side, as φ, with ε(±∞) = 0 and its jump K = −∫ε′ exact; the
    normal and tangential balances

        2 K ⋆ φ′ + cos φ (Υ φ′ cos φ + Υ_ε ε′ sin φ) = c_y,
        2 K ⋆ ε′ + cos φ (−Υ φ′ sin φ + Υ_ε ε′ cos φ) = c_x

    at every node (on a half-space the strain's stiffness is the slope's, so one kernel serves both),
    Υ(ε) of the side (SL at x < 0, SV at x > 0), and at the line the exact Neumann balance with Υ at
    the strained one-sided limits and the equality of the chemical potentials μ(ε⁻) = μ(ε⁺)
    (docs/model.md, "Field equations" and "Contact-line conditions"). Unknowns: φ′ and ε′ at the nodes, θ, c_y, c_x."""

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
        normal, tangential = cp * (ups * g * cp + ups_e * h * sp), cp * (-ups * g * sp + ups_e * h * cp)
        out[:M] = 2.0 * (self.A @ g) + normal - cy
        if self.B is None:
            out[M:2 * M] = 2.0 * (self.A @ h) + tangential - cx
        else:   # a layer: each traction moves the surface the other way too (B, E), K_X resists the strain
            out[:M] += self.B @ tangential
            out[M:2 * M] = 2.0 * (self._tangential_at() @ h) + tangential - cx + self._tangential()[2] @ normal
        out[2 * M:] = line_balance("front", self.vapour, self.liquid, *self._limits(g, h), theta)
        return out

    def _tractions(self, z) -> tuple[np.ndarray, np.ndarray]:
        """The capillary tractions (σ_x, σ_y) at the nodes of state z: the local parts of the two balances."""
        g, h, *_ = self.unpack_all(z)
        phi, eps = self.integrate(np.stack([g, h]))
        ups, ups_e, _ = self._surf(eps)
        cp, sp = np.cos(phi), np.sin(phi)
        return cp * (-ups * g * sp + ups_e * h * cp), cp * (ups * g * cp + ups_e * h * sp)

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
        neumann = neumann_coefficients("front", a, b, pm, pp, theta, da, db)
        border = np.stack([np.concatenate([r[1] * rp + r[0] * rm, r[3] * rp + r[2] * rm]) for r in neumann]
                          + [np.concatenate([0.0 * rp, float(self.vapour.chemical_potential_derivative(ep)) * rp
                                             - float(self.liquid.chemical_potential_derivative(em)) * rm])])
        corner = np.zeros((3, 3))
        corner[0, 0], corner[1, 0] = neumann[0][4], neumann[1][4]
        layer = {} if self.B is None else dict(kernels=(self.A, self._tangential_at()),
                                                cross=((0, self.B, 1), (1, self._tangential()[2], 0)))
        return Linearisation(self, [list(r[:2]) for r in local], [list(r[2:]) for r in local], border, corner,
                             (1, 2), scale, **layer)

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

    def strain_of(self, sol: GradedSolve) -> np.ndarray:
        """ε′ at the nodes: part of the solve's state."""
        return self.unpack_all(sol.state)[1]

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
