"""The graded real-space mesh (nonlinear/graded/): against the linear theory's quadrature, the
periodic FFT path where both are accurate, its own convergence order, the exact Neumann balance, the
mirror symmetry of the two lines, and the sweep's choice of discretisation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.nonlinear import IsolatedLineSolver, auto_ladder, solve_point
from softridge_cli.nonlinear.graded import (NEWTON_ATOL, ORDER_TEST_SAFETY, GradedLine, GradedMesh, GradedSolver, _gmres,
                                           graded_point, order_bound)
from softridge_cli.surfaces import SurfaceEnergy


def solved(U_sv, U_sl=None, n=0.5, v_max=100.0, **mesh):
    s = GradedSolver(n, U_sv, U_sv if U_sl is None else U_sl, GradedMesh(v_max=v_max, **mesh))
    assert s.prepare() is None
    return s


@pytest.mark.parametrize("v", [0.01, 1.0, 100.0])
def test_linear_limit_deviation_falls_like_a_power_of_one_over_upsilon(v):
    # the nonlinear line tends to the linear theory (an independent quadrature) as Υ grows, the gap a power of 1/Υ
    gaps = []
    for U in (10.0, 100.0, 1000.0):
        p = graded_point(solved(U), v)
        ref = LinearTheory(LinearProblem(0.5, U, 0.5 * math.pi, rtol=1e-12)).delta_theta(v).value
        gaps.append(abs(p.front.delta_theta - ref) / ref)
        if U == 1000.0:
            assert abs(p.front.delta_theta - ref) < 3.0 * p.front.delta_theta_error + 1e-3 / U * ref
    # the first correction is quadratic in the slope ~ 1/Υ (cos²φ = 1 − φ² + …): the gap falls like Υ^−2
    # (at U = 1000 the gap nears the numerical error, which the assertion above bounds)
    assert 1.7 < math.log10(gaps[0] / gaps[1]) < 2.3
    assert gaps[2] < gaps[1]


def test_agrees_with_the_periodic_path_where_both_are_accurate():
    # Υ = 10γ, v*: small slopes, where the FFT ladder's tail model holds
    g = graded_point(solved(10.0, v_max=1.0), 1.0)
    s = IsolatedLineSolver(0.5, SurfaceEnergy(10.0), SurfaceEnergy(10.0), auto_ladder(0.5, 10.0, 10.0, 1.0), "numpy")
    assert s.prepare() is None
    s.restart()
    f = solve_point(s, 1.0)
    assert f.success
    gap = abs(g.front.delta_theta - f.front.delta_theta)
    assert gap < f.front.delta_theta_error + g.front.delta_theta_error
    assert gap / g.front.delta_theta < 1e-3


def test_converges_at_high_order_and_the_estimate_bounds_the_error():
    # Υ = γ (slopes of order one), 10 v*: per_decade 2, 4, 8; the finest is the reference
    vals = []
    for pd in (2, 4, 8):
        line = GradedLine(0.5, 1.0, 1.0, GradedMesh(per_decade=pd, v_max=10.0))
        st = line.solve(0.0)
        dy = line.solve(10.0, st.state)
        assert dy.success
        vals.append(dy.theta - st.theta)
    d = np.abs(np.diff(vals))
    assert d[1] / d[0] < 2.0**-4   # at least fourth order per doubling (measured: 2^-5.2)
    p = graded_point(solved(1.0, v_max=10.0), 10.0)           # levels 2, 4
    assert abs(p.front.delta_theta - vals[-1]) <= p.front.delta_theta_error


def test_neumann_balance_and_mirror_symmetry():
    s = solved(1.3, 0.9, v_max=10.0)   # Young's angle 66°, asymmetric ridge
    p = graded_point(s, 3.0)
    assert p.success
    for name, line, sgn in (("front", p.front, -1.0), ("rear", p.rear, 1.0)):
        a, b = (1.3, 0.9) if name == "front" else (0.9, 1.3)   # (right, left) tensions
        bal = (a * math.cos(line.phi_plus) - b * math.cos(line.phi_minus) + sgn * math.cos(line.theta),
               a * math.sin(line.phi_plus) - b * math.sin(line.phi_minus) + math.sin(line.theta))
        assert max(map(abs, bal)) < 1e-10
    assert p.front.delta_theta > 0 > p.rear.delta_theta          # causality: advancing gains angle
    q = graded_point(s, -3.0)                                      # v → −v swaps the lines
    assert q.rear.theta == pytest.approx(p.front.theta, abs=1e-12)
    assert q.front.theta == pytest.approx(p.rear.theta, abs=1e-12)


@pytest.mark.parametrize("v", [10.0, 100.0])
def test_estimate_at_order_one_slopes_bounds_a_differently_built_mesh(v):
    # Υ = γ: the stored value (2 and 4 panels per decade, cubic panels) against sextic panels on a mesh
    # of 6 per decade whose ends lie 4 decades further out: no level of the same ladder
    p = graded_point(solved(1.0, v_max=v), v)
    line = GradedLine(0.5, 1.0, 1.0, GradedMesh(per_decade=6, nodes=6, tip_digits=12.0, decades_far=14.0, v_max=v))
    st = line.solve(0.0)
    z = st.state
    for w in np.geomspace(0.1, v, 7):
        got = line.solve(w, z)
        assert got.success
        z = got.state
    ref = got.theta - st.theta
    assert abs(p.front.delta_theta - ref) <= p.front.delta_theta_error
    assert p.front.delta_theta_error < 5e-5 * ref
    # the order test on a third mesh (3 panels per decade): the same value, and a bound that still holds
    # against the other mesh. Here what the mesh ends could miss (4.8e-7 at 10 v*, 1.7e-6 at 100 v*) is most
    # of it; the test's own part is 2.7e-7 and 3.0e-8 against changes of 4.7e-6 and 6.5e-7
    s = solved(1.0, v_max=v)
    graded_point(s, v)
    t = graded_point(s, v, tested=True)
    assert t.diagnostics["per_decade_middle"] == 3.0 and t.front.delta_theta == p.front.delta_theta
    assert abs(t.front.delta_theta - ref) <= t.front.delta_theta_error < p.front.delta_theta_error


def test_near_n_of_one_the_tip_panel_reaches_deep_enough():
    # n = 0.9, Υ = 10γ, v*: the cusp |x|^(−0.9) holds a part x_min^0.1 below the first panel; with x_min
    # from tip_digits the result moves by less than the estimate when x_min shrinks by 10^40, and sits
    # at the linear theory's value plus the small-slope gap (0.1–0.2 %, as at n = 0.5)
    p = graded_point(solved(10.0, n=0.9, v_max=1.0), 1.0)
    deeper = graded_point(solved(10.0, n=0.9, v_max=1.0, tip_digits=12.0), 1.0)
    assert abs(p.front.delta_theta - deeper.front.delta_theta) < 0.1 * p.front.delta_theta_error
    ref = LinearTheory(LinearProblem(0.9, 10.0, 0.5 * math.pi, rtol=1e-12)).delta_theta(1.0).value
    assert 0.0 < p.front.delta_theta / ref - 1.0 < 3e-3


def test_mesh_ends_are_far_enough():
    # moving x_min and x_max by decades changes Δθ by far less than the estimate
    base = graded_point(solved(1.0, v_max=100.0), 100.0)
    moved = graded_point(solved(1.0, v_max=100.0, tip_digits=12.0, decades_far=12.0), 100.0)
    assert abs(base.front.delta_theta - moved.front.delta_theta) < 0.1 * base.front.delta_theta_error


def test_rigid_triangle_rotates_with_the_ridge():
    # constant tensions: Δθ = Δφ_rot exactly, θ_S fixed at its static value
    p = graded_point(solved(1.0, v_max=10.0), 10.0)
    assert p.front.delta_theta == pytest.approx(p.front.delta_rotation, abs=1e-12)
    assert p.front.theta_s == pytest.approx(2.0 * math.pi / 3.0, abs=1e-12)


def power_law(order: float, scale: float, per_decade=(2, 3, 4), exact: float = 0.7, next_term: float = 0.0):
    """A quantity's values on meshes of ``per_decade`` panels per decade whose error is a power law (with a
    second term of order + 2 where ``next_term``)."""
    return [exact + scale * k**-order + next_term * k ** -(order + 2.0) for k in per_decade]


@pytest.mark.parametrize("order", [4.0, 4.5, 5.0, 6.0, 7.9])
@pytest.mark.parametrize("scale", [3e-4, -2e-6])
def test_the_order_test_bounds_power_laws_between_the_panels_orders(order, scale):
    # an error ∝ per_decade^(−p) with 4 ≤ p ≤ 8 (cubic panels: at least 4, Gauss superconvergence at most 8):
    # the bound holds and is the p = 4 tail, far below the plain change from the coarsest mesh
    q = power_law(order, scale)
    est = order_bound(*q, (2, 3, 4), 4)
    error = abs(q[-1] - 0.7)
    r = 4.0 / 3.0
    assert error <= est == pytest.approx(ORDER_TEST_SAFETY * error * (r**order - 1.0) / (r**4 - 1.0), rel=1e-9)
    assert est < 0.1 * abs(q[0] - q[-1])


@pytest.mark.parametrize("q", [power_law(3.0, 1e-4), power_law(9.0, 1e-4), [0.7 + 1e-5, 0.7 - 2e-6, 0.7 + 1e-7],
                               power_law(4.0, 1e-4, next_term=-2e-4)])
def test_the_order_test_falls_back_to_the_plain_change_outside_the_asymptotic_regime(q):
    # too slow (p = 3), too fast (p = 9: the panels cannot converge so fast: a coincidence), changes of both
    # signs, and a fourth-order error masked by an opposite sixth-order one (the ratio reads p ≈ 11): the
    # plain change from the coarsest mesh, which bounds the error in each case here
    assert order_bound(*q, (2, 3, 4), 4) == abs(q[0] - q[-1]) >= abs(q[-1] - 0.7)


def test_the_order_test_claims_no_less_than_newton_leaves():
    q = power_law(5.0, 1e-12)
    assert order_bound(*q, (2, 3, 4), 4) == NEWTON_ATOL


@pytest.mark.parametrize("n, per_decade", [(0.3, 8), (0.75, 3)])
def test_kernel_matrices_against_high_precision_quadrature(n, per_decade):
    # entries of the elastic and each sign's viscous matrix (the geometric panels' from a reference
    # panel, the first panels' integrated directly, v < 0's the mirror image of v > 0's) against
    # 45-digit quadrature of ∫ (K(x_i − s) − K(x_i)) L_k(s) ds, on rows at the line, near it, at the
    # ridge's scale and far away, relative to the row's largest entry
    import mpmath as mp
    from scipy.special import gamma

    mp.mp.dps = 45
    line = GradedLine(n, 1.0, 1.2, GradedMesh(per_decade=per_decade))
    line.set_velocity(1.0)
    p, M = line.mesh.nodes, line.size
    cos = mp.cos(mp.pi * n)   # each sign's viscous kernel: weight 1 ahead of the line, cos nπ behind it
    kernels = {"elastic": (line._elastic, -1.0 / math.pi, lambda u: mp.log(abs(u))),
               "v > 0": (line._viscous(True), gamma(n) / math.pi, lambda u: abs(u) ** -n * (1 if u > 0 else cos)),
               "v < 0": (line._viscous(False), gamma(n) / math.pi, lambda u: abs(u) ** -n * (1 if u < 0 else cos))}
    rng = np.random.default_rng(7)
    centre_row = M // 2
    rows = [centre_row - 1, centre_row + 2, centre_row + 5 * p + 1, int(np.argmin(np.abs(line.x - 1.0))),
            int(np.argmin(np.abs(line.x + 30.0))), M - 3, 2]
    for name, (A, c, K) in kernels.items():
        for i in rows:
            x = mp.mpf(line.x[i])
            own = i // p
            for col in sorted(set([own * p + 1, (own + 1) * p + 2, (own - 3) * p, centre_row, centre_row - 3,
                                   *rng.integers(0, M, 3)]) & set(range(M))):
                b, k = divmod(col, p)
                cen, h = mp.mpf(line.centre[b]), mp.mpf(line.half[b])
                coef = [mp.mpf(a) for a in line._vinv[:, k]]
                f = lambda tau, u: (K(u) - K(x)) * sum(a * tau**m for m, a in enumerate(coef)) * h   # u = x − s
                t0 = (x - cen) / h
                if abs(t0) < 1:   # the kernel's singularity inside: τ = t0 ∓ w⁴ makes the integrand smooth
                    exact = c * (mp.quad(lambda w: 4 * w**3 * f(t0 - w**4, h * w**4), [0, (t0 + 1) ** 0.25])
                                 + mp.quad(lambda w: 4 * w**3 * f(t0 + w**4, -h * w**4), [0, (1 - t0) ** 0.25]))
                else:
                    exact = c * mp.quad(lambda tau: f(tau, x - cen - h * tau), [-1, 1])
                assert abs(A[i, col] - float(exact)) <= 1e-13 * np.abs(A[i]).max(), (name, i, col)


def assert_equilibrated_is_the_scaled_jacobian(jac, linearisation):
    # the factored matrix, formed a block of rows at a time: each row of the Jacobian scaled to a
    # largest entry of 1, in the precision asked, column-major (LAPACK factors it in place)
    rows = 1.0 / np.abs(jac).max(axis=1)
    assert jac.shape[0] > 2 * 64   # several blocks of rows, and a field's rows ending inside one
    for dtype in (np.float64, np.float32):
        matrix, scales = linearisation.equilibrated(dtype)
        assert matrix.dtype == dtype and matrix.flags.f_contiguous
        assert np.array_equal(scales, rows)
        assert np.array_equal(matrix, (jac * rows[:, None]).astype(dtype))


@pytest.mark.parametrize("v", [0.0, 2.0, -2.0])
def test_jacobian_against_central_differences(v):
    # the dense Jacobian (formed in place, columns scaled) against differences of the residual
    line = GradedLine(0.5, 0.9, 1.3, GradedMesh(v_max=10.0))
    z = line.solve(0.0).state
    line.set_velocity(v)
    z = z + 1e-3 * np.random.default_rng(1).standard_normal(z.size) * line._unscale   # off the solution
    scale = np.random.default_rng(2).uniform(0.5, 2.0, z.size)
    jac = line.jacobian(z, scale)
    product = line.linearise(z, scale)   # GMRES's products, without the dense matrix
    for d in np.random.default_rng(4).standard_normal((3, z.size)):
        h = 1e-6 / np.linalg.norm(d * scale / line._unscale)
        fd = (line.residual(z + h * d * scale) - line.residual(z - h * d * scale)) / (2.0 * h)
        assert np.linalg.norm(jac @ d - fd) < 1e-6 * np.linalg.norm(fd)
        assert np.linalg.norm(product @ d - jac @ d) < 1e-13 * np.linalg.norm(jac @ d)
    assert_equilibrated_is_the_scaled_jacobian(jac, product)


def test_integral_and_transfer_between_meshes_are_exact_for_panel_polynomials():
    # φ = C g by panel sums against C's dense product; a slope that is one cubic on each side is its
    # own panel polynomial on any mesh, so carried from the 2- to the 3- and 4-per-decade mesh it is
    # exact at their nodes (and the tail is carried as it is)
    mesh = GradedMesh(v_max=10.0)
    coarse, middle, fine = (GradedLine(0.5, 1.0, 1.2, mesh, pd) for pd in (2, 3, 4))
    g = np.random.default_rng(5).standard_normal((2, coarse.size)) / coarse.weights
    assert np.abs(coarse.integrate(g) - (coarse.C @ g.T).T).max() <= 1e-14 * np.abs(coarse.C @ g.T).max()

    def cubic(x):
        return np.where(x < 0.0, 1.0 - 0.5 * x + 0.25 * x**2 - 0.125 * x**3, -2.0 + x - 0.3 * x**3)

    z = np.concatenate([cubic(coarse.x), [1.1, 0.2]])
    for line in (middle, fine):
        carried = line.transfer(coarse, z)
        assert np.allclose(carried[: line.size], cubic(line.x), rtol=1e-12, atol=1e-12)
        assert list(carried[line.size:]) == [1.1, 0.2]


def test_gmres_reaches_its_preconditioned_tolerance_or_says_it_cannot():
    # an ill-conditioned system (condition ~1e10, as the mesh's panels make it) with a preconditioner
    # from a matrix 20 % off: the answer meets rtol in the preconditioned norm, against a direct solve
    rng = np.random.default_rng(3)
    n = 120
    A = np.logspace(0, 10, n)[:, None] * (np.eye(n) + 0.3 * rng.standard_normal((n, n)) / math.sqrt(n))
    P = A * (1.0 + 0.2 * rng.standard_normal((n, n)) / math.sqrt(n))
    b = rng.standard_normal(n)
    pre = lambda r: np.linalg.solve(P, r)   # noqa: E731
    x = _gmres(A, b, pre, 1e-8, 40)
    exact = np.linalg.solve(A, b)
    assert np.linalg.norm(pre(A @ x - b)) <= 1e-8 * np.linalg.norm(pre(b))
    assert np.linalg.norm(x - exact) < 1e-6 * np.linalg.norm(exact)
    assert _gmres(A, b, pre, 1e-8, 2) is None      # two iterations cannot reach 1e-8 with a preconditioner 20 % off
    assert np.array_equal(_gmres(A, 0.0 * b, pre, 1e-8, 4), 0.0 * b)


def test_kept_factors_give_newtons_values_with_fewer_factorisations(monkeypatch):
    # a chain of speeds with the Jacobian's factors kept as GMRES's preconditioner against exact Newton
    # (a factorisation every iterate): the same values to 1e-12 rad, with a fraction of the factorisations
    speeds = [0.5, 0.8, 1.3, 2.0, 3.2]

    def chain(counts=(np.float32, np.float64)):
        count = [0]
        factor = GradedLine._factor

        def counted(self, jac, dtype=np.float32):
            count[0] += dtype in counts
            return factor(self, jac, dtype)

        monkeypatch.setattr(GradedLine, "_factor", counted)
        s = solved(1.3, 0.9, v_max=10.0)
        points = [graded_point(s, v) for v in speeds]
        monkeypatch.setattr(GradedLine, "_factor", factor)
        return points, count[0]

    kept, n_kept = chain()
    monkeypatch.setattr(GradedLine, "_krylov_cap", lambda self: 0)   # GMRES never suffices: Newton's own steps,
    exact, n_exact = chain(counts=(np.float64,))   # factored in double precision and solved directly
    for a, b in zip(kept, exact):
        for la, lb in ((a.front, b.front), (a.rear, b.rear)):
            assert abs(la.delta_theta - lb.delta_theta) < 1e-12
            assert abs(la.theta_s - lb.theta_s) < 1e-12
    assert n_kept < n_exact / 3


@pytest.mark.parametrize("surfaces", [None, "working"])
def test_the_chord_steps_give_newtons_values_with_fewer_solves(surfaces, monkeypatch):
    """Newton keeping its Jacobian where the simplified correction contracts (the chord method) against
    Newton forming one every iterate (CHORD_CONTRACTION = 0): the static states and a chain of speeds the
    same to Newton's tolerance (their θ, Δθ and θ_S within 1e-12 rad), with fewer GMRES solves (measured
    on the working scene's chains: three a speed on the finer level instead of four)."""
    from softridge_cli.nonlinear.graded import line as graded_line

    speeds = [0.01, 0.1, 1.0, 10.0]

    def chain():
        solves = [0]
        gmres = graded_line._gmres

        def counted(*args):
            solves[0] += 1
            return gmres(*args)
        monkeypatch.setattr(graded_line, "_gmres", counted)
        s = solved(1.3, 0.9, v_max=10.0) if surfaces is None else strained(v_max=10.0)
        s.restart()
        points = [graded_point(s, v) for v in speeds]
        monkeypatch.setattr(graded_line, "_gmres", gmres)
        return s, points, solves[0]

    s_chord, chord, n_chord = chain()
    monkeypatch.setattr(graded_line, "CHORD_CONTRACTION", 0.0)
    s_newton, newton, n_newton = chain()
    for a, b in zip(s_chord.static, s_newton.static):
        assert abs(a.theta - b.theta) < 1e-12
    for a, b in zip(chord, newton):
        for la, lb in ((a.front, b.front), (a.rear, b.rear)):
            assert abs(la.delta_theta - lb.delta_theta) < 1e-12
            assert abs(la.theta_s - lb.theta_s) < 1e-12
    assert n_chord < 0.85 * n_newton


