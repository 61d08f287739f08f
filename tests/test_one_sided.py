"""A Shuttleworth effect on one surface only (docs/model.md, decision 19): the one-sided line at rest and
moving away from its passive side against the limit of two-sided scenes computed here, Neumann's balance
and the tip's energy balance at the line, the mirror image, a line moving into its passive side against a
finer mesh, and the refusals."""

import math
from pathlib import Path

import numpy as np
import pytest

from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, GradedStrainLine, OneSidedStrainLine, graded_point
from softridge_cli.nonlinear.isolated import ONE_SIDED_REFUSAL
from softridge_cli.results import Status
from softridge_cli.surfaces import SurfaceEnergy

GAMMA = 0.072                                 # water on PDMS (issue 37), tensions in units of γ
SV = SurfaceEnergy(0.042 / GAMMA)             # constant: the passive side
SL = SurfaceEnergy(0.058 / GAMMA, 0.0, 0.01 / GAMMA)
N = 0.58


@pytest.fixture(scope="module")
def static():
    line = OneSidedStrainLine(N, SL, SV, GradedMesh(v_max=1.0), 2)
    got = line.solve(0.0)
    assert got.success, got.message
    return line, got


def test_static_line_is_the_limit_of_two_sided_ones(static):
    """θ and ε⁻ of the one-sided line against two-sided scenes with γ_SV² → 0, continued from 0.1 γ and
    extrapolated in (γ_SV²)^{1/3} (Aitken on the last three decades), on the same mesh; and the limit's
    μ_SL(ε⁻) against the energy release πA² of the one-sided line's singular passive strain."""
    _, one = static
    state, theta, eps, mu = None, [], [], []
    for k in range(1, 10):
        two = GradedStrainLine(N, SL, SurfaceEnergy(SV.g0, 0.0, 10.0 ** -k), GradedMesh(v_max=1.0), 2)
        got = two.solve(0.0, state)
        assert got.success, got.message
        state = got.state
        theta.append(got.theta), eps.append(got.eps_minus), mu.append(float(SL.chemical_potential(got.eps_minus)))

    def limit(f):
        d1, d2 = f[-2] - f[-3], f[-1] - f[-2]
        aitken = f[-1] + d2 * d2 / (d1 - d2)
        power = f[-1] + d2 * 10 ** (-1 / 3) / (1 - 10 ** (-1 / 3))   # the law (γ²)^{1/3} itself
        return aitken, abs(aitken - power)

    (t_lim, t_err), (e_lim, e_err), (m_lim, m_err) = limit(theta), limit(eps), limit(mu)
    # the limit's spread (7e-6 rad here) and the coarse mesh's error at γ² = 1e-9 (its boundary layer)
    assert abs(one.theta - t_lim) < 3.0 * t_err + 1e-5, (math.degrees(one.theta), math.degrees(t_lim))
    assert abs(one.eps_minus - e_lim) < 3.0 * e_err + 1e-5
    assert abs(math.pi * one.strain_amplitude**2 - m_lim) < 3.0 * m_err + 1e-5
    # and the reading that drops the condition with no singular strain (A = 0) is far off: 118.30 deg
    assert abs(math.degrees(one.theta) - 108.652) < 0.01


def test_neumann_and_energy_balance_at_the_line(static):
    _, got = static
    a, b = SV.g0, float(SL.stress(got.eps_minus))   # the passive side's Υ is γ⁰
    pm, pp, th = got.phi_minus, got.phi_plus, got.theta
    assert abs(a * math.cos(pp) - b * math.cos(pm) - math.cos(th)) < 1e-10
    assert abs(a * math.sin(pp) - b * math.sin(pm) + math.sin(th)) < 1e-10
    assert math.pi * got.strain_amplitude**2 == pytest.approx(float(SL.chemical_potential(got.eps_minus)), abs=1e-12)
    assert math.isnan(got.eps_plus)


def test_mirror_image():
    """Swapping the surfaces of a scene with equal γ⁰ mirrors the line: θ → π − θ, φ^∓ → −φ^±, the same
    strain at the line and the same singular amplitude (a passive side on the left, then on the right)."""
    plain, strained = SurfaceEnergy(5.0), SurfaceEnergy(5.0, 0.0, 10.0)
    sl_only = OneSidedStrainLine(N, strained, plain, GradedMesh(v_max=1.0), 2).solve(0.0)
    sv_only = OneSidedStrainLine(N, plain, strained, GradedMesh(v_max=1.0), 2).solve(0.0)
    assert sl_only.success and sv_only.success
    assert sv_only.theta == pytest.approx(math.pi - sl_only.theta, abs=1e-9)
    assert (sv_only.phi_minus, sv_only.phi_plus) == pytest.approx((-sl_only.phi_plus, -sl_only.phi_minus), abs=1e-9)
    assert sv_only.eps_plus == pytest.approx(sl_only.eps_minus, abs=1e-9)
    assert sv_only.strain_amplitude == pytest.approx(sl_only.strain_amplitude, abs=1e-9)
    assert math.isnan(sv_only.eps_minus)


