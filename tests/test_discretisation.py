"""The nonlinear solver's one interface to its discretisations (nonlinear/discretisation.py), the
sweep's one refinement loop through it, and the contact-line module both discretisations share
(nonlinear/balance.py): Neumann's balance and its linearisation, the liquid angle's admissibility."""

from __future__ import annotations

import math

import numpy as np
import pytest

from softridge_cli.nonlinear.balance import (line_balance, line_balance_linearised, liquid_angle_admissible,
                                             liquid_angle_margin, liquid_angle_refusal, liquid_angles_refusal)
from softridge_cli.nonlinear.continuation import solve_with_retries
from softridge_cli.nonlinear.discretisation import SolveResult
from softridge_cli.nonlinear.estimates import LineEstimate
from softridge_cli.results import Status
from softridge_cli.surfaces import SurfaceEnergy
from tests.scenes import scene_toml


def _scene(sets=(), **toml):
    from softridge_cli.scene import scenes_from_text

    text = scene_toml("iface", velocity=("values = [0.0, 1.0]",), extra='[solver]\nmethod = "nonlinear"\n', **toml)
    return scenes_from_text(text, "iface", list(sets))[0]


def _solved(disc, scene, v):
    """The point at v on the domain of v, from its static state, refined to the scene's tolerance."""
    from softridge_cli.sweep import SolverCache, to_tolerance

    cache = SolverCache()
    domain = disc.domain(v)
    solver, failure = cache.get(scene, domain)
    assert failure is None, failure.message
    solver.restart()
    return to_tolerance(scene, v, domain, solver, failure, cache)


def test_both_discretisations_through_one_call_agree_within_their_estimates():
    # Υ = 10γ (constant tensions, θ = 90°) at v*: the same calls on the graded mesh and the periodic
    # ladder give points whose Δθ and θ_S differ by less than the sum of their error estimates, each
    # marked with its discretisation's code, and a plain solve whose SolveResult carries per-line
    # LineEstimates that agree with the point to within its estimate
    from softridge_cli.sweep import discretisation_of, discretisations_of

    discs = discretisations_of(_scene())
    assert set(discs) == {"periodic", "graded"}
    points = {}
    for kind, disc in discs.items():
        scene = _scene([f'solver.discretisation="{kind}"'])
        assert discretisation_of(scene) == disc
        point, domain, solver = _solved(disc, scene, 1.0)
        assert point.success, point.message
        assert point.diagnostics["discretisation"] == disc.code
        assert hash(domain) == hash(disc.domain(1.0)) and domain == disc.domain(1.0)   # no refinement at 1e-2
        solver.restart()
        got = disc.solve(solver, 1.0)
        assert isinstance(got, SolveResult) and got.success and got.status == Status.CONVERGED
        assert got.message == "converged" and got.line == "" and got.velocity == 1.0
        assert set(got.lines) == {"front", "rear"}
        for name in ("front", "rear"):
            est = got.lines[name]["delta_theta"]
            assert isinstance(est, LineEstimate) and est.error > 0.0
            line = getattr(point, name)
            assert abs(est.value - line.delta_theta) <= line.delta_theta_error
        points[kind] = point
    p, g = points["periodic"], points["graded"]
    for a, b in ((p.front, g.front), (p.rear, g.rear)):
        assert abs(a.delta_theta) > 1e-3   # a moving line, not the static state
        assert abs(a.delta_theta - b.delta_theta) <= a.delta_theta_error + b.delta_theta_error
        assert abs(a.theta_s - b.theta_s) <= a.theta_s_error + b.theta_s_error
    assert {d.code for d in discs.values()} == {0.0, 1.0}
    assert discs["graded"].lines_apart and not discs["periodic"].lines_apart
    assert discs["periodic"].critical_speeds and discs["graded"].critical_speeds is None