@pytest.mark.parametrize("surfaces", [None, "working"])
def test_the_static_solve_of_a_finer_level_takes_the_coarser_levels_factors(surfaces, monkeypatch):
    """At rest a finer level is preconditioned by a two-grid cycle on the coarser level's factors and
    factors nothing of its own; its prolongation is the levels' transfer of a state, and its static
    state is the one its own factors give, to Newton's tolerance (the moving speeds the same to rounding)."""
    from softridge_cli.nonlinear.graded import TwoGrid

    factored = []
    factor = GradedLine._factor
    monkeypatch.setattr(GradedLine, "_factor", lambda self, jac, dtype=np.float32: (
        factored.append(self), factor(self, jac, dtype))[1])

    def build(two_grid):
        factored.clear()
        if surfaces is None:
            s = GradedSolver(0.5, 1.3, 0.9, GradedMesh(v_max=10.0))
        else:
            sv, sl = WORKING
            s = GradedSolver(0.5, float(sv.stress(0.0)), float(sl.stress(0.0)), GradedMesh(v_max=10.0), WORKING)
        if not two_grid:
            s.lines[1].coarser = None
        assert s.prepare() is None
        return s, [s.lines.index(line) for line in factored]

    (a, levels_a), (b, levels_b) = build(True), build(False)
    coarse, fine = a.lines
    assert 0 in levels_a and 1 not in levels_a and 1 in levels_b
    z = a.static[0].state
    prolonged = TwoGrid(fine, coarse).prolong @ (z / coarse._unscale) * fine._unscale
    assert np.allclose(prolonged, fine.transfer(coarse, z), rtol=1e-12, atol=1e-12 * np.abs(z).max())
    assert np.max(np.abs(a.static[1].state - b.static[1].state) / fine._unscale) < 10.0 * NEWTON_ATOL
    for v in (1.0, -3.0):
        pa, pb = graded_point(a, v), graded_point(b, v)
        assert abs(pa.front.delta_theta - pb.front.delta_theta) < 1e-12 and abs(pa.rear.theta_s - pb.rear.theta_s) < 1e-12


