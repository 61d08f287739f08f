"""A point made of its two lines' halves (results.merge_lines), and the CLI's count of finished speeds."""

from __future__ import annotations

import math

from softridge_cli.results import LineResult, PointResult, Status, merge_lines


def half(line: str, dtp: float, err: float, **diagnostics) -> PointResult:
    p = PointResult(velocity=2.0, line=line, nfev=3, wall_time=0.5, diagnostics=dict(diagnostics))
    setattr(p, line, LineResult(theta=1.0 if line == "front" else 1.2, delta_theta=0.01, delta_theta_error=1e-6,
                                delta_theta_p=dtp, delta_theta_p_error=err))
    return p


def test_halves_merge_into_the_drops_point():
    f = half("front", 0.03, 1e-5, newton_iterations=8.0, residual=1e-12, per_decade=2.0, far_phi=math.nan)
    r = half("rear", 0.02, 2e-5, newton_iterations=10.0, residual=3e-12, per_decade=4.0, far_phi=1e-4)
    p = merge_lines(f, r)
    assert p.success and p.line == "" and p.velocity == 2.0
    assert (p.front.theta, p.rear.theta) == (1.0, 1.2)
    # one dissipation for the drop: Δθ_P the sum of the lines' shares, the rear line's its negative
    assert math.isclose(p.front.delta_theta_p, 0.05, rel_tol=1e-15) and p.rear.delta_theta_p == -p.front.delta_theta_p
    assert math.isclose(p.front.delta_theta_p_error, 3e-5, rel_tol=1e-15)
    assert p.rear.delta_theta_p_error == p.front.delta_theta_p_error
    # counts add up, the rest is the larger (NaN where a half has no number)
    assert p.diagnostics == {"newton_iterations": 18.0, "residual": 3e-12, "per_decade": 4.0, "far_phi": 1e-4}
    assert (p.nfev, p.wall_time) == (6, 1.0)
    assert f.front.delta_theta_p == 0.03   # the halves are left as they were


def test_a_failed_half_fails_the_point_the_front_first():
    f, r = half("front", 0.03, 1e-5), half("rear", 0.02, 2e-5, critical_speed_rear=1.5)
    r.failed(Status.NO_SOLUTION, "rear line: beyond the critical speed")
    p = merge_lines(f, r)
    assert p.status == Status.NO_SOLUTION and p.message == "rear line: beyond the critical speed"
    assert math.isnan(p.front.theta) and math.isnan(p.front.delta_theta_p)   # no number of a failed point
    assert p.diagnostics["critical_speed_rear"] == 1.5
    f.failed(Status.NOT_CONVERGED, "front line: Newton stopped")   # beyond the rear's end the front may fail too:
    assert merge_lines(f, r).status == Status.NO_SOLUTION          # the drop has no travelling wave all the same
    r = half("rear", 0.02, 2e-5)
    r.failed(Status.ERROR, "rear line: the worker died")
    assert merge_lines(f, r).message == "front line: Newton stopped"   # else the front's failure first
    # both lines beyond their critical speeds: the drop's waves end at the smaller |v_c|, the rear's here
    f, r = half("front", 0.0, 0.0, critical_speed_front=-0.5), half("rear", 0.0, 0.0, critical_speed_rear=-1e-4)
    f.failed(Status.NO_SOLUTION, "beyond the critical speed of the front line")
    r.failed(Status.NO_SOLUTION, "beyond the critical speed of the rear line")
    assert merge_lines(f, r).message == "beyond the critical speed of the rear line"
    f.diagnostics["critical_speed_front"] = -1e-4 * (1.0 + 1e-9)   # the same end within its error: the front's
    f.diagnostics["critical_speed_front_error"] = 2e-8
    assert merge_lines(f, r).message == "beyond the critical speed of the front line"


def test_the_cli_counts_a_speed_once_both_halves_are_in():
    from softridge_cli.cli import _Tally
    from softridge_cli.sweep import TaskRecord

    tally = _Tally({"a": 0, "b": 0, "c": 1})   # tasks a, b of scene 0, c of scene 1
    assert tally.add("a", half("front", 0.0, 0.0)) == 0
    assert tally.add("c", half("rear", 0.0, 0.0)) == 0   # the same speed of another scene
    assert tally.add("b", half("rear", 0.0, 0.0)) == 1
    assert tally.add("a", PointResult(velocity=3.0)) == 1   # a whole point
    assert tally.add("z", PointResult(velocity=4.0)) == 0   # a task this sweep does not plan
    assert tally.done == 2
    records = [TaskRecord("a", points=[half("front", 0.0, 0.0)]), TaskRecord("b", points=[half("rear", 0.0, 0.0)])]
    assert _Tally({"a": 0, "b": 0}).count(records) == 1
