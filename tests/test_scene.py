"""Unit tests of softridge_cli.scene: resolving, validating and expanding scene files."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from softridge_cli.scene import SceneError, load_scenes, scenes_from_text
from scenes import scene_toml

WHERE = "test-scene.toml"

# A small valid scene; no description (it is optional), no [linear] table
# (theta_eq and upsilon default from the surface energies).
BASE = scene_toml("base")

GAMMA, G, TAU = 0.072, 390.0, 0.54


def scene_text(replace: dict[str, str] | None = None, append: str = "", prepend: str = "") -> str:
    """BASE with whole lines replaced (key: exact old line, value: new text, '' drops it)."""
    lines = BASE.splitlines()
    for old, new in (replace or {}).items():
        assert old in lines, f"test bug: {old!r} is not a line of BASE"
        lines = [new if line == old else line for line in lines]
    return prepend + "\n".join(lines) + "\n" + append


def one(text: str, overrides=()):
    scenes = scenes_from_text(text, WHERE, overrides)
    assert len(scenes) == 1
    return scenes[0]


def refused(text: str, *fragments: str, overrides=(), where: str = WHERE) -> str:
    """Assert SceneError with a one-line message naming the file and every fragment."""
    with pytest.raises(SceneError) as info:
        scenes_from_text(text, where, overrides)
    message = str(info.value)
    assert "\n" not in message, message
    assert where in message, message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    return message


# ---------------------------------------------------------------------------
# a valid scene resolves, with the unit conversions
# ---------------------------------------------------------------------------

def test_base_scene_resolves_with_natural_units():
    s = one(BASE)
    assert s.name == "base"
    assert s.gamma == GAMMA and s.G == G and s.tau == TAU and s.n == 0.5
    assert s.v_star == pytest.approx(GAMMA / (G * TAU), rel=1e-15)
    assert s.ell == pytest.approx(GAMMA / G, rel=1e-15)
    np.testing.assert_array_equal(s.velocities, [0.01, 1.0, 100.0])
    assert s.profile_velocities.size == 0
    assert math.isinf(s.thickness) and math.isinf(s.thickness_hat)
    assert s.method == "linear"
    assert s.description == ""
    assert (s.sv.g0, s.sv.g1, s.sv.g2) == (10.0, 0.0, 0.0)
    assert s.source == WHERE


def test_surface_units_newton_per_metre_divide_by_gamma():
    text = scene_text({
        "SV = [10.0, 0.0, 0.0]": 'units = "N/m"\nSV = [0.0396, 0.0072, 0.144]',
        "SL = [10.0, 0.0, 0.0]": "SL = [0.0036, 0.0, 0.0]",
    }, append="[linear]\nupsilon = 0.036\n")
    s = one(text)
    assert s.sv.g0 == pytest.approx(0.0396 / GAMMA)
    assert s.sv.g1 == pytest.approx(0.0072 / GAMMA)
    assert s.sv.g2 == pytest.approx(0.144 / GAMMA)
    assert s.sl.g0 == pytest.approx(0.0036 / GAMMA)
    # an explicit upsilon is in the surface units too
    assert s.upsilon == pytest.approx(0.036 / GAMMA)
    # Young's angle from the converted energies: cos = (0.0396 - 0.0036) / 0.072 = 0.5
    assert s.theta_eq == pytest.approx(math.acos((0.0396 - 0.0036) / GAMMA))
    assert s.theta_eq == pytest.approx(math.radians(60.0))


def test_surface_units_gamma_are_kept():
    s = one(scene_text({"SV = [10.0, 0.0, 0.0]": 'units = "gamma"\nSV = [2.0, 0.5, 1.0]',
                        "SL = [10.0, 0.0, 0.0]": "SL = [1.5, 0.0, 0.0]"}))
    assert s.theta_eq == pytest.approx(math.acos(0.5))
    assert (s.sv.g0, s.sv.g1, s.sv.g2) == (2.0, 0.5, 1.0)


def test_velocity_units_metre_per_second_divide_by_v_star():
    v_star = GAMMA / (G * TAU)
    s = one(scene_text({
        "values = [0.01, 1.0, 100.0]": 'units = "m/s"\nvalues = [1e-6, 3e-4, 2e-2]\nprofiles = [0.0, 1e-5]',
    }))
    np.testing.assert_allclose(s.velocities, np.array([1e-6, 3e-4, 2e-2]) / v_star, rtol=1e-14)
    np.testing.assert_allclose(s.profile_velocities, np.array([0.0, 1e-5]) / v_star, rtol=1e-14)


def test_velocity_units_v_star_are_kept():
    s = one(scene_text({"values = [0.01, 1.0, 100.0]": 'units = "v*"\nvalues = [0.5, 2.0]\nprofiles = [1.0]'}))
    np.testing.assert_array_equal(s.velocities, [0.5, 2.0])
    np.testing.assert_array_equal(s.profile_velocities, [1.0])


def test_layer_thickness_in_metres_gives_thickness_hat():
    s = one(scene_text(append="[substrate]\nthickness = 1.8e-3\n"))
    assert s.thickness == 1.8e-3
    assert s.thickness_hat == pytest.approx(1.8e-3 / (GAMMA / G), rel=1e-14)
    assert s.thickness_hat == pytest.approx(9.75, rel=1e-12)


@pytest.mark.parametrize("value", ['"inf"', "inf"])
def test_thickness_inf_is_a_half_space(value):
    # the string "inf" and the TOML float inf both mean a half-space
    s = one(scene_text(append=f"[substrate]\nthickness = {value}\n"))
    assert math.isinf(s.thickness) and s.thickness > 0
    assert math.isinf(s.thickness_hat)


def test_default_theta_eq_is_young_angle():
    s = one(scene_text({
        "SV = [10.0, 0.0, 0.0]": "SV = [1.3, 0.0, 0.0]",
        "SL = [10.0, 0.0, 0.0]": "SL = [0.9, 0.0, 0.0]",
    }))
    assert s.theta_eq == pytest.approx(math.acos(1.3 - 0.9), rel=1e-14)
    assert s.young_angle == pytest.approx(math.acos(0.4))


def test_default_upsilon_is_mean_zero_strain_stress():
    # the "working" asymmetric Shuttleworth scene: Upsilon(0) = g0 + g1 = 11 and 9.5
    s = one(scene_text({
        "SV = [10.0, 0.0, 0.0]": "SV = [5.5, 5.5, 10.0]",
        "SL = [10.0, 0.0, 0.0]": "SL = [5.0, 4.5, 10.0]",
    }))
    assert s.upsilon_sv0 == pytest.approx(11.0)
    assert s.upsilon_sl0 == pytest.approx(9.5)
    assert s.upsilon == pytest.approx(0.5 * ((5.5 + 5.5) + (5.0 + 4.5)))
    assert s.theta_eq == pytest.approx(math.acos(5.5 - 5.0))
    assert s.has_shuttleworth


def test_explicit_theta_eq_in_degrees_and_upsilon():
    s = one(scene_text(append="[linear]\ntheta_eq = 105.0\nupsilon = 0.375\n"))
    assert s.theta_eq == pytest.approx(math.radians(105.0))
    assert s.upsilon == 0.375


@pytest.mark.parametrize("lo, hi, num", [(1e-4, 1e4, 33), (1e-3, 1e3, 13), (100.0, 0.01, 5)])
def test_log_range(lo, hi, num):
    s = one(scene_text({"values = [0.01, 1.0, 100.0]": f"range = {{ min = {lo!r}, max = {hi!r}, num = {num} }}"}))
    expected = np.logspace(math.log10(lo), math.log10(hi), num)
    np.testing.assert_allclose(s.velocities, expected, rtol=1e-13)
    assert s.velocities[0] == pytest.approx(lo) and s.velocities[-1] == pytest.approx(hi)


def test_linear_range():
    s = one(scene_text({"values = [0.01, 1.0, 100.0]":
                        'range = { min = -2.0, max = 3.0, num = 11, spacing = "linear" }'}))
    np.testing.assert_allclose(s.velocities, np.linspace(-2.0, 3.0, 11), rtol=0, atol=1e-15)


@pytest.mark.parametrize("lo, hi", [(-100.0, -0.01), (-1e-3, -10.0)])
def test_negative_log_range(lo, hi):
    s = one(scene_text({"values = [0.01, 1.0, 100.0]": f'range = {{ min = {lo!r}, max = {hi!r}, num = 9, spacing = "log" }}'}))
    expected = -np.logspace(math.log10(-lo), math.log10(-hi), 9)
    np.testing.assert_allclose(s.velocities, expected, rtol=1e-13)
    np.testing.assert_allclose(s.velocities, np.geomspace(lo, hi, 9), rtol=1e-12)
    assert np.all(s.velocities < 0)


def test_load_scenes_reads_a_file(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(BASE, encoding="utf-8")
    scenes = load_scenes(path)
    assert [s.name for s in scenes] == ["base"]
    assert scenes[0].source == str(path)
    scenes = load_scenes(str(path), ["rheology.n=0.25"])
    assert scenes[0].n == 0.25


def test_settings_keep_the_merged_table():
    s = one(BASE)
    assert s.settings["rheology"] == {"G": 390.0, "tau": 0.54, "n": 0.5}
    assert s.settings["name"] == "base"


# ---------------------------------------------------------------------------
# bad input: SceneError, one line, naming the file, the key and what is allowed
# ---------------------------------------------------------------------------

def test_unknown_top_level_key_suggests():
    msg = refused(scene_text(prepend='nmae = "x"\n'), "nmae", "unknown key", "did you mean 'name'?", "allowed:",
                  "rheology", "velocity")
    assert msg.startswith(WHERE)


def test_unknown_nested_key_suggests():
    text = scene_text({"tau = 0.54": "tua = 0.54"})
    refused(text, "rheology.tua", "unknown key", "did you mean 'tau'?", "allowed: G, n, table, tau")


def test_unknown_nested_key_beside_a_valid_one():
    refused(scene_text({"tau = 0.54": "tau = 0.54\ntua = 1.0"}), "rheology.tua", "did you mean 'tau'?")


def test_unknown_key_without_close_match_lists_allowed():
    msg = refused(scene_text(append="[output]\nzzz = 1\n"), "output.zzz", "unknown key",
                  "allowed: passive_strain, profile_points, profile_window")
    assert "did you mean" not in msg


@pytest.mark.parametrize("old, new, key, shown, allowed", [
    ("G = 390.0", 'G = "390"', "rheology.G", '"390"', "allowed: a positive number"),
    ("G = 390.0", "G = true", "rheology.G", "True", "allowed: a positive number"),
    ("gamma = 0.072", 'gamma = "0.072"', "liquid.gamma", '"0.072"', "allowed: a positive number"),
    ("n = 0.5", "n = false", "rheology.n", "False", "allowed: a number in (0, 1)"),
    ("n = 0.5", "n = [0.5]", "rheology.n", "[0.5]", "allowed: a number in (0, 1)"),
])
def test_wrong_type_for_a_number(old, new, key, shown, allowed):
    refused(scene_text({old: new}), f"{key}: {shown} is not allowed", allowed)


@pytest.mark.parametrize("value, shown", [("1", "1"), ('"true"', '"true"'), ("0", "0")])
def test_passive_strain_is_a_boolean(value, shown):
    refused(scene_text(), f"output.passive_strain (from --set): {shown} is not allowed", "allowed: true or false",
            overrides=[f"output.passive_strain={value}"])
    assert one(scene_text()).passive_strain is True
    assert one(scene_text(), ["output.passive_strain=false"]).passive_strain is False


def test_list_of_two_for_sv():
    refused(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [10.0, 0.0]"}), "surface.SV", "[10.0, 0.0]",
            "allowed: a list of three numbers")


def test_list_with_a_string_for_sl():
    refused(scene_text({"SL = [10.0, 0.0, 0.0]": 'SL = [10.0, "a", 0.0]'}), "surface.SL",
            "allowed: a list of three numbers")


def test_table_expected_but_number_given():
    text = scene_text({"[rheology]": "", "G = 390.0": "", "tau = 0.54": "", "n = 0.5": ""},
                      prepend="rheology = 3\n")
    refused(text, "rheology", "must be a table", "G, n, table, tau")


@pytest.mark.parametrize("n", ["0", "0.0", "1", "1.0", "1.5", "-0.2"])
def test_exponent_outside_open_unit_interval(n):
    refused(scene_text({"n = 0.5": f"n = {n}"}), "rheology.n", f"{n} is not allowed", "allowed: a number in (0, 1)",
            "not integrable")


@pytest.mark.parametrize("old, key", [("G = 390.0", "G"), ("tau = 0.54", "tau"), ("gamma = 0.072", "gamma")])
@pytest.mark.parametrize("value", ["0", "0.0", "-1.0"])
def test_moduli_times_tensions_must_be_positive(old, key, value):
    table = "liquid" if key == "gamma" else "rheology"
    refused(scene_text({old: f"{key} = {value}"}), f"{table}.{key}", "is not allowed", "allowed: a positive number")


@pytest.mark.parametrize("old, key", [
    ('name = "base"', "name"),
    ("gamma = 0.072", "liquid.gamma"),
    ("n = 0.5", "rheology.n"),
    ("SV = [10.0, 0.0, 0.0]", "surface.SV"),
    ("tau = 0.54", "rheology.tau"),
])
def test_missing_required_key(old, key):
    msg = refused(scene_text({old: ""}), key, "missing", "required:")
    assert msg.startswith(f"{WHERE}: {key}: ")


def test_missing_required_table():
    refused(scene_text({"[liquid]": "", "gamma = 0.072": ""}), "liquid.gamma", "missing", "positive number")


def test_malformed_toml_reports_line():
    text = scene_text({"n = 0.5": "n = 0.5 0.6"})
    line = text.splitlines().index("n = 0.5 0.6") + 1
    msg = refused(text, "malformed TOML")
    assert re.search(rf"\bline {line}\b", msg), msg


def test_both_velocity_values_and_range():
    text = scene_text({"values = [0.01, 1.0, 100.0]": "values = [1.0]\nrange = { min = 1.0, max = 10.0, num = 3 }"})
    refused(text, "velocity", "exactly one of velocity.values or velocity.range")


def test_neither_velocity_values_nor_range():
    refused(scene_text({"values = [0.01, 1.0, 100.0]": ""}), "velocity", "exactly one of velocity.values or velocity.range")
    refused(scene_text({"[velocity]": "", "values = [0.01, 1.0, 100.0]": ""}), "velocity",
            "exactly one of velocity.values or velocity.range")


def test_empty_velocity_values():
    refused(scene_text({"values = [0.01, 1.0, 100.0]": "values = []"}), "velocity.values", "non-empty list")


@pytest.mark.parametrize("lo, hi", [(0.0, 10.0), (1.0, 0.0), (-1.0, 10.0), (1.0, -10.0)])
def test_log_range_with_zero_or_sign_change(lo, hi):
    text = scene_text({"values = [0.01, 1.0, 100.0]": f'range = {{ min = {lo}, max = {hi}, num = 5, spacing = "log" }}'})
    refused(text, "velocity.range", "log spacing", "non-zero", "one sign")


def test_linear_range_through_zero_is_fine():
    s = one(scene_text({"values = [0.01, 1.0, 100.0]": 'range = { min = -1.0, max = 1.0, num = 3, spacing = "linear" }'}))
    np.testing.assert_array_equal(s.velocities, [-1.0, 0.0, 1.0])


def test_range_with_bad_num_and_spacing():
    refused(scene_text({"values = [0.01, 1.0, 100.0]": "range = { min = 1.0, max = 10.0, num = 0 }"}),
            "velocity.range.num", "an integer from 1 to 100000")
    refused(scene_text({"values = [0.01, 1.0, 100.0]": 'range = { min = 1.0, max = 10.0, num = 3, spacing = "lin" }'}),
            "velocity.range.spacing", '"log" or "linear"')
    refused(scene_text({"values = [0.01, 1.0, 100.0]": "range = { min = 1.0, num = 3 }"}),
            "velocity.range.max", "missing")


@pytest.mark.parametrize("theta", ["0", "0.0", "180", "180.0", "-10", "200.5"])
def test_theta_eq_outside_open_interval(theta):
    refused(scene_text(append=f"[linear]\ntheta_eq = {theta}\n"), "linear.theta_eq", "allowed: a number in (0, 180)")


def test_nonlinear_method_and_what_it_refuses():
    nl = '[solver]\nmethod = "nonlinear"\n'
    s = one(scene_text(append=nl))
    assert s.method == "nonlinear" and s.fft == "pyfftw"
    assert one(scene_text(append=nl + 'fft = "numpy"\n')).fft == "numpy"
    assert one(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [5.0, 5.0, 10.0]"}, append=nl)).has_shuttleworth
    refused(scene_text(append=nl + "[substrate]\nthickness = 1e-14\n"), "substrate.thickness", "at least")
    # no Young angle is no input error for the nonlinear solver: it solves for the angles
    assert one(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [12.0, 0.0, 0.0]"}, append=nl)).method == "nonlinear"



def test_the_front_line_alone_needs_the_graded_mesh_and_no_profiles():
    nl = '[solver]\nmethod = "nonlinear"\n'
    front = {"values = [0.01, 1.0, 100.0]": 'values = [0.01, 1.0, 100.0]\nlines = "front"'}
    s = one(scene_text(front, append=nl))
    assert s.lines == ("front",) and s.nonlinear_discretisation == "graded"
    assert one(scene_text(append=nl)).lines == ("front", "rear")
    # a scene of both lines keeps its fingerprint (its run files and journals stay valid)
    assert one(scene_text(append=nl)).fingerprint() == one(scene_text(
        {"values = [0.01, 1.0, 100.0]": 'values = [0.01, 1.0, 100.0]\nlines = "both"'}, append=nl)).fingerprint()
    assert s.fingerprint() != one(scene_text(append=nl)).fingerprint()
    refused(scene_text(front), "velocity.lines", "linear theory", 'allowed: "both"')
    refused(scene_text(front, append=nl + 'discretisation = "periodic"\n'), "velocity.lines", "periodic grid")
    refused(scene_text({"values = [0.01, 1.0, 100.0]": 'values = [0.01, 1.0]\nprofiles = [1.0]\nlines = "front"'},
                       append=nl), "velocity.profiles", "allowed: []")
    refused(scene_text({"values = [0.01, 1.0, 100.0]": 'values = [0.01]\nlines = "rear"'}, append=nl),
            "velocity.lines", '"both"', '"front"')


def test_nonlinear_refuses_surfaces_that_wrinkle_flat():
    """Υ(0) = g0 + g1 ≤ 0, or a Shuttleworth surface with dΥ/dε(0) = 2 g1 + g2 ≤ 0: the flat far field
    has a zero mode (tests/test_shuttleworth.py), so there is no ridge to solve for."""
    nl = '[solver]\nmethod = "nonlinear"\n'
    refused(scene_text({"SL = [10.0, 0.0, 0.0]": "SL = [2.0, -2.0, 5.0]"}, append=nl),
            "surface.SL", "g0 + g1 = 0 gamma is not positive", "allowed: g0 + g1 > 0")
    refused(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [2.0, -0.6, 0.5]"}, append=nl),
            "surface.SV", "2 g1 + g2 = -0.7 gamma", "allowed: 2 g1 + g2 > 0")
    refused(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [2.0, -1.0, 2.0]"}, append=nl), "surface.SV", "2 g1 + g2 = 0 gamma")
    # constant tensions have no strain stiffness to lose; the linear theory uses the mean tension only
    assert one(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [2.0, 0.0, 0.0]"}, append=nl)).method == "nonlinear"
    assert one(scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [10.0, -3.0, 0.5]"})).method == "linear"


def test_unknown_method_refused():
    refused(scene_text(append='[solver]\nmethod = "spectral"\n'), "solver.method", '"spectral"',
            'allowed: "linear" or "nonlinear"')


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(SceneError) as info:
        load_scenes(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert str(path) in msg and "no such file" in msg


def test_file_not_utf8(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes(BASE.replace('"base"', '"b\xe9se"').encode("latin-1"))
    with pytest.raises(SceneError) as info:
        load_scenes(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)
    assert "not UTF-8 text" in str(info.value) and "allowed: a TOML scene file" in str(info.value)


def test_a_run_file_given_as_a_scene_is_named_so(tmp_path):
    import h5py

    path = tmp_path / "run.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "softridge-run"
    with pytest.raises(SceneError) as info:
        load_scenes(path)
    assert str(info.value) == (f"{path}: is an HDF5 file (a run file: softridge plot reads it), not a scene file; "
                               "allowed: a TOML scene file")


def test_no_young_angle_and_no_theta_eq():
    text = scene_text({"SV = [10.0, 0.0, 0.0]": "SV = [3.0, 0.0, 0.0]", "SL = [10.0, 0.0, 0.0]": "SL = [1.0, 0.0, 0.0]"})
    refused(text, "linear.theta_eq", "missing", "no Young angle", "allowed: a number in (0, 180)")
    # giving theta_eq makes the same surfaces usable
    s = one(text + "[linear]\ntheta_eq = 120.0\n")
    assert s.theta_eq == pytest.approx(math.radians(120.0))
    assert s.young_angle is None


def test_where_names_the_file_given():
    refused(scene_text({"n = 0.5": "n = 2.0"}), "rheology.n", where="configs/other-name.toml")


# ---------------------------------------------------------------------------
# [[scene]] tables
# ---------------------------------------------------------------------------

def test_scene_tables_inherit_and_deep_merge():
    text = scene_text(append="""