def test_a_restarted_solver_forgets_what_it_solved_before():
    # kept factors steer only GMRES, but their bits would carry one chain's history into the next: a kept
    # solver restarted (as the sweep's solver cache does between tasks) gives a new solver's bits
    used = solved(1.0, v_max=10.0)
    for v in (0.3, 3.0, -2.0):
        graded_point(used, v)
    used.restart()
    new = solved(1.0, v_max=10.0)
    for v in (1.0, 2.0):
        a, b = graded_point(used, v), graded_point(new, v)
        assert (a.front.delta_theta, a.rear.delta_theta, a.front.theta_s) == \
            (b.front.delta_theta, b.rear.delta_theta, b.front.theta_s)


def test_no_triangle_is_no_solution():
    s = GradedSolver(0.5, 0.4, 0.4, GradedMesh())
    got = s.prepare()
    assert got is not None and "Neumann" in got.message


def test_periodic_path_at_order_one_slopes_is_not_converged():
    # Υ = γ, 10 v*: the tail-corrected sequence over Δ, Δ/2, Δ/4 has growing differences (the tail
    # model adds about twice the rotation the grid misses); such a point must not be converged
    s = IsolatedLineSolver(0.5, SurfaceEnergy(1.0), SurfaceEnergy(1.0), auto_ladder(0.5, 1.0, 1.0, 10.0), "numpy")
    assert s.prepare() is None
    s.restart()
    p = solve_point(s, 10.0)
    assert not p.success and "asymptotic regime" in p.message
    g = graded_point(solved(1.0, v_max=10.0), 10.0)
    assert g.success and g.front.delta_theta_error < 1e-4   # the graded mesh resolves it


def graded_sweep(tmp_path, solver: str, **toml):
    """The run of a scene file (tests.scenes.scene_toml with ``toml``, the [solver] lines ``solver``)
    that the nonlinear solver puts on the graded mesh, and its first moving point, solved there."""
    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene
    from tests.scenes import scene_toml

    f = tmp_path / "s.toml"
    f.write_text(scene_toml("graded", extra=f'[solver]\nmethod = "nonlinear"\n{solver}', **toml))
    scene = load_scenes(f)[0]
    assert scene.nonlinear_discretisation == "graded"
    run = run_scene(scene)
    p = run.points[1]
    assert p.success and p.diagnostics["discretisation"] == 1.0
    return run, p


