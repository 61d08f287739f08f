"""The linear theory (docs/model.md, "Linear theory") against the model's reference numbers,
closed forms, limits and independent extended-precision quadratures written here.
"""

from __future__ import annotations

import math
import warnings

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import sici

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.results import Status
from softridge_cli.substrate import HalfSpace, Layer


def theory(n=0.5, upsilon=10.0, theta=math.pi / 2, substrate=HalfSpace(), rtol=1e-10):
    return LinearTheory(LinearProblem(n, upsilon, theta, substrate, rtol))


# ---------------------------------------------------------------------------
# independent reference: tanh-sinh quadrature in s = ln q at 30 digits of the
# formula exactly as docs/model.md ("Linear theory") prints it, Δθ = f ∫ dq/2π q k G'' / |kΥq² + μ(qv)|²
# ---------------------------------------------------------------------------

def reference_delta_theta(n, U, v, theta=math.pi / 2, k=None):
    mp.mp.dps = 30
    n, U, v, f = mp.mpf(n), mp.mpf(U), mp.mpf(v), mp.sin(mp.mpf(theta))
    k = k or (lambda q: 1 / (2 * q))

    def integrand(s):
        q = mp.e**s
        w = q * v
        mu = 1 + (1j * w) ** n
        loss = mp.sin(n * mp.pi / 2) * w**n
        kk = k(q)
        return q * q * kk * loss / abs(kk * U * q * q + mu) ** 2  # dq = q ds

    breaks = [-mp.inf] + list(range(-60, 40, 4)) + list(range(40, 400, 20)) + [600, 1000]
    # both halves of the q axis give the same contribution: 2 × (1/2π) = 1/π
    return float(f / mp.pi * mp.quad(integrand, breaks))


def test_reference_numbers_of_the_model():
    """docs/model.md, "Linear theory": half-space, θ = 90°, Υ = 10γ, n = 0.5."""
    t = theory()
    assert t.delta_theta(1.0).value == pytest.approx(1.3012e-2, abs=5e-7)
    assert t.delta_theta(1e4).value == pytest.approx(0.0498, abs=5e-5)
    ratio = t.delta_theta(1e-4).value / t.delta_theta_asymptote(1e-4)
    assert round(ratio, 3) == 0.998


@pytest.mark.parametrize(
    "n, U, v, theta",
    [
        (0.5, 10.0, 1.0, math.pi / 2),
        (0.5, 10.0, 1e-4, math.pi / 2),
        (0.5, 10.0, 1e4, math.pi / 2),
        (0.2, 1.0, 3.0, 1.2),
        (0.58, 0.375, 0.05, math.radians(105)),
        (0.9, 0.6, 100.0, math.pi / 2),
        (0.05, 50.0, 1e3, 0.3),
        (0.5, 1000.0, 0.01, math.pi / 2),
    ],
)
def test_half_space_against_independent_quadrature(n, U, v, theta):
    t = theory(n, U, theta)
    got = t.delta_theta(v)
    ref = reference_delta_theta(n, U, v, theta)
    assert got.value == pytest.approx(ref, rel=1e-10)
    # the error estimate is honest: the actual error is below it (plus a rounding floor)
    assert abs(got.value - ref) <= got.error + 1e-15 * abs(ref)
    assert got.error <= 1e-10 * abs(ref)


@pytest.mark.parametrize("h0, v", [(10.0, 1.0), (1.0, 0.1), (0.1, 10.0)])
def test_finite_layer_against_independent_quadrature(h0, v):
    mp.mp.dps = 30

    def k(q):
        x = q * h0
        return (mp.sinh(2 * x) - 2 * x) / (mp.cosh(2 * x) + 2 * x * x + 1) / (2 * q)

    got = theory(substrate=Layer(h0)).delta_theta(v)
    ref = reference_delta_theta(0.5, 10.0, v, k=k)
    assert got.value == pytest.approx(ref, rel=1e-10)


def test_thick_layer_tends_to_half_space():
    half = theory().delta_theta(1.0).value
    devs = [abs(theory(substrate=Layer(h)).delta_theta(1.0).value - half) / half for h in (1e2, 1e3, 1e4)]
    assert devs[0] > devs[1] > devs[2]
    assert devs[2] < 1e-3
    # the small-speed coefficient of the layer (a quadrature) tends to the half-space closed form
    c_half = theory().asymptote_coefficient().value
    c_layer = theory(substrate=Layer(1e5)).asymptote_coefficient().value
    assert c_layer == pytest.approx(c_half, rel=1e-3)


