"""Layers on the graded mesh: the layer's real-space kernels against quadratures written here, and the
solver against the linear layer theory (coupling removed) and the periodic grid (an independent
discretisation) within the combined estimates."""

from __future__ import annotations

import math
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from scipy import integrate

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver
from softridge_cli.nonlinear.graded import line as graded_line
from softridge_cli.nonlinear.graded.layer import COUPLING, SERIES, LayerKernels, TangentialKernels, _tangential_series
from softridge_cli.substrate import HalfSpace, Layer
from softridge_cli.surfaces import SurfaceEnergy
from scenes import scene_toml


def test_the_films_series_at_long_waves():
    # Q³/K_yy's Taylor coefficients from sinh and cosh by mpmath's own series, and K_c/K_yy ≈ 1.5/Q
    mp.mp.dps = 40
    g = mp.taylor(lambda q: q**3 * (mp.cosh(2 * q) + 2 * q**2 + 1) / (mp.sinh(2 * q) - 2 * q) if q != 0 else mp.mpf(1.5),
                  mp.mpf("1e-12"), 14, method="quad", radius=mp.mpf("0.5"))
    for k, coeff in enumerate(SERIES):
        assert float(mp.re(g[2 * k])) == pytest.approx(coeff, rel=1e-10, abs=1e-12)
        assert float(abs(g[2 * k + 1])) < 1e-9   # (an even function)
    _, kyy, kc = Layer(1.0).tensor(np.array([1e-4]))
    assert (kc / kyy)[0] * 1e-4 == pytest.approx(COUPLING, rel=1e-7)


