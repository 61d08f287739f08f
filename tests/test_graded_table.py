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

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.measurements import read_rheometry
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
from softridge_cli.nonlinear.graded.line import GradedLine
from softridge_cli.nonlinear.graded.table import NEGLIGIBLE, TableKernel
from softridge_cli.rheology import TabulatedGel, power_law_moduli
from softridge_cli.substrate import Layer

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


def _test_wave(sigma: float):
    """ψ = d⁴/ds⁴ exp(−s²/2σ²) and its transform ψ̂(q) = q⁴ √(2π) σ exp(−q²σ²/2): its moments 0 … 3 vanish,
    so its convolution with a layer's kernel (which grows like |x|³, defined up to a constant and an even
    quadratic) is defined, and its transform is finite at q = 0 against the kernel's q⁻⁴."""
    def psi(s):
        y = s / sigma
        return (y**4 - 6.0 * y**2 + 3.0) / sigma**4 * np.exp(-0.5 * y * y)

    def hat(q):
        return q**4 * math.sqrt(2.0 * math.pi) * sigma * math.exp(-0.5 * (q * sigma) ** 2)

    return psi, hat


@pytest.mark.parametrize("v", [0.3, 0.03])
def test_layer_share_meets_a_transform_of_the_layer_written_here(pdms, v):
    # what a 1 mm film adds to the PDMS table's kernel, F₀ + s a^b F_b + W_r (table_layer.py), convolved with a
    # smooth test wave in real space, against (1/π) Re ∫ conj μ̂(qv) f(qh)/q ψ̂(q) e^{iqx} dq with the table's
    # own μ̂ and the layer's own 1/K_yy − 1 (substrate.Layer): no part of the kernels' split enters it. At
    # 0.3 (~ 1e-4 m/s) W_r is ~ −700 (the film's long waves at frequencies above the table's lowest)
    from softridge_cli.nonlinear.graded.table_layer import LayerTable

    h, sigma = 5.43, 2.0
    layer = LayerTable(pdms, h)
    a = v / h
    rest, err = layer.rest(v, 40.0 / h + 2.0)
    assert rest is not None and err < 1e-10

    def share(xi):
        return layer.power.elastic(xi) + layer.s * a**layer.b * layer.low.viscous(xi) + rest(xi)

    psi, hat = _test_wave(sigma)
    t, w = np.polynomial.legendre.leggauss(8)
    grid = np.linspace(-40.0, 40.0, 80001)
    # the share's error bound (its splines', kernel units) times ∫|ψ|
    bound = (layer.power.error + layer.s * a**layer.b * layer.low.error + err) * float(np.sum(np.abs(psi(grid)))) * 1e-3
    assert bound < 5e-8
    film = Layer(h)
    knots = np.exp(np.array(pdms.gel._knots)) / v
    breaks = np.unique(np.concatenate([[1e-9], knots[knots < 7.0], [7.0]]))
    for x in (0.0, 2.5, -4.0, 12.0):
        edges = np.linspace(x - 40.0, x + 40.0, 321)
        s = (0.5 * (edges[1:] + edges[:-1]))[:, None] + (0.5 * np.diff(edges))[:, None] * t[None, :]
        real = float(np.sum(share((x - s) / h) * psi(s) * (0.5 * np.diff(edges))[:, None] * w[None, :]))

        def part(q):
            f = 1.0 / float(film.compliance_factor(np.array([q]))[0]) - 1.0
            return (np.conj(pdms.gel.modulus_at(q * v)) * f / q * hat(q) * complex(math.cos(q * x), math.sin(q * x))).real

        fourier = sum(integrate.quad(part, q0, q1, limit=200, epsabs=1e-13, epsrel=1e-12)[0]
                      for q0, q1 in zip(breaks[:-1], breaks[1:])) / math.pi
        assert abs(real - fourier) <= bound, (x, real, fourier, bound)


def test_a_table_on_a_stiff_layer_meets_the_linear_layer_theory(pdms, monkeypatch):
    # the PDMS table on a 1 mm film (5.43 γ/G) at Υ = 1000γ with the tangential traction's coupling removed
    # (the linear theory has none, decision 18): Δθ tends to the table's linear layer theory (Fourier
    # quadrature of μ̂ and the film's compliance, no real-space kernel) like Υ⁻² (~1e-7 relative here); at
    # 0.01 v* (W_r in the kernel: ω_lo h/v = 0.32) within the estimate. A finer mesh
    # (benchmarks/layer_table_checks.py) agrees at 0.001 … 0.3 v* to 1.2e-7 … 4e-6
    built = GradedLine._layer_kernels

    def uncoupled(self):
        built(self)
        self.B[:] = 0.0

    monkeypatch.setattr(GradedLine, "_layer_kernels", uncoupled)
    h, U, v = 5.43, 1000.0, 0.01
    gel = pdms.gel
    linear = LinearTheory(LinearProblem(gel.n, U, 0.5 * math.pi, Layer(h), rtol=1e-10, gel=gel)).delta_theta(v)
    solver = GradedSolver(gel.n, U, U, GradedMesh(v_max=v, thickness=h), gel=gel)
    assert solver.prepare() is None
    point = graded_point(solver, v)
    assert point.success
    for got, sign in ((point.front, 1.0), (point.rear, -1.0)):
        assert got.delta_theta_error < 1e-4 * abs(got.delta_theta)
        assert abs(got.delta_theta - sign * linear.value) <= got.delta_theta_error + linear.error


def test_a_wide_panel_about_its_own_node_keeps_its_fine_pieces(pdms):
    # Υ = 1000γ at 0.001 v*: the mesh reaches 1e13 γ/G, and a far node's own panel spans ~1e16 in ξ = x/v, where
    # t cannot place the pieces at ξ ≈ 0 (0.5/ω_hi wide): placed in ξ, its row is finite and meets the fine
    # quadrature (rounding had put a ripple's Gauss point at ξ = 0: a NaN row)
    K, v = pdms, 1e-3
    line = GradedLine(K.n, 1000.0, 1000.0, GradedMesh(v_max=v, per_decade=2), 2)
    p = line.mesh.nodes
    W = line.weights.reshape(line.panels, p)
    for i in (0, line.size - 1):
        with np.errstate(divide="raise", invalid="raise"):
            got = K._rows(line, line.x[i:i + 1], v)[0]
        ref = _reference_row(K, line, i, v)
        ok = np.isfinite(ref[:, 0])
        assert np.all(np.isfinite(got)) and ok.sum() > 0.5 * line.panels
        assert float(np.max(np.abs(got[ok] - ref[ok]) / W[ok])) <= K.error + NEGLIGIBLE