def test_thin_layer_height_spectrum_is_thin_film():
    """For q h0 ≪ 1 the layer's h̃ = f/(Υq² + μ/k) has the thin-film kernel k = q² h0³/3."""
    h0, v, n = 0.01, 3.0, 0.5
    t = theory(n, 10.0, substrate=Layer(h0))
    q = np.array([1e-4, 1e-3, 1e-2, 1e-1])
    mu = 1 + (-1j * q * v) ** n
    film = 1.0 / (10.0 * q * q + 3 * mu / (q * q * h0**3))
    rel = np.abs(t.height_spectrum(q, v) / film - 1)
    assert np.all(rel < 2 * (q * h0) ** 2)  # first correction of k is O((q h0)²)
    assert rel[-1] > 1e-7  # and it is there: the comparison can fail


def test_thin_layer_delta_theta_tends_to_thin_film():
    """Δθ on ever thinner layers approaches the thin-film Δθ; the gap closes like a power of h0.

    The gap comes from wavenumbers q ≳ 1/h0, where a layer is no thin film: the exact
    integrand keeps its q^{n−2} tail, worth ~ h0^{1−n}, against the film's ~ h0^{1/2} terms.
    """
    gaps = []
    hs = (0.03, 0.003, 0.0003)
    for h0 in hs:
        got = theory(substrate=Layer(h0)).delta_theta(1.0).value
        film = reference_delta_theta(0.5, 10.0, 1.0, k=lambda q, h0=h0: q * q * mp.mpf(h0) ** 3 / 3)
        gaps.append(abs(got - film) / film)
    rates = [math.log10(a / b) for a, b in zip(gaps, gaps[1:])]
    assert all(0.25 < r < 0.6 for r in rates), rates
    assert gaps[-1] < 0.1


def test_small_speed_asymptote_is_approached_at_the_expected_order():
    """Δθ / asymptote − 1 ∝ v^n: the first correction is one more power of the modulus (qv)^n."""
    for n, U in ((0.3, 4.0), (0.5, 10.0), (0.8, 1.0)):
        t = theory(n, U)
        vs = [1e-4, 1e-6, 1e-8]
        devs = [abs(t.delta_theta(v).value / t.delta_theta_asymptote(v) - 1) for v in vs]
        order = math.log(devs[1] / devs[2]) / math.log(vs[1] / vs[2])
        assert order == pytest.approx(n, abs=0.01)
        assert devs[-1] < 0.01


def test_layer_asymptote_matches_small_speed_limit():
    t = theory(substrate=Layer(2.0))
    v = 1e-7
    assert t.delta_theta(v).value / t.delta_theta_asymptote(v) == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("v", [1e-3, 1.0, 1e3, -5.0])
def test_dissipation_balance(v):
    """Δθ_P = P / (γ v sin θ) from the dissipated power equals Δθ (seed's proof of Neumann's law)."""
    t = theory(0.6, 3.0, math.radians(70))
    dth, dthp = t.delta_theta(v), t.delta_theta_dissipation(v)
    assert dthp.value == pytest.approx(dth.value, rel=1e-11)
    lay = theory(0.6, 3.0, math.radians(70), Layer(0.5))
    assert lay.delta_theta_dissipation(v).value == pytest.approx(lay.delta_theta(v).value, rel=1e-11)


@settings(max_examples=40, deadline=None)
@given(
    n=st.floats(0.05, 0.95),
    U=st.floats(0.6, 1e3),
    v=st.floats(1e-5, 1e5),
)
def test_odd_in_speed_positive_when_advancing_and_increasing(n, U, v):
    t = theory(n, U)
    a, b = t.delta_theta(v).value, t.delta_theta(-v).value
    assert a > 0
    assert b == -a
    assert t.delta_theta(2 * v).value > a


