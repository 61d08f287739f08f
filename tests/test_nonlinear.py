"""The nonlinear solver (stage 1, constant tensions): Jacobian, Neumann balance, symmetry, the
linear limit, the convergence order of spectral truncation, and honest error estimates."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from softridge_cli.fftplans import RealFFT, plan
from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.nonlinear import (IsolatedLineSolver, Ladder, NonlinearProblem, NonlinearSolver,
                                     auto_ladder, extrapolate_in_r, far_field_exponents, resolution_correction, resolution_orders,
                                     resolution_third, solve_points)
from softridge_cli.nonlinear.estimates import STRAIN_UNRESOLVED, strain_resolution_correction
from softridge_cli.results import Status
from softridge_cli.surfaces import SurfaceEnergy


def solver(U_sv=10.0, U_sl=10.0, n=0.5, R=100.0, L=400.0, N=4096, fft="pyfftw"):
    return NonlinearSolver(NonlinearProblem(n, SurfaceEnergy(U_sv), SurfaceEnergy(U_sl), R, L, N, fft))


# -- FFT plans -----------------------------------------------------------------

@pytest.mark.parametrize("n", [8, 1000, 4096, 6000])
def test_fft_backends_agree(n):
    rng = np.random.default_rng(1)
    x = rng.standard_normal(n)
    a, b = RealFFT(n, "pyfftw"), RealFFT(n, "numpy")
    np.testing.assert_allclose(a.forward(x), b.forward(x), atol=1e-12 * n)
    c = b.forward(x).copy()
    np.testing.assert_allclose(a.backward(c), x, atol=1e-13)
    np.testing.assert_allclose(b.backward(c), x, atol=1e-13)


def test_fft_plans_are_cached_and_checked():
    assert plan(512, "numpy") is plan(512, "numpy")
    with pytest.raises(ValueError, match="backend"):
        RealFFT(16, "fftpack")
    with pytest.raises(ValueError, match="even"):
        RealFFT(15, "numpy")


# -- the discrete problem ----------------------------------------------------------

def test_lines_sit_midway_between_nodes_on_every_level():
    for N in (1024, 2048, 4096):
        s = solver(N=N)
        d = np.abs(np.abs(s.x) - s.R)
        assert d.min() == pytest.approx(0.5 * s.dx, rel=1e-9)


@pytest.mark.parametrize("v", [0.0, 3.0])
def test_jacobian_matches_finite_differences(v):
    s = solver(U_sv=4.0, U_sl=3.0, N=512, fft="numpy")
    s.set_velocity(v)
    rng = np.random.default_rng(2)
    u = s.initial_state()
    u[:512] = 0.05 * np.sin(2 * np.pi * s.x / s.L) + 0.01 * rng.standard_normal(512)
    h = 1e-6
    jumps_only = np.zeros(u.size)   # the preconditioner's columns: no continuous part, no FFT
    jumps_only[512:] = rng.standard_normal(4)
    for du in (rng.standard_normal(u.size), jumps_only):
        fd = (s.residual(u + h * du) - s.residual(u - h * du)) / (2 * h)
        an = s.jvp(u, du)
        assert np.abs(fd - an).max() <= 1e-6 * np.abs(an).max()


def _law_of_cosines_jump(a, b):
    """The jump φ⁺ − φ⁻ of a Neumann triangle with solid tensions a, b and γ = 1 (ridge up: negative)."""
    return -math.acos((a * a + b * b - 1.0) / (2 * a * b))


def _neumann(a_plus, a_minus, phi_minus, phi_plus, t_lv):
    return np.array([a_plus * math.cos(phi_plus) - a_minus * math.cos(phi_minus) + t_lv[0],
                     a_plus * math.sin(phi_plus) - a_minus * math.sin(phi_minus) + t_lv[1]])


@pytest.mark.parametrize("U_sv, U_sl, v", [(10.0, 10.0, 0.0), (1.0, 1.0, 1.0), (1.3, 0.8, 10.0)])
def test_neumann_balance_and_solid_angle_at_both_tips(U_sv, U_sl, v):
    s = solver(U_sv, U_sl, R=40.0, L=160.0, N=4096)
    r0 = s.solve(0.0)
    r = s.solve(v, r0.state) if v else r0
    assert r.success, r.message
    fm, fp = r.phi_f
    rm, rp = r.phi_r
    front = _neumann(U_sv, U_sl, fm, fp, (-math.cos(r.theta_f), math.sin(r.theta_f)))
    rear = _neumann(U_sl, U_sv, rm, rp, (math.cos(r.theta_r), math.sin(r.theta_r)))
    assert np.abs(front).max() <= 1e-10 and np.abs(rear).max() <= 1e-10
    jump = _law_of_cosines_jump(U_sv, U_sl)
    assert r.theta_s_f == pytest.approx(math.pi + jump, abs=1e-10)
    assert r.theta_s_r == pytest.approx(math.pi + jump, abs=1e-10)
    # Young's law on the rigid triangle's horizontal component needs θ near the Young angle statically
    if v == 0.0 and U_sv == U_sl:
        assert r.theta_f == pytest.approx(r.theta_r, abs=1e-12)  # a static drop is symmetric


def test_rigid_triangle_gives_delta_theta_equal_rotation_and_causal_sign():
    s = solver(N=4096)
    r0 = s.solve(0.0)
    for v in (0.1, 10.0):
        r = s.solve(v, r0.state)
        dth_f, dth_r = r.theta_f - r0.theta_f, r.theta_r - r0.theta_r
        assert dth_f > 0 and dth_r < 0  # advancing front, receding rear
        assert dth_f == pytest.approx(r.rotation_f - r0.rotation_f, abs=1e-10)
        assert dth_r == pytest.approx(r.rotation_r - r0.rotation_r, abs=1e-10)


def test_fft_backends_give_the_same_solution():
    a = solver(N=2048, fft="pyfftw").solve(1.0)
    b = solver(N=2048, fft="numpy").solve(1.0)
    assert a.success and b.success
    assert a.theta_f == pytest.approx(b.theta_f, abs=1e-12)
    assert a.phi_r[0] == pytest.approx(b.phi_r[0], abs=1e-12)


def test_plain_truncation_converges_with_order_one_minus_n_and_the_tail_correction_removes_it():
    """Raw Δθ(N) − Δθ(2N) shrinks by 2^{n−1} per doubling (docs/model.md, "Linear theory");
    tail-corrected, the differences are over 30 times smaller."""
    n, v = 0.5, 1.0
    raw, corrected = [], []
    for N in (8192, 16384, 32768):
        s = solver(n=n, R=100.0, L=400.0, N=N)
        r0 = s.solve(0.0)
        r = s.solve(v, r0.state)
        d = r.theta_f - r0.theta_f
        raw.append(d)
        tail = LinearTheory(LinearProblem(n, 10.0 * math.cos(r.phi_f[0]) ** 2, math.pi / 2,
                                          force=abs(r.phi_f[1] - r.phi_f[0]) * 10.0 * math.cos(r.phi_f[0]) ** 2)
                            ).rotation_tail(v, s.q[-1]).value
        corrected.append(d + tail)
    d_raw = np.diff(raw)
    order = math.log2(d_raw[0] / d_raw[1])
    assert order == pytest.approx(1 - n, abs=0.05)
    assert np.abs(np.diff(corrected)).max() < np.abs(d_raw).min() / 30


# -- isolated lines ------------------------------------------------------------------

def test_far_field_powers_are_the_even_wake_and_the_dipole():
    assert far_field_exponents(0.5) == (1.5, 2.0, 2.5)
    assert far_field_exponents(0.05) == (1.05, 2.0, 3.0)     # 1.1, 1.15 folded into 1.05
    assert far_field_exponents(0.9) == (1.9, 2.8, 3.7)


def test_far_field_extrapolation_recovers_a_synthetic_limit():
    n = 0.5
    R = 100.0 * 2.0 ** np.arange(4)
    Q = 0.3 + 0.7 * R ** -(1 + n) - 2.0 * R ** -2.0 + 5.0 * R ** -(1 + 3 * n)
    est = extrapolate_in_r(R, Q, n)
    assert est.value == pytest.approx(0.3, abs=1e-13)
    # one power beyond the fit: the error estimate bounds what it leaves
    Q4 = Q + 40.0 * R ** -3.0
    est4 = extrapolate_in_r(R, Q4, n)
    assert 0.0 < abs(est4.value - 0.3) <= est4.error


@pytest.mark.parametrize("coefficients", [(0.7, -0.5, 0.2, -2.0), (1.0, 0.5, 0.25, 1.0)])
def test_far_field_cluster_at_small_n_is_fitted_with_its_logarithm(coefficients):
    """n = 0.05: the wake's R^−1.05, R^−1.1, R^−1.15 beside the dipoles' R^−2 on drops 100 … 800. Folded
    into R^−1.05 alone (the fit before) the limit misses by 4–6 times its own estimate; as
    R^−1.05 (a + b ln R) the estimate bounds the miss."""
    from softridge_cli.nonlinear.estimates import far_field_terms

    n = 0.05
    assert far_field_terms(n) == ((1.05, False), (1.05, True), (2.0, False))
    assert far_field_terms(0.5) == ((1.5, False), (2.0, False), (2.5, False))   # no cluster there
    a, b, c, d = coefficients
    R = 100.0 * 2.0 ** np.arange(4)
    Q = 0.3 + a * R ** -(1 + n) + b * R ** -(1 + 2 * n) + c * R ** -(1 + 3 * n) + d * R ** -2.0
    est = extrapolate_in_r(R, Q, n)
    assert abs(est.value - 0.3) <= est.error
    folded = np.linalg.solve(np.column_stack([np.ones(4)] + [(R / R[0]) ** -p for p in (1.05, 2.0, 3.0)]), Q)[0]
    folded_lower = np.linalg.solve(np.column_stack([np.ones(3)] + [(R[1:] / R[1]) ** -p for p in (1.05, 2.0)]), Q[1:])[0]
    assert abs(folded - 0.3) > 3.0 * abs(folded - folded_lower)


def _periodic_and_graded(n: float, U: float, v: float):
    """The point at v of constant tensions Υ = U on both sides, on the automatic periodic ladder (with
    its regime checks) and on the default graded mesh: a route that shares none of the periodic
    grid's tail model and far-field fit."""
    from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point

    p = solve_points(IsolatedLineSolver(n, SurfaceEnergy(U), SurfaceEnergy(U), auto_ladder(n, U, U, v)), [0.0, v])[1]
    g = GradedSolver(n, U, U, GradedMesh(v_max=v))
    assert g.prepare() is None
    return p, graded_point(g, v)