def test_a_point_whose_estimate_is_the_tip_bound_moves_to_a_deeper_first_panel(tmp_path):
    # Υ = γ, 100 v* at 1e-6: on the default mesh the order-tested change is 3e-8, but what the first panels
    # could miss bounds at 1.7e-6 (x_min^(1/2) = 1e-8): the point is solved again with the first panel 4
    # digits deeper, not with more panels per decade. The value moves by 3e-10 from the default mesh's (the
    # bound is 5000× pessimistic there), which the sextic mesh of the test above confirms to 1.3e-8
    run, p = graded_sweep(tmp_path, "tolerance = 1e-6\n", sv="[1.0, 0.0, 0.0]", velocity=("values = [0.0, 100.0]",))
    assert p.diagnostics["tip_digits"] == 12.0 and p.diagnostics["per_decade"] == 4.0
    assert p.diagnostics["tip_share"] < 1e-9 and p.front.delta_theta_error <= 1e-6 * p.front.delta_theta
    assert abs(p.front.delta_theta - 0.513258451342) < 1e-9   # the default mesh's value (tested above)


def test_passive_strain_is_the_limit_of_a_vanishing_shuttleworth_effect():
    """Constant tensions' passive strain (a c_x unknown and no net ε′ on the first panels) against the
    Shuttleworth line, whose chemical-potential condition closes the strain instead: with γ² = 3e-3
    and 1e-3 (γ¹ = 0) its Δθ_P approaches the passive one (measured 5.0e-7 and 2.0e-7 apart), and
    their extrapolation to γ² = 0 lands on it, well within its estimate (measured 4e-8)."""
    U, v = 10.0, 1.0
    p = graded_point(solved(U, v_max=v), v).front
    near = []
    for g2 in (3e-3, 1e-3):
        s = GradedSolver(0.5, U, U, GradedMesh(v_max=v), (SurfaceEnergy(U, 0.0, g2), SurfaceEnergy(U, 0.0, g2)))
        assert s.prepare() is None
        near.append(graded_point(s, v).front.delta_theta_p)
    gaps = [abs(x - p.delta_theta_p) for x in near]
    assert gaps[0] > 2.0 * gaps[1]
    limit = near[1] + (near[1] - near[0]) / 2.0   # linear in γ²
    assert abs(limit - p.delta_theta_p) < 0.5 * p.delta_theta_p_error
    assert 0.0 < p.delta_theta_p - p.delta_theta < 1e-3 * p.delta_theta   # the strain's dissipation adds to the slope's


@pytest.mark.parametrize("n", [0.05, 0.5, 0.9])
def test_passive_strain_closure_is_nonsingular_where_it_is_solved(n):
    """The kernel alone is singular to rounding on every mesh (one singular value ~1e-16 of the largest,
    the next ≥ 5e-6 of it); bordered with c_x and the first panels' gauge it is not, up to n = 0.9
    (PASSIVE_N_MAX; at 0.95 the coarser level's bordered matrix is singular again, docs/method.md)."""
    from softridge_cli.nonlinear.graded.line import StrainSystem
    from softridge_cli.nonlinear.graded.solver import PASSIVE_N_MAX

    assert n <= PASSIVE_N_MAX
    for v in (0.0, 1.0):
        line = GradedLine(n, 10.0, 10.0, GradedMesh(v_max=1.0))
        line.set_velocity(v)
        bordered = np.linalg.svd(StrainSystem(line).astype(np.float64), compute_uv=False)
        alone = 2.0 * line.A * line._unscale[None, : line.size]
        alone = np.linalg.svd(alone / np.abs(alone).max(axis=1)[:, None], compute_uv=False)
        assert alone[-1] < 1e-12 * alone[0] and alone[-2] > 1e-6 * alone[0]
        assert bordered[-1] > 1e-6 * bordered[0]   # (the scan of docs/method.md: ≥ 5.5e-6)
    assert not GradedSolver(0.95, 10.0, 10.0, GradedMesh(v_max=1.0)).passive_strain


def test_passive_strain_dissipation_against_a_spectral_sum_on_a_fine_grid():
    """A route without the graded closure: the graded φ sampled on a periodic grid of spacing Δ (L = 2000),
    ε from the half-space multiplier −2i sgn(q) μ(−qv) in Fourier space (no jump modelled), P_ε by the
    spectral sum of docs/model.md ("Linear theory"); its Δ → 0 limit from Δ = 2.5e-3 … 3.1e-4 fitted with
    Δ^(1/2) (1, ln Δ, ln² Δ) (the increments fall by 0.78 a halving, not 2^(−1/2): ε ~ ln|x| at the tip).
    Measured: 3.21983e-5 against the graded 3.21980e-5; the slope's share the same way agrees to 1e-5.
    The periodic path's strain share, 3.11e-5, is 3.5 % below (docs/accuracy.md)."""
    U, v, n = 10.0, 1.0, 0.5
    s = solved(U, v_max=v)
    graded_point(s, v)
    line, sol = s.lines[-1], s.last[1]["front"][-1]
    line.set_velocity(v)
    g, h = sol.state[: line.size], sol.strain
    graded = float(2.0 * v**(1 + n) * (line.weights * line.integrate(h)) @ (line._viscous(True) @ h))
    coef = line._monomials(g)

    def spectral(L, d):
        N = int(round(L / d))
        x = (np.arange(N) - N / 2 + 0.5) * d
        i, t = line._locate(x)
        gx = np.sum(coef[i] * t[:, None] ** np.arange(line.mesh.nodes), axis=1)
        phi = line.phi_at(sol.state, x)
        q = 2.0 * np.pi * np.fft.rfftfreq(N, d)[1:]
        eps_hat = -d * np.fft.rfft(U * gx * np.sin(phi) * np.cos(phi))[1:] / (-2j * (1.0 + (-1j * q * v) ** n))
        weight = np.where(np.arange(q.size) == q.size - 1, 1.0, 2.0)   # ±q; Nyquist once
        return 2.0 * v * np.sum(weight * math.sin(0.5 * math.pi * n) * (q * v) ** n * np.abs(eps_hat) ** 2) / L

    D = np.array([2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4])
    P = np.array([spectral(2000.0, d) for d in D])
    root = np.sqrt(D)
    fit = np.linalg.solve(np.stack([np.ones(4), root, root * np.log(D), root * np.log(D) ** 2], axis=1), P)
    assert abs(fit[0] / graded - 1.0) < 1e-3
    assert abs(P[-1] / graded - 1.0) > 3e-2   # (the finest grid alone is 4 % short: the limit is what agrees)


def _strain_matrix(line):
    """The passive strain's bordered matrix at the line's speed formed in double precision as written
    (2A in the scaled unknowns, the column of c_x, the first panels' gauge), each row scaled to a
    largest entry of 1, and those row scales: what StrainSystem stands for."""
    M = line.size
    matrix = np.empty((M + 1, M + 1))
    np.multiply(line.A, 2.0 * line._unscale[None, :M], out=matrix[:M, :M])
    matrix[:M, M] = -1.0
    matrix[M] = 0.0
    matrix[M, line._first_nodes] = 1.0
    rows = 1.0 / np.maximum(matrix.max(axis=1), -matrix.min(axis=1))
    matrix *= rows[:, None]
    return matrix, rows


def _extended_solve(matrix, b, x):
    """x refined against residuals in extended precision (x86's 80-bit long double, else double) with
    double-precision factors: a reference that shares no step of refined_solve's."""
    from scipy.linalg import lu_factor, lu_solve

    lu = lu_factor(matrix, check_finite=False)
    wide, rhs = matrix.astype(np.longdouble), b.astype(np.longdouble)
    x = x.astype(np.longdouble)
    for _ in range(8):
        x = x + lu_solve(lu, (rhs - wide @ x).astype(float), check_finite=False)
    return x


