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