def test_periodic_far_field_at_small_n_against_the_graded_mesh():
    """n = 0.05, Υ = 10γ, v*: the periodic grid's R → ∞ fit with the wake's cluster as R^−1.05 (a + b ln R)
    lies within its estimate of the graded mesh (which has no far-field fit: its mesh reaches 1e10;
    measured 0.07 of the estimate); folded into R^−1.05 alone it was 5.4 estimates off."""
    p, ref = _periodic_and_graded(0.05, 10.0, 1.0)
    for a, b in ((p.front, ref.front), (p.rear, ref.rear)):
        assert abs(a.delta_theta - b.delta_theta) <= 0.5 * a.delta_theta_error
        assert b.delta_theta_error < a.delta_theta_error


def test_resolution_correction_with_the_known_powers():
    n = 0.5
    p = resolution_orders(n)
    assert p == (0.5, 1.0)
    h = np.array([1.0, 0.5, 0.25]) * 0.02
    q0 = 0.3 + 2e-2 * h**0.5 + 0.05 * h
    corr, err = resolution_correction(q0, p)
    assert q0[0] + corr == pytest.approx(0.3, abs=1e-14) and err > 0.0
    # a third power: the estimate (the change against the one-power fit) bounds it
    q1 = q0 + 0.2 * h**1.5
    corr, err = resolution_correction(q1, p)
    assert 0.0 < abs(q1[0] + corr - 0.3) <= err < abs(q1[-1] - 0.3)
    # the second power dominating the first: outside the expansion, the first power alone; its error
    # spans the two-power solution, here the limit
    q2 = 0.3 + 1e-4 * h**0.5 + 1.0 * h
    corr, err = resolution_correction(q2, p)
    one = (q2[2] - q2[1]) / (2**0.5 - 1)
    assert q2[0] + corr == pytest.approx(q2[2] + one, rel=1e-14)
    assert err == pytest.approx(max(abs(one), abs(q2[2] - q2[1]), abs(q2[2] + one - 0.3)), rel=1e-9)
    assert abs(q2[0] + corr - 0.3) <= err + 1e-15
    # not monotone: no extrapolation, the error the larger difference or the change to the two-power fit
    q3 = np.array([0.3, 0.3 + 1e-6, 0.3 - 1e-6])
    corr, err = resolution_correction(q3, p)
    exact, _ = resolution_correction(q3, p, exact=True)
    assert corr == pytest.approx(-1e-6, rel=1e-9)
    assert err == pytest.approx(max(2e-6, abs(exact - corr)), rel=1e-9) and abs(exact - corr) > 2e-6
    # two powers of opposite signs make a sequence that is not monotone: the fit with its checks falls
    # back, the exact two-power solution (on which tail models are compared) recovers the limit, and
    # the fallback's error reaches it (its last differences alone are 5.7e-6 and 3.2e-6 against the
    # 3.25e-5 it is off: the n = 0.7 case of docs/method.md, "Honesty of the periodic path")
    s = h / h[0]
    q4 = 0.3 + 1e-4 * s**0.5 - 0.7e-4 * s
    assert np.sign(np.diff(q4)).tolist() == [1.0, -1.0]
    corr, err = resolution_correction(q4, p, exact=True)
    assert q4[0] + corr == pytest.approx(0.3, abs=1e-15) and err > 0.0
    corr, err = resolution_correction(q4, p)
    assert corr == q4[-1] - q4[0]
    assert abs(q4[0] + corr - 0.3) <= err + 1e-15 and max(abs(np.diff(q4))) < 0.2 * abs(q4[0] + corr - 0.3)
    # powers closer than POWER_GAP (n > ¾): the two-power solution is ill-conditioned and not spanned
    p9 = resolution_orders(0.9)
    assert resolution_correction(q3, p9)[1] == pytest.approx(2e-6, rel=1e-9)
    assert resolution_orders(0.05) == (0.95, 1.9) and resolution_orders(0.9) == pytest.approx((0.1, 0.2))