@pytest.mark.parametrize("v", [0.0, 1e-2, 1.0, 100.0])
def test_refined_strain_solve_meets_an_extended_precision_reference(v):
    """The passive strain's bordered system (Υ = 10γ, n = ½) solved by refined_solve (single-precision
    factors, double residuals), formed as a matrix and as passive_strain's StrainSystem, against the
    same system refined in extended precision: normwise within
    1e-13 of its largest entry, its outermost nodes (ε ~ 1/x there) within 1e-8 of themselves, and the
    dissipation it gives within 1e-14 (measured: 3e-15 … 2.5e-14, 1e-12 … 5e-10 and ≤ 2e-16; a plain
    double-precision LU solve was 2e-13 … 1.3e-4 normwise and up to 1.0 on the outermost nodes)."""
    from types import SimpleNamespace

    from softridge_cli.nonlinear.graded.krylov import refined_solve
    from softridge_cli.nonlinear.graded.line import StrainSystem

    if np.finfo(np.longdouble).eps >= np.finfo(float).eps:
        pytest.skip("no extended precision on this platform")
    s = solved(10.0)
    s.restart()
    if v != 0.0:
        graded_point(s, v)
    sol = s.static[-1] if v == 0.0 else s.last[1]["front"][-1]
    line = s.lines[-1]
    line.set_velocity(v)
    M = line.size
    g = sol.state[:M]
    phi = line.integrate(g)
    matrix, rows = _strain_matrix(line)
    system = StrainSystem(line)   # what passive_strain solves: the same matrix, never formed in double
    assert np.array_equal(system.rows, rows) and np.array_equal(system.astype(np.float64), matrix)
    b = np.append(line.upsilon * g * np.sin(phi) * np.cos(phi), 0.0) * rows
    before = matrix.copy()
    dense = refined_solve(matrix, b)
    assert np.array_equal(matrix, before)   # (not changed)
    ref = _extended_solve(matrix, b, dense)
    for x in (dense, refined_solve(system, b)):
        scale = float(np.max(np.abs(ref)))
        assert float(np.max(np.abs(x - ref))) <= 1e-13 * scale
        far = np.r_[0:M // 20, M - M // 20:M]
        assert float(np.max(np.abs(x[far] - ref[far]) / np.abs(ref[far]))) <= 1e-8
        if v != 0.0:
            def power(y):
                return line.dissipation(SimpleNamespace(velocity=v, state=sol.state, strain=y[:M] * line._unscale[:M]))[0]
            assert abs(power(x) - power(np.array(ref, dtype=float))) <= 1e-14 * abs(power(x))


def test_refined_solve_falls_back_to_double_factors_where_single_ones_cannot_refine():
    """A matrix of condition number ~1e10 (graded singular values, rows equilibrated): single-precision
    factors cannot refine it (κ × 6e-8 ≫ 1), so refined_solve refines double ones instead and meets the
    exact solution to κ × rounding; on a well-conditioned one it keeps the single ones (same answer)."""
    from softridge_cli.nonlinear.graded import krylov

    rng = np.random.default_rng(3)
    n = 200
    q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    for cond, expect in ((1e10, [np.float32, np.float64]), (1e2, [np.float32])):
        matrix = (q1 * np.logspace(0.0, -math.log10(cond), n)) @ q2
        matrix /= np.abs(matrix).max(axis=1)[:, None]
        x_true = rng.standard_normal(n)
        b = matrix @ x_true
        used = []
        factor = krylov.lu_factor

        def spy(a, **kw):
            used.append(a.dtype.type)
            return factor(a, **kw)
        krylov.lu_factor = spy
        try:
            x = krylov.refined_solve(np.ascontiguousarray(matrix), b)
        finally:
            krylov.lu_factor = factor
        assert used == expect
        assert np.max(np.abs(x - x_true)) <= 100.0 * cond * 2.0**-53 * np.max(np.abs(x_true))


def _tangential_misfit(line, sol) -> float:
    """The largest misfit of a solve's passive strain in the tangential balance 2K ⋆ ε′ = Υ φ′ sin φ cos φ
    + c_x at the nodes off the first panels, with the kernel the line holds, relative to the terms it
    balances there."""
    g, h = sol.state[: line.size], sol.strain
    phi = line.integrate(g)
    balance = 2.0 * (line.A @ h) - line.upsilon * g * np.sin(phi) * np.cos(phi) - sol.far_tangential
    off = np.setdiff1d(np.arange(line.size), line._first_nodes)
    scale = line.upsilon[off] * np.abs(g[off]) + np.abs(2.0 * line.A[off]) @ np.abs(h)
    return float(np.max(np.abs(balance[off]) / scale))


def test_passive_strain_solves_the_tangential_balance_and_its_estimate_bounds_a_finer_mesh():
    """At order-one slopes (Υ = γ, n = 0.3, v*): the passive strain satisfies 2K ⋆ ε′ = Υ φ′ sin φ cos φ +
    c_x at every node off the first panels, with c_x → 0; Δθ_P's estimate bounds its change to a mesh
    4× finer with a first panel 4 digits deeper reaching 100× farther (measured: 4e-8 against 3e-6),
    and ε(x) is the same there."""
    from dataclasses import replace

    v = 1.0
    base = GradedMesh(v_max=v)
    runs = {}
    for name, mesh in (("base", base), ("fine", replace(base, per_decade=8, tip_digits=12.0, decades_far=12.0))):
        s = GradedSolver(0.3, 1.0, 1.0, mesh)
        assert s.prepare() is None
        runs[name] = (s, graded_point(s, v))
    s, p = runs["base"]
    line, sol = s.lines[-1], s.last[1]["front"][-1]
    line.set_velocity(v)
    assert _tangential_misfit(line, sol) < 1e-7   # rounding (measured ≤ 8e-9, at the far nodes)
    assert abs(sol.far_tangential) < 1e-9
    fine = runs["fine"][1]
    for a, b in ((p.front, fine.front), (p.rear, fine.rear)):
        assert abs(a.delta_theta_p - b.delta_theta_p) <= a.delta_theta_p_error
    x = np.array([-3.0, -0.1, -1e-4, 1e-4, 0.1, 3.0])
    ea, eb = runs["base"][0].profile(x), runs["fine"][0].profile(x)
    assert np.all(np.isfinite(ea.eps)) and np.all(np.abs(ea.eps - eb.eps) <= ea.extra["front_eps_error"] + 1e-9)


def test_the_static_passive_strain_is_solved_when_the_profile_at_rest_asks_for_it():
    """Nothing dissipates at rest, so the static solves' passive strain is left out of a solver's
    one-time work and solved when the profile at rest draws it: it then satisfies the tangential
    balance with the elastic kernel (2K ⋆ ε′ = Υ φ′ sin φ cos φ + c_x off the first panels, c_x → 0), and
    gives the same ε bit for bit whether the profile at rest comes first or after a moving solve (whose
    kernel the line then holds)."""
    x = np.array([-3.0, -0.1, -1e-4, 1e-4, 0.1, 3.0])
    first = solved(1.0, n=0.3, v_max=1.0)
    assert all(sol.strain is None for sol in first.static)   # not solved by prepare()
    graded_point(first, 0.0)
    at_rest = first.profile(x)
    later = solved(1.0, n=0.3, v_max=1.0)
    graded_point(later, 1.0)
    graded_point(later, 0.0)
    again = later.profile(x)
    assert np.all(np.isfinite(at_rest.eps)) and np.array_equal(at_rest.eps, again.eps)
    assert np.array_equal(at_rest.extra["rear"]["eps"], again.extra["rear"]["eps"])
    line, sol = first.lines[-1], first.static[-1]
    line.set_velocity(0.0)
    assert _tangential_misfit(line, sol) < 1e-7 and abs(sol.far_tangential) < 1e-9


def test_without_the_passive_strain_the_file_says_why_its_numbers_are_missing(tmp_path):
    """output.passive_strain = false: the same Δθ, bit for bit, and Δθ_P and the profiles' ε NaN, with the
    reason in the file; with it (the default), finite numbers and no such attribute."""
    import h5py

    from softridge_cli.runfile import write_run

    runs = {}
    for on in ("true", "false"):
        run, _ = graded_sweep(tmp_path, f"tolerance = 1e-3\n[output]\npassive_strain = {on}\n", sv="[1.0, 0.0, 0.0]",
                              velocity=("values = [0.0, 1.0]", "profiles = [1.0]"))
        write_run(tmp_path / f"{on}.h5", [run])
        runs[on] = run
    on, off = runs["true"].points[1].front, runs["false"].points[1].front
    assert on.delta_theta == off.delta_theta and on.delta_theta_error == off.delta_theta_error
    assert math.isfinite(on.delta_theta_p) and math.isnan(off.delta_theta_p)
    with h5py.File(tmp_path / "false.h5") as f, h5py.File(tmp_path / "true.h5") as t:
        (name,) = f.keys()
        assert "passive_strain = false" in f[name]["front/delta_theta_p"].attrs["undefined"]
        assert "passive_strain = false" in f[name]["profiles/eps"].attrs["undefined"]
        assert np.isnan(f[name]["profiles/eps"][()]).all()
        assert "undefined" not in t[name]["front/delta_theta_p"].attrs
        assert "undefined" not in t[name]["profiles/eps"].attrs and np.isfinite(t[name]["profiles/eps"][()]).all()


def test_sweep_picks_the_graded_mesh_for_large_slopes(tmp_path):
    _, p = graded_sweep(tmp_path, "tolerance = 1e-4\n", sv="[1.0, 0.0, 0.0]", velocity=("values = [0.0, 10.0]",))
    assert p.front.delta_theta_error <= 1e-4 * p.front.delta_theta
    # with its passive strain's dissipation: Δθ_P is a number with an estimate (off Δθ by percents here)
    assert 0.0 < p.front.delta_theta_p_error <= 1e-4 * p.front.delta_theta_p
    assert 0.0 < p.front.delta_theta_p - p.front.delta_theta < 0.3 * p.front.delta_theta
    assert math.isnan(p.front.eps_minus)   # no one-sided limits (docs/model.md, "Contact-line conditions")


def test_critical_speed_against_the_crossing_of_the_tip_angle():
    # Υ = 0.6γ: rotating with v, one side of the ridge reaches vertical at the line. The solver brackets
    # where solves stop succeeding; here the crossing |φ±| = 90° is found instead from the tip angle
    # itself on a grid of speeds below it (it is smooth there), by a quadratic fit and its root
    from softridge_cli.nonlinear.graded import critical_speed

    s = solved(0.6, v_max=1.0)
    p = graded_point(s, 1.0)
    assert p.status.name == "NO_SOLUTION" and "beyond the critical speed" in p.message
    vc, err = p.diagnostics["critical_speed_front"], p.diagnostics["critical_speed_front_error"]
    line = s.lines[-1]
    z = s.static[-1].state
    for v in np.geomspace(0.01, 0.13, 9):   # continuation to below the crossing
        got = line.solve(v, z)
        assert got.success
        z = got.state

    excess = []   # |φ±| − 90° on 0.130, 0.131, … 0.134 v*: a quadratic through them, and its root
    for v in np.arange(0.130, 0.13401, 0.001):
        got = line.solve(v, z)
        assert got.success
        excess.append(max(abs(got.phi_minus), abs(got.phi_plus)) - 0.5 * math.pi)
    roots = np.roots(np.polyfit(np.arange(0.130, 0.13401, 0.001), excess, 2))
    b = float(min(roots.real, key=lambda r: abs(r - 0.134)))
    assert abs(vc - b) <= err and err < 1e-3 * vc
    # the line just below v_c is a travelling wave, and the rear line stops at the mirror speed
    assert line.solve(0.999 * vc, z).success
    rear = critical_speed(s, "rear", 1.0)
    assert abs(rear.value - vc) <= rear.error + err


def test_auto_puts_constant_tensions_at_small_slopes_on_the_graded_mesh(tmp_path):
    # linear check (Υ = 10γ) at 1e-4 with "auto": the graded mesh, at 100 and 1e3 v* (where the periodic
    # grid's far field needs drops beyond its cap, and its estimate at 1e-2 is 1.8× short,
    # docs/method.md), both against the linear theory and its small-slope gap (0.2 %); so do layers with
    # constant tensions, while a layer with a Shuttleworth effect and a tabulated gel stay periodic
    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene
    from tests.scenes import scene_toml

    f = tmp_path / "s.toml"
    f.write_text(scene_toml("lc", velocity=("values = [0.0, 100.0, 1000.0]",),
                            extra='[solver]\nmethod = "nonlinear"\ntolerance = 1e-4\n'))
    scene = load_scenes(f)[0]
    assert scene.nonlinear_discretisation == "graded"
    run = run_scene(scene)
    assert [p.diagnostics["discretisation"] for p in run.points[1:]] == [1.0, 1.0]
    for p in run.points[1:]:
        assert p.success and p.front.delta_theta_error <= 1e-4 * p.front.delta_theta
        lin = LinearTheory(LinearProblem(0.5, 10.0, 0.5 * math.pi, rtol=1e-12)).delta_theta(p.velocity).value
        assert 0.0 < p.front.delta_theta / lin - 1.0 < 3e-3
    from dataclasses import replace
    assert replace(scene, thickness=5.0).nonlinear_discretisation == "graded"
    assert replace(scene, thickness=5.0, sv=SurfaceEnergy(10.0, 1.0, 0.0)).nonlinear_discretisation == "periodic"
    # a tabulated gel with constant tensions: the graded mesh, on a layer where its low-frequency exponent
    # b lies in (0, 1) (table_layer.py), else the periodic grid
    from types import SimpleNamespace
    assert replace(scene, gel=SimpleNamespace(n_low=0.5)).nonlinear_discretisation == "graded"
    assert replace(scene, gel=SimpleNamespace(n_low=0.5), thickness=5.0).nonlinear_discretisation == "graded"
    assert replace(scene, gel=SimpleNamespace(n_low=1.0), thickness=5.0).nonlinear_discretisation == "periodic"


# -- the Shuttleworth effect on the graded mesh (GradedStrainLine) ------------------------------------

WORKING = (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0))   # the seed's asymmetric working scene


