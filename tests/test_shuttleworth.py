"""The Shuttleworth effect in the nonlinear solver: coupled strain, strain jumps, the chemical-potential
condition, and the seed paper's statements (docs/model.md, "The seed paper's scenes")."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from softridge_cli.nonlinear import (IsolatedLineSolver, Ladder, NonlinearProblem, ShuttleworthSolver,
                                     auto_ladder, correction_at_large_r, extrapolate_in_r,
                                     resolution_correction, resolution_orders, solve_point, solve_points)
from softridge_cli.results import Status
from softridge_cli.surfaces import SurfaceEnergy

SYMMETRIC = (SurfaceEnergy(5.0, 5.0, 10.0), SurfaceEnergy(5.0, 5.0, 10.0))
WORKING = (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0))
PRINTED = (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(4.5, 4.5, 10.0))


def line_conditions(line, sv, sl, pm, pp, em, ep, theta):
    """Neumann (x, y) and chemical-potential residuals of one line, written out here."""
    plus, minus = (sv, sl) if line == "front" else (sl, sv)
    t_lv = (-math.cos(theta), math.sin(theta)) if line == "front" else (math.cos(theta), math.sin(theta))
    a, b = float(plus.stress(ep)), float(minus.stress(em))
    mu = lambda s, e: (1 + e) ** 2 * (s.g1 + s.g2 * e)  # noqa: E731
    return np.array([a * math.cos(pp) - b * math.cos(pm) + t_lv[0],
                     a * math.sin(pp) - b * math.sin(pm) + t_lv[1],
                     mu(plus, ep) - mu(minus, em)])


@pytest.fixture(scope="module")
def working_points():
    sv, sl = WORKING
    s = IsolatedLineSolver(0.5, sv, sl, auto_ladder(0.5, 11.0, 9.5, 1000.0))
    return solve_points(s, [0.0, 1e-4, 1e-3, 1.0, 100.0, 1000.0])


@pytest.mark.parametrize("v", [0.0, 2.0])
def test_jacobian_matches_finite_differences(v):
    sv, sl = WORKING
    N = 512
    s = ShuttleworthSolver(NonlinearProblem(0.5, sv, sl, 40.0, 160.0, N, "numpy"))
    s.set_velocity(v)
    rng = np.random.default_rng(3)
    u = s.initial_state()
    u[:N] = 0.03 * np.sin(2 * np.pi * s.x / s.L)
    u[N:2 * N] = 0.02 * np.cos(2 * np.pi * s.x / s.L) + 1e-3 * rng.standard_normal(N)
    u[2 * N + 2:2 * N + 4] = (0.05, -0.04)
    h = 1e-6
    jumps_only = np.zeros(u.size)   # the preconditioner's columns: no continuous part, no FFT
    jumps_only[2 * N:] = rng.standard_normal(6)
    for du in (rng.standard_normal(u.size), jumps_only):
        fd = (s.residual(u + h * du) - s.residual(u - h * du)) / (2 * h)
        an = s.jvp(u, du)
        assert np.abs(fd - an).max() <= 1e-8 * np.abs(an).max()


def test_raw_solve_satisfies_the_line_conditions_and_both_backends_agree():
    sv, sl = WORKING
    results = []
    for fft in ("pyfftw", "numpy"):
        s = ShuttleworthSolver(NonlinearProblem(0.5, sv, sl, 60.0, 240.0, 4800, fft))
        r0 = s.solve(0.0)
        r = s.solve(3.0, r0.state)
        assert r0.success and r.success, r.message
        for res in (r0, r):
            front = line_conditions("front", sv, sl, *res.phi_f, *res.eps_f, res.theta_f)
            rear = line_conditions("rear", sv, sl, *res.phi_r, *res.eps_r, res.theta_r)
            assert np.abs(front).max() <= 1e-10 and np.abs(rear).max() <= 1e-10
        results.append(r)
    a, b = results
    assert a.theta_f == pytest.approx(b.theta_f, abs=1e-11)
    assert a.eps_r[1] == pytest.approx(b.eps_r[1], abs=1e-11)


def test_stored_isolated_line_results_satisfy_the_line_conditions(working_points):
    sv, sl = WORKING
    for p in working_points:
        assert p.success, p.message
        for name, line in (("front", p.front), ("rear", p.rear)):
            res = line_conditions(name, sv, sl, line.phi_minus, line.phi_plus, line.eps_minus, line.eps_plus,
                                  line.theta)
            assert np.abs(res).max() <= 1e-10
            assert line.theta_s == pytest.approx(math.pi - (line.phi_minus - line.phi_plus), abs=1e-14)
            assert line.upsilon_plus == pytest.approx(float((sv if name == "front" else sl).stress(line.eps_plus)))


def test_working_asymmetric_scene_statements_of_the_seed(working_points):
    """Strain jump ≈ 0.05 at the line; advancing ≠ receding; θ_S varies like vⁿ at small v and saturates."""
    static, v4, v3, v1, v100, v1000 = working_points
    jump = static.front.eps_plus - static.front.eps_minus
    assert abs(jump) == pytest.approx(0.05, abs=0.005)
    assert static.front.theta == pytest.approx(math.radians(60.0), abs=2e-3)   # Young's angle, 60 deg
    for p in (v1, v100):
        gap = abs(p.front.delta_theta) - abs(p.rear.delta_theta)
        assert gap > 5 * (p.front.delta_theta_error + p.rear.delta_theta_error)
        assert p.front.delta_theta > 0 > p.rear.delta_theta
    slope = math.log(v3.front.delta_theta_s / v4.front.delta_theta_s) / math.log(10.0)
    assert slope == pytest.approx(0.5, abs=0.02)   # Δθ_S ∝ vⁿ, n = 0.5
    assert v1000.front.delta_theta_s / v100.front.delta_theta_s < 1.3   # saturating
    assert v1000.front.delta_theta / v100.front.delta_theta < 1.25
    # advancing and receding solid angles move in opposite directions
    assert v1.front.delta_theta_s < 0 < v1.rear.delta_theta_s


def test_symmetric_shuttleworth_is_the_linear_check():
    """Equal strain laws on both sides: the strain is continuous at the line and small, and Δθ is
    that of constant tensions Υ = Υ(0) = 10γ (docs/model.md, "The seed paper's scenes")."""
    v = 1.0
    sv, sl = SYMMETRIC
    sym = solve_points(IsolatedLineSolver(0.5, sv, sl, auto_ladder(0.5, 10.0, 10.0, v)), [v])[0]
    const = solve_points(IsolatedLineSolver(0.5, SurfaceEnergy(10.0), SurfaceEnergy(10.0),
                                            auto_ladder(0.5, 10.0, 10.0, v)), [v])[0]
    assert sym.success and const.success
    for line in (sym.front, sym.rear):
        assert abs(line.eps_plus - line.eps_minus) < 1e-10
        assert abs(line.eps_plus) < 1e-2
    assert sym.front.delta_theta == pytest.approx(const.front.delta_theta, rel=5e-3)


def test_printed_asymmetric_scene_has_no_travelling_wave():
    sv, sl = PRINTED
    points = solve_points(IsolatedLineSolver(0.5, sv, sl, Ladder(110.0, 0.5, levels=2)), [0.0, 1.0, -1.0])
    assert all(p.status == Status.NO_SOLUTION for p in points)
    assert all("Young's angle is 0" in p.message and "receding" in p.message for p in points)
    assert all(math.isnan(p.front.theta) for p in points)


def test_the_line_conditions_imposed_on_the_limits_keep_delta_theta():
    """The stored φ±, ε±, θ come from the line conditions re-imposed on the extrapolated means φ̄, ε̄,
    so that they satisfy them exactly. The Δθ this gives must agree, within its error estimate, with
    the limit of the levels' own Δθ = θ(v) − θ(0), which no line condition enters: extrapolated
    here in R (the ladder's drops) and in Δ (the known powers, carried to R → ∞ by the 2R₀ solves).
    At 0.1 v* the resolution errors of the static and the dynamic θ, ε̄ have opposite signs; fitted
    as sums (not apart), they put Δθ off by 1.6e-6 rad against an estimate of 6e-7."""
    sv, sl = WORKING
    v = 0.1
    s = IsolatedLineSolver(0.5, sv, sl, auto_ladder(0.5, 11.0, 9.5, v))
    assert s.prepare() is None
    s.restart()
    got = s.solve(v)
    front, rear, levels = got.lines["front"], got.lines["rear"], got.solves
    nR = s.ladder.levels
    for name, est in (("front", front), ("rear", rear)):
        q = [getattr(lv, name)["delta_theta"] for lv in levels]
        direct = extrapolate_in_r([R for R, _ in s.grids[:nR]], q[:nR], 0.5).value
        fine = [q[0]] + [q[k] for k in s.refined_levels]
        corr, err = resolution_correction(fine, resolution_orders(0.5))
        cross = [q[1] - fine[0]] + [q[k] - fine[j] for j, k in enumerate(s.cross_levels, start=1)]
        carry, _ = correction_at_large_r(resolution_correction(cross, resolution_orders(0.5)), 0.5)
        corr += carry
        stored = est["delta_theta"]
        assert abs(stored.value - (direct + corr)) <= 0.5 * stored.error, name
        assert stored.error <= 1e-4 * abs(stored.value), name   # the accuracy target, on the default ladder


@pytest.mark.parametrize("v", [0.1, 1.0])
def test_error_estimate_is_honest_against_a_finer_solve(v):
    sv, sl = WORKING
    base = auto_ladder(0.5, 11.0, 9.5, v)
    fine = Ladder(2 * base.half_width, 0.5 * base.spacing, levels=4)
    a = solve_points(IsolatedLineSolver(0.5, sv, sl, base), [v])[0]
    b = solve_points(IsolatedLineSolver(0.5, sv, sl, fine), [v])[0]
    for la, lb in ((a.front, b.front), (a.rear, b.rear)):
        for key in ("delta_theta", "theta_s"):
            actual = abs(getattr(la, key) - getattr(lb, key))
            est, est_fine = getattr(la, f"{key}_error"), getattr(lb, f"{key}_error")
            assert actual <= 3 * est + est_fine, (key, actual, est)
            assert est <= 100 * max(actual, 1e-9)
    for line in (a.front, a.rear):   # the accuracy target is met on the default ladder (docs/accuracy.md)
        assert line.delta_theta_error <= 1e-4 * abs(line.delta_theta)


def test_at_1e4_the_large_speed_point_refines_until_it_meets_the_tolerance_and_is_honest():
    """100 v*, solver.tolerance = 1e-4: the default grid misses it, a fourth spacing at R₀ meets it on
    the same drops. That needs the carry of the resolution correction to R → ∞ measured (the solves at
    2R₀, correction_at_large_r); bracketed between no carry and a modelled one, it had needed Δ halved,
    twice the work. Its value agrees with the graded mesh's, a route with no tail model and no R → ∞
    fit, within the estimates."""
    from softridge_cli.scene import scenes_from_text
    from softridge_cli.sweep import run_scene

    from scenes import scene_toml

    points = {}
    for disc, tol in (("periodic", 1e-4), ("graded", 1e-6)):
        text = scene_toml("deep", sv="[5.5, 5.5, 10.0]", sl="[5.0, 4.5, 10.0]", velocity=("values = [100.0]",),
                          extra=f'[solver]\nmethod = "nonlinear"\ndiscretisation = "{disc}"\ntolerance = {tol}\n')
        (scene,) = scenes_from_text(text, "deep.toml")
        points[disc] = run_scene(scene).points[0]
    point, ref = points["periodic"], points["graded"]
    base = auto_ladder(0.5, 11.0, 9.5, 100.0)
    assert point.success, point.message
    assert ref.success, ref.message
    assert point.diagnostics["spacing"] == base.spacing and point.diagnostics["refined_spacings"] == 3
    for a, b in ((point.front, ref.front), (point.rear, ref.rear)):
        assert a.delta_theta_error <= 1e-4 * abs(a.delta_theta)
        assert abs(a.delta_theta - b.delta_theta) <= a.delta_theta_error + b.delta_theta_error
        assert abs(a.theta_s - b.theta_s) <= a.theta_s_error + b.theta_s_error


def test_periodic_resolution_carry_to_large_drops_is_measured_at_n_07():
    """The symmetric seed surfaces at n = 0.7, 0.1 v*: the resolution correction measured at R₀ changes by
    −3 % from R₀ to 2R₀, then like 1/R, while the first differences at the coarsest spacings change by
    −8 % (R scans, docs/method.md). Carried by those differences, the stored Δθ lay 1.15 estimates from
    the graded mesh's. Carried by the cross differences X_j = Q(2R₀, Δ/2^j) − Q(R₀, Δ/2^j), one on the
    default ladder (X fitted in the slowest power, its step the error) and two once a point refines
    (four spacings at R₀), the periodic estimate bounds the difference even if the graded value is off
    by its own estimate the wrong way, for both lines."""
    from dataclasses import replace

    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import discretisation_of, run_scene

    from conftest import CONFIGS

    path = CONFIGS / "seed-symmetric-shuttleworth-nonlinear.toml"
    n, v = 0.7, 0.1
    sets = [f"rheology.n={n}", f"velocity.values=[0.0, {v}]", "velocity.profiles=[]"]
    g = run_scene(load_scenes(path, sets + ['solver.discretisation="graded"', "solver.tolerance=1e-6"])[0]).points[1]
    scene = load_scenes(path, sets + ['solver.discretisation="periodic"'])[0]
    base = discretisation_of(scene).domain(v)
    assert base.cross_spacings == 1
    for ladder in (base, replace(base, refine=3)):
        p = solve_points(IsolatedLineSolver(n, scene.sv, scene.sl, ladder), [v])[0]
        assert p.success and g.success
        for a, b in ((p.front, g.front), (p.rear, g.rear)):
            assert abs(a.delta_theta - b.delta_theta) + b.delta_theta_error <= a.delta_theta_error
            assert b.delta_theta_error < 0.25 * a.delta_theta_error   # the reference is the tighter one


def test_no_neumann_triangle_at_the_strained_tensions_is_reported():
    """Υ(0) = 0.4γ on both sides with a weak Shuttleworth effect: no triangle closes, and the
    reason is given per point instead of a bare convergence failure (docs/model.md, "Where the model
    has no solution")."""
    weak = SurfaceEnergy(0.3, 0.1, 0.2)
    points = solve_points(IsolatedLineSolver(0.5, weak, weak, Ladder(10.0, 0.1, levels=2, refine=0)), [0.0, 1.0])
    assert all(p.status == Status.NO_SOLUTION for p in points)
    assert all("no Neumann triangle" in p.message and "strained" in p.message for p in points)


def test_a_surface_compressed_to_zero_length_is_no_solution():
    """1 + ε ≤ 0 anywhere is refused (docs/model.md, "Where the model has no solution"): a converged
    state with a strain below −1 somewhere must not be reported as a result."""
    sv, sl = WORKING
    N = 512
    s = ShuttleworthSolver(NonlinearProblem(0.5, sv, sl, 40.0, 160.0, N, "numpy"))
    r0 = s.solve(0.0)
    assert r0.success
    u = r0.state.copy()
    u[N + 10] = -1.5   # one node of ε_c pushed through zero length
    res = s._result(0.0, u, s.residual(u), 0.0, 1, 1, 0.0, Status.CONVERGED, "converged")
    assert res.status == Status.NO_SOLUTION and "1 + eps" in res.message


def _capped(max_newton: int):
    """The working asymmetric scene on a small ladder with Newton capped at max_newton iterations."""
    import dataclasses

    sv, sl = SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0)
    s = IsolatedLineSolver(0.5, sv, sl, Ladder(110.0, 0.5, levels=2, refine=0))
    assert s.prepare() is None
    s.restart()
    for sol in s.solvers:
        sol.problem = dataclasses.replace(sol.problem, max_newton=max_newton)
    return s


def test_a_point_newton_cannot_reach_is_retried_by_continuation():
    direct = [solve_point(_capped(40), v) for v in (1.0, 100.0)]
    capped = _capped(3)   # 3 iterations: too few from v = 0 or from 1 to 100, enough in small steps
    retried = [solve_point(capped, v) for v in (1.0, 100.0)]
    for d, r in zip(direct, retried):
        assert d.success and d.diagnostics["retries"] == 0
        assert r.success and r.diagnostics["retries"] == 2
        assert r.front.delta_theta == pytest.approx(d.front.delta_theta, rel=1e-9)
        assert r.rear.theta_s == pytest.approx(d.rear.theta_s, rel=1e-9)


def test_a_point_that_fails_every_retry_says_so_and_the_chain_goes_on():
    s = _capped(40)
    ok = solve_point(s, 1.0)
    for sol in s.solvers:
        sol.problem = dataclasses.replace(sol.problem, max_newton=1)
    bad = solve_point(s, 100.0)
    assert bad.status == Status.NOT_CONVERGED and math.isnan(bad.front.delta_theta)
    assert "also failed from the static state and by continuation from v = 1 v* in 4 steps" in bad.message
    assert s.at == 1.0   # back at the last converged state
    for sol in s.solvers:
        sol.problem = dataclasses.replace(sol.problem, max_newton=40)
    again = solve_point(s, 10.0)
    assert again.success and again.diagnostics["retries"] == 0 and ok.success


# ---------------------------------------------------------------------------
# continuation in the parameters, and surfaces that wrinkle
# ---------------------------------------------------------------------------

STRONG = (SurfaceEnergy(3.0, 3.0, 5.0), SurfaceEnergy(2.5, -2.0, 5.0))   # Υ(0) = 6, 0.5: no zero-strain triangle


def _static(surfaces, ladder, max_newton):
    s = IsolatedLineSolver(0.5, *surfaces, ladder)
    for sol in s.solvers:
        sol.problem = dataclasses.replace(sol.problem, max_newton=max_newton)
    return s, s.prepare()


@pytest.mark.parametrize("surfaces, ladder, cap", [
    (STRONG, Ladder(60.0, 0.06, levels=2, refine=0), 5),                               # Shuttleworth coefficients
    ((SurfaceEnergy(1.15), SurfaceEnergy(0.3)), Ladder(12.0, 0.006, levels=2, refine=0), 4),  # solid tensions
])
def test_a_static_state_newton_cannot_reach_is_found_by_continuation_in_the_parameters(surfaces, ladder, cap):
    direct, failure = _static(surfaces, ladder, 40)
    assert failure is None and direct.continued_levels == 0
    assert min(r.nit for r in direct.static) > cap   # the cap makes every direct solve fail ...
    capped, failure = _static(surfaces, ladder, cap)
    assert failure is None, failure.message
    assert capped.continued_levels == len(direct.static)   # ... and continuation finds every state
    capped.restart()
    assert solve_point(capped, 0.0).diagnostics["static_continued"] == capped.continued_levels
    for d, c in zip(direct.static, capped.static):
        assert c.theta_f == pytest.approx(d.theta_f, abs=1e-10)
        assert c.theta_r == pytest.approx(d.theta_r, abs=1e-10)
        assert c.phi_f == pytest.approx(d.phi_f, abs=1e-10)
        assert np.nan_to_num(c.eps_f) == pytest.approx(np.nan_to_num(d.eps_f), abs=1e-10)


def test_a_failed_continuation_in_the_parameters_says_where_it_stopped():
    _, failure = _static(WORKING, Ladder(110.0, 0.5, levels=1, refine=0), 1)
    assert failure.status == Status.NOT_CONVERGED
    assert failure.message.startswith("no convergence in 1 Newton iterations")
    assert "; continuation in the Shuttleworth coefficients stopped at t = 0 of 1 (no convergence" in failure.message


def test_a_surface_stress_that_falls_with_stretching_has_a_zero_mode():
    """Why such surfaces are refused: linearised about the flat state, the tangential balance
    m(q) ε̂ = iq Υ_ε ε̂ (m = −2i at v = 0) has a solution at q = 2G/|Υ_ε| when Υ_ε < 0. The solver's own
    Jacobian must annihilate that strain wave in the bulk, and no wave of any q when Υ_ε > 0."""
    N, L = 512, 64.0
    k = 20
    q = 2 * math.pi * k / L
    rows = {}
    for sign in (-1.0, 1.0):
        stiffness = sign * 2.0 / q                                   # Υ_ε(0) = 2 g1 + g2
        surface = SurfaceEnergy(3.0 - stiffness / 4, stiffness / 4, stiffness / 2)   # Υ(0) = 3
        s = ShuttleworthSolver(NonlinearProblem(0.5, surface, surface, 8.0, L, N))
        s.set_velocity(0.0)
        u = np.zeros(2 * N + 6)                                      # flat, no jumps: φ = ε = 0
        du = np.zeros_like(u)
        du[N:2 * N] = np.cos(q * s.x)
        rows[sign] = np.abs(s.jvp(u, du)[N:2 * N]).max()
    assert rows[-1.0] < 1e-10
    assert rows[1.0] > 3.0   # |m| + q Υ_ε = 4 for the wave's amplitude 1


def test_a_solution_with_a_softening_surface_is_no_solution():
    sv, sl = WORKING
    s = ShuttleworthSolver(NonlinearProblem(0.5, sv, sl, 30.0, 120.0, 1200))
    r0 = s.solve(0.0)
    assert r0.success
    N = s.problem.points
    u = r0.state.copy()
    u[N + 10] = -0.8   # one SV node: 1 + ε = 0.2 > 0, Υ = 3.8 > 0, dΥ/dε = 21 − 30·0.8 = −3
    res = s._result(0.0, u, s.residual(u), 0.0, 1, 1, 0.0, Status.CONVERGED, "converged")
    assert res.status == Status.NO_SOLUTION
    assert "dUpsilon_SV/deps = -3" in res.message and "falls with stretching" in res.message


def test_the_distance_to_another_root_of_the_chemical_potential_condition():
    """root_gap: from ε⁺ to the other strain of the plus side with the chemical potential of ε⁻,
    against roots found here by bisection on sign changes of μ₊(ε) − μ₋(ε⁻)."""
    from scipy.optimize import brentq

    from softridge_cli.nonlinear import _root_gap
    from softridge_cli.results import LineResult

    sv, sl = WORKING   # front: plus side SV, μ_SV(ε) = (1+ε)²(5.5 + 10ε), minimum −0.135 at ε = −0.7
    eps_minus = -0.5
    mu = float(sl.chemical_potential(eps_minus))   # (0.5)²(4.5 − 5) = −0.125: two SV roots
    f = lambda e: float(sv.chemical_potential(e)) - mu  # noqa: E731
    grid = np.linspace(-0.999, 1.0, 2001)
    roots = [brentq(f, a, b) for a, b in zip(grid[:-1], grid[1:]) if f(a) * f(b) < 0]
    assert len(roots) == 2
    line = LineResult(eps_minus=eps_minus, eps_plus=roots[1])
    assert _root_gap("front", sv, sl, line) == pytest.approx(roots[1] - roots[0], abs=1e-10)
    # a potential below μ_SV's minimum: no root at all, so no other root either
    line = LineResult(eps_minus=-0.6, eps_plus=0.0)   # μ_SL(−0.6) = 0.16·(4.5 − 6) = −0.24 < −0.135
    assert _root_gap("front", sv, sl, line) == math.inf


def test_a_failed_solve_whose_chemical_potential_has_no_root_says_so():
    from softridge_cli.nonlinear import NonlinearResult

    sv, sl = WORKING
    s = IsolatedLineSolver(0.5, sv, sl, Ladder(110.0, 0.5, levels=1, refine=0))
    res = NonlinearResult(0.0, False, Status.NOT_CONVERGED, "line search failed", eps_f=(-0.6, -0.5),
                          eps_r=(-0.0244, 0.0256))   # strained tensions 3.5, 4.25 and 10.5, 10.0: triangles close
    s._explain(res)
    assert res.status == Status.NOT_CONVERGED
    assert "the front line's chemical-potential condition has no root (mu = -0.24 gamma from eps- = -0.6)" in res.message


def test_periodic_delta_theta_p_of_a_shuttleworth_line_is_checked_for_its_regime():
    """The symmetric seed surfaces (γ = 5 + 5ε + 10ε²/2 on both sides) at n = 0.7, v*: on the automatic
    ladder the R₀ levels' Δθ_P change by −3.6e-7, then −3.9e-7 (growing), and the stored Δθ_P lay 4.5
    estimates from the graded mesh's. Δθ_P is in the differences check: the point is flagged, the sweep
    refines it, and the refined Δθ_P lies within its estimate of the graded mesh (both lines). The
    refined Δθ does not quite: 5.45e-7 from the graded value against 5.19e-7 + 1.9e-8 (1.01 of the two
    estimates together), a limit of the periodic grid at n = 0.7 with a Shuttleworth effect that
    docs/method.md states ("Honesty of the periodic path")."""
    from softridge_cli.nonlinear import auto_ladder, solve_points
    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene

    from conftest import CONFIGS

    path = CONFIGS / "seed-symmetric-shuttleworth-nonlinear.toml"
    n, v = 0.7, 1.0
    sc = load_scenes(path, [f"rheology.n={n}"])[0]
    first = solve_points(IsolatedLineSolver(n, sc.sv, sc.sl, auto_ladder(n, sc.upsilon_sv0, sc.upsilon_sl0, v)), [0.0, v])[1]
    assert first.status == Status.NOT_CONVERGED and "delta_theta_p" in first.message
    points = {}
    for disc, tol in (("periodic", 1e-2), ("graded", 1e-7)):
        sets = [f"rheology.n={n}", f"velocity.values=[0.0, {v}]", "velocity.profiles=[]",
                f'solver.discretisation="{disc}"', f"solver.tolerance={tol}"]
        points[disc] = run_scene(load_scenes(path, sets)[0]).points[1]
    p, g = points["periodic"], points["graded"]
    assert p.success and g.success
    for a, b in ((p.front, g.front), (p.rear, g.rear)):
        assert abs(a.delta_theta_p - b.delta_theta_p) <= a.delta_theta_p_error + b.delta_theta_p_error
        assert b.delta_theta_p_error < 0.1 * a.delta_theta_p_error