def test_the_carry_of_the_resolution_correction_to_large_drops():
    """Q(R, Δ) = Q∞ + A R^{−(1+n)} + (a₀ + a₁/R) Δ^{p₁} + (b₀ + b₁/R) Δ^{p₂}: the correction C(R) =
    Q(R, 0) − Q(R, Δ) varies like 1/R. The cross differences X_j = Q(2R₀, Δ_j) − Q(R₀, Δ_j) fitted with
    the resolution powers give C(2R₀) − C(R₀), and the carry to R → ∞ is then exact; its error spans
    the step in the drops' power 1 + n instead, and the cross fit's own error (twice: the step repeats it)."""
    from softridge_cli.nonlinear.estimates import correction_at_large_r

    n = 0.5
    p = resolution_orders(n)
    h = 0.05 * 2.0 ** -np.arange(3.0)
    R0 = 100.0

    def q(R, d):
        return 0.01 + 3.0 * R ** -(1.0 + n) + (2e-3 + 0.4 / R) * d ** p[0] + (-1e-3 + 0.2 / R) * d ** p[1]

    def c(R):   # the resolution correction at the coarsest spacing
        return q(R, 0.0) - q(R, h[0])

    cross = q(2 * R0, h) - q(R0, h)
    fit = resolution_correction(cross, p)
    assert fit[0] == pytest.approx(c(2 * R0) - c(R0), rel=1e-9)
    carry, err = correction_at_large_r(fit, n)
    c_inf = -(2e-3 * h[0] ** p[0] - 1e-3 * h[0] ** p[1])
    assert carry == pytest.approx(c_inf - c(R0), rel=1e-9)
    change = c(2 * R0) - c(R0)
    assert err == pytest.approx(2.0 * fit[1] + abs(change - change / (2**1.5 - 1)), rel=1e-9)
    assert correction_at_large_r((1e-6, 0.0), 0.7) == pytest.approx((2e-6, 1e-6 * (1 - 1 / (2**1.7 - 1))))


