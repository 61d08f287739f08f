"""A tabulated gel's kernel on the graded mesh (nonlinear/graded/table.py): R(ξ) against a transform of
r̂ = μ̂ − T − (iω)ⁿ written here (QUADPACK's Fourier rule between the table's knots, incomplete
gamma functions below it), the matrix against a fine quadrature of R in each panel's own coordinate, and a
table sampled from the power law against the power law's graded numbers."""

from __future__ import annotations

import math
from pathlib import Path

import mpmath
import numpy as np
import pytest
from scipy import integrate, special

from softridge_cli.measurements import read_rheometry
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
from softridge_cli.nonlinear.graded.line import GradedLine
from softridge_cli.nonlinear.graded.table import NEGLIGIBLE, TableKernel
from softridge_cli.rheology import TabulatedGel, power_law_moduli

PDMS = Path(__file__).resolve().parents[1] / "configs/data/pdms-rheometry-synthetic.csv"


@pytest.fixture(scope="module")
def pdms() -> TableKernel:
    data = np.column_stack(read_rheometry(PDMS))
    return TableKernel(TabulatedGel(data[:, 0], data[:, 1], data[:, 2]))


def transform(K: TableKernel, xi: float) -> float:
    """π R(ξ) = ∫₀^∞ [Re(conj r̂(p) e^{ipξ}) − D 1(p < ω_lo)]/p dp, from scratch: below ω_lo
    r̂ = D + s(ip)^b − (ip)ⁿ, whose terms are −D Cin(ω_lo|ξ|) and incomplete gamma functions; above,
    QUADPACK's Fourier rule on the table's own μ̂ up to ω_hi (r̂ = 0 beyond)."""
    gel, lo, hi = K.gel, K.lo, K.hi
    T, n = K.elastic, gel.n
    s, b = gel.low_frequency_law()
    D = 1.0 - T
    a = abs(xi)
    cin = float(mpmath.euler + mpmath.log(lo * a) - mpmath.ci(lo * a))

    def power(beta):   # ∫₀^{ω_lo} p^{β−1} e^{ipξ} dp = (−iξ)^{−β} γ(β, −iξ ω_lo)
        z = complex(0.0, -xi)
        return complex(z ** (-beta) * mpmath.gammainc(beta, 0, z * lo))

    low = -D * cin + (s * np.conj(1j**b) * power(b)).real - (np.conj(1j**n) * power(n)).real

    def r(p):
        return gel.modulus_at(p) - T - (1j * p) ** n

    knots = np.exp(np.array(gel._knots))
    mid = 0.0
    for p0, p1 in zip(knots[:-1], knots[1:]):   # (the interpolant's derivatives jump at its knots)
        mid += integrate.quad(lambda p: r(p).real / p, p0, p1, weight="cos", wvar=xi, limit=400, epsabs=1e-14)[0]
        mid += integrate.quad(lambda p: r(p).imag / p, p0, p1, weight="sin", wvar=xi, limit=400, epsabs=1e-14)[0]
    return (low + mid) / math.pi


def test_remainder_meets_a_transform_written_here(pdms):
    # every zone: R smooth (ω_hi|ξ| < 1), the top knot's ripple in the spline, its series, the low knots' series
    # and the asymptote beyond TAIL/ω_lo; the kernel's error bound holds at points it was not measured at
    K = pdms
    points = [0.37 / K.hi, 7.3 / K.hi, 61.0 / K.hi, 730.0 / K.hi, 3.1e4 / K.hi, 0.7 / K.lo, 23.0 / K.lo, 470.0 / K.lo]
    worst = 0.0
    for x in points:
        for xi in (x, -x):
            worst = max(worst, abs(float(K.values(np.array([xi]))[0]) - transform(K, xi)))
    assert worst <= K.error
    assert K.error < 1e-7