def test_solve_point_outputs():
    t = theory(0.5, 10.0, math.radians(80))
    p = t.solve(1.0)
    assert p.success and p.status == Status.CONVERGED
    d = t.delta_theta(1.0).value
    f = math.sin(math.radians(80))
    fr, re = p.front, p.rear
    assert fr.theta == pytest.approx(math.radians(80) + d, rel=1e-15)
    assert re.theta == pytest.approx(math.radians(80) - d, rel=1e-15)
    # rigid Neumann triangle: Δθ = Δφ_rot exactly, θ_S = π − f/Υ at every speed
    assert fr.delta_rotation == fr.delta_theta and re.delta_rotation == re.delta_theta
    assert fr.rotation == pytest.approx(-(fr.phi_minus + fr.phi_plus) / 2, abs=1e-16)
    assert re.rotation == pytest.approx((re.phi_minus + re.phi_plus) / 2, abs=1e-16)
    for line in (fr, re):
        assert line.theta_s == pytest.approx(math.pi - (line.phi_minus - line.phi_plus), abs=1e-15)
        assert line.theta_s == pytest.approx(math.pi - f / 10.0, abs=1e-15)
        assert math.isnan(line.eps_minus) and math.isnan(line.eps_plus)
    # the rear line at v is the mirror image of the front line at −v
    mirror = t.solve(-1.0)
    assert re.delta_theta == pytest.approx(mirror.front.delta_theta, rel=1e-15)
    assert re.phi_minus == pytest.approx(-mirror.front.phi_plus, rel=1e-15)
    assert re.phi_plus == pytest.approx(-mirror.front.phi_minus, rel=1e-15)


def test_static_point_and_refusals():
    p = theory().solve(0.0)
    assert p.success and p.front.delta_theta == 0.0 and p.front.theta == pytest.approx(math.pi / 2)
    # Young angle 0 (printed asymmetric scene): no contact line at all
    q = theory(theta=0.0).solve(1.0)
    assert q.status == Status.NO_SOLUTION and "no contact line" in q.message
    assert math.isnan(q.front.delta_theta) and math.isnan(q.rear.theta)
    # a receding angle driven below 0: reported, never written as a number
    r = theory(0.5, 0.4, math.radians(10)).solve(100.0)
    assert r.status == Status.NO_SOLUTION and "receding" in r.message
    assert math.isnan(r.rear.theta)


# ---------------------------------------------------------------------------
# profiles
# ---------------------------------------------------------------------------

def test_static_profile_closed_form():
    """v = 0 on a half-space: φ(x) = −(f/πΥ)[Ci(ax) sin(ax) − (Si(ax) − π/2) cos(ax)], a = 2/Υ, x > 0."""
    U, f = 10.0, 1.0
    a = 2.0 / U
    x = np.array([0.01, 0.3, 2.0, 7.0, 25.0])
    si, ci = sici(a * x)
    exact = -(f / (math.pi * U)) * (ci * np.sin(a * x) - (si - math.pi / 2) * np.cos(a * x))
    prof = theory(0.5, U).profile(0.0, np.concatenate([-x, x]))
    np.testing.assert_allclose(prof.phi[x.size:], exact, atol=1e-9)
    np.testing.assert_allclose(prof.phi[: x.size], -exact, atol=1e-9)  # static ridge is symmetric
    np.testing.assert_allclose(prof.h[: x.size], prof.h[x.size:], atol=1e-9)
    assert prof.phi_plus == pytest.approx(-f / (2 * U)) and prof.phi_minus == pytest.approx(f / (2 * U))


def _reference_profile(n, U, v, x):
    """φ(x) and h(x) − h(0) of h̃ = f/(Υq² + 2|q| μ(−qv)), f = 1, by mpmath: tanh-sinh on
    [0, 1] split at decades (the q^n endpoint of the rheology), oscillatory quadrature beyond."""
    mp.mp.dps = 20
    n, U, v, x = mp.mpf(n), mp.mpf(U), mp.mpf(v), mp.mpf(x)

    def hh(q):
        return 1 / (U * q * q + 2 * q * (1 + (-1j * q * v) ** n))

    near = [0] + [mp.mpf(10) ** k for k in range(-12, 1)]
    fphi = lambda q: (q * hh(q) * mp.expj(q * x)).imag  # noqa: E731
    fh = lambda q: (hh(q) * (mp.expj(q * x) - 1)).real  # noqa: E731
    phi = -(mp.quad(fphi, near) + mp.quadosc(fphi, [1, mp.inf], omega=abs(x))) / mp.pi
    h = (mp.quad(fh, near) + mp.quadosc(lambda q: (hh(q) * mp.expj(q * x)).real, [1, mp.inf], omega=abs(x))
         - mp.quad(lambda q: hh(q).real, [1, 10, 100, mp.inf])) / mp.pi
    return float(phi), float(h)