def test_four_spacings_fit_the_third_term():
    """n = ½: the cusp's square Δ^{2(1−n)} and the smooth Δ coincide, and the pair acts as Δ ln Δ.
    Four spacings solve Q* + aΔ^½ + bΔ + cΔ ln Δ exactly; a fourth term is bounded by the estimate
    (the change against the two-power fit of the finest three); a three-term fit that moves further
    than the two-power fit's own error is not taken."""
    assert resolution_third(0.5) == (1.0, True)
    assert resolution_third(0.3) == (1.4, False) and resolution_third(0.05) == (1.9, True)
    assert resolution_third(0.7) == pytest.approx((0.9, False))
    assert resolution_third(0.8) is None and resolution_third(0.95) is None   # powers ≤ 0.2 apart
    p, third = resolution_orders(0.5), resolution_third(0.5)
    h = 0.055 * 2.0 ** -np.arange(4.0)
    s = h / h[0]
    q = 0.06 - 8e-4 * s**0.5 + 8e-5 * s + 1e-5 * s * np.log(s)   # the sizes measured at 100 v*
    corr, err = resolution_correction(q, p, third=third)
    assert q[0] + corr == pytest.approx(0.06, abs=1e-15) and err > 0.0
    q4 = q + 1e-5 * s**1.5
    corr, err = resolution_correction(q4, p, third=third)
    two, two_err = resolution_correction(q4[1:], p)
    assert 0.0 < abs(q4[0] + corr - 0.06) <= err and abs(q4[0] + corr - 0.06) < abs(q4[1] + two - 0.06)
    # three terms that disagree with the two-power fit beyond its error: the two-power fit stands
    q5 = np.array([0.0, 1.0, 0.0, 1.0]) * 1e-6
    corr, err = resolution_correction(q5, p, third=third)
    two, two_err = resolution_correction(q5[1:], p)
    assert (corr, err) == (q5[1] + two - q5[0], two_err)
    assert resolution_correction(q5, p, exact=True, third=third)[0] != corr


def _isolated(U, v, ladder=None):
    lad = ladder or auto_ladder(0.5, U, U, v)
    s = IsolatedLineSolver(0.5, SurfaceEnergy(U), SurfaceEnergy(U), lad)
    assert s.prepare() is None
    got = s.solve(v)
    return got.lines["front"]["delta_theta"], got.lines["rear"]["delta_theta"]


