"""HDF5 run files: round trip, self-description (units, dimensions), xarray, atomic writes."""

from __future__ import annotations

import math
import os

import h5py
import numpy as np
import pytest
import xarray as xr

from softridge_cli import __version__
from softridge_cli.results import LineResult, Status
from softridge_cli.runfile import LINE_QUANTITIES, RunFileError, read_run, write_run
from softridge_cli.scene import scenes_from_text
from softridge_cli.sweep import run_scene
from scenes import scene_toml

SCENE = scene_toml("demo", velocity=("values = [-1.0, 0.0, 0.01, 1.0, 100.0]", "profiles = [0.0, 10.0]"),
                   extra="[output]\nprofile_points = 12\n")


@pytest.fixture(scope="module")
def run():
    (scene,) = scenes_from_text(SCENE, "demo.toml")
    return run_scene(scene)


@pytest.fixture
def written(tmp_path, run):
    path = write_run(tmp_path / "out.h5", [run], command_line="softridge sweep demo.toml",
                     scene_file="demo.toml", scene_text=SCENE)
    return path


def test_round_trip_values(written, run):
    root, (s,) = read_run(written)
    assert root["software_version"] == __version__
    assert root["command_line"] == "softridge sweep demo.toml"
    assert root["scene_file_text"] == SCENE
    np.testing.assert_array_equal(s.velocity, [p.velocity for p in run.points])
    np.testing.assert_array_equal(s.status, [int(p.status) for p in run.points])
    assert s.message == [p.message for p in run.points]
    for name in LineResult.names():
        np.testing.assert_array_equal(s.front[name], [getattr(p.front, name) for p in run.points])
        np.testing.assert_array_equal(s.rear[name], [getattr(p.rear, name) for p in run.points])
    assert s.profiles is not None
    np.testing.assert_array_equal(s.profiles["phi"][1], run.profiles[1].phi)
    np.testing.assert_array_equal(s.profiles["x"], run.profiles[0].x)


def test_required_paths_units_and_parameters(written, run):
    with h5py.File(written, "r") as f:
        g = f["demo"]
        assert g["velocity"].attrs["units"] == "v*"
        for line in ("front", "rear"):
            for name in ("theta", "delta_theta", "theta_s", "rotation", "phi_minus", "phi_plus",
                         "eps_minus", "eps_plus", "delta_theta_error"):
                ds = g[line][name]
                assert ds.shape == (5,)
                assert ds.attrs["units"] == LINE_QUANTITIES[name][0]
        assert "undefined" in g["front"]["eps_minus"].attrs  # ε± undefined without Shuttleworth
        for name in ("velocity", "x", "phi", "eps", "h"):
            assert name in g["profiles"]
        assert g["profiles"]["phi"].shape == (2, 12)
        assert g["profiles"]["x"].attrs["units"] == "gamma/G"
        a = g.attrs
        scene = run.scene
        assert a["gamma"] == 0.072 and a["gamma_units"] == "N/m"
        assert a["G"] == 390.0 and a["tau"] == 0.54 and a["n"] == 0.5
        assert a["v_star"] == pytest.approx(0.072 / (390 * 0.54)) and a["v_star_units"] == "m/s"
        assert a["ell"] == pytest.approx(0.072 / 390) and a["ell_units"] == "m"
        np.testing.assert_allclose(a["gamma_SV"], [0.72, 0.0, 0.0])
        assert a["upsilon"] == pytest.approx(scene.upsilon * 0.072)
        np.testing.assert_allclose(g["velocity_si"][()], g["velocity"][()] * a["v_star"])
        assert list(g["status"].attrs["flag_values"]) == [int(s) for s in Status]


def test_xarray_reads_labelled_arrays(written):
    ds = xr.open_dataset(written, group="demo", engine="h5netcdf")
    assert ds["status"].dims == ("velocity",)
    np.testing.assert_allclose(ds["velocity"].values, [-1.0, 0.0, 0.01, 1.0, 100.0])
    front = xr.open_dataset(written, group="demo/front", engine="h5netcdf")
    assert front["delta_theta"].dims == ("velocity",)
    assert front["delta_theta"].attrs["units"] == "rad"
    sel = front["delta_theta"].sel(velocity=1.0).item()
    assert sel == pytest.approx(1.3012e-2, abs=5e-7)
    prof = xr.open_dataset(written, group="demo/profiles", engine="h5netcdf")
    assert prof["phi"].dims == ("profile_velocity", "x")
    assert prof["h"].sel(profile_velocity=10.0).shape == (12,)
    np.testing.assert_array_equal(prof["velocity"].values, [0.0, 10.0])
    for d in (ds, front, prof):
        d.close()


def test_xarray_datatree_opens_the_whole_file(written):
    tree = xr.open_datatree(written, engine="h5netcdf")
    assert tree["demo/front"].dataset["delta_theta"].sel(velocity=1.0).item() == pytest.approx(1.3012e-2, abs=5e-7)
    assert tree["demo/profiles"].dataset["phi"].dims == ("profile_velocity", "x")
    tree.close()


def test_failed_points_are_never_numbers(tmp_path):
    text = SCENE.replace("SV = [10.0, 0.0, 0.0]", "SV = [5.5, 5.5, 10.0]").replace(
        "SL = [10.0, 0.0, 0.0]", "SL = [4.5, 4.5, 10.0]")
    (scene,) = scenes_from_text(text, "printed.toml")
    run = run_scene(scene)
    path = write_run(tmp_path / "printed.h5", [run])
    _, (s,) = read_run(path)
    assert np.all(s.status == int(Status.NO_SOLUTION))
    assert all("no contact line" in m for m in s.message)
    for name in LineResult.names():
        assert np.all(np.isnan(s.front[name])) and np.all(np.isnan(s.rear[name]))


