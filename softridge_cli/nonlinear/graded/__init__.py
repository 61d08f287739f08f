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
discretisation holds at slopes of order one. Above n = 0.95 on a half-space the first panels carry
the cusp itself (their unknown a polynomial in |x|^{1−n}, ``mesh.GradedMesh.enriched``), since the
depth a polynomial panel needs, 10^{−8/(1−n)}, is no double there. Newton's method on the exact Jacobian: GMRES with its
products from the blocks' fields (:class:`Linearisation`), preconditioned by kept single-precision
LU factors of the dense matrix.

One module per concept:

- ``mesh``: the panels and the levels of a ladder (:class:`GradedMesh`);
- ``line``: one front line on one level: the kernel's product integration, the residual, its
  Jacobian (:class:`Linearisation`) and Newton's method with kept factors (:class:`GradedLine`);
- ``strain``: the same with strain-dependent tensions (:class:`GradedStrainLine`);
- ``onesided``: the static line with a Shuttleworth effect on one surface only (:class:`OneSidedStrainLine`);
- ``krylov``: GMRES on the left-preconditioned system;
- ``twogrid``: the coarser level's factors and block Jacobi as a level's preconditioner at rest
  (:class:`TwoGrid`);
- ``orders``: the error from the levels, or from three meshes' order (:func:`order_bound`);
- ``solver``: both lines of a drop on every level, static states, continuation and the estimates
  (:class:`GradedSolver`);
- ``critical``: the speed where a line's travelling waves end (:func:`critical_speed`);
- ``point``: a speed's :class:`~softridge_cli.results.PointResult` (:func:`graded_point`).
"""

from .critical import CRITICAL_HALVINGS, CRITICAL_MARCH, CRITICAL_RTOL, CriticalSpeed, critical_speed
from .krylov import _gmres
from .line import (ASSEMBLY_CHUNK, EQUILIBRATE_ROWS, FAR_NODES, KRYLOV_PER_ITERATION, KRYLOV_RTOL, NEAR,
                   GradedLine, GradedSolve, Linearisation)
from .mesh import TIP_DEEPER, GradedMesh
from .onesided import EPS_UNDEFINED_PASSIVE, MOVING_REFUSAL, OneSidedStrainLine, one_sided
from .orders import NEWTON_ATOL, ORDER_TEST_SAFETY, order_bound, order_ratio
from .point import graded_point
from .solver import GradedSolver, _line_values
from .strain import GradedStrainLine
from .twogrid import TWO_GRID_CAP, TwoGrid

__all__ = ["EPS_UNDEFINED_PASSIVE", "MOVING_REFUSAL", "OneSidedStrainLine", "one_sided", "ASSEMBLY_CHUNK", "CRITICAL_HALVINGS", "CRITICAL_MARCH", "CRITICAL_RTOL", "EQUILIBRATE_ROWS", "FAR_NODES",
           "KRYLOV_PER_ITERATION", "KRYLOV_RTOL", "NEAR", "NEWTON_ATOL", "ORDER_TEST_SAFETY", "TIP_DEEPER",
           "TWO_GRID_CAP", "CriticalSpeed", "GradedLine", "GradedMesh", "GradedSolve", "GradedSolver", "GradedStrainLine",
           "Linearisation", "TwoGrid", "_gmres", "_line_values", "critical_speed", "graded_point", "order_bound", "order_ratio"]