@pytest.mark.parametrize("x", [-3.0, -0.2, 0.5, 6.0])
def test_moving_profile_against_oscillatory_quadrature(x):
    t = theory(0.5, 10.0)
    prof = t.profile(10.0, np.array([x]))
    phi_ref, h_ref = _reference_profile(0.5, 10.0, 10.0, x)
    assert prof.phi[0] == pytest.approx(phi_ref, abs=1e-8)
    assert prof.h[0] == pytest.approx(h_ref, abs=1e-8)
    assert prof.phi_error[0] < 1e-8 and prof.h_error[0] < 1e-8


def test_profile_one_sided_limits_and_slope():
    t = theory(0.5, 10.0)
    v = 10.0
    x = np.array([-1e-6, 1e-6])
    prof = t.profile(v, x)
    # φ − φ± ∝ |x|^{1−n} near the tip
    assert prof.phi[0] == pytest.approx(prof.phi_minus, abs=5e-4)
    assert prof.phi[1] == pytest.approx(prof.phi_plus, abs=5e-4)
    # h' = φ: centred difference of h against φ
    xs = np.array([2.0 - 1e-3, 2.0, 2.0 + 1e-3])
    p = t.profile(v, xs)
    assert (p.h[2] - p.h[0]) / 2e-3 == pytest.approx(p.phi[1], abs=1e-6)


def quadpack_profile(qh, x, f, U, breaks):
    """φ(x), h(x) − h(0) of the spectrum q h̃ = qh(q) (a scalar function) by QUADPACK, the kink
    f q/Υ(q² + a²), a = 2/Υ, subtracted as in docs/method.md ("Profiles"): plain quad with the kernel
    below 10/|x|, split at the break points there; QAWO (weight sin or cos) between the break points above and then by
    decades until |integrand|/|x| < 1e-17; the −1 of cos qx − 1 above 10/|x| by plain quad over
    decades. No QAWF: below 1e-11 its results drift with epsabs while its estimates stay at 1e-17.
    Returns φ, h and the sum of QUADPACK's error estimates (and of the bound on what is left out)."""
    from scipy import integrate

    a = 2.0 / U
    ax, sx = abs(x), math.copysign(1.0, x)
    funs = {  # name: (integrand, weight)
        "rs": (lambda q: qh(q).real - f * q / (U * (q * q + a * a)), "sin"),
        "rc": (lambda q: qh(q).imag, "cos"),
        "g2": (lambda q: qh(q).real / q - f / (U * (q * q + a * a)), "cos"),
        "s2": (lambda q: qh(q).imag / q, "sin"),
    }
    q_osc = 10.0 / ax
    low = [0.0] + sorted(b for b in breaks if b < q_osc) + [q_osc]
    high = [q_osc] + sorted(b for b in breaks if b > q_osc)
    decades = q_osc * 10.0 ** np.arange(0, 31)
    opts = dict(epsabs=1e-15, epsrel=1e-14, limit=500)
    val, err = {}, 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        for name, (g, wt) in funs.items():
            kern = (lambda q: math.sin(q * ax)) if wt == "sin" else (
                (lambda q: -2.0 * math.sin(0.5 * q * ax) ** 2) if name == "g2" else (lambda q: math.cos(q * ax)))
            parts = [integrate.quad(lambda q: g(q) * kern(q), lo, hi, **opts) for lo, hi in zip(low[:-1], low[1:])]
            parts += [integrate.quad(g, lo, hi, weight=wt, wvar=ax, **opts) for lo, hi in zip(high[:-1], high[1:])]
            far = high[-1]
            while abs(g(far)) / ax > 1e-17 or far < 10.0 * high[-1]:
                parts.append(integrate.quad(g, far, 10.0 * far, weight=wt, wvar=ax, **opts))
                far *= 10.0
            parts.append((0.0, 2.0 * abs(g(far)) / ax))
            if name == "g2":
                parts += [(-r[0], r[1]) for r in (integrate.quad(g, lo, hi, **opts)
                                                  for lo, hi in zip(decades[:-1], decades[1:]))]
            val[name] = sum(p[0] for p in parts)
            err += sum(p[1] for p in parts)
    e = math.exp(-a * ax)
    phi = -(sx * val["rs"] + val["rc"]) / math.pi - 0.5 * f / U * sx * e
    h = (val["g2"] - sx * val["s2"]) / math.pi + 0.25 * f * (e - 1.0)
    return phi, h, err / math.pi