def _direct(n: float, beta: float, x: float, kind: str) -> float:
    """(1/π) ∫ Q^{β−1} (1/K_yy − 1) [cos or sin Qx less its Taylor terms to Q³] dQ: the kernel's transform
    with its divergent polynomial part removed (by quadrature, independent of layer.py)."""
    def bracket(y):
        if y < 0.5:   # the Taylor series' next terms, without cancellation
            first = 4 if kind == "cos" else 5
            return sum((-1.0) ** ((j - first) // 2) * y**j / math.factorial(j) for j in range(first, first + 24, 2)) * (
                1.0 if kind == "cos" else -1.0) * (1.0 if kind == "cos" else -1.0)
        return (math.cos(y) - 1.0 + y * y / 2.0) if kind == "cos" else (math.sin(y) - y + y**3 / 6.0)

    def f(q):
        inv = 1.0 / Layer(1.0).compliance_factor(np.array([q]))[0] - 1.0
        return q ** (beta - 1.0) * inv * bracket(q * x)
    return integrate.quad(f, 0.0, 60.0, limit=2000, epsabs=1e-14, epsrel=1e-13, points=[0.5 / x, 1.0, 5.0])[0] / math.pi


@pytest.mark.parametrize("n", [0.3, 0.7])
def test_layer_kernels_against_their_transforms(n):
    # F₀ and F_n's even part differ from the Taylor-subtracted transforms by an even quadratic (the
    # regularisation, which pairs with ∫φ = 0); F_n's odd part by c₁ξ (regularisation) and a cubic whose
    # coefficient is a convergent integral, −(1/6π) ∫ Q^{n+2} f dQ; F_c is a convergent sine transform
    lk = LayerKernels(n)
    assert lk.error < 1e-7
    xs = np.array([0.2, 0.7, 1.5, 4.0, 11.0, 30.0, 45.0])   # spline and series (beyond 32)

    def polynomial_left(diff, powers, scale):
        """diff less its least-squares fit by the given powers of x: what the allowed polynomial misses."""
        basis = np.stack([xs**p for p in powers], axis=1)
        coef = np.linalg.lstsq(basis, diff, rcond=None)[0]
        return np.max(np.abs(diff - basis @ coef) / scale)

    e0 = lk.elastic(xs) - lk.elastic(np.array([0.0]))
    d0 = np.array([_direct(n, 0.0, x, "cos") for x in xs])
    assert polynomial_left(e0 - d0, [2], 1.0 + np.abs(e0)) < 1e-8
    fv, fm = lk.viscous(xs), lk.viscous(-xs)
    even, odd = 0.5 * (fv + fm) - lk.viscous(np.array([0.0])), 0.5 * (fv - fm)
    c, s = math.cos(0.5 * math.pi * n), math.sin(0.5 * math.pi * n)
    dn = np.array([_direct(n, n, x, "cos") for x in xs])
    assert polynomial_left(even - c * dn, [2], 1.0 + np.abs(even)) < 1e-8
    cubic = -s * integrate.quad(lambda q: q ** (n + 2.0) * (1.0 / Layer(1.0).compliance_factor(np.array([q]))[0] - 1.0),
                                0.0, 60.0, limit=400)[0] / (6.0 * math.pi)
    ds = np.array([_direct(n, n, x, "sin") for x in xs])
    assert polynomial_left(odd - s * ds - cubic * xs**3, [1], 1.0 + np.abs(odd)) < 1e-8

    def coupling(x):
        ratio = lambda q: (lambda t: t[2][0] / t[1][0])(Layer(1.0).tensor(np.array([q])))  # noqa: E731
        return (integrate.quad(lambda q: ratio(q) - COUPLING * math.exp(-q) / q, 1e-12, 80.0, weight="sin", wvar=x,
                               limit=2000)[0] + COUPLING * math.atan(x)) / math.pi
    np.testing.assert_allclose(lk.coupling(xs), [coupling(x) for x in xs], rtol=0, atol=1e-8)


def _layer_point(n, upsilon, h, v, monkeypatch=None):
    solver = GradedSolver(n, upsilon, upsilon, GradedMesh(v_max=abs(v), thickness=h))
    assert solver.prepare() is None
    out = solver.solve(v)
    assert out.success, out.message
    return out.lines["front"]


def test_without_the_coupling_a_stiff_layer_meets_the_linear_layer_theory(monkeypatch):
    # decision 18: with the tangential traction's coupling removed the nonlinear solver tends to the linear
    # layer theory like U^-2 (as on a half-space): at U = 1000, h0 = 1, v*, within 1e-6 and its estimate
    built = graded_line.GradedLine._layer_kernels

    def uncoupled(self):
        built(self)
        self.B[:] = 0.0
    monkeypatch.setattr(graded_line.GradedLine, "_layer_kernels", uncoupled)
    point = _layer_point(0.5, 1000.0, 1.0, 1.0)
    value, error = point["delta_theta"]
    linear = LinearTheory(LinearProblem(0.5, 1000.0, 0.5 * math.pi, substrate=Layer(1.0), rtol=1e-12)).delta_theta(1.0)
    assert abs(value - linear.value) < min(1e-6 * abs(linear.value), error + linear.error)


def _layer_scene(thickness: float, speeds: str, discretisation: str, tolerance: float) -> str:
    """A water-on-PDMS scene at Υ = γ on a layer (tests/scenes.py's template)."""
    return scene_toml("layer", sv="[1.0, 0.0, 0.0]", velocity=(f"values = [{speeds}]",),
                      extra=f'[substrate]\nthickness = {thickness}\n[solver]\nmethod = "nonlinear"\n'
                            f'discretisation = "{discretisation}"\ntolerance = {tolerance}\n')


@pytest.mark.parametrize("h0", [0.3, pytest.param(1.0, marks=pytest.mark.stress)])   # (1.0: ~12 s, make stress)
def test_a_layer_on_the_graded_mesh_meets_the_periodic_grid(tmp_path, h0):
    # the same scene (Upsilon = gamma, order-one slopes) on the periodic grid, an independent
    # discretisation (Fourier, the layer's tensor mode by mode, a ladder of line pairs extrapolated to
    # R -> inf): Δθ, θ_S and Δθ_P (with the passive strain's share) agree within the two estimates at both lines
    import subprocess
    import sys

    from softridge_cli.runfile import read_run

    thickness = h0 * 0.072 / 390.0
    runs = {}
    for disc, tol in (("graded", 1e-5), ("periodic", 1e-3)):
        path = tmp_path / f"{disc}.toml"
        path.write_text(_layer_scene(thickness, "-1.0, 0.1, 1.0", disc, tol))
        proc = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "sweep", str(path), "-o",
                               str(tmp_path / f"{disc}.h5"), "-q", "-w", "1"], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        _, (run,) = read_run(tmp_path / f"{disc}.h5")
        assert (run.status == 0).all(), run.message
        runs[disc] = run
    g, p = runs["graded"], runs["periodic"]
    for line in ("front", "rear"):
        for key in ("delta_theta", "theta_s", "delta_theta_p"):
            diff = np.abs(g.__getattribute__(line)[key] - p.__getattribute__(line)[key])
            both = g.__getattribute__(line)[key + "_error"] + p.__getattribute__(line)[key + "_error"]
            assert np.all(diff <= both), (line, key, diff, both)
    assert np.all(np.abs(g.front["delta_theta"][1:]) > 0.05)   # order-one slopes: far from the linear theory
    # the graded run file carries Δθ_P with its estimate on a layer, no longer NaN with a reason
    import h5py

    with h5py.File(tmp_path / "graded.h5") as f:
        (group,) = [f[k] for k in f if isinstance(f[k], h5py.Group) and "front" in f[k]]
        for line in ("front", "rear"):
            for key in ("delta_theta_p", "delta_theta_p_error"):
                ds = group[line][key]
                assert "undefined" not in ds.attrs and np.all(np.isfinite(ds[()])), (line, key)
            assert np.all(group[line]["delta_theta_p_error"][()][group[line]["velocity"][()] != 0.0] > 0.0)