def test_linear_limit_as_the_solid_tension_grows():
    """Υ_SV = Υ_SL = U: the isolated-line Δθ tends to the linear theory, the gap closing like U^{−2}
    (the first nonlinear correction is even in the slope), down to the solver's own error. Solved on
    the ladder a point refines to (four spacings at R₀, two at 2R₀): on the default one the estimate at
    U = 100, 2.8e-5 of Δθ, exceeds the gap it is to resolve (1.9e-5)."""
    v = 1.0
    devs, errs = [], []
    for U in (10.0, 100.0, 1000.0):
        lin = LinearTheory(LinearProblem(0.5, U, math.pi / 2)).delta_theta(v).value
        front, rear = _isolated(U, v, replace(auto_ladder(0.5, U, U, v), refine=3))
        devs.append(abs((front.value - rear.value) / 2 / lin - 1))
        errs.append(max(front.error, rear.error) / lin)
    assert devs[0] > 10 * devs[1] > 10 * devs[2] * 0.5
    order = math.log10(devs[0] / devs[1])
    assert 1.5 < order < 2.5
    assert abs(devs[1] - devs[0] / 100) <= 3 * errs[1]   # the U^{−2} law, within the estimate
    # at U = 1000 the physical gap (~ devs[1] / 100) is below the numerical error, which is estimated
    assert devs[2] <= devs[1] / 100 + 3 * errs[2]


def test_dissipation_angle_agrees_with_delta_theta_in_the_linear_limit():
    """Δθ_P = P/(γ v sin θ) from the dissipated power against Δθ from the angles: the linear theory
    makes them equal; with Υ_SV = Υ_SL = U their gap closes faster than 1/U (measured 1.4e-4, 8e-6,
    2e-7 at U = 10, 100, 1000) and at U = 1000 lies within the two estimates."""
    v, gaps = 1.0, []
    for U in (10.0, 100.0, 1000.0):
        p = solve_points(IsolatedLineSolver(0.5, SurfaceEnergy(U), SurfaceEnergy(U), auto_ladder(0.5, U, U, v)),
                         [0.0, v])[1]
        for line in (p.front, p.rear):
            assert line.delta_theta_p == pytest.approx(line.delta_theta, rel=1e-3)
        gaps.append(abs(p.front.delta_theta_p / p.front.delta_theta - 1.0))
    assert gaps[0] > 10.0 * gaps[1] > 100.0 * gaps[2]
    f = p.front
    assert abs(f.delta_theta_p - f.delta_theta) <= f.delta_theta_error + f.delta_theta_p_error


def test_strain_resolution_correction_fits_the_logarithmic_tail():
    """The passive strain's share of Δθ_P converges like Δ^(1−n) (a + b ln Δ): three spacings recover such a
    sequence exactly, whatever the scale of Δ, and the error (the change against Δ^(1−n) alone) bounds a
    term beyond the fit; two spacings take Δ^(1−n) alone, with its step as the error."""
    for n in (0.3, 0.5, 0.7):
        h = 0.05 * 2.0 ** -np.arange(3.0)
        q = 3e-5 - 2e-5 * h ** (1 - n) * (1.0 - 0.2 * np.log(h))
        corr, err = strain_resolution_correction(q, n)
        assert q[0] + corr == pytest.approx(3e-5, rel=1e-10) and err > 0.0
        for c in (-5e-6, 2e-5):
            q2 = q + c * h ** (2 * (1 - n))
            corr, err = strain_resolution_correction(q2, n)
            assert 0.0 < abs(q2[0] + corr - 3e-5) <= err
    corr, err = strain_resolution_correction([1.0, 1.5], 0.5)
    assert corr == pytest.approx(0.5 + 0.5 / (2**0.5 - 1.0)) and err == pytest.approx(0.5 / (2**0.5 - 1.0))


@pytest.mark.parametrize("n", [0.5, 0.7])
def test_periodic_delta_theta_p_of_constant_tensions_against_the_graded_mesh(n):
    """The periodic grid does not resolve the passive strain at the tip: its share of Δθ_P is extrapolated
    on its own with the ln Δ term, and STRAIN_UNRESOLVED of it is added to the estimate. Against the
    graded mesh (Υ = 10γ, v*; its passive strain checked by spectral sums in test_graded.py) the periodic
    value lies within a small part of that estimate (measured 0.06 and 0.10 of it); before the split it was
    1.3e-6 (1.8 estimates) low at n = ½ and 5.9e-5 (14) at n = 0.7."""
    p, ref = _periodic_and_graded(n, 10.0, 1.0)
    for a, b in ((p.front, ref.front), (p.rear, ref.rear)):
        assert abs(a.delta_theta_p - b.delta_theta_p) <= 0.3 * a.delta_theta_p_error
        assert b.delta_theta_p_error < 0.1 * a.delta_theta_p_error
    assert p.front.delta_theta_p_error > STRAIN_UNRESOLVED * 1e-5 * (1.0 if n == 0.5 else 5.0)   # the strain's share