def strained(surfaces=WORKING, v_max=100.0, **mesh):
    sv, sl = surfaces
    s = GradedSolver(0.5, float(sv.stress(0.0)), float(sl.stress(0.0)), GradedMesh(v_max=v_max, **mesh), (sv, sl))
    assert s.prepare() is None
    return s


@pytest.mark.parametrize("v", [0.0, 2.0, -2.0])
def test_strain_jacobian_against_central_differences(v):
    from softridge_cli.nonlinear.graded import GradedStrainLine

    sv, sl = WORKING
    line = GradedStrainLine(0.5, sl, sv, GradedMesh(v_max=10.0))
    z = line.solve(0.0).state
    line.set_velocity(v)
    z = z + 1e-3 * np.random.default_rng(1).standard_normal(z.size) * line._unscale   # off the solution
    jac = line.jacobian(z, line._unscale)
    product = line.linearise(z, line._unscale)   # GMRES's products, without the dense matrix
    for d in np.random.default_rng(4).standard_normal((3, z.size)):
        h = 1e-6 / np.linalg.norm(d)
        fd = (line.residual(z + h * d * line._unscale) - line.residual(z - h * d * line._unscale)) / (2.0 * h)
        assert np.linalg.norm(jac @ d - fd) < 1e-6 * np.linalg.norm(fd)
        assert np.linalg.norm(product @ d - jac @ d) < 1e-13 * np.linalg.norm(jac @ d)
    assert_equilibrated_is_the_scaled_jacobian(jac, product)
    # a strained state carried to a finer mesh: each field as a single field is, the three tail unknowns
    fine = GradedStrainLine(0.5, sl, sv, GradedMesh(v_max=10.0), 4)
    carried = fine.transfer(line, z)
    M, F = line.size, fine.size
    assert carried.size == 2 * F + 3 and np.array_equal(carried[2 * F:], z[2 * M:])
    single = [GradedLine(0.5, line.ul, line.uv, GradedMesh(v_max=10.0), pd) for pd in (2, 4)]   # the same meshes
    for f in range(2):
        alone = single[1].transfer(single[0], np.concatenate([z[f * M:(f + 1) * M], [0.0, 0.0]]))
        assert np.array_equal(carried[f * F:(f + 1) * F], alone[:F])


def test_strain_line_converges_at_high_order_and_the_estimate_bounds_the_error():
    # the working scene's front line at v*: 2, 4 and 8 panels per decade; the finest is the reference
    from softridge_cli.nonlinear.graded import GradedStrainLine

    sv, sl = WORKING
    vals = []
    for pd in (2, 4, 8):
        line = GradedStrainLine(0.5, sl, sv, GradedMesh(per_decade=pd, v_max=1.0))
        st = line.solve(0.0)
        dy = line.solve(1.0, st.state)
        assert st.success and dy.success
        vals.append((dy.theta - st.theta, dy.eps_plus - dy.eps_minus))
    d = np.abs(np.diff(np.array(vals), axis=0))
    assert np.all(d[1] / d[0] < 2.0**-4)   # at least fourth order per doubling (measured: 2^-5.0 on Δθ)
    s = strained(v_max=1.0)
    p = graded_point(s, 1.0)                  # levels 2, 4
    assert abs(p.front.delta_theta - vals[-1][0]) <= p.front.delta_theta_error
    # with the order test (a third mesh at 3 per decade) the bound is 15× tighter and holds against the
    # finest (whose own error is ~2^-5 of the stored value's; measured: 0.5 of the bound)
    t = graded_point(s, 1.0, tested=True)
    assert abs(t.front.delta_theta - vals[-1][0]) <= t.front.delta_theta_error < p.front.delta_theta_error / 10


