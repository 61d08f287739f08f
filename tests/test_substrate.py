"""The layer's surface Green's tensor against a boundary-value solve of incompressible elasticity
written here (Stokes-like equations μ∇²u = ∇p, ∇·u = 0 in 0 < y < h₀, u = 0 on the rigid base,
tractions on the surface), its limits (half-space, thin film), reciprocity and the linear theory's
k(q) (docs/model.md, "Linear theory")."""

from __future__ import annotations

import numpy as np
import pytest

from softridge_cli.substrate import HalfSpace, Layer


def boundary_value_compliance(q: float, h: float) -> np.ndarray:
    """2|q| μ × (ũ_x, ũ_y)(surface) per unit (σ̃_x, σ̃_y), μ = 1, from the general solution
    V = (A + By)e^{qy} + (C + Dy)e^{−qy} of (D² − q²)²V = 0, U = iV'/q (incompressibility),
    P = (U'' − q²U)/(iq) (x momentum), σ_xy = U' + iqV, σ_yy = −P + 2V'; base at y = 0."""
    def fields(y):
        E, F = np.exp(q * y), np.exp(-q * y)
        basis = np.array([(E, q * E, q**2 * E, q**3 * E),
                          (y * E, E + q * y * E, 2 * q * E + q**2 * y * E, 3 * q**2 * E + q**3 * y * E),
                          (F, -q * F, q**2 * F, -q**3 * F),
                          (y * F, F - q * y * F, -2 * q * F + q**2 * y * F, 3 * q**2 * F - q**3 * y * F)],
                         dtype=complex)
        V, V1, V2, V3 = basis.T
        U, U1, U2 = 1j * V1 / q, 1j * V2 / q, 1j * V3 / q
        P = (U2 - q * q * U) / (1j * q)
        return U, V, U1 + 1j * q * V, -P + 2 * V1
    U0, V0, _, _ = fields(0.0)
    Uh, Vh, Sx, Sy = fields(h)
    M = np.array([U0, V0, Sx, Sy])
    G = np.empty((2, 2), dtype=complex)
    for j, rhs in enumerate(([0, 0, 1, 0], [0, 0, 0, 1])):
        c = np.linalg.solve(M, np.array(rhs, dtype=complex))
        G[:, j] = (Uh @ c, Vh @ c)
    return 2.0 * abs(q) * G


def tensor_matrix(sub, q: float) -> np.ndarray:
    kxx, kyy, kc = (float(a[0]) for a in sub.tensor(np.array([q])))
    s = np.sign(q)
    return np.array([[kxx, 1j * s * kc], [-1j * s * kc, kyy]])


@pytest.mark.parametrize("q,h", [(1.0, 0.03), (1.0, 0.3), (1.0, 1.0), (2.0, 1.5), (-1.0, 1.0), (0.7, 6.0),
                                 (3.0, 0.4)])
def test_the_tensor_solves_the_layer_boundary_value_problem(q, h):
    assert np.allclose(tensor_matrix(Layer(h), q), boundary_value_compliance(q, h), rtol=1e-9, atol=1e-12)


def test_the_normal_entry_is_models_k():
    # docs/model.md, "Linear theory": k(q) = [sinh(2qh) − 2qh] / [cosh(2qh) + 2(qh)² + 1] / (2q)
    h = 0.8
    q = np.geomspace(1e-3, 40.0, 60)
    kyy = Layer(h).tensor(q)[1]
    model = (np.sinh(2 * q * h) - 2 * q * h) / (np.cosh(2 * q * h) + 2 * (q * h) ** 2 + 1) / (2 * q)
    assert np.allclose(kyy / (2 * q), model, rtol=1e-12)
    assert np.array_equal(kyy, Layer(h).compliance_factor(q))


def test_thick_layers_tend_to_the_half_space_and_thin_ones_to_the_film_laws():
    q = np.geomspace(1e-6, 1e3, 200)
    kxx, kyy, kc = Layer(1.0).tensor(q)
    thick = q > 20.0
    assert np.allclose(kxx[thick], 1.0, atol=1e-14) and np.allclose(kyy[thick], 1.0, atol=1e-14)
    assert np.all(kc[thick] < 1e-14) and np.all(np.isfinite(kxx))
    thin = q < 1e-3   # Q → 0: shear of a film u_x = h σ_x/μ, lubrication u_y = q²h³σ_y/3μ, coupling qh²/2μ
    assert np.allclose(kxx[thin] / (2 * q[thin]), 1.0, rtol=1e-5)
    assert np.allclose(kyy[thin] / (2 * q[thin] ** 3 / 3), 1.0, rtol=1e-5)
    assert np.allclose(kc[thin] / q[thin] ** 2, 1.0, rtol=1e-5)
    one, one2, zero = HalfSpace().tensor(q)
    assert np.all(one == 1.0) and np.all(one2 == 1.0) and np.all(zero == 0.0)


def test_reciprocity_and_positive_dissipation():
    # Hermitian in Fourier space (the real-space tensor G_ij(x) = G_ji(−x)) and positive definite
    for h in (0.03, 1.0, 30.0):
        for q in (-5.0, -0.2, 0.01, 0.5, 4.0):
            K = tensor_matrix(Layer(h), q)
            assert np.allclose(K, K.conj().T, atol=0)
            assert np.all(np.linalg.eigvalsh(K) > 0)
            assert np.allclose(tensor_matrix(Layer(h), -q), K.T, atol=0)