def test_the_factory_makes_the_scenes_choice_once():
    # "auto" takes the graded mesh where it applies (the power-law gel, n <= 0.97 here), the periodic grid
    # elsewhere; a set discretisation is taken as it is; the graded mesh is one domain for every speed
    from softridge_cli.sweep import discretisation_of

    assert discretisation_of(_scene()).code == 1.0
    assert discretisation_of(_scene(['solver.discretisation="periodic"'])).code == 0.0
    assert discretisation_of(_scene(["rheology.n=0.97"])).code == 1.0
    assert discretisation_of(_scene(["rheology.n=0.98"])).code == 0.0
    graded = discretisation_of(_scene())
    assert graded.domain(0.01) == graded.domain(1.0)
    periodic = discretisation_of(_scene(['solver.discretisation="periodic"']))
    assert periodic.domain(0.01).spacing >= periodic.domain(100.0).spacing


def test_a_periodic_point_at_the_finest_grid_allowed_is_not_converged(monkeypatch):
    # with the finest grid allowed set to the ladder's own, a point that misses 1e-7 deepens the
    # ladder (three spacings at R0) and then cannot halve it: the one loop stops there and the point
    # is not_converged, its message naming the finest grid and the tolerance, its resolution recorded
    from softridge_cli.nonlinear import isolated
    from softridge_cli.sweep import discretisation_of

    scene = _scene(['solver.discretisation="periodic"', "solver.tolerance=1e-7"])
    disc = discretisation_of(scene)
    monkeypatch.setattr(isolated, "MAX_REFINED_POINTS", disc.domain(1.0).largest_points)
    point, domain, _ = _solved(disc, scene, 1.0)
    assert point.status == Status.NOT_CONVERGED
    assert f"the finest grid allowed ({disc.domain(1.0).largest_points} points on the largest drop)" in point.message
    assert "raise solver.tolerance" in point.message and math.isnan(point.front.delta_theta)
    assert domain.refine == 3 and point.diagnostics["refined_spacings"] == 3.0
    assert point.diagnostics["spacing"] == domain.spacing == disc.domain(1.0).spacing


class _Stub:
    """A solver whose solves are ``solve(stub, v)``, for the retries' bookkeeping."""

    def __init__(self, solve):
        self.at, self.calls, self._solve = 0.5, [], solve

    def solve(self, v):
        return self._solve(self, v)

    def snapshot(self):
        return self.at

    def resume(self, snap):
        self.at = snap

    def restart(self):
        self.at = 0.0

    def reached(self, v, **options):
        return self.at


def test_retries_go_from_the_static_state_and_say_why_they_gave_up():
    def from_rest(solver, v):
        solver.calls.append((solver.at, v))
        if solver.at != 0.0:
            return SolveResult(v, Status.NOT_CONVERGED, "lost")
        solver.at = v
        return SolveResult(v, lines={"front": {}, "rear": {}})

    stub = _Stub(from_rest)
    got, retries = solve_with_retries(stub, 1.0)
    assert got.success and retries == 1 and stub.calls == [(0.5, 1.0), (0.0, 1.0)]

    def raising(solver, v):
        raise RuntimeError("singular")

    stub = _Stub(raising)
    got, retries = solve_with_retries(stub, 1.0)
    assert not got.success and got.status == Status.ERROR and retries == 2
    assert got.message.startswith("RuntimeError: singular; also failed from the static state and by continuation")
    assert stub.at == 0.5   # back at the last converged state


@pytest.mark.parametrize("line", ["front", "rear"])
def test_neumanns_balance_closes_the_equilateral_triangle(line):
    # Υ_SV = Υ_SL = γ: the three tensions balance at 120° to each other, θ = 90° and φ⁻ = 30°, φ⁺ = −30°
    # at either line (the liquid pulls straight up); one degree off in θ or φ⁺, they do not
    one = SurfaceEnergy(1.0)
    r = line_balance(line, one, one, math.pi / 6, -math.pi / 6, 0.0, 0.0, 0.5 * math.pi)
    assert np.max(np.abs(r)) < 1e-15
    off = line_balance(line, one, one, math.pi / 6, -math.pi / 6, 0.0, 0.0, 0.5 * math.pi + 0.017)
    assert abs(off[0]) == pytest.approx(math.sin(0.017), rel=1e-12) and abs(off[1]) > 1e-4
    tilted = line_balance(line, one, one, math.pi / 6, -math.pi / 6 + 0.017, 0.0, 0.0, 0.5 * math.pi)
    assert abs(tilted[1]) == pytest.approx(math.sin(math.pi / 6) - math.sin(math.pi / 6 - 0.017), rel=1e-12)