def test_atomic_write_leaves_nothing_on_failure(tmp_path, run, monkeypatch):
    """An exception while writing leaves neither the target nor a temporary file; an old file survives."""
    target = tmp_path / "keep.h5"
    target.write_bytes(b"previous result")
    import softridge_cli.runfile as rf

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(rf, "_write_scene", boom)
    with pytest.raises(KeyboardInterrupt):
        write_run(target, [run])
    assert target.read_bytes() == b"previous result"
    assert sorted(os.listdir(tmp_path)) == ["keep.h5"]


def test_read_rejects_foreign_files(tmp_path):
    with pytest.raises(RunFileError, match="no such file"):
        read_run(tmp_path / "nothing.h5")
    (tmp_path / "text.h5").write_text("not hdf5")
    with pytest.raises(RunFileError, match="not an HDF5 file"):
        read_run(tmp_path / "text.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(RunFileError, match="not a softridge run"):
        read_run(tmp_path / "other.h5")


def test_delta_theta_rear_mirrors_front(written):
    _, (s,) = read_run(written)
    ok = s.converged
    v = s.velocity[ok]
    np.testing.assert_allclose(s.rear["delta_theta"][ok], -s.front["delta_theta"][ok], rtol=0, atol=0)
    assert np.all(s.front["delta_theta"][ok][v > 0] > 0)
    assert math.isclose(s.front["delta_theta"][ok][v == -1.0][0], -s.front["delta_theta"][ok][v == 1.0][0])


# ---------------------------------------------------------------------------
# the speed in SI: an xarray coordinate, and the scene's velocity units
# ---------------------------------------------------------------------------

V_STAR = 0.072 / (390.0 * 0.54)   # m/s
SI_SCENE = scene_toml("si", velocity=('units = "m/s"', "values = [-1e-5, 0.0, 1e-6, 1e-5, 1e-4]",
                                      "profiles = [0.0, 1e-5]"),
                      extra="[output]\nprofile_points = 12\n")


@pytest.fixture(scope="module")
def si_written(tmp_path_factory):
    (scene,) = scenes_from_text(SI_SCENE, "si.toml")
    path = tmp_path_factory.mktemp("si") / "si.h5"
    return write_run(path, [run_scene(scene)], command_line="softridge sweep si.toml", scene_file="si.toml",
                     scene_text=SI_SCENE)


def test_an_m_s_scene_selects_by_its_si_speed_in_xarray(si_written):
    with h5py.File(si_written, "r") as f:
        g = f["si"]
        assert g.attrs["velocity_units_scene"] == "m/s"
        assert g["speed"].attrs["units"] == "m/s"
        np.testing.assert_allclose(g["speed"][()], [-1e-5, 0.0, 1e-6, 1e-5, 1e-4], rtol=1e-12)
        assert g["front"]["delta_theta"].attrs["coordinates"] == "speed"
        expected = g["front"]["delta_theta"][3]      # the point at 1e-5 m/s
        assert g["front"]["speed"] == g["speed"] == g["velocity_si"]   # hard links of one dataset
    front = xr.open_dataset(si_written, group="si/front", engine="h5netcdf")
    assert "speed" in front.coords and front["speed"].attrs["units"] == "m/s"
    by_si = front.set_xindex("speed")
    assert by_si["delta_theta"].sel(speed=1.02e-5, method="nearest").item() == expected
    assert by_si["delta_theta"].sel(speed=1e-5, method="nearest").item() == pytest.approx(
        front["delta_theta"].sel(velocity=1e-5 / V_STAR, method="nearest").item(), rel=0, abs=0)
    assert by_si["delta_theta"].sel(speed=-1e-5, method="nearest").item() == pytest.approx(-expected, rel=1e-12)
    scene = xr.open_dataset(si_written, group="si", engine="h5netcdf").set_xindex("speed")
    assert int(scene["status"].sel(speed=1e-4, method="nearest")) == int(Status.CONVERGED)
    prof = xr.open_dataset(si_written, group="si/profiles", engine="h5netcdf").set_xindex("profile_speed")
    phi = prof["phi"].sel(profile_speed=1e-5, method="nearest")
    assert phi.dims == ("x",) and float(phi["profile_velocity"]) == pytest.approx(1e-5 / V_STAR, rel=1e-12)
    tree = xr.open_datatree(si_written, engine="h5netcdf")   # the tree still aligns
    assert tree["si/rear"].dataset["speed"].attrs["units"] == "m/s"
    for d in (front, scene, prof, tree):
        d.close()


def test_velocity_units_read_back_and_from_files_written_before(si_written, written, tmp_path):
    _, (s,) = read_run(si_written)
    assert s.velocity_units == "m/s" and s.v_star == pytest.approx(V_STAR)
    _, (d,) = read_run(written)
    assert d.velocity_units == "v*"
    # a file without the attribute: the scene file's text says m/s; a --set in the command line overrides
    old = tmp_path / "old.h5"
    old.write_bytes(si_written.read_bytes())
    with h5py.File(old, "r+") as f:
        del f["si"].attrs["velocity_units_scene"]
    assert read_run(old)[1][0].velocity_units == "m/s"
    with h5py.File(old, "r+") as f:
        f.attrs["scene_file_text"] = SCENE
    assert read_run(old)[1][0].velocity_units == "v*"
    with h5py.File(old, "r+") as f:
        f.attrs["command_line"] = "softridge sweep demo.toml --set 'velocity.units=\"m/s\"'"
    assert read_run(old)[1][0].velocity_units == "m/s"
