"""The nonlinear solver on finite layers (constant tensions): the solved state obeys the layer's
Green's tensor from a boundary-value solve written in the tests, the linear limit of the layer
theory, the approach to the half-space, the line conditions, the kernel switch and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import softridge_cli.nonlinear.periodic as periodic
from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.nonlinear import IsolatedLineSolver, NonlinearProblem, NonlinearSolver, auto_ladder, solve_points
from softridge_cli.nonlinear.isolated import thinnest_layer
from softridge_cli.scene import SceneError, scenes_from_text
from softridge_cli.substrate import HalfSpace, Layer
from softridge_cli.surfaces import SurfaceEnergy
from softridge_cli.sweep import kernel_thickness
from test_substrate import boundary_value_compliance

V = 1.0


def isolated(U: float, h: float, v: float = V):
    """The isolated line's point at v (n = ½, θ = 90°) on the auto ladder of a layer (h finite) or the half-space."""
    sub = Layer(h) if math.isfinite(h) else None
    solver = IsolatedLineSolver(0.5, SurfaceEnergy(U), SurfaceEnergy(U), auto_ladder(0.5, U, U, v, thickness=h),
                                substrate=sub)
    return solve_points(solver, [0.0, v])[1]


def linear(U: float, h: float, v: float = V) -> LinearTheory:
    return LinearTheory(LinearProblem(0.5, U, 0.5 * math.pi, Layer(h) if math.isfinite(h) else HalfSpace(),
                                      rtol=1e-10))


@pytest.fixture
def uncoupled(monkeypatch):
    """The solver with the layer's tangential-to-normal coupling K_c removed: the ordering of docs/model.md's
    "Linear theory", which keeps the normal traction alone."""
    original = periodic.NonlinearSolver.set_velocity

    def set_velocity(self, v):
        original(self, v)
        if self.layer is not None:
            self.c_phi = np.zeros_like(self.c_phi)

    monkeypatch.setattr(periodic.NonlinearSolver, "set_velocity", set_velocity)