def test_the_integral_operators_rows_in_linear_time():
    # X @ C from C's structure (the coupling's dense Jacobian rows) against the dense product
    line = graded_line.GradedLine(0.5, 1.0, 2.0, GradedMesh(thickness=0.3), 4)
    X = np.random.default_rng(1).normal(size=(9, line.size))
    np.testing.assert_allclose(line.integrate_rows(X), X @ line.C, rtol=0, atol=1e-12 * np.abs(X @ line.C).max())



def test_the_films_tangential_series_at_long_waves():
    # Q/K_xx's Taylor coefficients (layer.py's exact series division) against mpmath's own series of the
    # substrate's tensor written out here: ½ + (5/6)Q² + … (the film's simple shear)
    mp.mp.dps = 40
    g = mp.taylor(lambda q: q * (mp.cosh(2 * q) + 2 * q**2 + 1) / (mp.sinh(2 * q) + 2 * q) if q != 0 else mp.mpf(0.5),
                  mp.mpf("1e-12"), 14, method="quad", radius=mp.mpf("0.5"))
    series = _tangential_series(7)
    assert series[:2] == pytest.approx([0.5, 5.0 / 6.0], rel=1e-15)
    for k, coeff in enumerate(series):
        assert float(mp.re(g[2 * k])) == pytest.approx(coeff, rel=1e-10, abs=1e-12)
        assert float(abs(g[2 * k + 1])) < 1e-9


def _inv_kxx_less_one_direct(q: float) -> float:
    """1/K_xx − 1 from substrate.py's tensor (independent of layer.py)."""
    kxx = Layer(1.0).tensor(np.array([q]))[0][0]
    return 1.0 / kxx - 1.0


