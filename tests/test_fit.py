"""softridge fit: parameters recovered from synthetic data with honest errors (a coverage test over
noise draws), the Neumann observation of the model paper, FIT.json and its figure, every bad input."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from softridge_cli.fitting import fit
from softridge_cli.linear import LinearTheory
from softridge_cli.measurements import Measurements
from softridge_cli.scene import load_scenes
from softridge_cli.sweep import linear_problem
from test_cli import one_error_line, softridge

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
PDMS = CONFIGS / "pdms-water.toml"


def synthetic(path: Path, v, sigma_deg: float, rng):
    """Angles of the scene's linear theory at speeds v (scene units), with Gaussian noise (rad)."""
    (scene,) = load_scenes(path)
    theory = LinearTheory(linear_problem(scene))
    true = np.array([scene.theta_eq + theory.delta_theta(x / scene.v_star).value for x in v])
    return true + math.radians(sigma_deg) * rng.standard_normal(len(v))


@pytest.mark.stress
def test_coverage_of_the_linear_fit_over_noise_draws():
    # (a long statistical test, ~1 min: make stress) 200 draws of 12 points (0.3 deg noise) around Upsilon_s = 27 mN/m, theta_eq = 105 deg: each fitted
    # value within 1 and 2 of its standard errors about as often as a Gaussian says, and the errors
    # equal to the scatter of the fitted values across draws (to 20 %)
    text = PDMS.read_text()
    v = np.concatenate([np.geomspace(1e-8, 3e-5, 6), -np.geomspace(1e-8, 3e-5, 6)])
    rng = np.random.default_rng(7)
    sigma = math.radians(0.3)
    values, errors = [], []
    for _ in range(200):
        data = Measurements(v, synthetic(PDMS, v, 0.3, rng), np.full(v.size, sigma), ("synthetic",))
        r = fit(text, "pdms", [], ["linear.upsilon", "linear.theta_eq"], data)
        assert r.success
        values.append(r.value)
        errors.append(r.error)
    values, errors = np.array(values), np.array(errors)
    z = np.abs(values - np.array([0.027, 105.0])) / errors
    assert np.all((0.58 < (z < 1).mean(axis=0)) & ((z < 1).mean(axis=0) < 0.78)), (z < 1).mean(axis=0)
    assert np.all((0.90 < (z < 2).mean(axis=0)) & ((z < 2).mean(axis=0) < 0.99)), (z < 2).mean(axis=0)
    ratio = values.std(axis=0) / errors.mean(axis=0)
    assert np.all(np.abs(ratio - 1.0) < 0.2), ratio


def test_unweighted_errors_are_scaled_by_the_scatter():
    # no theta_error: the errors come from chi2/dof; data with 3x the noise get about 3x the errors
    text = PDMS.read_text()
    v = np.concatenate([np.geomspace(1e-8, 3e-5, 10), -np.geomspace(1e-8, 3e-5, 10)])
    a = fit(text, "pdms", [], ["linear.upsilon"], Measurements(v, synthetic(PDMS, v, 0.2, np.random.default_rng(3)),
                                                               None, ("a",)))
    b = fit(text, "pdms", [], ["linear.upsilon"], Measurements(v, synthetic(PDMS, v, 0.6, np.random.default_rng(3)),
                                                               None, ("b",)))
    assert not a.weighted and a.dof == 19
    assert b.error[0] / a.error[0] == pytest.approx(3.0, rel=0.05)


# theta and theta_s (deg) of the working asymmetric scene's front line at gamma_SL^1 = 4.5 gamma, by the
# nonlinear solver (the fit's own model), plus Gaussian noise of 0.05 deg (numpy default_rng(5)), at v (v*)
WORKING_DATA = """v,theta,theta_error,theta_s,theta_s_error
0.1,60.2898,0.05,175.107,0.05
0.3,60.4898,0.05,175.0807,0.05
1.0,60.9381,0.05,175.1311,0.05
-0.1,59.6772,0.05,175.2592,0.05
-0.3,59.4925,0.05,175.2055,0.05
-1.0,59.0629,0.05,175.1555,0.05
"""


