"""The stiff and extreme scenes of configs/stress/, coarse (a few points each; `make stress` runs them
in full): every point converges with an honest error estimate or ends with a status and a message
that say what went wrong — never a silent wrong number, a NaN result or a hang."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.nonlinear import line_balance, _sides
from softridge_cli.results import Status
from softridge_cli.runfile import read_run
from softridge_cli.scene import load_scenes

STRESS = Path(__file__).resolve().parents[1] / "configs" / "stress"
LINEAR_GAP = 5e-3   # the nonlinear solver's physical departure from the linear theory at Υ = 10γ (≈ 2e-3)

# the estimate of a point that misses the tolerance shrinks too slowly with the grid, or would need too fine a grid
TOO_SLOW = ("the tail model limits it", "beyond the finest grid allowed")

# scene -> (smoke speeds, {speed: expected status}, messages allowed on failed points)
CASES = {
    "n-0.05": ([0.0, 0.01, 1.0], {}, ()),
    "n-0.9": ([0.0, 0.01, 1.0], {}, ()),    # the graded mesh (n > 0.75): the linear theory plus its 0.1 % gap
    "n-0.95": ([0.0, 0.01, 1.0], {}, ()),   # the graded mesh, its first panel ending at 1e-160 gamma/G
    "n-0.99": ([0.0, 0.01, 1.0], {1.0: Status.NOT_CONVERGED}, TOO_SLOW),
    "speeds-extreme": ([-1e-8, 0.0, 1e-8, 1e6], {}, ()),
    "neumann-needle": ([0.0, 0.01], {0.01: Status.NO_SOLUTION}, ("beyond the critical speed",)),
    "neumann-tilted": ([0.0, 0.01], {}, ()),
    "neumann-outside": ([0.0, 1.0], {0.0: Status.NO_SOLUTION, 1.0: Status.NO_SOLUTION}, ("no Neumann triangle",)),
    "tension-0.6": ([0.0, 0.01, 1.0], {1.0: Status.NO_SOLUTION}, ("beyond the critical speed",)),
    "tension-1e4": ([0.0, 0.01, 1.0], {}, ()),
    "shuttleworth-strong": ([0.0, 0.01, 1.0], {}, ()),
    # the SV stiffness 2 + 6ε nears zero on the way: the graded mesh's Newton loses its way there and says where
    "shuttleworth-collapse": ([0.0, 1.0], {1.0: Status.NOT_CONVERGED}, ("the surface may wrinkle",)),
}


def test_every_stress_scene_has_a_case():
    assert {p.stem for p in STRESS.glob("*.toml")} == set(CASES) | {"n-1.0"}


def test_n_of_one_is_refused_with_the_reason(tmp_path):
    r = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "sweep", str(STRESS / "n-1.0.toml"), "-o",
                        str(tmp_path / "x.h5")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and not (tmp_path / "x.h5").exists()
    assert r.stderr.strip().endswith("rheology.n: 1.0 is not allowed; allowed: a number in (0, 1) (for n >= 1 "
                                     "the contact-line stress is not integrable)")


def _static_theta_s(u_sv: float, u_sl: float) -> float:
    """The Neumann triangle's solid opening angle: |Υ_SV t_SV + Υ_SL t_SL| = γ."""
    return math.acos((1.0 - u_sv**2 - u_sl**2) / (2.0 * u_sv * u_sl))


@pytest.mark.parametrize("name", sorted(CASES))
def test_stress_scene(name, tmp_path):
    speeds, expected, allowed = CASES[name]
    config = STRESS / f"{name}.toml"
    (scene,) = load_scenes(config)
    out = tmp_path / f"{name}.h5"
    r = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "sweep", str(config), "-o", str(out), "-q",
                        "--set", f"velocity.values={speeds}"], capture_output=True, text=True, timeout=600)
    assert "Traceback" not in r.stderr
    _, (s,) = read_run(out)
    # the model's own no_solution is an answer (exit 0); only numerical failures exit 1
    assert r.returncode == (0 if np.isin(s.status, (int(Status.CONVERGED), int(Status.NO_SOLUTION))).all() else 1), r.stderr
    theory = LinearTheory(LinearProblem(scene.n, scene.upsilon, scene.theta_eq)) if (
        not scene.has_shuttleworth and scene.upsilon_sv0 == scene.upsilon_sl0 >= 10.0) else None
    for i, v in enumerate(s.velocity):
        status, message = Status(s.status[i]), s.message[i]
        assert status == expected.get(v, Status.CONVERGED), (v, message)
        if status != Status.CONVERGED:
            assert any(a in message for a in allowed), message
            assert all(math.isnan(s.front[k][i]) for k in ("delta_theta", "theta_s", "theta"))
            continue
        for line in (s.front, s.rear):   # a converged point: finite numbers within the tolerance
            for key in ("theta", "delta_theta", "delta_theta_error", "theta_s", "theta_s_error"):
                assert np.isfinite(line[key][i]), key
            assert line["delta_theta_error"][i] <= max(scene.tolerance * abs(line["delta_theta"][i]), 1e-7)
        if not scene.has_shuttleworth:   # a rigid Neumann triangle: θ_S is the closed form at every speed
            ts = _static_theta_s(scene.upsilon_sv0, scene.upsilon_sl0)
            assert s.front["theta_s"][i] == pytest.approx(ts, abs=1e-9)
        else:   # the stored limits satisfy Neumann and the chemical-potential condition
            for line, data in (("front", s.front), ("rear", s.rear)):
                plus, minus = _sides(line, scene.sv, scene.sl)
                res = line_balance(line, plus, minus, data["phi_minus"][i], data["phi_plus"][i],
                                   data["eps_minus"][i], data["eps_plus"][i], data["theta"][i])
                assert np.abs(res).max() <= 1e-10
        if theory is not None and v != 0.0:   # small slopes: the linear theory, to the estimate and the gap
            lin = theory.solve(float(v)).front.delta_theta
            nl = 0.5 * (s.front["delta_theta"][i] - s.rear["delta_theta"][i])
            err = s.front["delta_theta_error"][i]
            assert abs(nl - lin) <= 3.0 * err + LINEAR_GAP * abs(lin), (v, nl, lin, err)