def test_moving_into_the_passive_side_estimate_brackets_a_finer_mesh():
    """The advancing front line (into the constant SV side) on coarse levels (1 and 2 panels per decade):
    its θ and Δθ estimates contain the 4-panel mesh's values."""
    v = 3e-3
    solver = GradedSolver(N, SV.g0, SL.g0, GradedMesh(per_decade=1, v_max=v), (SV, SL))
    assert solver.prepare() is None
    est = solver.solve(v, lines=("front",)).lines
    fine = OneSidedStrainLine(N, SL, SV, GradedMesh(v_max=v), 4)
    rest = fine.solve(0.0)
    moving = fine.solve(v, rest.state)
    assert rest.success and moving.success, moving.message
    for key, value in (("theta", moving.theta), ("delta_theta", moving.theta - rest.theta)):
        got, error = est["front"][key]
        assert abs(got - value) <= error, (key, got, value, error)
        assert error < 1e-2 * abs(got)   # (a coarse estimate, not a vacuous one)
    assert moving.strain_amplitude == 0.0


def test_moving_away_from_the_passive_side_is_the_limit_of_two_sided_ones():
    """The receding front line (away from the constant SV side) at −1e-4 v* against two-sided scenes with
    γ_SV¹ → 0 (γ_SV² = 0: its stiffness 2γ¹ stays positive under compression), continued from rest: the
    active strain pinned to the root of γ_SL′ (μ_SL(ε⁻) → 0) and the same θ; and no solution, its passive
    strain's limit at the line below −1."""
    v, mesh = -1e-4, GradedMesh(v_max=1.0)
    one = OneSidedStrainLine(N, SL, SV, mesh, 2)
    got = one.solve(v, one.solve(0.0).state)
    assert got.status == Status.NO_SOLUTION and "compressed past zero length" in got.message, got.message
    e0 = float(one.row_plus @ got.state[one.size:2 * one.size])
    assert e0 < -1.0 and f"eps = {e0:.4g}" in got.message
    # the compressed zone against the mode's own asymptote, e0 + A (x/|v|)^(n - 1/2) = -1 (the regular
    # part's slope is negligible there): the scan's bound lies within its factor 10^(1/8) above it
    zone, ideal = one.compressed_zone(got.state), abs(v) * ((-1.0 - e0) / got.strain_amplitude) ** (1.0 / (N - 0.5))
    assert ideal <= zone <= ideal * 10 ** (1 / 8) * (1 + 1e-9) and zone < 1e-20, (zone, ideal)
    assert f"within {zone:.1g} gamma/G of the tip" in got.message
    state, theta = None, []
    for k in range(2, 11):
        two = GradedStrainLine(N, SL, SurfaceEnergy(SV.g0, 10.0 ** -k, 0.0), mesh, 2)
        if state is None:
            state = two.solve(0.0).state
            for f in (1e-2, 0.1, 0.3, 0.6):
                state = two.solve(f * v, state).state
        lim = two.solve(v, state)
        assert lim.success, lim.message
        state = lim.state
        theta.append(lim.theta)
    assert abs(theta[-1] - theta[-2]) < 1e-7   # (converged: the limit's steps fall twentyfold a decade)
    assert abs(got.theta - theta[-1]) < 1e-6, (math.degrees(got.theta), math.degrees(theta[-1]))
    assert abs(got.eps_minus) < 1e-12 and abs(float(SL.chemical_potential(lim.eps_minus))) < 1e-5


def test_refusals():
    """A line moving away from its passive side at n <= 1/2 (its mode is not bounded there) is refused at
    once with the reason, as is a one-sided scene on the periodic grid."""
    solver = GradedSolver(0.5, SV.g0, SL.g0, GradedMesh(per_decade=1, v_max=1e-3), (SV, SL))
    assert solver.prepare() is None
    assert solver.refused(1e-3, "rear") and not solver.refused(1e-3, "front")
    assert solver.refused(-1e-3, "front") and not solver.refused(0.0, "front")
    point = graded_point(solver, 1e-3, lines=("rear",))
    assert point.status == Status.NOT_CONVERGED and "moving away from its constant-tension side" in point.message
    assert not GradedSolver(N, SV.g0, SL.g0, GradedMesh(v_max=1e-3), (SV, SL)).refused(1e-3, "rear")
    from softridge_cli.nonlinear.isolated import IsolatedLineSolver

    refusal = IsolatedLineSolver.no_young_angle(type("Grid", (), {"sv": SV, "sl": SL})())
    assert refusal.status == Status.NOT_CONVERGED and refusal.message == ONE_SIDED_REFUSAL
    assert np.isfinite(solver.static[-1].theta)


