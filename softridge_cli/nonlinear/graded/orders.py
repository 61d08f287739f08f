"""The error of a graded solve from its meshes: the change between levels, or the order's tail."""

from __future__ import annotations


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
