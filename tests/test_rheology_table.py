"""rheology.table: a gel's μ(ω) from rheometer data, used by the linear theory and the nonlinear
solver. Checked against the power-law gel it was sampled from (its own closed forms), against a
quadrature written here with an analytic two-mode modulus the solvers never see, and its bad input."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.results import Status
from softridge_cli.rheology import PowerLawGel, TableError, TabulatedGel, power_law_moduli
from softridge_cli.runfile import _no_passive_strain
from softridge_cli.scene import SceneError, load_scenes
from softridge_cli.substrate import Layer
from softridge_cli.sweep import linear_problem, run_scene
from test_cli import one_error_line
from test_cli import softridge as _softridge


def softridge(*args: str):
    return _softridge(*args, cwd=Path.cwd())

G, TAU, N = 1000.0, 0.01, 0.55


def power_law_table(per_decade: int, lo=1e-2, hi=1e6):
    w = np.geomspace(lo, hi, int(round(per_decade * math.log10(hi / lo))) + 1)
    return (w, *power_law_moduli(w, G, TAU, N))


def write_csv(path: Path, omega, g1, g2) -> Path:
    path.write_text("# omega rad/s, G' and G'' Pa\nomega,G1,G2\n"
                    + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, b, c in zip(omega, g1, g2)))
    return path


def scene_file(tmp_path: Path, rheology: str, method: str = "nonlinear", extra: str = "") -> Path:
    path = tmp_path / "gel.toml"
    path.write_text(f'name = "gel"\n[liquid]\ngamma = 0.072\n[rheology]\n{rheology}\n[surface]\n'
                    f'SV = [10.0, 0.0, 0.0]\nSL = [10.0, 0.0, 0.0]\n[linear]\ntheta_eq = 90.0\n[velocity]\n'
                    f'values = [0.0, 1.0, 100.0]\nprofiles = []\n[solver]\nmethod = "{method}"\n{extra}')
    return path


def test_a_sampled_power_law_gives_back_its_g_tau_n_and_modulus():
    gel = TabulatedGel(*power_law_table(5))
    assert gel.G == pytest.approx(G, rel=1e-12) and gel.tau == pytest.approx(TAU, rel=1e-10)
    assert gel.n == pytest.approx(N, rel=1e-12) and gel.n_low == pytest.approx(N, rel=1e-12)
    s, b = gel.low_frequency_law()
    assert s == pytest.approx(1.0, rel=1e-10) and b == pytest.approx(N, rel=1e-12)
    w = np.geomspace(1e-9, 1e10, 400)   # natural units: inside the table and far beyond both ends
    ref = PowerLawGel(N).modulus(w)
    assert np.max(np.abs(gel.modulus(w) / ref - 1.0)) < 1e-4
    assert np.allclose(gel.modulus(-w), np.conj(gel.modulus(w)), rtol=0, atol=0)
    beyond = (w < 0.1 * 1e-2 * TAU) | (w > 10.0 * 1e6 * TAU)   # the power laws are exact there
    assert np.max(np.abs(gel.modulus(w[beyond]) / ref[beyond] - 1.0)) < 1e-11


def test_interpolation_converges_with_the_table_density():
    # monotone cubic (PCHIP) in log-log: the error falls at least as h^2 (measured: h^3 at these densities)
    w = np.geomspace(1e-3, 1e3, 500)
    ref = PowerLawGel(N).modulus(w)
    err = [np.max(np.abs(TabulatedGel(*power_law_table(k)).modulus(w) / ref - 1.0)) for k in (2, 4, 8)]
    assert err[0] / err[1] > 4.0 and err[1] / err[2] > 4.0, err


@pytest.mark.parametrize("substrate", [None, Layer(1.0)])
def test_linear_theory_of_a_sampled_power_law_matches_the_closed_forms(substrate):
    gel = TabulatedGel(*power_law_table(10))
    kw = {} if substrate is None else {"substrate": substrate}
    exact = LinearTheory(LinearProblem(N, 2.0, 1.5, rtol=1e-9, **kw))
    table = LinearTheory(LinearProblem(gel.n, 2.0, 1.5, rtol=1e-9, gel=gel, **kw))
    for v in (1e-6, 1e-2, 1.0, 1e2, 1e3):
        assert table.delta_theta(v).value == pytest.approx(exact.delta_theta(v).value, rel=2e-7)
        assert table.delta_theta_dissipation(v).value == pytest.approx(exact.delta_theta_dissipation(v).value,
                                                                       rel=2e-7)
    assert table.asymptote_coefficient().value == pytest.approx(exact.asymptote_coefficient().value, rel=1e-9)


def two_mode(w):
    """An analytic gel the solvers never see: a power law (n = 0.6) plus a Maxwell mode at ωτ₁ = 30,
    μ/G = 1 + (iω)^0.6 + 0.8 iω t/(1 + iω t), t = 1/30 (natural units)."""
    t = 1.0 / 30.0
    return 1.0 + (1j * w) ** 0.6 + 0.8 * 1j * w * t / (1.0 + 1j * w * t)


def test_linear_theory_of_a_two_mode_gel_against_a_quadrature_written_here():
    # tabulated at 10 points per decade over 1e-5 ... 1e8 (natural units, G = tau = 1 of the scene
    # are the table's own: G = mu(0), tau from the high-frequency law, both 1 here by construction);
    # delta_theta = (2f/pi) int_0^inf G''(qv) / |Upsilon q + 2 mu(-qv)|^2 dq on a half-space
    w = np.geomspace(1e-5, 1e8, 131)
    mu = two_mode(w)
    gel = TabulatedGel(w, mu.real, mu.imag)
    assert gel.G == pytest.approx(1.0, rel=2e-3) and gel.n == pytest.approx(0.6, rel=2e-3)
    U, f = 2.0, 1.0
    theory = LinearTheory(LinearProblem(gel.n, U, 0.5 * math.pi, rtol=1e-9, gel=gel))
    for v in (0.01, 1.0, 30.0):
        def integrand(q):
            m = two_mode(q * v * gel.tau) / gel.G   # the table's natural units
            return 2.0 * f / math.pi * m.imag / abs(U * q + 2.0 * np.conj(m)) ** 2

        Q = 1e16   # above it the integrand is 2f/pi sin(0.3 pi) (qv)^0.6 / (U q)^2 to 1e-6: summed in closed form
        edges = [0.0] + list(np.geomspace(1e-6, Q, 45))
        ref = sum(integrate.quad(integrand, a, b, epsabs=0, epsrel=1e-11, limit=200)[0]
                  for a, b in zip(edges[:-1], edges[1:]))
        ref += 2.0 * f / math.pi * math.sin(0.3 * math.pi) * (v * gel.tau) ** 0.6 / gel.G / U**2 * Q**-0.4 / 0.4
        got = theory.delta_theta(v).value
        assert got == pytest.approx(ref, rel=3e-5), (v, got, ref)


def test_the_nonlinear_solver_on_a_sampled_power_law_matches_the_power_law_scene(tmp_path):
    write_csv(tmp_path / "gel.csv", *power_law_table(4))
    (table,) = load_scenes(scene_file(tmp_path, 'table = "gel.csv"'))
    # the table on the graded mesh ("auto" on a half-space with constant tensions) against the power law it
    # was sampled from on the periodic grid: the other discretisation and the closed-form gel
    (power,) = load_scenes(scene_file(tmp_path, f"G = {G}\ntau = {TAU}\nn = {N}", extra='discretisation = "periodic"'))
    assert table.gel is not None and table.nonlinear_discretisation == "graded"
    assert table.v_star == pytest.approx(power.v_star, rel=1e-9)
    a, b = run_scene(table), run_scene(power)
    for p, q in zip(a.points[1:], b.points[1:]):
        assert p.success and q.success and p.diagnostics["discretisation"] == 1.0
        for x, y in ((p.front, q.front), (p.rear, q.rear)):
            err = x.delta_theta_error + y.delta_theta_error
            assert abs(x.delta_theta - y.delta_theta) <= err, (p.velocity, x.delta_theta, y.delta_theta, err)
    # the linear theory of the same scene, through linear_problem
    (lin,) = load_scenes(scene_file(tmp_path, 'table = "gel.csv"', method="linear"))
    assert LinearTheory(linear_problem(lin)).delta_theta(1.0).value == pytest.approx(
        LinearTheory(LinearProblem(N, 10.0, 0.5 * math.pi)).delta_theta(1.0).value, rel=1e-5)


def test_the_run_file_records_the_table_and_the_n_it_gave(tmp_path):
    write_csv(tmp_path / "gel.csv", *power_law_table(4))
    path = scene_file(tmp_path, 'table = "gel.csv"', method="linear")
    out = tmp_path / "run.h5"
    r = softridge("sweep", str(path), "-o", str(out), "-q")
    assert r.returncode == 0, r.stderr
    import h5py

    with h5py.File(out) as f:
        attrs = f["gel"].attrs
        assert attrs["rheology"] == "table" and attrs["n"] == pytest.approx(N, rel=1e-9)
        assert attrs["rheology_table_omega"].size == 33 and "top decade" in attrs["rheology_description"]


def bad_table(kind: str):
    w = np.geomspace(1e-2, 1e4, 13)
    g1, g2 = power_law_moduli(w, G, TAU, N)
    if kind == "no plateau":
        g1 = g1 * (w / w[0]) ** 0.5
    elif kind == "n above 1":
        g2 = g2 * (w / w[0]) ** 0.6
    elif kind == "narrow":
        w = np.geomspace(1.0, 5.0, 5)
        g1, g2 = power_law_moduli(w, G, TAU, N)
    return w, g1, g2


@pytest.mark.parametrize("kind,fragment", [("no plateau", "plateau"), ("n above 1", "(0, 1)"),
                                           ("narrow", "decades")])
def test_a_table_that_defines_no_gel_is_refused(tmp_path, kind, fragment):
    with pytest.raises(TableError) as info:
        TabulatedGel(*bad_table(kind))
    assert fragment in str(info.value)
    write_csv(tmp_path / "gel.csv", *bad_table(kind))
    r = softridge("sweep", str(scene_file(tmp_path, 'table = "gel.csv"')), "-o", str(tmp_path / "x.h5"))
    line = one_error_line(r.stderr)
    assert "rheology.table" in line and fragment in line
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize("rheology,extra,fragment", [
    ('table = "gel.csv"\nn = 0.5', "", "rheology.n: given with rheology.table"),
    ('table = "missing.csv"', "", "rheology.table: "),
    ("G = 1000.0\ntau = 0.01", "", "rheology.n: missing; required: G (Pa), tau (s) and n, or rheology.table"),
])
def test_bad_rheology_keys_are_one_line(tmp_path, rheology, extra, fragment):
    write_csv(tmp_path / "gel.csv", *power_law_table(2))
    with pytest.raises(SceneError) as info:
        load_scenes(scene_file(tmp_path, rheology, extra=extra))
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_tables_take_the_graded_mesh_with_constant_tensions_only(tmp_path):
    write_csv(tmp_path / "gel.csv", *power_law_table(2))
    path = scene_file(tmp_path, 'table = "gel.csv"')
    (half,) = load_scenes(path)
    (layer,) = load_scenes(scene_file(tmp_path, 'table = "gel.csv"\n[substrate]\nthickness = 1e-4'))
    path.write_text(path.read_text().replace("SV = [10.0, 0.0, 0.0]", "SV = [10.0, 1.0, 0.0]"))
    (strained,) = load_scenes(path)
    assert strained.has_shuttleworth and math.isfinite(layer.thickness)
    assert [s.nonlinear_discretisation for s in (half, layer, strained)] == ["graded", "graded", "periodic"]
    # the run file's reason for Δθ_P, NaN at a table's graded points (its passive strain is not solved there)
    assert _no_passive_strain(half).startswith("rheology.table: ") and _no_passive_strain(strained) == ""
    with pytest.raises(SceneError, match="takes rheology.table with constant tensions only"):
        load_scenes(path, ['solver.discretisation="graded"'])


def test_a_table_whose_lowest_decade_is_viscous_stays_on_the_periodic_grid_on_a_layer(tmp_path):
    # G'' ~ omega at the lowest frequencies (b = 1): the layer kernel F_b has no closed form there
    # (table_layer.py), so "auto" keeps the periodic grid on a layer and "graded" is refused with b named
    w = np.geomspace(1e-3, 1e3, 61)
    x = w * TAU
    g1, g2 = G * (1.0 + 0.3 * x**N / (1.0 + x**0.5)), G * (x + x * x) / (1.0 + x**1.5)
    write_csv(tmp_path / "gel.csv", w, g1, g2)
    (half,) = load_scenes(scene_file(tmp_path, 'table = "gel.csv"'))
    (layer,) = load_scenes(scene_file(tmp_path, 'table = "gel.csv"\n[substrate]\nthickness = 1e-4'))
    assert 1.0 <= half.gel.n_low < 1.001 and 0.0 < half.gel.n < 1.0
    assert [s.nonlinear_discretisation for s in (half, layer)] == ["graded", "periodic"]
    with pytest.raises(SceneError) as info:
        load_scenes(scene_file(tmp_path, 'table = "gel.csv"\n[substrate]\nthickness = 1e-4',
                               extra='discretisation = "graded"'))
    assert "solver.discretisation" in str(info.value) and "0 < b < 1" in str(info.value)


def test_a_fit_refuses_rheology_keys_of_a_table_scene(tmp_path):
    write_csv(tmp_path / "gel.csv", *power_law_table(2))
    path = scene_file(tmp_path, 'table = "gel.csv"', method="linear")
    data = tmp_path / "d.csv"
    data.write_text("v,theta\n0.1,91\n1,92\n10,93\n")
    r = softridge("fit", str(path), str(data), "--free", "rheology.n", "-o", str(tmp_path / "f.json"))
    line = one_error_line(r.stderr)
    assert "rheology.n" in line and "rheology.table sets G, tau and n" in line


@pytest.mark.parametrize("v", [0.0, 3.2162e-4, 1.0, 100.0])
def test_a_table_scenes_profile_against_quadpack(v):
    """configs/pdms-water-table.toml (its profiles at 0 and 1e-7 m/s = 3.2e-4 v*, and v*, 100 v*):
    the vectorised profile against QUADPACK on the same Fourier integrals of the same tabulated μ,
    split at every tabulated ω τ/v (its cubics join there), to 1e-12 (the default epsabs is 1e-10).
    The spectrum is evaluated on arrays: no scalar modulus call beyond the Δθ of φ±."""
    from test_linear import assert_profile_matches, quadpack_profile

    (scene,) = load_scenes(Path(__file__).resolve().parents[1] / "configs" / "pdms-water-table.toml")
    theory = LinearTheory(linear_problem(scene))
    gel, f, U = theory.gel, theory.force, theory.problem.upsilon
    x = np.array([-3.0, -0.5, -1.1e-3, 1.1e-3, 0.17, 3.0])
    calls = []
    modulus_at = gel.modulus_at
    object.__setattr__(gel, "modulus_at", lambda w: calls.append(w) or modulus_at(w))
    try:
        prof = theory.profile(v, x)
        in_profile = len(calls)
        theory.delta_theta(v)
    finally:
        object.__delattr__(gel, "modulus_at")
    assert in_profile == len(calls) - in_profile
    assert prof.status == Status.CONVERGED

    def qh(q):
        return f / (U * q + 2.0 * gel.modulus_at(-q * v))

    knots = list(gel.omega * gel.tau / v) if v else []
    breaks = sorted({10.0**k for k in range(-12, 8)} | {s for s in theory.scales(v) if s > 0} | set(knots))
    assert_profile_matches(prof, [quadpack_profile(qh, xi, f, U, breaks) for xi in x], 1e-12)