@pytest.mark.parametrize("v", [0.1, 100.0])
def test_strain_line_agrees_with_the_periodic_path(v):
    # the same isolated line by an independent discretisation: the FFT ladder with its jumps, tail model
    # and R → ∞ and Δ → 0 fits (the working scene's values, docs/accuracy.md). Δθ, θ_S, Δθ_P (the periodic
    # path's from its spectrum, the graded mesh's from the viscous kernel's response in real space) and the
    # strain's one-sided limits agree within the sum of the two estimates
    sv, sl = WORKING
    g = graded_point(strained(v_max=v), v)
    s = IsolatedLineSolver(0.5, sv, sl, auto_ladder(0.5, 11.0, 9.5, v))
    assert s.prepare() is None
    s.restart()
    f = solve_point(s, v)
    assert g.success and f.success
    for a, b in ((g.front, f.front), (g.rear, f.rear)):
        assert abs(a.delta_theta - b.delta_theta) <= a.delta_theta_error + b.delta_theta_error
        assert abs(a.theta_s - b.theta_s) <= a.theta_s_error + b.theta_s_error
        assert abs(a.delta_theta_p - b.delta_theta_p) <= a.delta_theta_p_error + b.delta_theta_p_error
        assert abs((a.eps_plus - a.eps_minus) - (b.eps_plus - b.eps_minus)) < 1e-5
    assert g.front.delta_theta_p > 0.0 and g.rear.delta_theta_p == -g.front.delta_theta_p   # P ≥ 0, one per drop


# shuttleworth-strong (configs/stress): Υ_SL(0) = 1.5γ with γ¹_SL = −1, slopes of order one. Front and rear Δθ
# at v* by brute force: raw periodic line pairs (ShuttleworthSolver, no tail model, no drop traction) on
# R = 10 … 1280 γ/G and spacings down to 1e-5 γ/G (4e6 points), Δ → 0 fits in powers of Δ^{1/2} and R → ∞
# steps each extrapolated in Δ (docs/accuracy.md, "The Shuttleworth effect on the graded mesh")
STRONG = (SurfaceEnergy(3.0, 3.0, 5.0), SurfaceEnergy(2.5, -1.0, 5.0))
STRONG_BRUTE = {"front": (0.514828, 1.0e-5), "rear": (-0.440459, 1.0e-5)}   # benchmarks/brute_force_shuttleworth.py


def test_strain_line_at_order_one_slopes_agrees_with_brute_force():
    # the periodic path with its tail model is 3.2e-4 off here (0.5151479 ± 2.8e-4); the graded mesh is within
    # its estimate plus the brute force's uncertainty, with the order test too
    s = strained(STRONG, v_max=1.0)
    graded_point(s, 0.1)
    p = graded_point(s, 1.0)
    t = graded_point(s, 1.0, tested=True)
    for point in (p, t):
        for name, (ref, err) in STRONG_BRUTE.items():
            line = getattr(point, name)
            assert abs(line.delta_theta - ref) <= line.delta_theta_error + err
    assert t.front.delta_theta_error < 2e-6 < p.front.delta_theta_error


def test_strain_line_conditions_hold_and_the_lines_mirror():
    # the stored one-sided limits satisfy Neumann's vector balance and the equal chemical potentials;
    # v → −v swaps the lines (x → −x: φ odd, ε even, the sides exchanged)
    from softridge_cli.nonlinear.balance import line_balance

    sv, sl = WORKING
    s = strained(v_max=10.0)
    p = graded_point(s, 3.0)
    assert p.success and p.front.delta_theta > 0 > p.rear.delta_theta
    for name, line, (plus, minus) in (("front", p.front, (sv, sl)), ("rear", p.rear, (sl, sv))):
        res = line_balance(name, plus, minus, line.phi_minus, line.phi_plus, line.eps_minus, line.eps_plus, line.theta)
        assert np.abs(res).max() < 1e-10
        assert line.upsilon_plus == pytest.approx(float(plus.stress(line.eps_plus)), abs=1e-14)
    q = graded_point(s, -3.0)
    assert q.rear.theta == pytest.approx(p.front.theta, abs=1e-12)
    assert (q.rear.eps_minus, q.rear.eps_plus) == pytest.approx((p.front.eps_plus, p.front.eps_minus), abs=1e-12)


def test_a_shuttleworth_sweep_on_the_graded_mesh(tmp_path):
    # discretisation = "graded" on a Shuttleworth scene: 1e-6 met at 100 v* (the periodic grid cannot,
    # docs/accuracy.md), the strain's limits and profile stored
    run, p = graded_sweep(tmp_path, 'discretisation = "graded"\ntolerance = 1e-6\n', sv="[5.5, 5.5, 10.0]",
                          sl="[5.0, 4.5, 10.0]", velocity=("values = [0.0, 100.0]", "profiles = [100.0]"))
    assert p.front.delta_theta_error <= 1e-7 and p.front.delta_theta == pytest.approx(0.0621014, abs=1e-6)
    # met on the default mesh (2 and 4 panels per decade) by its order test at 3, without the 4/8 mesh
    assert (p.diagnostics["per_decade"], p.diagnostics["per_decade_middle"]) == (4.0, 3.0)
    assert p.front.eps_plus - p.front.eps_minus == pytest.approx(-0.0505, abs=1e-3)
    prof = run.profiles[0]
    assert np.all(np.isfinite(prof.eps)) and np.max(np.abs(prof.eps)) < 0.06


def test_a_strained_state_that_would_wrinkle_is_no_solution_and_a_failure_says_why():
    # the stress scene shuttleworth-collapse: Υ_SV(ε) = 1 + 2ε + 3ε², whose stiffness 2 + 6ε vanishes at
    # ε = −1/3. Continued in v the front line fails before its strain gets there, and says where the last
    # iterate had gone; a state pushed past it, or past 1 + ε = 0, is refused as the periodic path refuses it
    from softridge_cli.nonlinear.graded import GradedStrainLine

    sv, sl = SurfaceEnergy(1.0, 0.0, 2.0), SurfaceEnergy(0.8, -0.5, 2.0)
    line = GradedStrainLine(0.5, sl, sv, GradedMesh(v_max=100.0))
    z = line.solve(0.0).state
    assert line._inadmissible(z) is None
    for v in np.geomspace(0.01, 3.0, 14):
        got = line.solve(v, z)
        if not got.success:
            break
        z = got.state
    assert not got.success and "dUpsilon_SV/deps" in got.message and "may wrinkle" in got.message
    M = line.size
    for factor, words in ((2.0, "falls with stretching"), (10.0, "1 + eps")):
        pushed = z.copy()
        pushed[M:2 * M] *= factor   # the strain's slope, hence ε, scaled up
        assert words in line._inadmissible(pushed)


# -- the two lines solved apart (a graded sweep's line tasks) -----------------------------------------

def test_each_line_solved_alone_gives_the_both_lines_point_bit_for_bit():
    # the lines share only the static state: a chain of one line, then the other's, merged, is the chain
    # of both lines point by point (the sweep's line tasks rest on this), Δθ_P included (the sum of shares)
    from dataclasses import astuple

    from softridge_cli.results import merge_lines

    speeds = [0.05, 0.3, 2.0, 20.0]
    s = strained()
    s.restart()
    both = [graded_point(s, v) for v in speeds]
    halves = {}
    for line in ("rear", "front"):   # the rear first: the order of the lines' chains does not matter
        s.restart()
        halves[line] = [graded_point(s, v, lines=(line,)) for v in speeds]
    for k, p in enumerate(both):
        f, r = halves["front"][k], halves["rear"][k]
        assert p.success and f.success and r.success and (f.line, r.line, p.line) == ("front", "rear", "")
        assert np.isnan(f.rear.theta) and np.isnan(r.front.theta)   # a half holds its own line only
        m = merge_lines(f, r)
        for line in ("front", "rear"):
            assert np.array_equal(np.array(astuple(getattr(m, line))), np.array(astuple(getattr(p, line))))
        assert m.diagnostics == p.diagnostics and m.nfev == p.nfev
        # Δθ_P is the drop's: one dissipation for both lines, the rear's the front's negative
        assert p.front.delta_theta_p == f.front.delta_theta_p + r.rear.delta_theta_p == -p.rear.delta_theta_p
        assert p.front.delta_theta_p_error == f.front.delta_theta_p_error + r.rear.delta_theta_p_error