def test_crossover_excess_says_where_the_automatic_spacing_resolves_the_dynamic_crossover():
    """auto_ladder halves the static spacing until it is 0.2/q_c, q_c = (2vⁿ/Υ)^{1/(1−n)} (crossover_excess
    ≤ 0), unless the largest drop would pass its point cap; then the crossover stays unresolved (> 0)."""
    from softridge_cli.nonlinear.isolated import crossover_excess

    n, U = 0.5, 10.0
    for v in (0.01, 1.0, 100.0, 1000.0):
        qc = (2.0 * v**n / U) ** (1.0 / (1.0 - n))
        lad = auto_ladder(n, U, U, v, max_points=2**30)   # no cap
        assert crossover_excess(n, U, v, lad.spacing) <= 0.0
        assert crossover_excess(n, U, v, 0.2 / qc) == pytest.approx(0.0, abs=1e-12)
    assert crossover_excess(n, U, 1000.0, auto_ladder(n, U, U, 1000.0).spacing) > 2.0   # the cap: 0.025 for 0.005
    assert crossover_excess(n, U, 0.0, 1.0) == -math.inf


def _periodic_sweep(tmp_path, n: float, speeds) -> list:
    """The moving points of a sweep (after v = 0) of the Υ = 10γ scene of tests.scenes at exponent n on the
    periodic grid, as the CLI runs it: regime checks and the tolerance loop's refinements included."""
    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene

    from scenes import scene_toml

    path = tmp_path / "periodic.toml"
    path.write_text(scene_toml("periodic", velocity=(f"units = \"v*\"\nvalues = {[0.0] + list(speeds)}",),
                               extra='[solver]\nmethod = "nonlinear"\ndiscretisation = "periodic"\n')
                    .replace("n = 0.5", f"n = {n}"))
    return run_scene(load_scenes(path)[0]).points[1:]


@pytest.mark.parametrize("n, v", [(0.5, 1000.0), pytest.param(0.7, 100.0, marks=pytest.mark.stress)])   # (~12 s each)
def test_periodic_points_where_the_dynamic_crossover_is_unresolved(n, v, tmp_path):
    """Where the grid cap leaves the dynamic crossover unresolved (Υ = 10γ; 0.2/q_c = 0.005 against a
    spacing of 0.025 at n = ½, 1e3 v*; 9e-4 at n = 0.7, 100 v*), the tail correction carries the dynamic
    ridge. Against the graded mesh (a route with no tail model, its estimate thousands of times
    smaller) the plain estimates (resolution and R fits) were exceeded 1.85 and 1.81 times. Now:
    - the R₀ levels' differences, growing or changing sign, flag the point (not in the asymptotic
      regime) at any slope;
    - the sweep refines it: at n = ½ the refined point converges, its estimate with the tail's first
      neglected order (φ_max² of it) covering the graded value (measured 0.19 of it; 1.21 without);
      at n = 0.7 its differences still do not converge, and it stays not_converged."""
    from softridge_cli.nonlinear import isolated
    from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
    U = 10.0
    lad = auto_ladder(n, U, U, v)
    assert isolated.crossover_excess(n, U, v, lad.spacing) > 0.0
    first = solve_points(IsolatedLineSolver(n, SurfaceEnergy(U), SurfaceEnergy(U), lad), [0.0, v])[1]
    assert first.status == Status.NOT_CONVERGED and "not in the asymptotic regime" in first.message
    point = _periodic_sweep(tmp_path, n, [v])[0]
    if n == 0.7:
        assert point.status == Status.NOT_CONVERGED and "not in the asymptotic regime" in point.message
        return
    assert point.success and point.diagnostics["spacing"] < lad.spacing
    g = GradedSolver(n, U, U, GradedMesh(v_max=v))
    assert g.prepare() is None
    ref = graded_point(g, v)
    for a, b in ((point.front, ref.front), (point.rear, ref.rear)):
        assert abs(a.delta_theta - b.delta_theta) <= 0.5 * a.delta_theta_error
        assert b.delta_theta_error < 0.01 * a.delta_theta_error
    # the premise: the refined point's estimate without the bound misses the graded value
    refined = replace(lad, spacing=point.diagnostics["spacing"], refine=int(point.diagnostics["refined_spacings"]))
    saved = isolated.IsolatedLineSolver._bound_unresolved_ridge
    isolated.IsolatedLineSolver._bound_unresolved_ridge = lambda self, v, levels, lines: None
    try:
        s = IsolatedLineSolver(n, SurfaceEnergy(U), SurfaceEnergy(U), refined)
        assert s.prepare() is None
        s.restart()
        plain = isolated.solve_point(s, v, regime_check=False)
    finally:
        isolated.IsolatedLineSolver._bound_unresolved_ridge = saved
    assert plain.front.delta_theta == point.front.delta_theta
    assert abs(plain.front.delta_theta - ref.front.delta_theta) > plain.front.delta_theta_error