def assert_profile_matches(prof, refs, tol):
    """Each (φ, h, error) of ``refs`` against the profile's point: within tol, and within the
    profile's own error estimate plus the reference's (an honest estimate)."""
    for i, (phi, h, err) in enumerate(refs):
        assert prof.phi[i] == pytest.approx(phi, abs=tol) and prof.h[i] == pytest.approx(h, abs=tol), (i, prof.x[i])
        assert abs(prof.phi[i] - phi) <= prof.phi_error[i] + err, (i, prof.x[i], prof.phi[i] - phi, prof.phi_error[i])
        assert abs(prof.h[i] - h) <= prof.h_error[i] + err, (i, prof.x[i], prof.h[i] - h, prof.h_error[i])


def test_static_profile_and_height_closed_forms_to_rounding():
    """v = 0 on a half-space, u = a|x|: φ as above and, its integral, h(x) − h(0) =
    −(f/πΥa)[ln u + γ − Ci(u) cos u − (Si(u) − π/2) sin u]; at 400 points of a sweep's grid."""
    U, f = 0.375, math.sin(math.radians(105.0))
    a = 2.0 / U
    x = 3.0 * np.sinh(4.0 * np.linspace(-1.0, 1.0, 400)) / math.sinh(4.0)
    u = a * np.abs(x)
    si, ci = sici(u)
    phi = -np.sign(x) * (f / (math.pi * U)) * (ci * np.sin(u) - (si - math.pi / 2) * np.cos(u))
    h = -(f / (math.pi * U * a)) * (np.log(u) + np.euler_gamma - ci * np.cos(u) - (si - math.pi / 2) * np.sin(u))
    prof = theory(0.5, U, math.radians(105.0)).profile(0.0, x)
    assert prof.status == Status.CONVERGED
    np.testing.assert_allclose(prof.phi, phi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(prof.h, h, rtol=0, atol=1e-12)
    assert np.all(np.abs(prof.phi - phi) <= prof.phi_error + 1e-15)
    assert np.all(np.abs(prof.h - h) <= prof.h_error + 1e-15)


@pytest.mark.parametrize("n, U, substrate, v", [(0.5, 10.0, HalfSpace(), 1e-3), (0.58, 0.375, HalfSpace(), 1.0),
                                                 (0.58, 0.375, HalfSpace(), 100.0), (0.9, 300.0, HalfSpace(), 0.3),
                                                 (0.7, 3.0, Layer(0.5), 10.0)])
def test_moving_profile_against_quadpack(n, U, substrate, v):
    """The vectorised profile (fixed Gauss–Legendre and Filon rules) against QUADPACK on the same
    Fourier integrals, to 1e-12 (the default epsabs is 1e-10), at points from the line to the window."""
    t = theory(n, U, 1.3, substrate)
    f = math.sin(1.3)
    w = 6.0 * t.ridge_size()
    x = np.array([-w, -0.3 * w, -1e-3 * w, 2e-3 * w, 0.05 * w, w])
    prof = t.profile(v, x)
    assert prof.status == Status.CONVERGED and prof.message == "converged"

    def qh(q):
        K = substrate.factor(q)
        return f * K / (K * U * q + 2.0 * (1.0 + (-1j * q * v) ** n))

    breaks = sorted({10.0**k for k in range(-12, 6)} | {s for s in t.scales(v) if s > 0})
    assert_profile_matches(prof, [quadpack_profile(qh, xi, f, U, breaks) for xi in x], 1e-12)


def test_profile_error_estimate_and_status():
    """The estimate is reported per point; asked for less than rounding allows, the profile says so."""
    t = theory(0.5, 10.0)
    x = np.linspace(-30.0, 30.0, 61)   # x = 0 among them: no angle there, h(0) = 0
    prof = t.profile(1.0, x)
    assert prof.status == Status.CONVERGED
    assert math.isnan(prof.phi[30]) and prof.h[30] == 0.0
    others = np.arange(x.size) != 30
    assert np.all(prof.phi_error[others] > 0.0) and np.all(prof.phi_error < 1e-10) and np.all(prof.h_error < 1e-10)
    tight = t.profile(1.0, x, epsabs=1e-19)
    assert tight.status == Status.NOT_CONVERGED and "profile quadrature error" in tight.message
    np.testing.assert_allclose(tight.phi[others], prof.phi[others], rtol=0, atol=1e-13)