def test_the_solved_state_obeys_the_boundary_value_greens_tensor():
    # one drop on a layer h0 = 0.3 at v*: the surface gradient phi~ and the capillary tractions the
    # solver balanced satisfy  -2i mu(-qv) phi~ = Kyx sigma_x~ + Kyy sigma_y~  with K from the test's own
    # boundary-value solve, mode by mode below a quarter of Nyquist (the gauged mean excluded)
    U, h = 3.0, 0.3
    p = NonlinearProblem(0.5, SurfaceEnergy(U), SurfaceEnergy(U), 10.0, 40.0, 4000, "numpy",
                         drop_traction=False, substrate=Layer(h))
    s = NonlinearSolver(p)
    res = s.solve(0.0)
    res = s.solve(V, res.state)
    assert res.success, res.message
    u = res.state
    phic, Jf, Jr, thf, thr = s.unpack(u)
    phi, dphi = s.fields(u)[:2]
    py, px = s._traction(thf, thr)
    Fy = np.cos(phi) * (s.ups * np.cos(phi) * dphi + py)
    Fx = np.cos(phi) * (px - s.ups * np.sin(phi) * dphi)
    scale = s.L / p.points
    phi_hat = s._hat(phic, Jf, Jr)
    Fy_hat, Fx_hat = (np.fft.rfft(f) * scale for f in (Fy, Fx))
    ks = np.arange(1, s.q.size // 4, 7)
    lhs, rhs, coupling = [], [], []
    for k in ks:
        q = s.q[k]
        K = boundary_value_compliance(q, h)
        lhs.append(-2j * (1.0 + (-1j * q * V) ** 0.5) * phi_hat[k])
        rhs.append(K[1, 0] * Fx_hat[k] + K[1, 1] * Fy_hat[k])
        coupling.append(K[1, 0] * Fx_hat[k])
    lhs, rhs = np.array(lhs), np.array(rhs)
    assert np.max(np.abs(lhs - rhs)) < 1e-8 * np.max(np.abs(lhs)), np.max(np.abs(lhs - rhs))
    assert np.max(np.abs(coupling)) > 1e-3 * np.max(np.abs(lhs))   # the coupling takes part
    # the line conditions: Neumann residuals, and dtheta = dphi_rot for constant tensions
    static = s.solve(0.0)
    assert res.neumann_residual <= 1e-10 and static.neumann_residual <= 1e-10
    assert res.theta_f - static.theta_f == pytest.approx(res.rotation_f - static.rotation_f, abs=1e-12)
    assert res.theta_r - static.theta_r == pytest.approx(res.rotation_r - static.rotation_r, abs=1e-12)


def test_the_linear_limit_on_layers(uncoupled):
    # without the coupling the solver reaches the linear layer theory like U^-2, as on the half-space,
    # and at U = 1000 within its estimate, on a thin and a thick-ish layer (make stress: the whole
    # matrix U = 10, 100, 1000 by h0 = 0.1, 1, 10)
    for h in (0.1, 1.0):
        gaps = []
        for U in (10.0, 100.0, 1000.0):
            p = isolated(U, h)
            assert p.success, p.message
            lin = linear(U, h)
            ref = lin.delta_theta(V).value
            gaps.append(abs(p.front.delta_theta - ref) / ref)
            if U == 1000.0:   # there the gap is at the estimates' level, so the rate is read from 10 and 100
                assert abs(p.front.delta_theta - ref) < p.front.delta_theta_error + 1e-12 * ref, (h, gaps)
        assert 1.7 < math.log10(gaps[0] / gaps[1]) < 2.3, (h, gaps)


def test_the_coupling_is_first_order_in_the_slope():
    # with the coupling (the model), the gap to the linear theory is first order in the slope: on a film
    # whose ridge spans (U h^3/3)^(1/4) the coupling's strength grows as that width over h, so the gap
    # falls as U^-3/4 rather than U^-2 (measured: 0.70 and 0.72 decades per decade of U at h = 1, 0.1).
    # dtheta_P, from the dissipation in the layer (w^H K^-1 w), tends to the linear theory's layer
    # dissipation formula (docs/model.md, "Linear theory") the same way
    for h in (0.1, 1.0):
        gaps, dissipation = [], []
        for U in (100.0, 1000.0):
            p = isolated(U, h)
            assert p.success, p.message
            lin = linear(U, h)
            ref = lin.delta_theta(V).value
            gaps.append((ref - p.front.delta_theta) / ref)
            dissipation.append(abs(p.front.delta_theta_p / lin.delta_theta_dissipation(V).value - 1.0))
        assert gaps[0] > gaps[1] > 0.0
        assert 0.55 < math.log10(gaps[0] / gaps[1]) < 0.9, (h, gaps)
        assert dissipation[1] < 0.3 * dissipation[0], (h, dissipation)


def test_thick_layers_approach_the_half_space_as_the_linear_theory_says():
    # U = 10: the change from the half-space, Dtheta(h) - Dtheta(inf), falls monotonically with h and
    # equals the linear theory's change to 15 % (the rest is the O(slope) nonlinear share; measured
    # at h0 = 30, 100, 300: 6 %, 8 %, 12 %)
    half = isolated(10.0, math.inf)
    lin_half = linear(10.0, math.inf).delta_theta(V).value
    changes = []
    for h in (3.0, 10.0, 30.0):
        p = isolated(10.0, h)
        assert p.success, p.message
        change = p.front.delta_theta - half.front.delta_theta
        lin_change = linear(10.0, h).delta_theta(V).value - lin_half
        assert change == pytest.approx(lin_change, rel=0.15), (h, change, lin_change)
        changes.append(abs(change))
    assert changes[0] > changes[1] > changes[2]


def scene(thickness: str, extra: str = "", surface: str = "[10.0, 0.0, 0.0]", tolerance: float = 1e-2) -> str:
    return (f'name = "l"\n[liquid]\ngamma = 0.072\n[rheology]\nG = 1000.0\ntau = 0.01\nn = 0.5\n[surface]\n'
            f'SV = {surface}\nSL = [10.0, 0.0, 0.0]\n[substrate]\nthickness = {thickness}\n[velocity]\n'
            f'values = [0.01, 1.0, 100.0]\n[solver]\nmethod = "nonlinear"\ntolerance = {tolerance}\n{extra}')


def test_thick_layers_use_the_half_space_kernel_where_the_linear_theory_allows():
    # gamma/G = 7.2e-5 m. h0 = 1000 gamma/G changes the linear delta_theta by at most 8.7e-4 (100 v*),
    # below a tenth of 1e-2; h0 = 100 by 1.2e-2, above it; at 1e-3 the h0 = 1000 layer needs its kernel
    (far,) = scenes_from_text(scene("0.072"), "x")
    (near,) = scenes_from_text(scene("0.0072"), "x")
    (strict,) = scenes_from_text(scene("0.072", tolerance=1e-3), "x")
    assert math.isinf(kernel_thickness(far))
    assert kernel_thickness(near) == pytest.approx(100.0)
    assert kernel_thickness(strict) == pytest.approx(1000.0)
    for v in (0.01, 1.0, 100.0):
        lay, half = linear(10.0, 1000.0).delta_theta(v).value, linear(10.0, math.inf).delta_theta(v).value
        assert abs(lay - half) <= 1e-3 * abs(half)


@pytest.mark.parametrize("thickness,fragment", [
    ("0.0", "substrate.thickness"), ("-1e-3", "substrate.thickness"), ("nan", "substrate.thickness"),
    ("1e-12", "thinner than the nonlinear solver resolves"),
])
def test_bad_thickness_is_one_line(thickness, fragment):
    with pytest.raises(SceneError) as info:
        scenes_from_text(scene(thickness), "x")
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_the_thinnest_layer_is_where_the_grid_runs_out():
    # 8 points a thickness within 2^17 on the largest drop: a bisection's answer, checked both sides
    for U in (1.0, 10.0, 1000.0):
        h = thinnest_layer(U)
        assert auto_ladder(0.5, U, U, 0.0, max_points=2**62, thickness=h).largest_points <= 2**17
        assert auto_ladder(0.5, U, U, 0.0, max_points=2**62, thickness=0.9 * h).largest_points > 2**17


def test_refusals_that_say_what_is_allowed():
    # the graded mesh takes a layer with constant tensions, and one with a Shuttleworth effect on both surfaces
    # where asked ("auto" keeps the periodic grid there), not one with it on one surface only (decision 19)
    (constant,) = scenes_from_text(scene("7.2e-5", extra='discretisation = "graded"'), "x")
    assert constant.nonlinear_discretisation == "graded"
    both = scene("7.2e-5", surface="[10.0, 1.0, 0.0]").replace("SL = [10.0, 0.0, 0.0]", "SL = [10.0, 1.0, 0.0]")
    (auto,) = scenes_from_text(both, "x")
    (asked,) = scenes_from_text(both + 'discretisation = "graded"', "x")
    assert (auto.nonlinear_discretisation, asked.nonlinear_discretisation) == ("periodic", "graded")
    with pytest.raises(SceneError, match='"graded" solves a Shuttleworth effect on one surface only on a half-space'):
        scenes_from_text(scene("7.2e-5", extra='discretisation = "graded"', surface="[10.0, 1.0, 0.0]"), "x")


@pytest.mark.parametrize("shuttleworth", [False, True])
def test_the_jacobian_on_a_layer_is_exact(shuttleworth):
    # the Jacobian-vector product with the layer's coupling terms against central differences of the
    # residual, at a random state near the static one (both solvers)
    sv, sl = ((SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0)) if shuttleworth
              else (SurfaceEnergy(2.0), SurfaceEnergy(2.5)))
    p = NonlinearProblem(0.5, sv, sl, 5.0, 20.0, 512, "numpy", drop_traction=True, substrate=Layer(0.4))
    s = periodic.ShuttleworthSolver(p) if shuttleworth else NonlinearSolver(p)
    s.set_velocity(0.7)
    rng = np.random.default_rng(4)
    u = s.initial_state() + 0.02 * rng.standard_normal(s.initial_state().size)
    du = rng.standard_normal(u.size)
    h = 1e-6
    fd = (s.residual(u + h * du) - s.residual(u - h * du)) / (2 * h)
    assert np.allclose(s.jvp(u, du), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_a_shuttleworth_state_obeys_the_greens_tensor_in_both_balances():
    # the working asymmetric scene's tensions on a layer h0 = 0.5 at v*: both gradients against the
    # boundary-value tensor, -2i mu (eps~, phi~) = K (sigma_x~, sigma_y~), and the line conditions
    h = 0.5
    sv, sl = SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0)
    p = NonlinearProblem(0.5, sv, sl, 15.0, 60.0, 4000, "numpy", drop_traction=False, substrate=Layer(h))
    s = periodic.ShuttleworthSolver(p)
    static = s.solve(0.0)
    res = s.solve(V, static.state)
    assert static.success and res.success, res.message
    assert res.neumann_residual <= 1e-10   # Neumann and the chemical potentials at both lines
    u = res.state
    phic, epsc, Jf, Jr, Kf, Kr, thf, thr = s.unpack_all(u)
    phi, eps, dphi, deps = s.all_fields(u)[:4]
    ups, ups_e, _ = s._surf(eps)
    py, px = s._traction(thf, thr)
    cp, sp = np.cos(phi), np.sin(phi)
    capy = cp * (ups * dphi * cp + ups_e * deps * sp + py)
    capx = cp * (-ups * dphi * sp + ups_e * deps * cp + px)
    scale = s.L / p.points
    w = np.array([s._hat(epsc, Kf, Kr), s._hat(phic, Jf, Jr)])
    sig = np.array([np.fft.rfft(capx) * scale, np.fft.rfft(capy) * scale])
    worst, size = 0.0, 0.0
    for k in np.arange(1, s.q.size // 4, 11):
        q = s.q[k]
        lhs = -2j * (1.0 + (-1j * q * V) ** 0.5) * w[:, k]
        rhs = boundary_value_compliance(q, h) @ sig[:, k]
        worst, size = max(worst, np.max(np.abs(lhs - rhs))), max(size, np.max(np.abs(lhs)))
    assert worst < 1e-8 * size, (worst, size)


def test_a_tip_turned_past_vertical_is_no_solution():
    # Upsilon = 0.6 gamma on h0 = 0.1: at 3 v* the raw grids put phi+ beyond -90 deg, further out at
    # every refinement (-90.0, -92.0, -93.5 deg at h0 = 1): no travelling wave, with the reason;
    # at 0.1 v* the tip stays below vertical and the point is solved
    from softridge_cli.nonlinear import solve_point
    from softridge_cli.results import Status

    U, h = 0.6, 0.1
    for v, status in ((0.1, Status.CONVERGED), (3.0, Status.NO_SOLUTION)):
        solver = IsolatedLineSolver(0.5, SurfaceEnergy(U), SurfaceEnergy(U), auto_ladder(0.5, U, U, v, thickness=h),
                                    substrate=Layer(h))
        assert solver.prepare() is None
        solver.restart()
        p = solve_point(solver, v, regime_check=False)
        assert p.status == status, p.message
        if status == Status.NO_SOLUTION:
            assert "turns past vertical at the front line" in p.message and "decision 16" in p.message