def test_periodic_points_whose_spacing_series_is_not_converging_at_small_slopes(tmp_path):
    """n = 0.7, Υ = 10γ (static jump 0.1 rad, the crossover resolved): at 0.1 and 10 v* the R₀ levels'
    Δθ over Δ, Δ/2, Δ/4 change by −1.6e-7, then −1.8e-7 (growing) at 0.1 v*, and the resolution fit
    with the powers 0.3, 0.6 left the stored values 2.1 and 4.9 estimates from the graded mesh. The
    differences check now applies at any slope: the auto-ladder points are flagged, the sweep refines
    them, and the refined values lie within their estimates of the graded mesh (measured 0.52, 0.02)."""
    from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point
    n, U, speeds = 0.7, 10.0, [0.1, 10.0]
    lad = auto_ladder(n, U, U, max(speeds))
    first = solve_points(IsolatedLineSolver(n, SurfaceEnergy(U), SurfaceEnergy(U), lad), [0.0, 0.1])[1]
    assert first.status == Status.NOT_CONVERGED and "not in the asymptotic regime" in first.message
    points = _periodic_sweep(tmp_path, n, speeds)
    g = GradedSolver(n, U, U, GradedMesh(v_max=max(speeds)))
    assert g.prepare() is None
    for v, point in zip(speeds, points):
        refined = point.diagnostics["refined_spacings"] > lad.refine or point.diagnostics["spacing"] < lad.spacing
        assert point.success and refined
        g.restart()
        ref = graded_point(g, v)
        for a, b in ((point.front, ref.front), (point.rear, ref.rear)):
            assert abs(a.delta_theta - b.delta_theta) <= 0.8 * a.delta_theta_error
            assert b.delta_theta_error < 0.2 * a.delta_theta_error


def test_error_estimate_is_honest_against_a_finer_solve():
    U, v = 10.0, 1.0
    base = auto_ladder(0.5, U, U, v)
    front, rear = _isolated(U, v, base)
    fine = Ladder(2 * base.half_width, 0.5 * base.spacing, levels=4)
    f2, r2 = _isolated(U, v, fine)
    for est, ref in ((front, f2), (rear, r2)):
        actual = abs(est.value - ref.value)
        assert actual <= 3 * est.error + 2 * ref.error
        assert est.error <= 100 * max(actual, 1e-7)
        assert est.error <= 1e-4 * abs(est.value) * 10  # within 1e-3 relative on the default ladder


def test_solve_points_refuses_without_a_neumann_triangle():
    s = IsolatedLineSolver(0.5, SurfaceEnergy(0.375), SurfaceEnergy(0.375), Ladder(10.0, 0.1, levels=2))
    points = solve_points(s, [0.0, 1.0, -1.0])
    assert all(p.status == Status.NO_SOLUTION for p in points)
    assert all("Neumann triangle" in p.message for p in points)
    assert all(math.isnan(p.front.delta_theta) for p in points)


def test_solve_points_orders_and_signs():
    s = IsolatedLineSolver(0.5, SurfaceEnergy(10.0), SurfaceEnergy(10.0), auto_ladder(0.5, 10.0, 10.0, 1.0))
    points = solve_points(s, [1.0, -1.0, 0.0, 0.1])
    assert [p.velocity for p in points] == [1.0, -1.0, 0.0, 0.1]
    assert all(p.success for p in points)
    a, b, z, c = points
    assert z.front.delta_theta == pytest.approx(0.0, abs=1e-14)
    assert a.front.delta_theta > c.front.delta_theta > 0
    # the front at −v is the mirror of the rear at +v
    assert b.front.delta_theta == pytest.approx(a.rear.delta_theta, rel=1e-6)
    assert b.rear.delta_theta == pytest.approx(a.front.delta_theta, rel=1e-6)


def test_constant_tension_solver_refuses_the_shuttleworth_effect_and_bad_domains():
    with pytest.raises(ValueError, match="ShuttleworthSolver"):
        NonlinearSolver(NonlinearProblem(0.5, SurfaceEnergy(5, 5, 10), SurfaceEnergy(5, 5, 10), 10.0, 40.0, 256))
    with pytest.raises(ValueError, match="2R < L"):
        NonlinearProblem(0.5, SurfaceEnergy(1.0), SurfaceEnergy(1.0), 10.0, 15.0, 256)