# the shipped scene: water on PDMS, SV constant at 42 mN/m, SL = [0.058, 0, 0.01] N/m, its front line alone;
# the theta_S (deg) below are its advancing line's by benchmarks/theta_s_exponent.py (graded mesh, tolerance
# 1e-5; docs/theta-s-exponent.md)
ONE_SIDED = Path(__file__).resolve().parents[1] / "configs" / "pdms-water-one-sided.toml"


def test_a_one_sided_scene_is_fitted_from_its_advancing_line(tmp_path):
    """The receding line of this scene has no solution (moving away from its passive side, the passive
    strain tends to -1.9 at the line), so a sweep's drop points have none; a fit solves only the lines
    its rows measure, and finds the hidden gamma_SL^2 = 0.01 N/m from advancing theta_S alone."""
    import json

    from test_cli import softridge

    (tmp_path / "d.csv").write_text("v,theta_s,theta_s_error\n1e-8,108.541299,0.05\n1e-6,106.598854,0.05\n")
    r = softridge("fit", str(ONE_SIDED), "d.csv", "--free", "surface.SL[2]", "--set", "surface.SL=[0.058, 0.0, 0.012]",
                  "--set", "velocity.values=[1e-8, 1e-6]", "--set", "solver.tolerance=1e-2", "-o", "f.json",
                  cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    p = json.loads((tmp_path / "f.json").read_text())["parameters"]["surface.SL[2]"]
    assert abs(p["value"] - 0.01) < 2.0 * p["error"] and p["error"] < 5e-4, p


def test_a_sweep_of_the_front_line_alone_writes_the_lines_that_exist():
    """velocity.lines = "front": the advancing line of the one-sided scene is a result below its critical
    speed (theta_S against the tighter solve above, within the estimates; beyond v_c = 0.0108 v* it is
    no_solution, not asserted here: the search for v_c takes ~25 s); the receding front line (moving away
    from the passive side) no_solution; the rear line and the drop's delta_theta_p are not solved (NaN)."""
    from softridge_cli.scene import load_scenes
    from softridge_cli.sweep import run_scene

    (scene,) = load_scenes(ONE_SIDED, ["velocity.values=[1e-8, 1e-6, -1e-6]", "solver.tolerance=1e-3"])
    assert scene.lines == ("front",)
    run = run_scene(scene)
    slow, fast, away = run.points
    for p, ref in ((slow, 108.541299), (fast, 106.598854)):   # (the reference's estimate: 2e-5 deg)
        assert p.success, p.message
        assert abs(math.degrees(p.front.theta_s) - ref) <= math.degrees(p.front.theta_s_error) + 3e-5
        assert math.isnan(p.rear.theta) and math.isnan(p.front.delta_theta_p)
    assert away.status == Status.NO_SOLUTION and "moving away from its constant-tension side" in away.message


def test_the_front_line_alone_is_the_drops_front_line():
    """A two-sided scene: the front line solved alone against the drop's sweep, within the estimates."""
    from softridge_cli.scene import scenes_from_text
    from softridge_cli.sweep import run_scene

    text = (Path(__file__).resolve().parents[1] / "configs" / "seed-asymmetric-working-nonlinear.toml").read_text()
    sets = ["velocity.values=[0.1, -1.0]", "velocity.profiles=[]"]
    (both,) = scenes_from_text(text, "x", sets)
    (alone,) = scenes_from_text(text, "x", sets + ['velocity.lines="front"'])
    for a, b in zip(run_scene(alone).points, run_scene(both).points):
        assert a.success and b.success, (a.message, b.message)
        for name in ("delta_theta", "theta_s"):
            err = getattr(a.front, f"{name}_error") + getattr(b.front, f"{name}_error")
            assert abs(getattr(a.front, name) - getattr(b.front, name)) <= err, name
        assert math.isnan(a.rear.delta_theta) and math.isfinite(b.rear.delta_theta)


def test_the_advancing_lines_critical_speed_is_bracketed_by_direct_solves():
    """A sweep finds v_c = 0.0108362 +- 1.8e-6 v* for the advancing line of this scene (moving into its
    passive side, the passive strain's limit at the line reaches -1 there): solved directly on a mesh of
    its own, by continuation from rest, the line is a result 1 % below it and has none 1 % above."""
    vc = 0.0108362
    line = OneSidedStrainLine(N, SL, SV, GradedMesh(v_max=0.02), 2)
    state = line.solve(0.0).state
    for v in (1e-4, 1e-3, 4e-3, 8e-3, 0.99 * vc):
        got = line.solve(v, state)
        assert got.success, (v, got.message)
        state = got.state
    above = line.solve(1.01 * vc, state)
    assert not above.success and "moving into its constant-tension side" in above.message, above.message
