"""Smoke sweeps of every shipped scene file: a few coarse points each, then the files they write."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from softridge_cli.results import Status
from softridge_cli.runfile import read_run
from softridge_cli.scene import load_scenes

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.toml"))  # stress/: test_stress.py
SMOKE = ["--set", "velocity.units=\"v*\"", "--set", "velocity.values=[-0.001, 0.0, 0.001, 0.01]"]
PROFILES = ["--set", "velocity.profiles=[0.0, 0.01]", "--set", "output.profile_points=16"]
# Young angle 0 (docs/model.md, "The seed paper's scenes")
NO_CONTACT_LINE = {"asymmetric-printed", "asymmetric-printed-nonlinear"}
# order-one slopes on layers run on the periodic grid, whose regime check may refuse a point whose
# tail-corrected sequence is not yet asymptotic (docs/accuracy.md, Limits): such points are no result
REGIME_REFUSALS = {"layers-large-deformation"}
# the front line alone (velocity.lines = "front") of a one-sided Shuttleworth scene: at v < 0 it recedes,
# away from its constant-tension side, where it has no solution (docs/model.md, decision 19)
FRONT_ALONE = {"pdms-water-one-sided"}


def softridge(*args, cwd):
    return subprocess.run([sys.executable, "-m", "softridge_cli.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_every_config_is_found():
    names = {p.name for p in CONFIGS}
    for expected in ("seed-linear-check.toml", "seed-large-deformation.toml", "seed-symmetric-shuttleworth.toml",
                     "seed-asymmetric-printed.toml", "seed-asymmetric-working.toml", "pdms-water.toml",
                     "pvs-water.toml"):
        assert expected in names


@pytest.mark.smoke
@pytest.mark.parametrize("config", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_smoke_sweep(config, tmp_path):
    out = tmp_path / f"{config.stem}.h5"
    scenes = load_scenes(config)
    linear = all(s.method == "linear" for s in scenes)
    res = softridge("sweep", str(config), "-o", str(out), *SMOKE, *(PROFILES if linear else []), cwd=tmp_path)
    blocked = {s.name for s in scenes} & NO_CONTACT_LINE
    refusing = config.stem in REGIME_REFUSALS
    # no contact line is the model's answer (exit 0, the points no_solution); a refused point is numerical (1)
    assert res.returncode == 0 or (refusing and res.returncode == 1), res.stderr
    if blocked:
        assert "have no solution: the model has none there" in res.stderr and "numerics failed" not in res.stderr
    assert "Traceback" not in res.stderr
    root, data = read_run(out)
    assert [s.name for s in data] == [s.name for s in scenes]
    for s in data:
        np.testing.assert_array_equal(s.velocity, [-0.001, 0.0, 0.001, 0.01])
        if s.name in NO_CONTACT_LINE:
            assert np.all(s.status == int(Status.NO_SOLUTION))
            assert all("no contact line" in m or "Young's angle is 0" in m for m in s.message), s.message
            continue
        if s.name in FRONT_ALONE:
            v = s.velocity
            assert np.all(s.status[v >= 0] == 0) and np.all(s.status[v < 0] == int(Status.NO_SOLUTION)), s.message
            assert all("moving away from its constant-tension side" in m for m, w in zip(s.message, v) if w < 0)
            for key in ("theta", "delta_theta", "theta_s", "rotation"):
                assert np.all(np.isfinite(s.front[key][v >= 0])) and np.all(np.isnan(s.rear[key])), key
            assert np.all(s.front["delta_theta"][v > 0] > 0) and s.attrs["lines"] == "front"
            continue
        if refusing:   # measured: 2 of 28 points (h0 = 3 gamma/G at +-0.001 v*); the rest is checked below
            refused = s.status != 0
            assert all(s.status[i] == int(Status.NOT_CONVERGED) and "not in the asymptotic regime" in s.message[i]
                       for i in np.flatnonzero(refused)), s.message
            assert refused.sum() <= 2 and s.status[s.velocity == 0.0][0] == 0, s.message
            keep = ~refused
            s.velocity = s.velocity[keep]
            for line in ("front", "rear"):
                s.__dict__[line] = {k: np.asarray(x)[keep] for k, x in s.__dict__[line].items()
                                    if np.ndim(x) and np.shape(x)[0] == keep.size}
        else:
            assert np.all(s.status == 0), s.message
        for line in ("front", "rear"):
            for key in ("theta", "delta_theta", "theta_s", "rotation", "phi_minus", "phi_plus"):
                assert np.all(np.isfinite(s.__dict__[line][key])), (line, key)
            # error estimates: quadrature (linear) or extrapolation (nonlinear, docs/model.md, "Linear theory")
            bound = 1e-9 if s.attrs["method"] == "linear" else 5e-2  # accuracy: tests/test_nonlinear.py
            assert np.all(s.__dict__[line]["delta_theta_error"] <= bound * np.abs(s.front["delta_theta"]) + 1e-12)
        v = s.velocity
        assert np.all(s.front["delta_theta"][v > 0] > 0) and np.all(s.front["delta_theta"][v < 0] < 0)
        assert s.front["delta_theta"][v == 0] == 0
        if s.attrs["method"] == "linear":
            assert s.profiles is not None and s.profiles["phi"].shape == (2, 16)
            assert np.all(s.profiles["status"] == 0)
    figs = tmp_path / "figs"
    res = softridge("plot", str(out), "-o", str(figs), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    pngs = list(figs.glob("*.png"))
    assert len(pngs) >= 3 * len(data)  # delta_theta, theta_s, rotation per scene
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