@pytest.mark.parametrize("line", ["front", "rear"])
def test_the_linearised_balance_is_the_balances_derivative(line):
    # random states and directions of a Shuttleworth line (Υ(ε) and μ(ε) quadratic and cubic in ε):
    # the linearisation against central differences of line_balance, step 1e-6 (error ~1e-12)
    rng = np.random.default_rng(7)
    for _ in range(20):
        plus = SurfaceEnergy(*rng.uniform([3.0, -2.0, 0.0], [8.0, 2.0, 10.0]))
        minus = SurfaceEnergy(*rng.uniform([3.0, -2.0, 0.0], [8.0, 2.0, 10.0]))
        x = np.array([*rng.uniform(-0.5, 0.5, 2), *rng.uniform(-0.05, 0.05, 2), rng.uniform(0.3, 2.8)])
        d = rng.standard_normal(5)

        def f(z):
            return line_balance(line, plus, minus, z[0], z[1], z[2], z[3], z[4])

        h = 1e-6
        numeric = (f(x + h * d) - f(x - h * d)) / (2.0 * h)
        pm, pp, em, ep, th = x
        exact = line_balance_linearised(
            line, float(plus.stress(ep)), float(minus.stress(em)), pm, pp, th, d[0], d[1], d[4],
            float(plus.stress_derivative(ep)), float(minus.stress_derivative(em)), d[2], d[3],
            float(plus.chemical_potential_derivative(ep)), float(minus.chemical_potential_derivative(em)))
        assert np.max(np.abs(np.array(exact) - numeric)) < 1e-7 * max(1.0, np.max(np.abs(numeric)))


def test_the_constant_tension_linearisation_is_the_explicit_one_to_the_bit():
    # with no strain the shared linearisation's Neumann rows are, bit for bit, Υ₊ and Υ₋ times the
    # tangents' derivatives and sin θ δθ (front: +, rear: −), and its chemical-potential row is zero
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = rng.uniform(0.5, 20.0, 2)
        fm, fp, th = rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(0.1, 3.0)
        dm, dp, dth = rng.standard_normal(3)
        front = line_balance_linearised("front", a, b, fm, fp, th, dm, dp, dth)
        rear = line_balance_linearised("rear", a, b, fm, fp, th, dm, dp, dth)
        assert front[0] == -a * math.sin(fp) * dp + b * math.sin(fm) * dm + math.sin(th) * dth
        assert front[1] == a * math.cos(fp) * dp - b * math.cos(fm) * dm + math.cos(th) * dth
        assert rear[0] == -a * math.sin(fp) * dp + b * math.sin(fm) * dm - math.sin(th) * dth
        assert rear[1] == front[1] and front[2] == rear[2] == 0.0


def test_the_liquid_angle_admissibility_refuses_what_has_no_travelling_wave():
    assert liquid_angle_admissible(1.0) and not liquid_angle_admissible(0.0)
    assert not liquid_angle_admissible(math.pi) and not liquid_angle_admissible(math.nan)
    assert liquid_angles_refusal(0.5, 2.5) is None
    why = liquid_angles_refusal(0.5, math.pi + 0.1)
    assert why == "no travelling wave: liquid angles 28.65, 185.7 deg, outside (0, 180)"
    assert liquid_angle_refusal("front", 1.0, 0.5) is None
    status, why = liquid_angle_refusal("rear", -0.1, 0.01)   # 10 estimates outside: no solution
    assert status == Status.NO_SOLUTION and why.startswith("no travelling wave: the rear liquid angle is -5.73")
    status, why = liquid_angle_refusal("front", math.pi + 0.02, 0.01)   # 2 estimates outside: not resolved
    assert status == Status.NOT_CONVERGED and "by less than three error estimates" in why
    assert liquid_angle_refusal("front", math.nan, 0.01)[0] == Status.NOT_CONVERGED
    assert liquid_angle_margin(0.1) == (0.1, "the liquid angle reaches 0")
    assert liquid_angle_margin(3.0) == (math.pi - 3.0, "the liquid angle reaches 180 deg")