[[scene]]
name = "soft"
rheology = { n = 0.3 }

[[scene]]
name = "layer"
description = "a thin layer"
substrate = { thickness = 1.8e-4 }

[[scene]]
""")
    soft, layer, base = scenes_from_text(text, WHERE)
    assert (soft.name, layer.name, base.name) == ("soft", "layer", "base")
    assert soft.n == 0.3
    assert soft.G == G and soft.tau == TAU and soft.gamma == GAMMA   # rheology.G kept by the deep merge
    assert math.isinf(soft.thickness)
    assert layer.n == 0.5 and layer.thickness == 1.8e-4 and layer.description == "a thin layer"
    assert base.n == 0.5 and math.isinf(base.thickness)
    for s in (soft, layer, base):
        np.testing.assert_array_equal(s.velocities, [0.01, 1.0, 100.0])


def test_scene_table_errors_name_file_and_scene():
    text = scene_text(append='[[scene]]\nname = "a"\n[[scene]]\nname = "b"\nrheology = { n = 1.5 }\n')
    refused(text, "scene[1]", "rheology.n", "a number in (0, 1)")


def test_scene_table_velocity_range_replaces_inherited_values():
    text = scene_text(append='[[scene]]\nname = "a"\n[[scene]]\nname = "b"\n'
                             "velocity = { range = { min = 1.0, max = 100.0, num = 3 } }\n")
    a, b = scenes_from_text(text, WHERE)
    np.testing.assert_array_equal(a.velocities, [0.01, 1.0, 100.0])
    np.testing.assert_allclose(b.velocities, [1.0, 10.0, 100.0], rtol=1e-14)


def test_duplicate_scene_names_refused():
    text = scene_text(append='[[scene]]\nname = "twin"\n[[scene]]\nname = "twin"\n')
    refused(text, "name", "unique", "twin")


def test_duplicate_scene_names_by_inheritance_refused():
    refused(scene_text(append="[[scene]]\n[[scene]]\nrheology = { n = 0.3 }\n"), "name", "unique", "base")


def test_scene_must_be_array_of_tables():
    refused(scene_text(prepend="scene = 3\n"), "scene", "[[scene]]")


# ---------------------------------------------------------------------------
# [sweep]
# ---------------------------------------------------------------------------

SWEEP = """
[sweep]
"rheology.n" = [0.3, 0.5, 0.7]
"substrate.thickness" = ["inf", 1.8e-3]
"""


def test_sweep_cartesian_product():
    scenes = scenes_from_text(scene_text(append=SWEEP), WHERE)
    assert len(scenes) == 6
    names = [s.name for s in scenes]
    assert len(set(names)) == 6
    expected = {f"base-n{n}-thickness{h}": (n, h)
                for n, h in itertools.product(["0.3", "0.5", "0.7"], ["inf", "0.0018"])}
    assert set(names) == set(expected)
    combos = set()
    for s in scenes:
        n_label, h_label = expected[s.name]
        # each scene carries its own combination, resolved and in its settings
        assert s.n == float(n_label)
        assert s.thickness == float(h_label)
        assert s.settings["rheology"]["n"] == float(n_label)
        assert s.settings["rheology"]["G"] == G
        combos.add((s.n, s.thickness))
    assert combos == set(itertools.product([0.3, 0.5, 0.7], [math.inf, 1.8e-3]))


def test_sweep_as_nested_table():
    scenes = scenes_from_text(scene_text(append="[sweep.rheology]\nn = [0.2, 0.4]\n"), WHERE)
    assert [(s.name, s.n) for s in scenes] == [("base-n0.2", 0.2), ("base-n0.4", 0.4)]


def test_sweep_in_scene_tables_combines_with_top_level():
    text = scene_text(append='[sweep]\n"rheology.n" = [0.3, 0.6]\n'
                             '[[scene]]\nname = "a"\n'
                             '[[scene]]\nname = "b"\nsweep = { "liquid.gamma" = [0.05, 0.07] }\n')
    scenes = scenes_from_text(text, WHERE)
    assert [s.name for s in scenes] == ["a-n0.3", "a-n0.6", "b-n0.3-gamma0.05", "b-n0.3-gamma0.07",
                                        "b-n0.6-gamma0.05", "b-n0.6-gamma0.07"]
    assert [s.gamma for s in scenes[2:]] == [0.05, 0.07, 0.05, 0.07]


def test_sweep_values_are_validated():
    refused(scene_text(append='[sweep]\n"rheology.n" = [0.3, 1.5]\n'), "rheology.n", "1.5", "a number in (0, 1)")


@pytest.mark.parametrize("sweep", ["rheology = [1, 2]", 'name = ["a", "b"]', "surface = [1]"])
def test_sweeping_a_table_or_name_refused(sweep):
    key = sweep.split(" ")[0]
    refused(scene_text(append=f"[sweep]\n{sweep}\n"), f"sweep.{key}", "cannot be swept", "allowed:")


def test_sweep_unknown_key_suggests():
    refused(scene_text(append='[sweep]\n"rheology.tua" = [1.0, 2.0]\n'), "sweep.rheology.tua", "unknown key",
            "did you mean 'tau'?", "allowed: G, n, table, tau")
    refused(scene_text(append='[sweep]\n"rheolgy.n" = [0.3]\n'), "sweep.rheolgy", "did you mean 'rheology'?")


@pytest.mark.parametrize("values", ["[]", "0.3"])
def test_sweep_needs_a_non_empty_list(values):
    refused(scene_text(append=f'[sweep]\n"rheology.n" = {values}\n'), "sweep.rheology.n", "non-empty list")


def test_sweep_into_a_non_table_names_the_file():
    text = scene_text({"[rheology]": "", "G = 390.0": "", "tau = 0.54": "", "n = 0.5": ""},
                      prepend="rheology = 3\n", append='[sweep]\n"rheology.n" = [0.3]\n')
    refused(text, "rheology")


def test_sweep_velocity_values_replaces_range():
    text = scene_text({"values = [0.01, 1.0, 100.0]": "range = { min = 1.0, max = 100.0, num = 3 }"},
                      append='[sweep]\n"velocity.values" = [[1.0], [2.0, 3.0]]\n')
    scenes = scenes_from_text(text, WHERE)
    assert [s.velocities.tolist() for s in scenes] == [[1.0], [2.0, 3.0]]
    assert len({s.name for s in scenes}) == 2


# ---------------------------------------------------------------------------
# --set overrides
# ---------------------------------------------------------------------------

def test_override_parsed_as_toml():
    s = one(BASE, ["rheology.n=0.3", "liquid.gamma = 0.05", "surface.SV=[2.0, 1.0, 0.0]",
                   "surface.SL = [1.5, 0.0, 0.0]"])
    assert s.n == 0.3 and s.gamma == 0.05
    assert (s.sv.g0, s.sv.g1, s.sv.g2) == (2.0, 1.0, 0.0)
    assert s.sl.g0 == 1.5 and s.theta_eq == pytest.approx(math.acos(0.5))
    assert s.v_star == pytest.approx(0.05 / (G * TAU))


def test_override_bare_word_is_a_string():
    s = one(BASE, ["name=renamed", "description=hello world", 'velocity.units=m/s', "surface.units=N/m",
                   "output.profile_window=auto"])
    assert s.name == "renamed" and s.description == "hello world"
    assert s.profile_window is None
    np.testing.assert_allclose(s.velocities, np.array([0.01, 1.0, 100.0]) / (GAMMA / (G * TAU)))
    assert s.sv.g0 == pytest.approx(10.0 / GAMMA)


def test_override_quoted_string_and_inf():
    s = one(scene_text(append="[substrate]\nthickness = 1e-3\n"), ['solver.method="linear"', "substrate.thickness=inf"])
    assert s.method == "linear"
    assert math.isinf(s.thickness)


def test_override_unknown_key_suggests():
    with pytest.raises(SceneError) as info:
        scenes_from_text(BASE, WHERE, ["rheology.tua=3"])
    msg = str(info.value)
    assert "\n" not in msg
    assert "--set" in msg and "rheology.tua" in msg and "did you mean 'tau'?" in msg and "allowed: G, n, table, tau" in msg
    with pytest.raises(SceneError, match=r"did you mean 'rheology'\?"):
        scenes_from_text(BASE, WHERE, ["rheolgy.n=0.3"])


def test_override_without_equals_or_of_a_table():
    with pytest.raises(SceneError, match="expected key.path=value"):
        scenes_from_text(BASE, WHERE, ["rheology.n"])
    with pytest.raises(SceneError, match="is a table"):
        scenes_from_text(BASE, WHERE, ["rheology=3"])


@pytest.mark.parametrize("override, key", [
    ("rheology.n=1.5", "rheology.n"),
    ("rheology.n=0", "rheology.n"),
    ("liquid.gamma=-1", "liquid.gamma"),
    ("velocity.values=[]", "velocity.values"),
    ("linear.theta_eq=180", "linear.theta_eq"),
    ("solver.fft=fftpack", "solver.fft"),
])
def test_override_making_a_value_invalid_says_from_set(override, key):
    refused(BASE, f"{key} (from --set)", overrides=[override])


def test_override_that_is_not_a_table_names_the_file():
    text = scene_text({"[liquid]": "", "gamma = 0.072": ""}, prepend="liquid = 3\n")
    refused(text, "liquid", overrides=["liquid.gamma=0.072"])


def test_override_values_replaces_range_in_file():
    text = scene_text({"values = [0.01, 1.0, 100.0]": "range = { min = 1.0, max = 100.0, num = 3 }"})
    s = one(text, ["velocity.values=[0.5, 5.0]"])
    np.testing.assert_array_equal(s.velocities, [0.5, 5.0])
    assert "range" not in s.settings["velocity"]


def test_override_range_replaces_values_in_file():
    s = one(BASE, ["velocity.range={ min = 1.0, max = 1000.0, num = 4 }"])
    np.testing.assert_allclose(s.velocities, [1.0, 10.0, 100.0, 1000.0], rtol=1e-14)
    assert "values" not in s.settings["velocity"]


def test_override_removes_a_sweep_axis():
    scenes = scenes_from_text(scene_text(append=SWEEP), WHERE, ["rheology.n=0.4"])
    assert [s.name for s in scenes] == ["base-thicknessinf", "base-thickness0.0018"]
    assert all(s.n == 0.4 for s in scenes)
    s = one(scene_text(append='[sweep]\n"rheology.n" = [0.3, 0.5]\n'), ["rheology.n=0.4"])
    assert s.name == "base" and s.n == 0.4


def test_override_applies_to_every_scene():
    text = scene_text(append='[[scene]]\nname = "a"\n[[scene]]\nname = "b"\nrheology = { n = 0.3 }\n')
    scenes = scenes_from_text(text, WHERE, ["rheology.n=0.7"])
    assert [s.n for s in scenes] == [0.7, 0.7]


# ---------------------------------------------------------------------------
# property tests
# ---------------------------------------------------------------------------

def _scene_with(gamma: float, g: float, tau: float, n: float) -> str:
    return scene_text({
        "gamma = 0.072": f"gamma = {gamma!r}",
        "G = 390.0": f"G = {g!r}",
        "tau = 0.54": f"tau = {tau!r}",
        "n = 0.5": f"n = {n!r}",
    })


@settings(max_examples=150, deadline=None)
@given(
    gamma=st.floats(1e-4, 1.0),
    g=st.floats(1e-1, 1e8),
    tau=st.floats(1e-6, 1e4),
    n=st.floats(0.0, 1.0, exclude_min=True, exclude_max=True),
)
def test_property_natural_units(gamma, g, tau, n):
    s = one(_scene_with(gamma, g, tau, n))
    assert (s.gamma, s.G, s.tau, s.n) == (gamma, g, tau, n)
    assert s.v_star == pytest.approx(gamma / (g * tau), rel=1e-14)
    assert s.ell == pytest.approx(gamma / g, rel=1e-14)


@settings(max_examples=150, deadline=None)
@given(n=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.floats(min_value=1.0, allow_nan=False)))
def test_property_exponent_outside_unit_interval_refused(n):
    with pytest.raises(SceneError) as info:
        scenes_from_text(_scene_with(0.072, 390.0, 0.54, n), WHERE)
    msg = str(info.value)
    assert "\n" not in msg and WHERE in msg and "rheology.n" in msg and "(0, 1)" in msg


@pytest.mark.parametrize("text,key,allowed", [
    ('range = { min = 1e-3, max = 1e3, num = 100000000 }', "velocity.range.num", "an integer from 1 to 100000"),
    ("values = [" + ", ".join(["1.0"] * 100001) + "]", "velocity.values", "at most 100000 numbers"),
    ("values = [1.0]\nprofiles = [" + ", ".join(["1.0"] * 101) + "]", "velocity.profiles", "at most 100"),
])
def test_size_limits_are_checked_up_front(text, key, allowed):
    # a hundred million speeds used to hang without a word: every size is bounded at input
    with pytest.raises(SceneError) as exc:
        scenes_from_text(scene_toml("big", velocity=(text,)))
    assert f"{key}: " in str(exc.value) and allowed in str(exc.value)


def test_too_many_swept_scenes_are_refused_before_they_are_made():
    text = scene_toml("big", extra='[sweep]\n"rheology.n" = [' + ", ".join(["0.5"] * 101) + ']\n'
                                   '"rheology.G" = [' + ", ".join(["390.0"] * 101) + "]\n")
    with pytest.raises(SceneError, match=r"sweep: 10201 scenes \(101 x 101 sweep values\); allowed: at most 10000"):
        scenes_from_text(text)


# ---------------------------------------------------------------------------
# plausibility: accepted, but warned about (one line each, naming the file, the key and the range)
# ---------------------------------------------------------------------------

def test_a_plausible_scene_has_no_warnings():
    (scene,) = scenes_from_text(scene_toml("ok", extra='[substrate]\nthickness = 1e-3\n'), "ok.toml")
    assert scene.warnings == ()


@pytest.mark.parametrize("old, new, key, words", [
    ("gamma = 0.072", "gamma = 72", "liquid.gamma", ["72 N/m", "0.001 to 1 N/m", "water: 0.072 N/m", "mN/m"]),
    ("G = 390.0", "G = 0.39", "rheology.G", ["0.39 Pa", "1 to 1e+09 Pa", "kPa"]),
    ("G = 390.0", "G = 3.9e10", "rheology.G", ["3.9e+10 Pa", "1 Pa to 1 GPa"]),
    ("tau = 0.54", "tau = 1e8", "rheology.tau", ["1e+08 s", "1e-09 to 1e+06 s"]),
    ("tau = 0.54", "tau = 1e-12", "rheology.tau", ["1e-12 s"]),
])
def test_a_value_orders_of_magnitude_from_any_liquid_or_gel_is_warned_of(old, new, key, words):
    (scene,) = scenes_from_text(scene_toml("odd").replace(old, new), "odd.toml")
    (warning,) = scene.warnings
    assert warning.startswith(f"odd.toml: {key} = "), warning
    assert all(w in warning for w in words), warning
    assert scene.fingerprint() == scenes_from_text(scene_toml("odd").replace(old, new), "x.toml")[0].fingerprint()


def test_a_layer_thickness_that_looks_like_mm_is_warned_of():
    (scene,) = scenes_from_text(scene_toml("thick", extra="[substrate]\nthickness = 2.0\n"), "t.toml")
    (warning,) = scene.warnings
    assert warning.startswith("t.toml: substrate.thickness = 2 m is outside 1e-09 to 0.1 m"), warning
    assert "is it in mm? 2 mm = 0.002 m" in warning


def test_surface_values_in_n_per_m_without_units_are_warned_of():
    text = scene_toml("water", sv="[0.042, 0.0, 0.0]", sl="[0.058, 0.0, 0.0]",
                      extra="[linear]\ntheta_eq = 90.0\n")
    (scene,) = scenes_from_text(text, "w.toml")
    (warning,) = scene.warnings
    assert warning.startswith("w.toml: surface.units: not given"), warning
    assert "surface.SV = [0.042, 0, 0]" in warning and "0.042 gamma" in warning
    assert 'look like N/m: set surface.units = "N/m"' in warning
    given = text.replace("[surface]\n", '[surface]\nunits = "N/m"\n')   # the same values, said to be N/m: fine
    assert scenes_from_text(given, "w.toml")[0].warnings == ()
    assert scenes_from_text(scene_toml("low", sv="[0.49, 0.0, 0.0]"), "l.toml")[0].warnings == ()   # 0.49 gamma