@pytest.mark.parametrize("shuttleworth", [False, True])
def test_the_memory_a_graded_solver_holds_is_bounded_by_its_estimate(shuttleworth):
    """GradedMesh.solver_bytes, which caps the meshes a point may refine to, against the arrays a solver
    actually holds after solving both signs of v with the order test's mesh (every kept kernel,
    integration matrix and factor counted once): the estimate bounds them and is not more than twice."""
    from softridge_cli.surfaces import SurfaceEnergy

    surfaces = (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0)) if shuttleworth else None
    mesh = GradedMesh(v_max=1.0)
    s = GradedSolver(0.5, 5.5, 5.0, mesh, surfaces)
    assert s.prepare() is None
    for v in (1.0, -1.0):
        s.restart()
        assert s.solve(v, tested=True).success

    def held(obj, seen):
        if id(obj) in seen:
            return 0
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            return obj.nbytes if obj.base is None else 0
        if isinstance(obj, dict):
            return sum(held(x, seen) for x in obj.values())
        if isinstance(obj, (list, tuple)):
            return sum(held(x, seen) for x in obj)
        if hasattr(obj, "__dict__") and not isinstance(obj, type):
            return sum(held(x, seen) for k, x in vars(obj).items() if k != "coarser")
        return 0

    seen: set = set()
    actual = sum(held(line, seen) for line in s.lines + [s.middle])
    estimate = mesh.solver_bytes(0.5, 5.5, strain=shuttleworth)
    assert actual <= estimate <= 2.0 * actual


def test_a_profile_at_a_point_that_misses_the_tolerance_is_drawn_with_its_status(tmp_path, monkeypatch):
    """A profile at a swept speed comes from that speed's solves (its lines' chains): where the point
    is not a result because its estimate stays above the tolerance, the profile is still there, from
    the same solve, with the point's status and message; the converged speed's profile is not."""
    from softridge_cli import sweep
    from softridge_cli.nonlinear import discretisation
    from softridge_cli.results import Status
    from softridge_cli.scene import load_scenes
    from tests.scenes import scene_toml

    monkeypatch.setattr(discretisation, "GRADED_MAX_BYTES", 2**20)   # no refinement: 1 v* misses 1e-6 (as above)
    f = tmp_path / "s.toml"
    f.write_text(scene_toml("capped", sv="[1.0, 0.0, 0.0]", velocity=("values = [0.0, 1.0]", "profiles = [0.0, 1.0]"),
                            extra='[solver]\nmethod = "nonlinear"\ntolerance = 1e-6\n'))
    scene = load_scenes(f)[0]
    assert not [t for t in sweep.plan_scene(scene) if t.kind == "profile"]   # both from the chains
    run = sweep.run_scene(scene)
    point = run.points[1]
    assert point.status == Status.NOT_CONVERGED
    rest, moving = run.profiles
    assert rest.status == Status.CONVERGED and (moving.status, moving.message) == (point.status, point.message)
    assert np.all(np.isfinite(moving.phi)) and np.all(np.isfinite(moving.extra["rear"]["phi"]))
    # the same solve as the profile task's, which solves the speed from rest on the default mesh
    domain = next(t.domain for t in sweep.plan_scene(scene) if t.kind == "points")
    task = sweep.Task(scene, 0, "profile", (1.0,), domain)
    alone = next(p for kind, p in sweep.run_task(task, sweep.SolverCache()) if kind == "profile")
    assert np.max(np.abs(moving.phi - alone.phi)) < 1e-9


def test_a_point_is_not_refined_to_a_mesh_beyond_the_memory_cap(tmp_path, monkeypatch):
    """At a tolerance the default mesh cannot meet, the next mesh is built only within GRADED_MAX_BYTES
    (a solver at n = 0.9 and 16 panels per decade would take ~14 GiB): beyond it the point is
    not_converged, the message naming the memory the next mesh would take."""
    from softridge_cli import sweep
    from softridge_cli.nonlinear import discretisation

    monkeypatch.setattr(discretisation, "GRADED_MAX_BYTES", 2**20)   # below the first refinement's
    from softridge_cli.scene import load_scenes
    from tests.scenes import scene_toml

    f = tmp_path / "s.toml"
    f.write_text(scene_toml("capped", sv="[1.0, 0.0, 0.0]", velocity=("values = [0.0, 1.0]",),   # pd 8 at 1e-6
                            extra='[solver]\nmethod = "nonlinear"\ntolerance = 1e-6\n'))
    p = sweep.run_scene(load_scenes(f)[0]).points[1]
    assert p.status.name == "NOT_CONVERGED"
    assert "the next one would take 0.2 GiB, beyond the 0.000976562 GiB a solver may" in p.message
    assert "raise solver.tolerance" in p.message
    big = GradedMesh(per_decade=8, v_max=100.0)   # finest 16 panels per decade
    assert big.solver_bytes(0.9, 10.0) > 12 * 2**30


def test_a_refined_point_takes_the_level_both_meshes_share_from_the_coarser_mesh(tmp_path, monkeypatch):
    """Refining 2, 4 → 4, 8 panels per decade (Υ = γ, v* at 1e-6), the new level 0 is the old level 1: its
    solves at that speed are the old mesh's (GradedSolver.seed), not solved again from rest. The point
    is the one solved without the seed to far within its estimate; a mesh only deeper shares no level."""
    from softridge_cli.nonlinear.graded import solver as graded_solver

    shared = GradedLine(0.5, 1.0, 1.0, GradedMesh(v_max=1.0), 4)
    assert shared.same_mesh(GradedLine(0.5, 1.0, 1.0, GradedMesh(v_max=1.0).finer(), 4))
    for other in (GradedLine(0.5, 1.0, 1.0, GradedMesh(v_max=1.0).deeper(), 4),
                  GradedLine(0.5, 1.0, 1.1, GradedMesh(v_max=1.0), 4), GradedLine(0.6, 1.0, 1.0, GradedMesh(v_max=1.0), 4)):
        assert not shared.same_mesh(other)
    solves = []
    original = GradedLine.solve

    def counted(self, v, guess=None, **kw):
        solves.append((self.size, v))
        return original(self, v, guess, **kw)

    monkeypatch.setattr(GradedLine, "solve", counted)
    _, seeded = graded_sweep(tmp_path, "tolerance = 1e-6\n", sv="[1.0, 0.0, 0.0]", velocity=("values = [0.0, 1.0]",))
    assert seeded.diagnostics["per_decade"] == 8.0
    assert solves.count((shared.size, 1.0)) == 1 and solves.count((shared.size, -1.0)) == 1   # each line's half
    solves.clear()
    monkeypatch.setattr(graded_solver.GradedSolver, "seed", lambda self, other: None)
    _, plain = graded_sweep(tmp_path, "tolerance = 1e-6\n", sv="[1.0, 0.0, 0.0]", velocity=("values = [0.0, 1.0]",))
    assert solves.count((shared.size, 1.0)) == 2 and solves.count((shared.size, -1.0)) == 2
    for a, b in ((seeded.front, plain.front), (seeded.rear, plain.rear)):
        for key in ("delta_theta", "theta_s", "delta_theta_p"):
            assert abs(getattr(a, key) - getattr(b, key)) <= 1e-3 * getattr(b, f"{key}_error"), key
            assert getattr(a, f"{key}_error") == pytest.approx(getattr(b, f"{key}_error"), rel=1e-3)


def test_each_lines_critical_speed_reason_quotes_its_own_speed(tmp_path):
    # a run's critical_speed_reason is written from the line's own v_c, not from the message of the point
    # (which quotes whichever line stopped first)
    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene

    config = __import__("pathlib").Path(__file__).resolve().parents[1] / "configs/stress/tension-0.6.toml"
    (scene,) = load_scenes(config, ["velocity.values=[0.0, 0.1, 1.0]", "velocity.profiles=[]"])
    run = run_scene(scene)
    for line in ("front", "rear"):
        (value, error, why), _ = run.critical_speed(line)
        role = "advancing" if line == "front" else "receding"
        assert math.isfinite(value) and f"the {line} line ({role} for v > 0)" in why and f"{abs(value):.6g}" in why
