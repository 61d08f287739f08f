"""Error against run time: the convergence study, its file and figure, and the honesty of the
isolated-line error estimate (the one every sweep stores) against finer solves."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from softridge_cli.converge import converge_scene
from softridge_cli.scene import load_scenes

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
# the seed scenes with a solution, at speeds where the grid resolves the ridge and where it does not
STUDIES = {
    "linear-check": ("seed-linear-check-nonlinear.toml", [1.0, 100.0]),
    "asymmetric-working": ("seed-asymmetric-working-nonlinear.toml", [1.0]),
    "large-deformation": ("seed-large-deformation-nonlinear.toml", [1.0]),
    "symmetric-shuttleworth": ("seed-symmetric-shuttleworth-nonlinear.toml", [1.0, 100.0]),
    # on layers (gamma/G = 0.1846 mm): the same honesty at h0 = 0.1 and 1 gamma/G
    "linear-check-layer-0.1": ("seed-linear-check-nonlinear.toml", [1.0], ["substrate.thickness=1.846e-5"]),
    "large-deformation-layer-1": ("seed-large-deformation-nonlinear.toml", [1.0], ["substrate.thickness=1.846e-4"]),
}


# (the symmetric Shuttleworth study, ~10 s, runs with make stress: CI's 15 minutes are nearly full)
LONG = {"symmetric-shuttleworth"}


@pytest.fixture(scope="module", params=[pytest.param(k, marks=pytest.mark.stress) if k in LONG else k
                                        for k in sorted(STUDIES)])
def study(request):
    config, speeds, *overrides = STUDIES[request.param]
    (scene,) = load_scenes(CONFIGS / config, *overrides)
    return converge_scene(scene, speeds, levels=4)


def _rows(study, method, line="front"):
    return [r for r in study.rows if r.method == method and r.line == line]


def test_every_level_converged(study):
    assert not study.failures
    graded = 4 if study.scene.graded_mesh_applies else 0   # (layers with constant tensions too)
    assert len(study.rows) == len({r.velocity for r in study.rows}) * (3 * 4 + graded) * 2
    assert study.methods == ("truncated", "tail", "isolated") + (("graded",) if graded else ())


def test_the_estimate_is_honest_against_finer_solves(study):
    """On the grids a sweep stores (the automatic spacing, level 2, and finer), the actual error
    (against the finest level) ≤ 3 × the estimate; where the actual error is resolvable (above the
    reference's own estimate), the estimate is within 100 × of it. Coarser levels do not resolve the
    dynamic crossover and are only drawn (docs/accuracy.md says how far their estimates miss)."""
    for line in ("front", "rear"):
        rows = _rows(study, "isolated", line)
        for v in {r.velocity for r in rows}:
            series = sorted((r for r in rows if r.velocity == v), key=lambda r: r.level)
            ref = series[-1]
            assert math.isnan(ref.actual_error)
            for r in series[:-1]:
                if r.level < 2:
                    continue
                for actual, est, ref_est in ((r.actual_error, r.error_estimate, ref.error_estimate),
                                             (r.theta_s_actual_error, r.theta_s_error_estimate,
                                              ref.theta_s_error_estimate)):
                    assert actual <= 3.0 * est, (study.scene.name, v, line, r.level, actual, est)
                    if actual > ref_est:
                        assert est <= 100.0 * actual, (study.scene.name, v, line, r.level, actual, est)


def test_the_graded_estimate_is_honest_against_finer_meshes_and_the_periodic_grid(study):
    """The graded mesh from a sweep's (level 1: 2 panels per decade, the finer of its two levels 4) on:
    the actual error (against the finest graded level) ≤ the estimate; and, a route that shares none of
    its discretisation, the finest graded and finest isolated levels lie within their two estimates
    (measured: 0.05 … 0.66 of them at v*, 0.07 at 100 v*)."""
    if not study.scene.graded_mesh_applies:
        pytest.skip("no graded mesh for this scene")
    for line in ("front", "rear"):
        for v in {r.velocity for r in study.rows}:
            graded = sorted((r for r in _rows(study, "graded", line) if r.velocity == v), key=lambda r: r.level)
            iso = max((r for r in _rows(study, "isolated", line) if r.velocity == v), key=lambda r: r.level)
            for r in graded[1:-1]:
                assert r.actual_error <= r.error_estimate, (study.scene.name, v, line, r.level)
                assert r.theta_s_actual_error <= r.theta_s_error_estimate
            top = graded[-1]
            assert top.independent_error == iso.independent_error
            assert top.independent_error <= top.error_estimate + iso.error_estimate, (study.scene.name, v, line)
            assert top.theta_s_independent_error <= top.theta_s_error_estimate + iso.theta_s_error_estimate


def test_plain_truncation_converges_with_order_one_minus_n(study):
    """Where the grid resolves the ridge (v = v*), plain truncation's observed order is 1 − n; at
    Υ ~ γ these grids are pre-asymptotic and the order stays below it (0.4 measured)."""
    rows = [r for r in _rows(study, "truncated") if r.velocity == 1.0]
    last = max(rows, key=lambda r: r.level)
    if study.scene.upsilon_sv0 < 2.0:
        assert 0.2 < last.order < study.expected_order - 0.05
    else:
        assert last.order == pytest.approx(study.expected_order, abs=0.05)


def test_the_tail_treatment_buys_accuracy_per_second(study):
    """At equal cost the tail-corrected drop beats plain truncation, and the isolated line the finest
    plain truncation."""
    for v in {r.velocity for r in study.rows}:
        trunc = {r.level: r for r in _rows(study, "truncated") if r.velocity == v}
        tail = {r.level: r for r in _rows(study, "tail") if r.velocity == v}
        iso = {r.level: r for r in _rows(study, "isolated") if r.velocity == v}
        for k in trunc:
            assert tail[k].run_time == trunc[k].run_time and iso[k].run_time > trunc[k].run_time
            assert tail[k].actual_error < trunc[k].actual_error
        assert iso[0].actual_error < trunc[max(trunc)].actual_error


def test_converge_command_writes_the_study_and_plot_draws_it(tmp_path):
    out = tmp_path / "study.h5"
    r = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "converge",
                        str(CONFIGS / "seed-linear-check-nonlinear.toml"), "--speeds", "1", "--levels", "3",
                        "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "expected order of plain truncation 1 - n = 0.5" in r.stdout and "isolated" in r.stdout
    with h5py.File(out) as f:
        c = f["linear-check-nonlinear/converge"]
        for key in ("velocity", "method", "level", "run_time", "delta_theta", "theta_s", "error_estimate",
                    "actual_error", "line", "order"):
            assert c[key].shape == ((3 * 3 + 3) * 2,), key
        assert set(c["method"].asstr()[()]) == {"truncated", "tail", "isolated", "graded"}
        assert np.isfinite(c["independent_error"][()]).all()
        assert c.attrs["expected_order"] == 0.5 and c["run_time"].attrs["units"] == "s"
        assert np.all(c["run_time"][()] > 0)
    r = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "plot", str(out), "-o", str(tmp_path / "fig")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    png = tmp_path / "fig" / "linear-check-nonlinear-work-precision.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a study written before the graded mesh's columns: read with them NaN, and drawn
    from softridge_cli.runfile import read_converge

    with h5py.File(out, "r+") as f:
        for key in ("independent_error", "theta_s_independent_error"):
            del f["linear-check-nonlinear/converge"][key]
    cols = read_converge(out)[1]["linear-check-nonlinear"]["columns"]
    assert np.isnan(cols["independent_error"]).all() and cols["independent_error"].shape == (24,)
    png.unlink()
    r = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "plot", str(out), "-o", str(tmp_path / "fig")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, message", [
    (["configs/seed-linear-check.toml"], 'solver.method: \'linear\' in scene linear-check; allowed: "nonlinear"'),
    (["configs/seed-linear-check-nonlinear.toml", "--speeds", "one"], "--speeds: 'one'; allowed: a comma"),
])
def test_converge_bad_input_is_one_line(tmp_path, args, message):
    root = CONFIGS.parent
    r = subprocess.run([sys.executable, "-m", "softridge_cli.cli", "converge", *args, "-o", str(tmp_path / "x.h5")],
                       capture_output=True, text=True, timeout=120, cwd=root)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "x.h5").exists()