def test_a_nonlinear_fit_recovers_its_coefficient_and_is_the_same_on_one_and_two_workers(tmp_path):
    # gamma_SL^1 freed from 4.0: the fit finds 4.5 within 2 of its standard errors, and the fit file
    # on two worker processes is the one of a single process, bit for bit (every field but provenance)
    (tmp_path / "d.csv").write_text(WORKING_DATA)
    docs = []
    for w in ("1", "2"):
        r = softridge("fit", str(CONFIGS / "seed-asymmetric-working-nonlinear.toml"), "d.csv", "--free", "surface.SL[1]",
                      "--set", "velocity.profiles=[]", "--set", "surface.SL=[5.0, 4.0, 10.0]", "-w", w,
                      "-o", f"w{w}.json", cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        doc = json.loads((tmp_path / f"w{w}.json").read_text())
        docs.append({k: v for k, v in doc.items() if k != "provenance"})
    p = docs[0]["parameters"]["surface.SL[1]"]
    assert abs(p["value"] - 4.5) < 2.0 * p["error"] and p["error"] < 0.2, p
    assert docs[0]["curve"] and docs[1] == docs[0]


def _working_scene_model(sets):
    from softridge_cli.fitting import Model, free_parameters
    from softridge_cli.scene import scenes_from_text

    text = (CONFIGS / "seed-asymmetric-working-nonlinear.toml").read_text()
    (scene,) = scenes_from_text(text, "x", sets)
    return text, Model(text, "x", sets, free_parameters(scene, ["surface.SL[1]"]))


def test_warm_starts_between_evaluations_do_not_change_the_model():
    # a model evaluated at 4.0 first, then at 4.5 from those states and grids, against a fresh one at
    # 4.5: the same angles to far below the solver's tolerance (1e-2 relative on delta_theta)
    sets = ["velocity.values=[0.1, 1.0]", "velocity.profiles=[]", "surface.SL=[5.0, 4.0, 10.0]"]
    v = np.array([0.1, 1.0, -1.0])
    _, warmed = _working_scene_model(sets)
    warmed.theta([4.0], v)
    again = warmed.theta([4.5], v)
    assert warmed._warm.warm == 3 and warmed._warm.cold == 3
    _, fresh = _working_scene_model(sets)
    first = fresh.theta([4.5], v)
    assert np.max(np.abs(again - first)) < 1e-8, again - first


def test_warm_starts_take_the_order_test_where_the_plain_estimate_misses():
    # at 1e-6 the graded mesh's plain estimate misses and its order test meets: a warm evaluation takes
    # the order test from its warm states too, instead of solving the speed again from the static state
    sets = ["velocity.values=[1.0]", "velocity.profiles=[]", "surface.SL=[5.0, 4.0, 10.0]", "solver.tolerance=1e-6"]
    v = np.array([1.0, -1.0])
    _, warmed = _working_scene_model(sets)
    warmed.theta([4.0], v)
    again = warmed.theta([4.5], v)
    assert warmed._warm.warm == 2 and warmed._warm.cold == 2
    _, fresh = _working_scene_model(sets)
    assert np.max(np.abs(again - fresh.theta([4.5], v))) < 1e-10


@pytest.mark.stress
def test_coverage_of_the_nonlinear_fit_over_noise_draws():
    # 50 draws of the working asymmetric scene's angles at +-0.1, +-1 v* (nonlinear solver, gamma_SL^1 =
    # 4.5 gamma, 0.05 deg of noise), each fitted from 4.0: within 1 and 2 standard errors about as often
    # as a Gaussian says (68 %, 95 %, bands of 3 binomial deviations at 50 draws), and the errors equal
    # to the scatter of the fitted values to 20 %. make stress runs it (52 min beside other jobs; measured
    # 72 %, 98 %, 0.93)
    sets = ["velocity.values=[0.1, 1.0]", "velocity.profiles=[]", "surface.SL=[5.0, 4.0, 10.0]"]
    text, true_model = _working_scene_model(sets)
    v = np.array([0.1, 1.0, -0.1, -1.0])
    true = true_model.theta([4.5], v)
    sigma = math.radians(0.05)
    rng = np.random.default_rng(11)
    values, errors = [], []
    for _ in range(50):
        data = Measurements(v, true + sigma * rng.standard_normal(v.size), np.full(v.size, sigma), ("synthetic",))
        r = fit(text, "x", sets, ["surface.SL[1]"], data, curve=False)
        assert r.success, r.message
        values.append(r.value[0])
        errors.append(r.error[0])
    values, errors = np.array(values), np.array(errors)
    z = np.abs(values - 4.5) / errors
    print(f"within 1 sigma {(z < 1).mean():.2f}, 2 sigma {(z < 2).mean():.2f}, "
          f"scatter/error {values.std() / errors.mean():.3f}")
    assert 0.48 < (z < 1).mean() < 0.88
    assert 0.86 < (z < 2).mean() <= 1.0
    assert abs(values.std() / errors.mean() - 1.0) < 0.2


@pytest.mark.parametrize("scene,warns", [("pdms-water.toml", True), ("pvs-water.toml", True),
                                         ("seed-linear-check.toml", False)])
def test_the_neumann_observation(tmp_path, scene, warns):
    # the model paper's fitted Upsilon_s (27 and 15 mN/m with water) close no Neumann triangle; a scene
    # with Upsilon = 10 gamma does
    path = CONFIGS / scene
    (sc,) = load_scenes(path)
    units = sc.settings["velocity"].get("units", "v*")
    v = np.array([1e-8, 1e-7, 1e-6, -1e-8, -1e-7, -1e-6]) if units == "m/s" else np.array([0.01, 0.1, 1, -0.01, -1])
    theta = synthetic(path, v, 0.1, np.random.default_rng(2))
    data = tmp_path / "d.csv"
    data.write_text("v,theta\n" + "\n".join(f"{float(a)!r},{math.degrees(b)!r}" for a, b in zip(v, theta)) + "\n")
    r = softridge("fit", str(path), str(data), "--free", "linear.upsilon", "-o", str(tmp_path / "f.json"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert ("no Neumann triangle closes" in r.stdout) == warns
    doc = json.loads((tmp_path / "f.json").read_text())
    assert (doc["neumann"] is not None) == warns


def test_fit_file_and_figure(tmp_path):
    shutil.copy(CONFIGS / "data" / "pdms-water-synthetic.csv", tmp_path / "d.csv")
    r = softridge("fit", str(PDMS), "d.csv", "--free", "linear.upsilon", "--free", "linear.theta_eq", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "runs" / "pdms-water-fit.json"
    doc = json.loads(out.read_text())
    assert set(doc["parameters"]) == {"linear.upsilon", "linear.theta_eq"}
    up = doc["parameters"]["linear.upsilon"]
    assert up["units"] == "N/m" and abs(up["value"] - 0.027) < 3 * up["error"]
    assert doc["dof"] == doc["n_points"] - 2 and len(doc["correlation"]) == 2 and doc["correlation"][0][0] == 1.0
    assert doc["scene"]["name"] == "pdms-water" and doc["data_files"] == ["d.csv"]
    assert "git_commit" in doc["provenance"]
    r = softridge("plot", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "runs" / "pdms-water-fit.png").stat().st_size > 10000


def test_correlated_parameters_are_flagged():
    # a narrow range of small speeds: Upsilon and theta_eq both shift theta about alike
    text = PDMS.read_text()
    v = np.geomspace(1e-9, 2e-9, 8)
    data = Measurements(v, synthetic(PDMS, v, 0.05, np.random.default_rng(4)), np.full(8, math.radians(0.05)), ("n",))
    r = fit(text, "pdms", [], ["linear.upsilon", "linear.theta_eq"], data)
    assert any("correlated" in w or "not identifiable" in w for w in r.warnings), r.warnings


BAD = {
    "missing column": ("v,angle\n1e-8,105\n1e-7,106\n1e-6,107\n", ["--free", "linear.upsilon"],
                       "no column 'theta'"),
    "not a number": ("v,theta\n1e-8,105\n1e-7,abc\n1e-6,107\n", ["--free", "linear.upsilon"],
                     "line 3: column theta: 'abc' is not a number"),
    "nan": ("v,theta\n1e-8,105\n1e-7,nan\n1e-6,107\n", ["--free", "linear.upsilon"], "allowed: a finite number"),
    "too few points": ("v,theta\n1e-8,105.5\n1e-7,106\n", ["--free", "linear.upsilon", "--free", "linear.theta_eq"],
                       "2 points for 2 free parameters"),
    "not a parameter": ("v,theta\n1e-8,105\n1e-7,106\n1e-6,107\n", ["--free", "liquid.gamma"],
                        "--free: liquid.gamma is not a fit parameter; allowed:"),
    "ignored parameter": ("v,theta\n0.01,105\n0.1,106\n1,107\n", ["--free", "linear.upsilon"],
                          "the model does not depend on it"),
    "wrong sign": ("v,theta\n1e-7,104\n1e-6,103\n1e-5,100\n", ["--free", "linear.upsilon"],
                   "wrong side of the static angle"),
    "no data rows": ("v,theta\n", ["--free", "linear.upsilon"], "no data rows"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, case):
    text, args, expected = BAD[case]
    (tmp_path / "d.csv").write_text(text)
    scene = CONFIGS / ("seed-large-deformation-nonlinear.toml" if case == "ignored parameter" else "pdms-water.toml")
    r = softridge("fit", str(scene), "d.csv", *args, cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert expected in one_error_line(r.stderr)
    assert not (tmp_path / "runs").exists()


def test_a_tau_with_speeds_in_v_star_is_refused(tmp_path):
    (tmp_path / "d.csv").write_text("v,theta\n0.01,91\n0.1,93\n1,96\n")
    r = softridge("fit", str(CONFIGS / "seed-linear-check.toml"), "d.csv", "--free", "rheology.tau", cwd=tmp_path)
    assert r.returncode == 2 and 'velocity.units = "v*"' in one_error_line(r.stderr)


def test_a_fit_that_stops_early_is_no_result():
    data = Measurements(*np.loadtxt(CONFIGS / "data" / "pdms-water-synthetic.csv", delimiter=",", comments="#",
                                    skiprows=5, unpack=True)[:2], None, ("d",))
    data = Measurements(data.v, np.radians(data.theta), None, ("d",))
    r = fit(PDMS.read_text(), "pdms", ["linear.upsilon=0.05"], ["linear.upsilon", "linear.theta_eq"], data, max_nfev=2)
    assert not r.success and "did not converge" in r.message and r.scene is None


def test_a_scene_without_solution_is_refused(tmp_path):
    # the printed asymmetric scene (Young's angle 0) has no static line to start from
    (tmp_path / "d.csv").write_text("v,theta\n0.01,10\n0.1,12\n1,15\n")
    r = softridge("fit", str(CONFIGS / "seed-asymmetric-printed-nonlinear.toml"), "d.csv", "--free", "surface.SL[1]",
                  cwd=tmp_path)
    assert r.returncode == 2 and "Young's angle is 0" in one_error_line(r.stderr)
    assert not (tmp_path / "runs").exists()


def test_power_law_gel_from_rheometry_with_honest_errors():
    # 200 draws of G', G'' at 16 frequencies with 3 % log-normal noise around the PDMS gel of the model
    # paper (G = 390 Pa, tau = 0.54 s, n = 0.58): coverage and the errors against the scatter
    from softridge_cli.rheology import fit_power_law, power_law_moduli

    rng = np.random.default_rng(11)
    w = np.geomspace(0.01, 100.0, 16)
    g1, g2 = power_law_moduli(w, 390.0, 0.54, 0.58)
    truth = np.array([390.0, 0.54, 0.58])
    values, errors = [], []
    for _ in range(200):
        r = fit_power_law(w, g1 * np.exp(0.03 * rng.standard_normal(16)), g2 * np.exp(0.03 * rng.standard_normal(16)))
        assert r.success
        values.append(r.value)
        errors.append(r.error)
    values, errors = np.array(values), np.array(errors)
    z = np.abs(values - truth) / errors
    assert np.all((0.58 < (z < 1).mean(axis=0)) & ((z < 1).mean(axis=0) < 0.78)), (z < 1).mean(axis=0)
    assert np.all((z < 2).mean(axis=0) > 0.90), (z < 2).mean(axis=0)
    assert np.all(np.abs(values.std(axis=0) / errors.mean(axis=0) - 1.0) < 0.2)


def test_rheology_command(tmp_path):
    from softridge_cli.rheology import power_law_moduli

    w = np.geomspace(0.1, 100.0, 10)
    g1, g2 = power_law_moduli(w, 415.0, 0.08, 0.61)
    (tmp_path / "gel.csv").write_text("omega,G1,G2,temperature\n" + "\n".join(
        f"{float(a)!r},{float(b) * 1.01!r},{float(c) * 0.99!r},20" for a, b, c in zip(w, g1, g2)) + "\n")
    r = softridge("rheology", "gel.csv", "-o", "gel.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "gel.json").read_text())
    assert doc["kind"] == "rheometry" and set(doc["parameters"]) == {"rheology.G", "rheology.tau", "rheology.n"}
    assert doc["parameters"]["rheology.n"]["value"] == pytest.approx(0.61, abs=0.01)
    assert softridge("plot", "gel.json", cwd=tmp_path).returncode == 0
    (tmp_path / "bad.csv").write_text("omega,G1\n1,400\n2,410\n3,420\n4,430\n")
    r = softridge("rheology", "bad.csv", cwd=tmp_path)
    assert r.returncode == 2 and "no column 'G2'" in one_error_line(r.stderr) and not (tmp_path / "runs").exists()
    (tmp_path / "short.csv").write_text("omega,G1,G2\n1,400,10\n2,410,12\n")
    r = softridge("rheology", "short.csv", cwd=tmp_path)
    assert r.returncode == 2 and "at least 4 distinct frequencies" in one_error_line(r.stderr)


def test_implausible_fit_inputs_and_results_are_warned_of(tmp_path):
    # PDMS data (m/s) with one receding row flipped above theta_eq: fitted, and that row named; the
    # fitted Upsilon_s = 27 mN/m puts the linear theory's tip angle at 2.6 rad: warned of, in FIT.json
    # and on the figure
    v = np.array([1e-8, 1e-7, 1e-6, 1e-5, -1e-8, -1e-7, -1e-6, -1e-5])
    theta = np.degrees(synthetic(PDMS, v, 0.1, np.random.default_rng(2)))
    theta[6] = 112.0   # v = -1e-6 m/s, a receding line, above theta_eq = 105 deg
    data = tmp_path / "d.csv"
    data.write_text("v,theta\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(v, theta)) + "\n")
    r = softridge("fit", str(PDMS), "d.csv", "--free", "linear.upsilon", "-o", "f.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("softridge: warning: ")]
    assert len(lines) == 2, r.stderr
    assert lines[0].startswith("softridge: warning: d.csv: line 8: v = -1e-06 m/s (receding) has theta = 112 deg, "
                               "above the fitted static angle 105 deg"), lines[0]
    assert lines[1].startswith(f"softridge: warning: {PDMS}: at the fitted values the linear theory is outside its "
                               "range (small slopes) at 8 of 8 speeds"), lines[1]
    doc = json.loads((tmp_path / "f.json").read_text())
    assert any("the linear theory is outside its range" in w for w in doc["warnings"])
    assert "outside its range" not in r.stdout   # said once, on stderr
    # the same speeds taken as v*: every one below 1e-4 v*, a unit slip
    vstar = tmp_path / "vstar.toml"
    vstar.write_text(PDMS.read_text().replace('units = "m/s"', 'units = "v*"').replace(
        "range = { min = 1e-9, max = 1e-5, num = 17, spacing = \"log\" }", "values = [0.01, 1.0]")
        .replace("profiles = [0.0, 1e-7, 1e-5]", "profiles = []"))
    slip = softridge("fit", str(vstar), "d.csv", "--free", "linear.upsilon", "-o", "g.json", cwd=tmp_path)
    assert any("d.csv: the data speeds are 1e-08 to 1e-05 v*" in ln and "every one below 0.0001 v*" in ln
               and 'velocity.units = "v*"' in ln for ln in slip.stderr.splitlines()), slip.stderr


def test_a_fitted_value_far_from_any_gel_is_warned_of():
    # angles of Upsilon = 0.9 N/m = 12.5 gamma (the linear theory at small slopes): fitted, then warned of
    text = PDMS.read_text().replace("SV = [0.027, 0.0, 0.0]", "SV = [0.9, 0.0, 0.0]").replace(
        "SL = [0.027, 0.0, 0.0]", "SL = [0.9, 0.0, 0.0]")
    v = np.array([1e-7, 1e-6, 1e-5, -1e-7, -1e-6, -1e-5])
    (scene,) = __import__("softridge_cli.scene", fromlist=["scenes_from_text"]).scenes_from_text(text, "big")
    theory = LinearTheory(linear_problem(scene))
    true = np.array([scene.theta_eq + theory.delta_theta(x / scene.v_star).value for x in v])
    data = Measurements(v, true, np.full(v.size, math.radians(0.1)), ("d.csv",))
    r = fit(text.replace("SV = [0.9", "SV = [0.03").replace("SL = [0.9", "SL = [0.03"), "big.toml", [],
            ["linear.upsilon"], data, curve=False)
    assert r.success and abs(r.value[0] - 0.9) < 1e-3
    assert r.alerts == ["big.toml: the fitted linear.upsilon = 0.9 N/m is outside 0.001 to 0.5 N/m, far from the "
                        "surface stress of gels (about 0.001 to 0.5 N/m)"], r.alerts


# --- joint fits: theta, theta_s and the ridge rotation ------------------------------------------

SHUTTLEWORTH = CONFIGS / "pdms-water-shuttleworth.toml"


def _linear_lines(scene_text: str, sets, v):
    """theta, theta_s and the rotation of the linear theory at speeds v (the scene's units), computed
    here from LinearTheory.solve: the advancing line (front) for v > 0, the receding one (rear, at
    |v|) for v < 0, theta_s = pi - sin(theta_eq)/Upsilon."""
    from softridge_cli.scene import scenes_from_text

    (scene,) = scenes_from_text(scene_text, "x", sets)
    theory = LinearTheory(linear_problem(scene))
    out = {"theta": [], "theta_s": [], "rotation": []}
    for x in v:
        point = theory.solve(abs(x) / scene.v_star)
        line = point.front if x > 0 else point.rear
        out["theta"].append(line.theta)
        out["theta_s"].append(math.pi - math.sin(scene.theta_eq) / scene.upsilon)
        out["rotation"].append(line.rotation)
    return {k: np.array(a) for k, a in out.items()}


def _joint_data(v, got, pick, sigma_deg, rng=None):
    """Measurements of the observables ``pick`` (name -> row mask) from model values ``got``, with
    Gaussian noise where ``rng`` is given; NaN (not measured) outside each mask."""
    cols = {}
    for name in ("theta", "theta_s", "rotation"):
        if name not in pick:
            cols[name], cols[name + "_error"] = None, None
            continue
        values = got[name] + (0.0 if rng is None else math.radians(sigma_deg[name]) * rng.standard_normal(v.size))
        cols[name] = np.where(pick[name], values, np.nan)
        cols[name + "_error"] = np.where(pick[name], math.radians(sigma_deg[name]), np.nan)
    theta = cols["theta"] if cols["theta"] is not None else np.full(v.size, np.nan)
    return Measurements(v, theta, cols["theta_error"], ("synthetic",), None, cols["theta_s"], cols["theta_s_error"],
                        cols["rotation"], cols["rotation_error"])


def test_a_noise_free_joint_data_set_is_fitted_back_to_its_hidden_values():
    # the linear theory's theta, theta_s and rotation of water on PDMS (Upsilon_s = 27 mN/m, theta_eq
    # = 105 deg) on rows that each measure some of them (receding rows: the rear line), fitted from
    # 35 mN/m and 100 deg: the hidden values to 1e-7 relative, chi2 ~ 0
    text = PDMS.read_text()
    v = np.array([1e-8, 1e-7, 1e-6, 1e-5, -1e-8, -1e-7, -1e-6, -1e-5])
    got = _linear_lines(text, [], v)
    pick = {"theta": np.array([1, 0, 1, 0, 1, 0, 0, 1], bool), "theta_s": np.array([1, 1, 0, 0, 0, 1, 0, 0], bool),
            "rotation": np.array([0, 1, 1, 1, 0, 1, 1, 0], bool)}
    data = _joint_data(v, got, pick, {"theta": 0.3, "theta_s": 0.5, "rotation": 0.2})
    r = fit(text, "pdms", ["linear.upsilon=0.035", "linear.theta_eq=100.0"], ["linear.upsilon", "linear.theta_eq"],
            data, curve=False)
    assert r.success, r.message
    assert r.observables == ("theta", "theta_s", "rotation") and r.n_points == 12 and r.dof == 10
    assert r.value == pytest.approx([0.027, 105.0], rel=1e-7)
    assert r.chi2 < 1e-12 and set(r.chi2_parts) == {"theta", "theta_s", "rotation"}
    assert np.isnan(r.residuals[1]) and np.isfinite(r.residual_parts["rotation"][1])


def test_joint_chi2_and_errors_against_an_independent_computation():
    # noisy joint data (theta and rotation advancing and receding, theta_s at three rows): chi2 from
    # the fit's residuals against chi2 of the model computed here (LinearTheory.solve's front and
    # rear lines), and the standard errors against (J^T J)^-1 of that model's own central differences
    text = PDMS.read_text()
    v = np.concatenate([np.geomspace(1e-8, 1e-5, 5), -np.geomspace(1e-8, 1e-5, 5)])
    pick = {"theta": np.ones(10, bool), "theta_s": np.arange(10) % 3 == 0, "rotation": np.arange(10) % 2 == 0}
    sigma = {"theta": 0.3, "theta_s": 0.5, "rotation": 0.2}
    data = _joint_data(v, _linear_lines(text, [], v), pick, sigma, np.random.default_rng(8))
    r = fit(text, "pdms", [], ["linear.upsilon", "linear.theta_eq"], data, curve=False)
    assert r.success, r.message

    def weighted(x):
        got = _linear_lines(text, [f"linear.upsilon={float(x[0])!r}", f"linear.theta_eq={float(x[1])!r}"], v)
        return np.concatenate([(got[k][pick[k]] - getattr(data, k)[pick[k]]) / math.radians(sigma[k]) for k in sigma])

    chi2 = float(weighted(r.value) @ weighted(r.value))
    assert r.chi2 == pytest.approx(chi2, rel=1e-9)
    assert sum(r.chi2_parts.values()) == pytest.approx(r.chi2, rel=1e-12)
    steps = np.array([1e-6, 1e-4])
    jac = np.column_stack([(weighted(r.value + h) - weighted(r.value - h)) / (2 * h[i])
                           for i, h in enumerate(np.diag(steps))])
    cov = np.linalg.inv(jac.T @ jac)
    assert r.error == pytest.approx(np.sqrt(np.diag(cov)), rel=1e-3)
    assert r.correlation[0, 1] == pytest.approx(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1]), abs=1e-3)


def test_a_combination_the_joint_data_cannot_identify_is_named():
    # the linear theory's theta_s = pi - sin(theta_eq)/Upsilon does not depend on the speed: theta_s
    # data alone fix one combination of Upsilon and theta_eq
    text = PDMS.read_text()
    v = np.array([1e-8, 1e-7, 1e-6, -1e-6])
    got = _linear_lines(text, [], v)
    data = _joint_data(v, got, {"theta_s": np.ones(4, bool)}, {"theta_s": 0.5})
    r = fit(text, "pdms", ["linear.upsilon=0.03"], ["linear.upsilon", "linear.theta_eq"], data, curve=False)
    weak = [w for w in r.warnings if w.startswith("not identifiable")]
    assert weak and "change theta_s(v) the same way" in weak[0] and "leaves them unchanged" in weak[0], r.warnings


def test_receding_rows_are_the_rear_line_of_the_nonlinear_solver():
    # the model at v = -1 v* (the front line receding) against a sweep's rear line at +1 v*: theta,
    # theta_s and the rotation with the rear line's sign (docs/model.md, "Outputs")
    from softridge_cli.fitting import Model, free_parameters
    from softridge_cli.scene import scenes_from_text
    from softridge_cli.sweep import run_scene

    text = (CONFIGS / "seed-asymmetric-working-nonlinear.toml").read_text()
    sets = ["velocity.values=[1.0]", "velocity.profiles=[]"]
    (scene,) = scenes_from_text(text, "x", sets)
    got = Model(text, "x", sets, free_parameters(scene, ["surface.SL[1]"])).lines([4.5], np.array([-1.0]))
    (point,) = run_scene(scene).points
    assert point.success
    for name in ("theta", "theta_s", "rotation"):
        assert got[name][0] == pytest.approx(getattr(point.rear, name), abs=1e-6), name
    assert got["rotation"][0] < 0.0 < point.front.rotation


def test_a_joint_fit_file_and_its_figure(tmp_path):
    # theta and theta_s in one file, rotation in another (no theta): FIT.json holds every observable's
    # data, residuals and chi2; the figure has a column per observable
    text = PDMS.read_text()
    v = np.array([1e-8, 1e-7, 1e-6, -1e-8, -1e-7, -1e-6])
    got = _linear_lines(text, [], v)
    rng = np.random.default_rng(9)
    rows = [f"{float(a)!r},{math.degrees(t) + 0.3 * rng.standard_normal():.5f},0.3,"
            + (f"{math.degrees(s) + 0.5 * rng.standard_normal():.5f}" if i % 2 == 0 else "") + ",0.5"
            for i, (a, t, s) in enumerate(zip(v, got["theta"], got["theta_s"]))]
    (tmp_path / "a.csv").write_text("v,theta,theta_error,theta_s,theta_s_error\n" + "\n".join(rows) + "\n")
    (tmp_path / "b.csv").write_text("# rotation only\nv,rotation,rotation_error\n" + "\n".join(
        f"{float(a)!r},{math.degrees(p) + 0.2 * rng.standard_normal():.5f},0.2" for a, p in zip(v, got["rotation"]))
        + "\n")
    r = softridge("fit", str(PDMS), "a.csv", "b.csv", "--free", "linear.upsilon", "-o", "f.json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "joint fit of 15 measured values (theta, theta_s, rotation)" in r.stdout and "chi2 by observable" in r.stdout
    doc = json.loads((tmp_path / "f.json").read_text())
    assert doc["observables"] == ["theta", "theta_s", "rotation"] and doc["n_points"] == 15 and doc["dof"] == 14
    assert doc["n_by_observable"] == {"theta": 6, "theta_s": 3, "rotation": 6}
    assert sum(doc["chi2_by_observable"].values()) == pytest.approx(doc["chi2"], rel=1e-12)
    assert doc["data"]["theta_deg"][6] is None and doc["data"]["theta_s_deg"][1] is None
    assert doc["data"]["rotation_error_deg"][6] == pytest.approx(0.2)
    res = doc["residuals_by_observable_deg"]
    assert res["theta_s"][1] is None and res["rotation"][6] is not None
    assert abs(doc["parameters"]["linear.upsilon"]["value"] - 0.027) < 3 * doc["parameters"]["linear.upsilon"]["error"]
    assert set(doc["curve"]["advancing"]) == {"v", "theta", "law", "theta_s", "rotation"}
    from softridge_cli.plots import plot_fit   # in this process: the command's plot path is test_fit_file_and_figure's

    assert plot_fit(doc, tmp_path / "f.png").stat().st_size > 10000


def test_theta_only_fit_files_have_no_joint_fields():
    from softridge_cli.fitfile import fit_document
    from softridge_cli.measurements import read_measurements

    data = read_measurements([CONFIGS / "data" / "pdms-water-synthetic.csv"])
    assert data.theta_only and data.weighted and data.theta_s is None and data.rotation is None
    r = fit(PDMS.read_text(), "pdms", [], ["linear.upsilon"], data, curve=False)
    doc = fit_document(r, data, {})
    assert not {"observables", "residuals_by_observable_deg", "chi2_by_observable"} & set(doc)
    assert set(doc["data"]) == {"v", "theta_deg", "theta_error_deg", "v_units"} and not r.chi2_parts


BAD_JOINT = {
    "theta_s without its error": ("v,theta,theta_error,theta_s\n1e-8,105,0.3,110\n",
                                  "line 1: column theta_s has no theta_s_error, which theta has (theta_error); "
                                  "allowed: an error column for every observable given, or for none"),
    "negative error": ("v,theta,theta_s,theta_s_error,theta_error\n1e-8,105,110,-0.5,0.3\n",
                       "line 2: column theta_s_error: -0.5; allowed: a positive number (degrees)"),
    "zero error": ("v,rotation,rotation_error\n1e-8,1.0,0\n",
                   "line 2: column rotation_error: 0; allowed: a positive number (degrees)"),
    "theta_s outside (0, 180)": ("v,theta,theta_s\n1e-8,105,110\n1e-7,106,185\n",
                                 "line 3: column theta_s: 185; allowed: a solid opening angle in (0, 180) degrees"),
    "rotation outside (-90, 90)": ("v,rotation\n1e-8,-95\n",
                                   "line 2: column rotation: -95; allowed: a ridge rotation in (-90, 90) degrees"),
    "a row without an observable": ("v,theta,theta_s\n1e-8,105,110\n1e-7,,\n",
                                    "line 3: no observable: the cells of theta, theta_s are all empty; allowed: at "
                                    "least one measured value a row"),
    "a value without its error": ("v,theta,theta_error,theta_s,theta_s_error\n1e-8,105,0.3,110,\n",
                                  "line 2: column theta_s_error: empty where theta_s = 110 is given; allowed: an "
                                  "error for every theta_s given"),
    "no observable column": ("v,angle\n1e-8,105\n",
                             "line 1: no column 'theta' (nor theta_s, rotation) in the header (v, angle); allowed: "
                             "columns v and at least one of theta"),
}


@pytest.mark.parametrize("case", sorted(BAD_JOINT))
def test_bad_joint_data_are_refused_naming_file_line_and_column(tmp_path, case):
    from softridge_cli.measurements import DataError, read_measurements

    text, expected = BAD_JOINT[case]
    (tmp_path / "d.csv").write_text(text)
    with pytest.raises(DataError) as exc:
        read_measurements([tmp_path / "d.csv"])
    assert str(exc.value).startswith(f"{tmp_path / 'd.csv'}: ") and expected in str(exc.value), str(exc.value)


def test_errors_are_all_or_none_across_files(tmp_path):
    from softridge_cli.measurements import DataError, read_measurements

    (tmp_path / "a.csv").write_text("v,theta,theta_error\n1e-8,105,0.3\n")
    (tmp_path / "b.csv").write_text("v,theta_s\n1e-8,110\n")
    with pytest.raises(DataError, match=r"b\.csv: no column theta_s_error, where the other data files have errors"):
        read_measurements([tmp_path / "a.csv", tmp_path / "b.csv"])
    (tmp_path / "c.csv").write_text("v,theta_s,theta_s_error\n1e-8,110,0.5\n-1e-8,,\n1e-7,111,0.5\n")
    with pytest.raises(DataError, match="line 3: no observable"):
        read_measurements([tmp_path / "a.csv", tmp_path / "c.csv"])


def test_bad_joint_data_through_the_command_exit_2_before_any_solve(tmp_path):
    (tmp_path / "d.csv").write_text("v,theta,theta_error,theta_s\n1e-6,108,0.3,110\n-1e-6,102,0.3,100\n")
    r = softridge("fit", str(SHUTTLEWORTH), "d.csv", "--free", "surface.SL[2]", cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert one_error_line(r.stderr) == ("softridge: error: d.csv: line 1: column theta_s has no theta_s_error, which "
                                        "theta has (theta_error); allowed: an error column for every observable "
                                        "given, or for none")
    assert "model evaluation" not in r.stderr and not (tmp_path / "runs").exists()


def _shuttleworth_truth(v, sets=()):
    """theta, theta_s and the rotation of configs/pdms-water-shuttleworth.toml (SL = [0.0536, 0.0044,
    0.3] N/m) by the nonlinear solver, the fit's own model, at speeds v (m/s)."""
    from softridge_cli.fitting import Model, free_parameters
    from softridge_cli.scene import scenes_from_text

    text = SHUTTLEWORTH.read_text()
    (scene,) = scenes_from_text(text, "x", list(sets))
    keys = ["surface.SL[1]", "surface.SL[2]"]
    return text, Model(text, "x", list(sets), free_parameters(scene, keys)).lines([0.0044, 0.3], v)


@pytest.mark.stress
def test_a_noise_free_nonlinear_joint_data_set_is_fitted_back():
    # theta_s and the rotation alone (no theta) of the two-sided Shuttleworth scene at +-3e-5 m/s, made
    # by the solver itself at gamma_SL^2 = 0.3 N/m, fitted from 0.27: 0.3 to 1e-6 relative (~40 s)
    v = np.array([3e-5, -3e-5])
    sets = ["velocity.values=[3e-5]", "velocity.profiles=[]"]
    text, got = _shuttleworth_truth(v, sets)
    data = _joint_data(v, got, {"theta_s": np.ones(2, bool), "rotation": np.ones(2, bool)},
                       {"theta_s": 0.5, "rotation": 0.5})
    r = fit(text, "x", sets + ["surface.SL=[0.0536, 0.0044, 0.27]"], ["surface.SL[2]"], data, curve=False)
    assert r.success, r.message
    assert r.value[0] == pytest.approx(0.3, rel=1e-6) and r.chi2 < 1e-12


@pytest.mark.stress
def test_coverage_of_the_joint_nonlinear_fit_over_noise_draws():
    # 40 draws of theta (0.3 deg) and theta_s (0.5 deg) of the two-sided Shuttleworth scene (nonlinear
    # solver, gamma_SL^1 = 4.4 mN/m, gamma_SL^2 = 0.3 N/m) at 4 speeds a direction over 3e-7 ... 1e-4
    # m/s, each fitted for both from [3, 250] mN/m: within 1 and 2 standard errors about as often as a
    # Gaussian says (bands of 3 binomial deviations at 40 draws), the errors equal to the scatter of the
    # fitted values to 25 %. make stress runs it (62 min at low priority beside other jobs, with the
    # noise-free one; measured 75 %, 70 % within 1 sigma, 97.5 %, 95 % within 2, scatter/error 0.93, 0.94)
    speeds = np.geomspace(3e-7, 1e-4, 4)
    v = np.concatenate([speeds, -speeds])
    text, got = _shuttleworth_truth(v)
    rng = np.random.default_rng(12)
    sigma = {"theta": 0.3, "theta_s": 0.5}
    rows = np.ones(v.size, bool)
    values, errors = [], []
    for _ in range(40):
        data = _joint_data(v, got, {"theta": rows, "theta_s": rows}, sigma, rng)
        r = fit(text, "x", ["surface.SL=[0.0536, 0.003, 0.25]"], ["surface.SL[1]", "surface.SL[2]"], data,
                curve=False)
        assert r.success, r.message
        values.append(r.value)
        errors.append(r.error)
    values, errors = np.array(values), np.array(errors)
    z = np.abs(values - np.array([0.0044, 0.3])) / errors
    ratio = values.std(axis=0) / errors.mean(axis=0)
    print(f"within 1 sigma {(z < 1).mean(axis=0)}, 2 sigma {(z < 2).mean(axis=0)}, scatter/error {ratio}")
    assert np.all((0.46 < (z < 1).mean(axis=0)) & ((z < 1).mean(axis=0) < 0.90)), (z < 1).mean(axis=0)
    assert np.all((z < 2).mean(axis=0) > 0.84), (z < 2).mean(axis=0)
    assert np.all(np.abs(ratio - 1.0) < 0.25), ratio