def test_profiles_of_the_largest_drop(tmp_path):
    """Windows around both lines and the thinned period: h' = tan φ, ε finite away from the tips,
    error fields present; the run file holds them and opens as a DataTree."""
    import xarray as xr

    from softridge_cli.runfile import read_run, write_run
    from softridge_cli.scene import scenes_from_text
    from softridge_cli.sweep import run_scene

    from scenes import scene_toml

    text = scene_toml("nl", sv="[2.0, 0.0, 0.0]", velocity=("values = [0.0, 1.0]", "profiles = [0.0, 1.0]"),
                      extra='[solver]\nmethod = "nonlinear"\ndiscretisation = "periodic"\n')
    (scene,) = scenes_from_text(text, "nl.toml")
    run = run_scene(scene)
    assert all(p.success for p in run.points)
    assert len(run.profiles) == 2
    static, moving = run.profiles
    # h' = tan φ away from the tip (centred differences on the uniform window grid)
    x, h, phi = moving.x, moving.h, moving.phi
    far = np.abs(x) > 0.5
    dh = np.gradient(h, x)
    assert np.abs(dh[far][2:-2] - np.tan(phi[far][2:-2])).max() < 2e-3
    assert abs(h[np.argmin(np.abs(x))]) < 0.05 and h.max() <= 1e-3  # the tip is the highest point
    # a static drop is mirror-symmetric about its centre: φ_front(x) = −φ_rear(−x)
    rear = static.extra["rear"]
    np.testing.assert_allclose(rear["x"], -static.x[::-1], atol=1e-12)
    np.testing.assert_allclose(static.phi, -rear["phi"][::-1], atol=1e-9)
    np.testing.assert_allclose(static.h, rear["h"][::-1], atol=1e-9)
    assert np.all(np.isfinite(moving.eps)) and np.all(moving.phi_error >= 0)
    path = write_run(tmp_path / "nl.h5", [run])
    _, (data,) = read_run(path)
    for key in ("phi_rear", "x_rear", "phi_period", "x_period", "eps_error"):
        assert key in data.profiles
    tree = xr.open_datatree(path, engine="h5netcdf")
    assert tree["nl/profiles"].dataset["phi_rear"].dims == ("profile_velocity", "x_rear")
    tree.close()


def test_a_tolerance_picks_the_cheapest_grid_that_meets_it_or_says_what_it_would_take():
    """solver.tolerance: the base grid's point misses it → solved again with a fourth spacing Δ/8 at R₀
    (the three-term resolution fit), which meets it and is kept with its resolution; far below reach →
    halvings of Δ after that, until not_converged, with the halvings the measured rate needs."""
    from dataclasses import replace

    from softridge_cli.nonlinear import MAX_REFINED_POINTS, auto_ladder, error_excess, finer
    from softridge_cli.scene import scenes_from_text
    from softridge_cli.sweep import run_scene

    from scenes import scene_toml

    def point(tolerance):
        text = scene_toml("tol", sv="[2.0, 0.0, 0.0]", velocity=("values = [1.0]",),
                          extra=f'[solver]\nmethod = "nonlinear"\ndiscretisation = "periodic"\ntolerance = {tolerance}\n')
        (scene,) = scenes_from_text(text, "tol.toml")
        return run_scene(scene).points[0]

    base = point(1.0)
    ladder = auto_ladder(0.5, 2.0, 2.0, 1.0)
    assert base.success and base.diagnostics["spacing"] == ladder.spacing
    relative = error_excess(base, 1.0)           # the base grid's estimate, relative
    assert base.diagnostics["refined_spacings"] == 2
    kept = point(0.8 * relative)                 # misses by 1.25×
    assert kept.success, kept.message
    assert kept.diagnostics["spacing"] == ladder.spacing and kept.diagnostics["refined_spacings"] == 3
    assert error_excess(kept, 0.8 * relative) <= 1.0
    for a, b in ((kept.front, base.front), (kept.rear, base.rear)):   # the two grids agree within the estimates
        assert abs(a.delta_theta - b.delta_theta) <= a.delta_theta_error + b.delta_theta_error
    far = point(1e-3 * relative)
    assert far.status == Status.NOT_CONVERGED and math.isnan(far.front.delta_theta)
    # the halvings follow from the excess and the rate of the last refinement, both in the message
    import re
    excess, spacing, rate, halvings = re.search(r"([0-9.e+-]+) times solver.tolerance .* at spacing ([0-9.e+-]+) "
                                                r"gamma/G: at ([0-9.e+-]+)x per halving of the spacing it would take "
                                                r"(\d+) more halvings, beyond the finest grid allowed \(" +
                                                str(MAX_REFINED_POINTS), far.message).groups()
    assert float(rate) > 2.0 ** ((1 - 0.5) / 2)
    need = math.log(float(excess)) / math.log(float(rate))   # (both printed to 3 digits)
    assert math.ceil(need * 0.99) <= int(halvings) <= math.ceil(need * 1.01)
    last = replace(ladder, spacing=float(spacing))
    assert finer(last, int(halvings)) is None and float(spacing) < 0.5 * ladder.spacing * 1.001
