"""Rheology, surface energies and substrate kernels against closed forms and limits."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from softridge_cli.rheology import PowerLawGel
from softridge_cli.substrate import HalfSpace, Layer
from softridge_cli.surfaces import SurfaceEnergy, neumann_triangle_closes, young_angle

exponents = st.floats(min_value=0.01, max_value=0.99)
freqs = st.floats(min_value=1e-6, max_value=1e6)


@given(exponents, freqs)
def test_modulus_parts_and_causal_symmetry(n, w):
    gel = PowerLawGel(n)
    mu = complex(gel.modulus(w))
    assert mu.real == pytest.approx(1 + w**n * math.cos(n * math.pi / 2), rel=1e-12)
    assert mu.imag == pytest.approx(w**n * math.sin(n * math.pi / 2), rel=1e-12)
    assert complex(gel.modulus(-w)) == pytest.approx(mu.conjugate(), rel=1e-12)
    assert float(gel.storage(w)) == pytest.approx(mu.real, rel=1e-12)
    assert float(gel.loss(w)) == pytest.approx(mu.imag, rel=1e-12)
    assert float(gel.loss(-w)) == pytest.approx(-mu.imag, rel=1e-12)


@pytest.mark.parametrize("n", [0.0, 1.0, 1.3, -0.1])
def test_exponent_outside_unit_interval_refused(n):
    with pytest.raises(ValueError, match="not integrable"):
        PowerLawGel(n)


coef = st.floats(min_value=-20, max_value=20)


@given(coef, coef, coef, st.floats(min_value=-0.5, max_value=0.5))
def test_shuttleworth_stress_is_derivative_of_total_energy(g0, g1, g2, eps):
    """Υ = d[(1+ε)γ(ε)]/dε and dΥ/dε, checked by a centred difference of the energy per reference area."""
    s = SurfaceEnergy(g0, g1, g2)
    total = lambda e: (1 + e) * float(s.energy(e))  # noqa: E731
    h = 1e-5
    fd = (total(eps + h) - total(eps - h)) / (2 * h)
    assert float(s.stress(eps)) == pytest.approx(fd, abs=1e-7 * (1 + abs(fd)))
    fd2 = (float(s.stress(eps + h)) - float(s.stress(eps - h))) / (2 * h)
    assert float(s.stress_derivative(eps)) == pytest.approx(fd2, abs=1e-6 * (1 + abs(fd2)))
    assert float(s.chemical_potential(eps)) == pytest.approx((1 + eps) ** 2 * (g1 + g2 * eps), abs=1e-12)


def test_shuttleworth_flags_and_constant_stress():
    assert not SurfaceEnergy(10.0).has_shuttleworth
    assert float(SurfaceEnergy(10.0).stress(0.3)) == 10.0
    assert SurfaceEnergy(5, 5, 10).has_shuttleworth
    assert float(SurfaceEnergy(5, 5, 10).stress(0.0)) == 10.0


def test_young_angle_and_neumann_triangle():
    assert young_angle(SurfaceEnergy(5.5), SurfaceEnergy(5.0)) == pytest.approx(math.pi / 3)
    assert young_angle(SurfaceEnergy(5.5), SurfaceEnergy(4.5)) == pytest.approx(0.0)
    assert young_angle(SurfaceEnergy(3.0), SurfaceEnergy(1.0)) is None
    assert neumann_triangle_closes(10, 10, 1)
    assert not neumann_triangle_closes(0.375, 0.375, 1)  # PDMS-water fit: 27 + 27 < 72 mN/m
    assert not neumann_triangle_closes(11, 9, 1)  # printed asymmetric scene at zero strain: 11 > 9 + 1
    assert neumann_triangle_closes(11, 10, 1) and not neumann_triangle_closes(11, 9.9, 1)


def _layer_factor_mp(x):
    x = mp.mpf(x)
    return (mp.sinh(2 * x) - 2 * x) / (mp.cosh(2 * x) + 2 * x * x + 1)


@pytest.mark.parametrize("x", [1e-8, 1e-3, 0.1, 0.4999, 0.5, 0.5001, 1.0, 3.0, 20.0, 400.0])
def test_layer_factor_matches_extended_precision(x):
    mp.mp.dps = 40
    K = float(Layer(1.0).compliance_factor(np.array([x]))[0])
    assert K == pytest.approx(float(_layer_factor_mp(x)), rel=1e-14)
    assert Layer(1.0).factor(x) == pytest.approx(K, rel=1e-15)


def test_layer_limits():
    h0 = 2.0
    q = np.logspace(-6, -3, 7)
    # thin layer: k -> q^2 h0^3 / 3
    np.testing.assert_allclose(Layer(h0).compliance(q), q**2 * h0**3 / 3, rtol=1e-5)
    # thick layer: k -> 1/(2|q|) of the half-space
    q = np.logspace(2, 5, 7)
    np.testing.assert_allclose(Layer(h0).compliance(q), HalfSpace().compliance(q), rtol=1e-14)
    np.testing.assert_allclose(Layer(h0).compliance(-q), Layer(h0).compliance(q))
    with pytest.raises(ValueError):
        Layer(0.0)


def test_the_chemical_potential_roots_are_every_strain_of_that_potential():
    from softridge_cli.surfaces import SurfaceEnergy

    s = SurfaceEnergy(5.5, 5.5, 10.0)   # μ(ε) = (1+ε)²(5.5 + 10ε): a minimum at ε = −0.7, 1 + ε > 0
    for mu in (6.0, 5.5, 0.0, -0.1, -0.4):
        roots = s.strains_at_potential(mu)
        assert np.all(1.0 + roots > 0.0)
        np.testing.assert_allclose(s.chemical_potential(roots), mu, atol=1e-12)
        # a fine scan finds as many sign changes of μ − mu on (−1, 2)
        eps = np.linspace(-1.0 + 1e-9, 2.0, 300001)
        changes = np.count_nonzero(np.diff(np.sign(s.chemical_potential(eps) - mu)))
        assert roots.size == changes, mu
    # μ ∈ (μ(−0.7), 0) = (−0.135, 0): two admissible strains; above: one; below: none
    assert s.strains_at_potential(-0.1).size == 2 and s.strains_at_potential(5.5).size == 1
    assert s.strains_at_potential(-0.2).size == 0
    assert SurfaceEnergy(1.0).strains_at_potential(0.0).size == 0
