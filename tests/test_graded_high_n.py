"""The graded mesh as n → 1 (GradedMesh.enriched): the enriched first panels' kernel entries against
high-precision quadrature, the enriched tip against the deep polynomial one where both fit in a double,
the estimates against a finer mesh at n = 0.97, and the scene's choice of discretisation up to
GRADED_N_MAX."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softridge_cli.nonlinear.graded import GradedLine, GradedMesh, GradedSolver, graded_point
from softridge_cli.nonlinear.graded.mesh import TIP_FLOOR


def test_enriched_tip_entries_against_high_precision_quadrature():
    # the elastic and each sign's viscous matrix in the rows and columns of the enriched first panels
    # (their nodes at x = ±x_min (|ξ|/x_min)^{1/(1−n)}, the rows times dx/dξ, the basis polynomial in ξ)
    # against 16-digit quadrature of ∫ (K(X − s) − K(X)) L_k ds, written in ξ for the first panels'
    # sources, relative to the row's largest entry
    import mpmath as mp
    from scipy.special import gamma

    mp.mp.dps = 16
    n = 0.97
    line = GradedLine(n, 10.0, 10.0, GradedMesh(decades_far=3.0))
    assert line.enriched
    line.set_velocity(1.0)
    p, M = line.mesh.nodes, line.size
    k0 = line.panels // 2 - 1
    first = list(range(k0 * p, (k0 + 2) * p))
    x_min = mp.mpf(line.edges[k0 + 2])
    cos = mp.cos(mp.pi * n)
    kernels = {"elastic": (line._elastic, -1.0 / math.pi, lambda u: mp.log(abs(u))),
               "v > 0": (line._viscous(True), gamma(n) / math.pi, lambda u: abs(u) ** -n * (1 if u > 0 else cos)),
               "v < 0": (line._viscous(False), gamma(n) / math.pi, lambda u: abs(u) ** -n * (1 if u < 0 else cos))}

    def where(i):   # a node's true place
        xi = mp.mpf(line.x[i])
        return mp.sign(xi) * x_min * (abs(xi) / x_min) ** (1 / (1 - mp.mpf(n))) if i in first else xi

    rows = [first[0], first[7], first[7] + 2, M - 3]
    for name, (A, c, K) in kernels.items():
        for i in rows:
            X = where(i)
            scale = mp.mpf(line._c_rows[i]) if i in first else 1
            cols = [first[0], first[3], first[5], first[6], first[0] - 3, first[-1] + 2]
            for col in cols:
                b, k = divmod(col, p)
                cen, h = mp.mpf(line.centre[b]), mp.mpf(line.half[b])
                coef = [mp.mpf(a) for a in line._vinv[:, k]]
                L = lambda s: sum(a * ((s - cen) / h) ** m for m, a in enumerate(coef))
                if col in first:   # in ξ: s = ±x_min (|ξ|/x_min)^{1/(1−n)}, ds φ′ = dξ dφ/dξ
                    y = lambda xi: mp.sign(xi) * x_min * (abs(xi) / x_min) ** (1 / (1 - mp.mpf(n)))
                    f = lambda xi: (K(X - y(xi)) - K(X)) * L(xi)
                else:
                    f = lambda s: (K(X - s) - K(X)) * L(s)
                lo, hi = cen - h, cen + h
                inside = [mp.mpf(line.x[i])] if (i in first) == (col in first) and lo < line.x[i] < hi else []
                exact = c * mp.quad(f, [lo, *inside, hi]) * scale
                assert abs(A[i, col] - float(exact)) <= 1e-9 * np.abs(A[i]).max(), (name, i, col)


def _solved(n, U, mesh):
    s = GradedSolver(n, U, U, mesh)
    assert s.prepare() is None
    return s


def test_enriched_tip_agrees_with_the_deep_polynomial_tip():
    # n = 0.75, Υ = 2γ, 0.3 v*: the enriched first panel ending at 1e-14 against the polynomial one at
    # 10^(−8/(1−n)) = 1e-32 (the cusp's content below it a part in 1e8): 1.3e-9 apart, 5e-4 of their
    # estimates; a polynomial one at 1e-14 misses the cusp below it, 1e-14^0.25 = 3e-4 of it, 2.6e-5
    n, U = 0.75, 2.0
    enriched = GradedMesh(v_max=1.0, enrich=True, decades_far=5.0)
    assert enriched.x_min(n, U) == 1e-14
    values = {}
    for key, mesh in (("enriched", enriched), ("deep", GradedMesh(v_max=1.0, decades_far=5.0)),
                      ("shallow", GradedMesh(v_max=1.0, decades_far=5.0, tip_digits=3.5))):
        pt = graded_point(_solved(n, U, mesh), 0.3)
        assert pt.success, pt.message
        values[key] = pt.front
    e, d, sh = values["enriched"], values["deep"], values["shallow"]
    assert abs(e.delta_theta - d.delta_theta) <= 0.01 * (e.delta_theta_error + d.delta_theta_error)
    assert abs(e.delta_theta - d.delta_theta) < 1e-7 * e.delta_theta
    assert abs(sh.delta_theta - d.delta_theta) > 1e3 * abs(e.delta_theta - d.delta_theta)
    assert abs(sh.delta_theta - d.delta_theta) <= sh.delta_theta_error   # (its tip share says so)


def test_estimates_at_n_097_hold_against_a_mesh_twice_as_fine():
    # n = 0.97, Υ = 30γ, ±0.3 v*: the stored values of levels 1 and 2 panels per decade against those of
    # 2 and 4, within their estimates (the tip's share included), each line's
    n, U = 0.97, 30.0
    got = {}
    for pd in (1, 2):
        s = _solved(n, U, GradedMesh(v_max=1.0, per_decade=pd, decades_far=4.0))
        got[pd] = graded_point(s, 0.3)
        assert got[pd].success, got[pd].message
    coarse, fine = got[1], got[2]
    for line in ("front", "rear"):
        c, f = getattr(coarse, line), getattr(fine, line)
        assert abs(c.delta_theta - f.delta_theta) <= c.delta_theta_error
        assert abs(c.theta_s - f.theta_s) <= c.theta_s_error
        assert f.delta_theta_error < 0.3 * c.delta_theta_error   # the finer mesh's estimate: smaller
    assert coarse.front.delta_theta == pytest.approx(-coarse.rear.delta_theta, rel=1e-12)


def test_an_enriched_tip_stays_in_doubles_as_n_goes_to_one():
    # x_min from the tip's expansion parameter, no deeper than a first node at TIP_FLOOR: at n = 0.99
    # the polynomial panel's 10^(−8/(1−n)) = 1e-800 is no double, the enriched panel's nodes are
    for n, U, v in ((0.97, 1.0, 100.0), (0.99, 10.0, 1.0), (0.99, 1.0, 100.0)):
        mesh = GradedMesh(v_max=v)
        line = GradedLine(n, U, U, mesh)
        assert line.enriched and np.all(np.isfinite(line.x))
        assert np.abs(line._tip_x).min() >= TIP_FLOOR * (1.0 - 1e-9)
        assert line.edges[line.panels // 2 + 1] == mesh.x_min(n, U) <= 1e-14
    assert GradedMesh().x_min(0.5) == 1e-16 and not GradedMesh().enriched(0.95) and GradedMesh().enriched(0.96)
    assert not GradedMesh(thickness=3.0).enriched(0.97)


def test_auto_sends_n_up_to_graded_n_max_to_the_graded_mesh():
    from dataclasses import replace

    from softridge_cli.scene import GRADED_N_MAX, load_scenes
    from tests.scenes import scene_toml
    import tempfile, pathlib

    with tempfile.TemporaryDirectory() as d:
        f = pathlib.Path(d) / "s.toml"
        f.write_text(scene_toml("lc", velocity=("values = [0.0, 1.0]",),
                                extra='[solver]\nmethod = "nonlinear"\ntolerance = 1e-4\n'))
        scene = load_scenes(f)[0]
    assert replace(scene, n=GRADED_N_MAX).nonlinear_discretisation == "graded"
    assert replace(scene, n=0.5 * (GRADED_N_MAX + 1.0)).nonlinear_discretisation == "periodic"


def test_above_0_95_only_constant_tensions_on_a_half_space_take_the_graded_mesh(tmp_path):
    # the enriched tip is the constant-tension half-space's; a strain line or a layer keeps the polynomial
    # first panel, 10^(-8/(1-n)) deep (1e-267 at 0.97): such scenes stay on the periodic grid, and asking for
    # "graded" is refused with the limit that applies
    from dataclasses import replace

    from softridge_cli.scene import GRADED_N_PLAIN, SceneError, load_scenes
    from softridge_cli.surfaces import SurfaceEnergy
    from tests.scenes import scene_toml

    f = tmp_path / "s.toml"
    f.write_text(scene_toml("lc", velocity=("values = [0.0, 1.0]",),
                            extra='[solver]\nmethod = "nonlinear"\ntolerance = 1e-4\n'))
    scene = load_scenes(f)[0]
    n = 0.96
    assert replace(scene, n=n).nonlinear_discretisation == "graded"
    assert replace(scene, n=n, thickness=1e-3).nonlinear_discretisation == "periodic"
    strained = SurfaceEnergy(10.0, 0.0, 1.0)
    assert replace(scene, n=n, sv=strained, sl=strained).nonlinear_discretisation == "periodic"
    assert replace(scene, n=GRADED_N_PLAIN, thickness=1e-3).nonlinear_discretisation == "graded"
    f.write_text(scene_toml("lc", sv="[10.0, 0.0, 1.0]", velocity=("values = [0.0, 1.0]",),
                            extra='[solver]\nmethod = "nonlinear"\ndiscretisation = "graded"\n').replace(
                                "n = 0.5", f"n = {n}"))
    with pytest.raises(SceneError, match=r'"graded" needs n <= 0.95 here'):
        load_scenes(f)