def _direct_tangential(beta: float, x: float, kind: str) -> float:
    """(1/π) ∫ Q^{β−1} (1/K_xx − 1) [cos Qx − 1 or sin Qx] dQ by quadrature: convergent at Q → 0, where
    1/K_xx − 1 ≈ ½/Q (the constant removed from the cosine is the regularisation's, which the assembly cancels)."""
    def bracket(y):
        if kind == "sin":
            return math.sin(y)
        if y < 0.5:   # cos y − 1 without cancellation
            return sum((-1.0) ** (j // 2) * y**j / math.factorial(j) for j in range(2, 30, 2))
        return math.cos(y) - 1.0
    f = lambda q: q ** (beta - 1.0) * _inv_kxx_less_one_direct(q) * bracket(q * x)  # noqa: E731
    return integrate.quad(f, 0.0, 60.0, limit=2000, epsabs=1e-14, epsrel=1e-13, points=[0.5 / x, 1.0, 5.0])[0] / math.pi


@pytest.mark.parametrize("n", [0.3, 0.7])
def test_tangential_kernels_against_their_transforms(n):
    # G₀ and G_n's even part are the cosine transforms of Q^{β−1} f_x up to a constant (the regularisation of
    # ½Q^{β−2}, cancelled by the jump's subtraction); G_n's odd part and F_ε are convergent sine transforms
    # and meet theirs exactly; spline (ξ ≤ 32, degree 7) and series (beyond) alike, to 1e-10
    tk = TangentialKernels(n)
    assert tk.error < 1e-10
    xs = np.array([0.2, 0.7, 1.5, 4.0, 11.0, 30.0, 45.0])
    zero = np.array([0.0])
    e0 = tk.elastic(xs) - tk.elastic(zero)
    np.testing.assert_allclose(e0, [_direct_tangential(0.0, x, "cos") for x in xs], rtol=1e-10, atol=1e-10)
    fv, fm = tk.viscous(xs), tk.viscous(-xs)
    even, odd = 0.5 * (fv + fm) - tk.viscous(zero), 0.5 * (fv - fm)
    c, s = math.cos(0.5 * math.pi * n), math.sin(0.5 * math.pi * n)
    np.testing.assert_allclose(even, [c * _direct_tangential(n, x, "cos") for x in xs], rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(odd, [s * _direct_tangential(n, x, "sin") for x in xs], rtol=1e-10, atol=1e-10)
    # F_ε: K_c/K_xx = 2Q²/(sinh 2Q + 2Q) from the tensor, QUADPACK's sine rule
    ratio = lambda q: (lambda t: t[2][0] / t[0][0])(Layer(1.0).tensor(np.array([q])))  # noqa: E731
    direct = [integrate.quad(ratio, 1e-12, 60.0, weight="sin", wvar=x, limit=2000)[0] / math.pi for x in xs]
    np.testing.assert_allclose(tk.coupling(xs), direct, rtol=0, atol=1e-10)
    np.testing.assert_allclose(tk.coupling(-xs), -tk.coupling(xs), rtol=0, atol=0)
    assert abs(direct[2]) > 0.05 and abs(direct[-1]) < 1e-12   # (decays exponentially: 0 beyond ξ = 32)


def _layer_solve(n, upsilon, h, v):
    """Both levels' front-line solves of a layer at v (with their passive strain) and the solver."""
    solver = GradedSolver(n, upsilon, upsilon, GradedMesh(v_max=abs(v), thickness=h))
    assert solver.prepare() is None
    got = solver.solve(v)
    return solver, got.lines, got.solves["front"]


@pytest.fixture(scope="module")
def layer_strain_point():
    return _layer_solve(0.5, 10.0, 1.0, 1.0)


def test_a_layers_passive_strain_meets_the_layers_tensor_mode_by_mode(layer_strain_point):
    # the solved ε(x) and φ(x) of each level, Fourier transformed here by 24 Gauss points on every panel
    # (the panel polynomials themselves), against substrate.py's tensor mode by mode: (m/K_xx) ε̃ = σ̃_x +
    # i K_c/K_xx σ̃_y with the capillary tractions of the solved state (docs/method.md, "Layers on the
    # periodic grid"), independent of the real-space kernels; at 0.5 ≤ qh ≤ 30 (longer waves feel the
    # mesh's end) the finer level meets it to 2e-3 of its terms and 4× closer than the coarser one; without
    # the normal traction's share the relation misses by tens of percent
    solver, _, solves = layer_strain_point
    n, U, h, v = 0.5, 10.0, 1.0, 1.0
    q = np.geomspace(0.5, 30.0, 24) / h
    kxx, _, kc = Layer(h).tensor(q)
    m = -2j * (1.0 + (-1j * q * v) ** n)
    t, w = np.polynomial.legendre.leggauss(24)
    worst = []
    for line, sol in zip(solver.lines, solves):
        g, strain = sol.state[:line.size], sol.strain
        x = (line.centre[:, None] + line.half[:, None] * t).ravel()
        weights = (line.half[:, None] * w).ravel()
        i, tt = line._locate(x)
        slope = np.einsum("ij,ij->i", line._monomials(g)[i], tt[:, None] ** np.arange(line.mesh.nodes))
        phi, eps = line._integral_at(g, x), line._integral_at(strain, x)
        fourier = np.exp(-1j * np.outer(q, x)) * weights
        sx = fourier @ (-U * np.cos(phi) * np.sin(phi) * slope)
        sy = fourier @ (U * np.cos(phi) ** 2 * slope)
        stiff = m / kxx * (fourier @ eps)
        share = 1j * kc / kxx * sy
        size = np.abs(sx) + np.abs(share)
        worst.append(float(np.max(np.abs(stiff - sx - share) / size)))
        if line is solver.lines[-1]:
            assert np.max(np.abs(stiff - sx) / size) > 0.1
    assert worst[1] < 2e-3 and worst[1] < 0.25 * worst[0], worst


@pytest.mark.parametrize("h", [1.0, math.inf])
def test_the_dissipation_by_the_tractions(layer_strain_point, h):
    # P = −v ∫ (σ_x ε + σ_y φ) dx with the solved state's elastic tractions, which the balances make the
    # capillary ones less the uniform stresses (σ_x = −Υ cos φ sin φ φ′ − c_x, σ_y = Υ cos²φ φ′ − c), by the
    # panels' weights, against GradedLine.dissipation (the viscous kernels, a layer's couplings): the two
    # differ by the elastic parts' discrete leak only, which falls with the mesh, and within Δθ_P's estimate
    if math.isfinite(h):
        solver, out, solves = layer_strain_point
    else:
        solver, out, solves = _layer_solve(0.5, 10.0, h, 1.0)
    U, v = 10.0, 1.0
    apart = []
    for line, sol in zip(solver.lines, solves):
        g, strain = sol.state[:line.size], sol.strain
        phi, eps = line.integrate(g), line.integrate(strain)
        sx = -U * np.cos(phi) * np.sin(phi) * g - sol.far_tangential
        sy = U * np.cos(phi) ** 2 * g - sol.far_stress
        traction = -v * float(line.weights @ (sx * eps + sy * phi))
        kernel = line.dissipation(sol)[0]
        apart.append(abs(traction - kernel) / kernel)
    value, error = out["front"]["delta_theta_p"]
    assert apart[1] < 1e-6 and apart[1] < 0.1 * apart[0], apart
    assert apart[1] * value < 0.01 * error


def test_a_thick_layers_dissipation_tends_to_the_half_spaces():
    # h₀ → ∞: at h₀ = 1000 γ/G (Υ = 10γ, v*) the layer's Δθ_P, passive strain included, lies below the
    # half-space's graded value by the linear layer theory's relative effect (4.4e-4, ten times the
    # two estimates together), within those estimates, at both lines
    h, U, v = 1000.0, 10.0, 1.0
    _, layer, _ = _layer_solve(0.5, U, h, v)
    _, half, _ = _layer_solve(0.5, U, math.inf, v)
    linear = [LinearTheory(LinearProblem(0.5, U, 0.5 * math.pi, substrate=s, rtol=1e-12)).delta_theta(v).value
              for s in (Layer(h), HalfSpace())]
    effect = linear[0] / linear[1] - 1.0
    assert -5e-4 < effect < -4e-4
    for line in ("front", "rear"):
        (a, ea), (b, eb) = layer[line]["delta_theta_p"], half[line]["delta_theta_p"]
        assert abs(a - b) > 5.0 * (ea + eb)
        assert abs(a - b * (1.0 + effect)) <= ea + eb, (line, a, b, effect)


# -- a Shuttleworth effect on a layer (GradedStrainLine with the layer's kernels and couplings) ---------

WORKING = (SurfaceEnergy(5.5, 5.5, 10.0), SurfaceEnergy(5.0, 4.5, 10.0))   # the seed's asymmetric working scene


@pytest.mark.parametrize("v", [0.0, 2.0, -2.0])
def test_a_layers_strain_jacobian_against_central_differences(v):
    # the normal balance gains B ⋆ (the tangential traction), the tangential one E ⋆ (the normal traction)
    # and K_X in place of K: the exact Jacobian (dense, and as GMRES's products) against central differences
    from softridge_cli.nonlinear.graded import GradedStrainLine

    sv, sl = WORKING
    line = GradedStrainLine(0.5, sl, sv, GradedMesh(v_max=10.0, thickness=0.3))
    line.set_velocity(v)
    rng = np.random.default_rng(2)
    z = line.initial_state() + 3e-2 * rng.standard_normal(2 * line.size + 3) * line._unscale
    jac = line.jacobian(z, line._unscale)
    product = line.linearise(z, line._unscale)
    for d in rng.standard_normal((3, z.size)):
        h = 1e-6 / np.linalg.norm(d)
        fd = (line.residual(z + h * d * line._unscale) - line.residual(z - h * d * line._unscale)) / (2.0 * h)
        assert np.linalg.norm(jac @ d - fd) < 1e-6 * np.linalg.norm(fd)
        assert np.linalg.norm(product @ d - jac @ d) < 1e-13 * np.linalg.norm(jac @ d)


@pytest.mark.stress   # (~20 s: make stress; benchmarks/layers_shuttleworth_graded.py runs h0 = 0.03 ... 30)
def test_a_shuttleworth_layer_on_the_graded_mesh_meets_the_periodic_grid():
    # the working scene on h0 = 1 gamma/G at 0.1 and 1 v*: the periodic grid (Fourier, the layer's tensor mode
    # by mode, line pairs extrapolated) and the graded mesh agree within their summed estimates, both lines
    from dataclasses import replace

    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene

    (scene,) = load_scenes(Path(__file__).resolve().parents[1] / "configs/seed-asymmetric-working-nonlinear.toml",
                           ["substrate.thickness=1.846e-4", 'velocity.units="v*"', "velocity.values=[0.0, 0.1, 1.0]",
                            "velocity.profiles=[]", "solver.tolerance=1e-3"])
    assert scene.graded_mesh_applies and scene.nonlinear_discretisation == "periodic"   # ("auto": for now)
    runs = [run_scene(replace(scene, discretisation=d)) for d in ("graded", "periodic")]
    g, p = ([q for q in r.points if q.velocity != 0.0] for r in runs)
    assert all(q.success for q in g + p)
    for a, b in zip(g, p):
        for x, y in ((a.front, b.front), (a.rear, b.rear)):
            assert abs(x.delta_theta - y.delta_theta) <= x.delta_theta_error + y.delta_theta_error
            assert abs(x.theta_s - y.theta_s) <= x.theta_s_error + y.theta_s_error