def _reference_row(K, line, i, v):
    """∫ R((x_i − s)/v) L_k(s) ds over every panel by 30-point Gauss rules on pieces of the panel's own
    coordinate: 40 equal ones away from the node, geometric ones about it (ratio 1.05, down to 1e-3 of
    the scale v/ω_hi); None for a panel whose ripple the pieces would not resolve."""
    p, tq, wq = line.mesh.nodes, *np.polynomial.legendre.leggauss(30)
    out = np.full((line.panels, p), np.nan)
    for j in range(line.panels):
        c, h = line.centre[j], line.half[j]
        H, d = 2 * h / abs(v), abs(line.x[i] - c) / abs(v)
        reach = max(d - H / 2, 1.0 / K.hi)
        env = (np.abs(K.a) / reach ** (np.arange(K.a.shape[1]) + 1.0)).sum(axis=1)   # the knots' ripples there
        fastest = K.p[env > 1e-14].max() if (env > 1e-14).any() else 0.0
        if d < H + 40 / K.hi:
            fastest = max(fastest, K.hi)
        if fastest * H > 1000:
            continue
        tn = (line.x[i] - c) / h
        if abs(tn) > 2.0:
            cuts = np.linspace(-1.0, 1.0, 41)
        else:
            cuts, g = [-1.0, 1.0] + ([tn] if -1 < tn < 1 else []), 1e-3 * abs(v) / K.hi / h
            while g < 4.0:
                cuts += [e for e in (tn + g, tn - g) if -1 < e < 1]
                g *= 1.05
            cuts = np.sort(cuts)
        m, hh = 0.5 * (cuts[1:] + cuts[:-1]), 0.5 * (cuts[1:] - cuts[:-1])
        t = (m[:, None] + hh[:, None] * tq).ravel()
        w = (hh[:, None] * wq).ravel() * h
        u = line.x[i] - (c + h * t)
        out[j] = (K.values(u / v) * w) @ ((t[:, None] ** np.arange(p)) @ line._vinv)
    return out


@pytest.mark.parametrize("v", [0.0032, -1.0])
def test_matrix_meets_a_fine_quadrature_of_the_remainder(pdms, v):
    # rows from the tip to the mesh's end on both sides: near panels (the node inside), wide panels whose
    # ripples go by parts, tiny panels at the line seen from far rows (a range of ξ below ξ's rounding)
    K = pdms
    line = GradedLine(K.n, 1.0, 1.0, GradedMesh(v_max=abs(v), per_decade=2), 2)
    p = line.mesh.nodes
    worst = 0.0
    for X in (1e-6, 1e-2, 1e2, 1e5, 1e9, -1e-4, -1e3, -1e8):
        i = int(np.argmin(np.abs(line.x - X)))
        got = K._rows(line, line.x[i:i + 1], v)[0]
        ref = _reference_row(K, line, i, v)
        ok = np.isfinite(ref[:, 0])
        assert ok.sum() > 0.5 * line.panels   # (the rest: ripples too fast for the pieces, by parts only)
        W = line.weights.reshape(line.panels, p)
        worst = max(worst, float(np.max(np.abs(got[ok] - ref[ok]) / W[ok])))
    assert worst <= K.error + NEGLIGIBLE
    # and the matrix is those rows with the jump's share taken off
    A = K.matrix(line, v)
    i = int(np.argmin(np.abs(line.x - 1e2)))
    row = K._rows(line, line.x[i:i + 1], v)[0].ravel() - K.values(np.array([line.x[i] / v]))[0] * line.weights
    assert np.array_equal(A[i], row)
    # the correction at the other sign is the mirrored assembly (node i ↔ M − 1 − i): the direct one to rounding
    mirrored = K.correction(line, -v)
    direct = K.matrix(line, -v) - K.D * line._elastic
    assert np.max(np.abs(mirrored - direct) / line.weights[None, :]) < 1e-12


def test_a_table_sampled_from_the_power_law_gives_its_graded_numbers():
    # one decade of the power law at 80 points a decade (PCHIP's error ~2.5e-7 of μ), ω̂ = 1e-3 … 1e-2 (the
    # lowest decade must show the plateau): below and above it the table's laws are the power law's own, so
    # the graded numbers must agree within the two estimates at tolerance 1e-6
    n, G, tau = 0.55, 1000.0, 0.01
    w = np.geomspace(1e-3 / tau, 1e-2 / tau, 81)
    gel = TabulatedGel(w, *power_law_moduli(w, G, tau, n))
    assert gel.n == pytest.approx(n, rel=1e-12) and gel.G == pytest.approx(G, rel=1e-12)
    v = 0.3
    mesh = GradedMesh(v_max=v, per_decade=4)   # levels 4, 8 and the order test's 6: estimates below 1e-6
    table, power = GradedSolver(gel.n, 1.0, 1.0, mesh, gel=gel), GradedSolver(n, 1.0, 1.0, mesh)
    assert table.prepare() is None and power.prepare() is None
    a, b = graded_point(table, v, tested=True), graded_point(power, v, tested=True)
    assert a.success and b.success
    for x, y in ((a.front, b.front), (a.rear, b.rear)):
        assert x.delta_theta_error < 1e-6 * abs(x.delta_theta)
        assert abs(x.delta_theta - y.delta_theta) <= x.delta_theta_error + y.delta_theta_error
