"""A two-grid cycle for a graded mesh level: the next coarser level's factors for the smooth part of a
Newton step, block Jacobi on the panels for the rest. It preconditions GMRES where a level would
otherwise factor its Jacobian for a few iterates only: the static solve, whose factors no moving
speed reuses (v's sign keys them), started from the coarser level's static state carried over."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:
    from .line import GradedLine, Linearisation

TWO_GRID_CAP = 40   # GMRES iterations on the cycle before the level factors its own Jacobian (measured: 6 at v*, 1e-4)


def _interpolation(to: "GradedLine", frm: "GradedLine") -> sp.csr_matrix:
    """The node values of a field on ``frm``'s mesh → its panel polynomials at ``to``'s nodes (each row:
    the nodes of the one panel of ``frm`` the node lies in)."""
    p = frm.mesh.nodes
    i, t = frm._locate(to.x)
    weights = (t[:, None] ** np.arange(p)) @ frm._vinv
    columns = i[:, None] * p + np.arange(p)
    return sp.csr_matrix((weights.ravel(), columns.ravel(), np.arange(0, weights.size + 1, p)),
                         shape=(to.size, frm.size))


class TwoGrid:
    """x ↦ P Jc⁻¹ R r, then one block-Jacobi sweep on the panels of the residual that leaves; P carries
    a coarse step to the fine level's scaled unknowns (the slope fields' panel polynomials at the fine
    nodes, the line's unknowns as they are), R the fine level's balances to the coarse nodes (the same
    interpolation the other way: each row is a collocated balance)."""

    def __init__(self, fine: "GradedLine", coarse: "GradedLine"):
        self.coarse = coarse
        F = fine.FIELDS
        tail = sp.identity(fine._unscale.size - F * fine.size)
        up, down = _interpolation(fine, coarse), _interpolation(coarse, fine)
        self.prolong = (sp.diags(1.0 / fine._unscale) @ sp.block_diag([up] * F + [tail])
                        @ sp.diags(coarse._unscale)).tocsr()
        self.restrict = sp.block_diag([down] * F + [tail], format="csr")

    def cycle(self, jac: "Linearisation", factors):
        """The preconditioner x ↦ M⁻¹x for ``jac`` (the fine level's scaled Jacobian) with the coarse
        level's kept ``factors``."""
        coarse = self.coarse._preconditioner(factors)
        smooth = jac.panel_smoother()

        def apply(r):
            x = self.prolong @ coarse(self.restrict @ r)
            x += smooth(r - jac @ x)
            return x
        return apply
