"""End-to-end tests of the ``softridge`` command line: sweep, info, plot, exit codes."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version as dist_version
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from softridge_cli import __version__
from softridge_cli.cli import main
from softridge_cli.results import Status
from softridge_cli.runfile import read_run
from scenes import scene_toml

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
GAMMA, G, TAU = 0.072, 390.0, 0.54

SMALL = scene_toml("small", description="Upsilon = 10 gamma, n = 0.5",
                   velocity=("values = [0.01, 1, 100]", "profiles = [1.0]"),
                   extra="\n[output]\nprofile_points = 16\n")


def with_surfaces(sv: str, sl: str, text: str = SMALL) -> str:
    return text.replace("SV = [10.0, 0.0, 0.0]", f"SV = {sv}").replace("SL = [10.0, 0.0, 0.0]", f"SL = {sl}")


def _console_script() -> Path:
    name = "softridge.exe" if sys.platform == "win32" else "softridge"
    return Path(sys.executable).parent / name


def softridge(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run the CLI in a fresh interpreter, as a user would."""
    return subprocess.run([sys.executable, "-m", "softridge_cli.cli", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


def one_error_line(stderr: str) -> str:
    assert "Traceback" not in stderr, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("softridge: error: "), stderr
    return lines[0]


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def table_rows(stdout: str) -> list[list[str]]:
    """The data rows of the summary tables: lines whose first field is a speed."""
    rows = []
    for line in stdout.splitlines():
        fields = line.split()
        if not fields:
            continue
        try:
            float(fields[0])
        except ValueError:
            continue
        rows.append(fields)
    return rows


# ---------------------------------------------------------------------------
# sweep
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """One small sweep, shared: (folder, completed process, run file)."""
    tmp = tmp_path_factory.mktemp("swept")
    write(tmp, SMALL)
    proc = softridge("sweep", "scene.toml", "-o", "out.h5", cwd=tmp)
    return tmp, proc, tmp / "out.h5"


def test_sweep_writes_run_and_summary(swept):
    tmp, proc, out = swept
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert out.is_file() and out.stat().st_size > 0
    assert "scene small" in proc.stdout
    rows = table_rows(proc.stdout)
    assert [float(r[0]) for r in rows] == [0.01, 1.0, 100.0]
    assert all(r[-1] == "ok" for r in rows), proc.stdout
    # advancing and receding delta_theta are printed, opposite in the linear theory, growing with speed
    adv = [float(r[1]) for r in rows]
    rec = [float(r[2]) for r in rows]
    assert all(a > 0 for a in adv) and adv == sorted(adv)
    np.testing.assert_allclose(rec, -np.array(adv), rtol=1e-5)
    assert proc.stdout.splitlines()[-1] == "wrote out.h5"
    # nothing but the run file (no temporary left behind)
    assert sorted(p.name for p in tmp.iterdir()) == ["out.h5", "scene.toml"]


def test_sweep_run_file_contents(swept):
    tmp, proc, out = swept
    assert proc.returncode == 0, proc.stderr
    root, scenes = read_run(out)
    assert root["format"] == "softridge-run"
    assert root["scene_file_text"] == SMALL
    assert root["scenes"] == ["small"]
    (s,) = scenes
    np.testing.assert_array_equal(s.velocity, [0.01, 1.0, 100.0])
    assert (s.status == int(Status.CONVERGED)).all()
    assert s.attrs["v_star"] == pytest.approx(GAMMA / (G * TAU))
    assert s.attrs["n"] == 0.5
    assert np.isfinite(s.front["delta_theta"]).all()
    assert s.profiles is not None
    np.testing.assert_array_equal(s.profiles["velocity"], [1.0])
    assert s.profiles["x"].shape == (16,)
    assert s.profiles["h"].shape == (1, 16)


def test_sweep_default_output_is_runs_stem(tmp_path):
    write(tmp_path, SMALL, "my-scene.toml")
    proc = softridge("sweep", "my-scene.toml", "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "runs" / "my-scene.h5"
    assert out.is_file()
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["my-scene.h5"]
    # --quiet: no summary table, only where it went
    assert proc.stdout.strip() == f"wrote {Path('runs') / 'my-scene.h5'}"


def test_sweep_set_override_reaches_the_run(tmp_path):
    write(tmp_path, SMALL)
    proc = softridge("sweep", "scene.toml", "-o", "o.h5", "-q", "--set", "rheology.n=0.3",
                     "--set", "velocity.values=[2.0]", "--set", "velocity.profiles=[]", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    _, (s,) = read_run(tmp_path / "o.h5")
    assert s.attrs["n"] == 0.3
    np.testing.assert_array_equal(s.velocity, [2.0])
    assert s.profiles is None


# ---------------------------------------------------------------------------
# bad input: exit 2, one line on stderr, nothing written
# ---------------------------------------------------------------------------

BAD_SCENES = {
    "unknown-key": (SMALL.replace("tau = 0.54", "tua = 0.54"), (), ["rheology.tua", "did you mean 'tau'?"]),
    "exponent": (SMALL.replace("n = 0.5", "n = 1.5"), (), ["rheology.n", "(0, 1)"]),
    "wrong-type": (SMALL.replace("G = 390.0", 'G = "390"'), (), ["rheology.G", "positive number"]),
    "malformed": (SMALL.replace("n = 0.5", "n = = 0.5"), (), ["malformed TOML", f"line {SMALL.splitlines().index('n = 0.5') + 1},"]),
    "nonlinear-thinnest-layer": (SMALL + '[solver]\nmethod = "nonlinear"\n[substrate]\nthickness = 1e-14\n', (),
                                 ["substrate.thickness", "thinner than the nonlinear solver resolves"]),
    "both-velocities": (SMALL.replace("profiles = [1.0]", "range = { min = 1.0, max = 2.0, num = 2 }"), (),
                        ["velocity.values or velocity.range"]),
    "no-young-angle": (with_surfaces("[3.0, 0.0, 0.0]", "[1.0, 0.0, 0.0]"), (), ["linear.theta_eq", "Young"]),
    "set-unknown": (SMALL, ("--set", "rheology.tua=3"), ["--set", "did you mean 'tau'?"]),
    "set-invalid": (SMALL, ("--set", "rheology.n=0"), ["rheology.n (from --set)", "(0, 1)"]),
    "duplicate-names": (SMALL + '[[scene]]\nname = "a"\n[[scene]]\nname = "a"\n', (), ["unique"]),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
@pytest.mark.parametrize("explicit_output", [True, False], ids=["-o", "default"])
def test_sweep_bad_input_exit_2_nothing_written(tmp_path, case, explicit_output):
    text, extra, fragments = BAD_SCENES[case]
    write(tmp_path, text)
    args = ["sweep", "scene.toml", *extra]
    outdir = tmp_path / ("results" if explicit_output else "runs")
    if explicit_output:
        args += ["-o", str(Path("results") / "out.h5")]
    proc = softridge(*args, cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    line = one_error_line(proc.stderr)
    if not case.startswith("set-unknown"):
        assert "scene.toml" in line
    for fragment in fragments:
        assert fragment in line, line
    assert "wrote" not in proc.stdout
    assert not outdir.exists() or list(outdir.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "results" and p.name != "runs") == ["scene.toml"]


def test_sweep_missing_scene_file(tmp_path):
    proc = softridge("sweep", "nope.toml", "-o", "out.h5", cwd=tmp_path)
    assert proc.returncode == 2
    line = one_error_line(proc.stderr)
    assert "nope.toml" in line and "no such file" in line
    assert list(tmp_path.iterdir()) == []


def test_sweep_output_is_a_directory(tmp_path):
    write(tmp_path, SMALL)
    (tmp_path / "out.h5").mkdir()
    proc = softridge("sweep", "scene.toml", "-o", "out.h5", cwd=tmp_path)
    assert proc.returncode == 2
    line = one_error_line(proc.stderr)
    assert "--output" in line and "directory" in line
    assert list((tmp_path / "out.h5").iterdir()) == []


def test_sweep_output_cannot_be_written(tmp_path):
    write(tmp_path, SMALL)
    (tmp_path / "blocker").write_text("a file, not a folder")
    proc = softridge("sweep", "scene.toml", "-o", "blocker/out.h5", cwd=tmp_path)
    assert proc.returncode == 2
    line = one_error_line(proc.stderr)
    assert "--output" in line and "blocker" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker", "scene.toml"]


def test_info_bad_input_exit_2(tmp_path):
    path = write(tmp_path, SMALL.replace("n = 0.5", "n = 1"))
    result = CliRunner().invoke(main, ["info", str(path)])
    assert result.exit_code == 2
    line = one_error_line(result.stderr)
    assert f"{path}: rheology.n" in line and "(0, 1)" in line
    assert result.stdout == ""


# ---------------------------------------------------------------------------
# points without a solution
# ---------------------------------------------------------------------------

def test_sweep_all_points_without_solution_exit_0(tmp_path):
    # the printed asymmetric scene: gamma_SV0 - gamma_SL0 = gamma, a Young angle of 0: the model's answer is
    # that no point has a solution, which is a result of the sweep (exit 0), not a numerical failure (1)
    write(tmp_path, with_surfaces("[5.5, 5.5, 10]", "[4.5, 4.5, 10]"))
    proc = softridge("sweep", "scene.toml", "-o", "out.h5", cwd=tmp_path)
    assert proc.returncode == 0, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    out = tmp_path / "out.h5"
    assert out.is_file()
    assert "wrote out.h5" in proc.stdout
    assert "liquid angle" in proc.stderr and "no contact line" in proc.stderr
    assert "3 of 3 points have no solution: the model has none there" in proc.stderr
    assert "numerics failed" not in proc.stderr
    # each point's message once on stderr (its two lines fail alike) and once in the table
    for v in ("0.01", "1", "100"):
        assert sum(line.startswith(f"small: v = {v} v*:") for line in proc.stderr.splitlines()) == 1, proc.stderr
    rows = table_rows(proc.stdout)
    assert [float(r[0]) for r in rows] == [0.01, 1.0, 100.0]
    assert all("no_solution" in " ".join(r) for r in rows)
    _, (s,) = read_run(out)
    assert (s.status == int(Status.NO_SOLUTION)).all()
    assert all("no contact line" in m for m in s.message)
    assert np.isnan(s.front["delta_theta"]).all() and np.isnan(s.rear["delta_theta"]).all()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.h5", "scene.toml"]


# ---------------------------------------------------------------------------
# info
# ---------------------------------------------------------------------------

def test_info_no_neumann_triangle(tmp_path):
    write(tmp_path, with_surfaces("[0.375, 0, 0]", "[0.375, 0, 0]"))
    proc = softridge("info", "scene.toml", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert f"{GAMMA / (G * TAU):.6g} m/s" in out
    assert f"{GAMMA / G:.6g} m" in out
    assert "v*" in out and "gamma/G" in out
    assert "Upsilon(0)  SV = 0.375 gamma, SL = 0.375 gamma" in out
    assert "no triangle" in out
    assert "close a triangle" not in out
    assert "Young angle 90 deg" in out
    assert list(tmp_path.iterdir()) == [tmp_path / "scene.toml"]


def test_info_triangle_closes_and_set(tmp_path):
    path = write(tmp_path, SMALL)
    result = CliRunner().invoke(main, ["info", str(path), "--set", "rheology.n=0.3", "--set", "rheology.G=100"])
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert "scene small: Upsilon = 10 gamma, n = 0.5" in out
    assert "n = 0.3" in out
    assert f"{GAMMA / (100.0 * TAU):.6g} m/s" in out
    assert f"{GAMMA / 100.0:.6g} m" in out
    assert "Upsilon(0)  SV = 10 gamma, SL = 10 gamma" in out
    assert "close a triangle" in out and "no triangle" not in out
    assert "speeds      3 from 0.01 to 100 v*" in out


def test_info_every_scene_of_a_sweep(tmp_path):
    path = write(tmp_path, SMALL + '[sweep]\n"rheology.n" = [0.3, 0.7]\n')
    result = CliRunner().invoke(main, ["info", str(path)])
    assert result.exit_code == 0, result.output
    assert "scene small-n0.3" in result.stdout and "scene small-n0.7" in result.stdout


# ---------------------------------------------------------------------------
# plot
# ---------------------------------------------------------------------------

def test_plot_writes_pngs(swept):
    tmp, proc, out = swept
    assert proc.returncode == 0, proc.stderr
    plot = softridge("plot", "out.h5", "-o", "figs", cwd=tmp)
    assert plot.returncode == 0, plot.stderr
    assert "Traceback" not in plot.stderr
    figs = sorted((tmp / "figs").glob("*.png"))
    assert len(figs) >= 2
    for fig in figs:
        data = fig.read_bytes()
        assert len(data) > 1000
        assert data.startswith(PNG_SIGNATURE)
    # the command lists what it wrote
    printed = {Path(line).name for line in plot.stdout.splitlines() if line.strip()}
    assert printed == {f.name for f in figs}
    assert any("profiles" in f.name for f in figs)


def test_plot_missing_run_file(tmp_path):
    proc = softridge("plot", "missing.h5", cwd=tmp_path)
    assert proc.returncode == 2
    line = one_error_line(proc.stderr)
    assert "missing.h5" in line
    assert list(tmp_path.iterdir()) == []


def test_plot_not_a_run_file(tmp_path):
    (tmp_path / "junk.h5").write_bytes(b"not hdf5 at all")
    result = CliRunner().invoke(main, ["plot", str(tmp_path / "junk.h5"), "-o", str(tmp_path / "figs")])
    assert result.exit_code == 2
    line = one_error_line(result.stderr)
    assert "junk.h5" in line
    assert not (tmp_path / "figs").exists()


# ---------------------------------------------------------------------------
# version
# ---------------------------------------------------------------------------

def test_version(tmp_path):
    proc = softridge("--version", cwd=tmp_path)
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"softridge, version {__version__}"
    assert __version__ == dist_version("softridge")


def test_version_console_script(tmp_path):
    script = _console_script()
    if not script.exists():
        pytest.skip(f"no console script next to {sys.executable}")
    proc = subprocess.run([str(script), "--version"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0
    assert __version__ in proc.stdout


def test_version_cli_runner():
    result = CliRunner().invoke(main, ["--version"])
    assert result.exit_code == 0
    assert __version__ in result.stdout


def test_plot_several_run_files_draws_one_overview(tmp_path):
    for name in ("a", "b"):
        text = SMALL.replace('name = "small"', f'name = "{name}"')
        write(tmp_path, text, f"{name}.toml")
        proc = softridge("sweep", f"{name}.toml", "-o", f"{name}.h5", "-q", cwd=tmp_path)
        assert proc.returncode == 0, proc.stderr
    proc = softridge("plot", "a.h5", "b.h5", "-o", "figs", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    overview = tmp_path / "figs" / "all-delta_theta.png"
    assert overview.read_bytes()[:8] == PNG_SIGNATURE
    proc = softridge("plot", "a.h5", "a.h5", cwd=tmp_path)
    assert proc.returncode == 2
    assert "distinct scene names" in one_error_line(proc.stderr)


# ---------------------------------------------------------------------------
# outputs: modes, checks before work, quiet
# ---------------------------------------------------------------------------

def test_outputs_follow_the_umask(tmp_path):
    # run files, fit files and journals get 0666 less the umask, like the figures beside them
    import os
    import stat

    write(tmp_path, SMALL)
    configs = Path(__file__).resolve().parents[1] / "configs"
    for mask, mode in ((0o022, 0o644), (0o002, 0o664), (0o077, 0o600)):
        old = os.umask(mask)
        try:
            proc = softridge("sweep", "scene.toml", "-o", f"run-{mask:o}.h5", "-q", cwd=tmp_path)
            assert proc.returncode == 0, proc.stderr
            fit = softridge("fit", str(configs / "pdms-water.toml"), str(configs / "data/pdms-water-synthetic.csv"),
                            "--free", "linear.upsilon", "-o", f"fit-{mask:o}.json", cwd=tmp_path)
            assert fit.returncode == 0, fit.stderr
        finally:
            os.umask(old)
        for name in (f"run-{mask:o}.h5", f"fit-{mask:o}.json"):
            assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode, (name, oct(mask))


@pytest.mark.parametrize("command", [
    ("fit", "{configs}/pdms-water.toml", "{configs}/data/pdms-water-synthetic.csv", "--free", "linear.upsilon",
     "-o", "/proc/fit.json"),
    ("sweep", "scene.toml", "-o", "/proc/run.h5"),
    ("rheology", "{configs}/data/pdms-rheometry-synthetic.csv", "-o", "/proc/rheo.json"),
    ("plot", "{run}", "-o", "/proc/figures"),
])
def test_an_output_that_cannot_be_written_is_refused_before_any_work(tmp_path, command):
    configs = Path(__file__).resolve().parents[1] / "configs"
    write(tmp_path, SMALL)
    run = tmp_path / "run.h5"
    if command[0] == "plot":
        assert softridge("sweep", "scene.toml", "-o", str(run), "-q", cwd=tmp_path).returncode == 0
    args = [a.format(configs=configs, run=run) for a in command]
    proc = softridge(*args, cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    line = one_error_line(proc.stderr)
    assert "--output" in line and "/proc" in line
    assert "model evaluation" not in proc.stdout and "wrote" not in proc.stdout


def test_quiet_sweep_prints_no_point_messages(tmp_path):
    write(tmp_path, with_surfaces("[5.5, 5.5, 10]", "[4.5, 4.5, 10]"))
    proc = softridge("sweep", "scene.toml", "-o", "out.h5", "-q", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == ["3 of 3 points have no solution: the model has none there (see status/message)"]


def test_a_scene_in_si_units_is_shown_in_si_units(tmp_path):
    # the terminal table and the point messages in m/s first, v/v* beside them
    write(tmp_path, SMALL)
    proc = softridge("sweep", "scene.toml", "-o", "out.h5", "--set", 'velocity.units="m/s"',
                     "--set", "velocity.values=[1e-5, 1e-4]", "--set", "velocity.profiles=[]", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    v_star = GAMMA / (G * TAU)
    assert f"v* = {v_star:.4g} m/s" in proc.stdout and "v [m/s]" in proc.stdout
    rows = table_rows(proc.stdout)
    assert [float(r[0]) for r in rows] == [1e-5, 1e-4]
    np.testing.assert_allclose([float(r[1]) for r in rows], [1e-5 / v_star, 1e-4 / v_star], rtol=1e-3)


def test_the_linear_theory_outside_its_range_is_warned_of(tmp_path):
    # water on PDMS with Upsilon_s = 27 mN/m: the linear theory's own tip angle pi - theta_S is
    # gamma sin(theta)/Upsilon = 2.58 rad at rest, far beyond small slopes, at every speed
    configs = Path(__file__).resolve().parents[1] / "configs"
    proc = softridge("sweep", str(configs / "pdms-water.toml"), "-o", "out.h5", "-q", "--set",
                     "velocity.values=[1e-7, 1e-5]", "--set", "velocity.profiles=[]", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (line,) = [ln for ln in proc.stderr.splitlines() if "warning" in ln]
    assert "outside its range" in line and "2 of 2 speeds" in line and "the slowest 1e-07 m/s" in line, line
    _, (s,) = read_run(tmp_path / "out.h5")
    tip = max(max(abs(ln["phi_minus"]).max(), abs(ln["phi_plus"]).max(), abs(np.pi - ln["theta_s"]).max())
              for ln in (s.front, s.rear))
    assert tip > 2.5 and f"tip angles up to {tip:.3g} rad" in line, line
    write(tmp_path, SMALL)   # Upsilon = 10 gamma: small slopes, no warning
    quiet = softridge("sweep", "scene.toml", "-o", "small.h5", "-q", cwd=tmp_path)
    assert quiet.returncode == 0 and "warning" not in quiet.stderr, quiet.stderr


def warning_lines(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if ln.startswith("softridge: warning: ")]


def test_implausible_scene_values_are_warned_of_by_every_command_that_loads_scenes(tmp_path):
    # gamma = 72 "N/m" (water is 0.072 N/m): accepted, one warning line on stderr, the exit status unchanged
    write(tmp_path, SMALL.replace("gamma = 0.072", "gamma = 72"))
    info = CliRunner().invoke(main, ["info", str(tmp_path / "scene.toml")])
    assert info.exit_code == 0, info.output
    (line,) = warning_lines(info.stderr)
    assert "scene.toml: liquid.gamma = 72 N/m is outside 0.001 to 1 N/m" in line and "mN/m" in line, line
    proc = softridge("sweep", "scene.toml", "-o", "out.h5", "-q", "--set", "solver.method=\"linear\"", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert [ln for ln in warning_lines(proc.stderr) if "liquid.gamma" in ln] == [line.replace(str(tmp_path) + "/", "")]
    write(tmp_path, SMALL)
    clean = CliRunner().invoke(main, ["info", str(tmp_path / "scene.toml")])
    assert clean.exit_code == 0 and warning_lines(clean.stderr) == []


def test_the_progress_bar_is_weighed_by_the_tasks_expected_costs():
    from types import SimpleNamespace

    from softridge_cli.cli import _Progress

    class Bar:   # tqdm's part that _Progress uses
        def __init__(self, total, initial, **kw):
            self.total, self.n, self.desc = total, initial, ""

        def set_description_str(self, text, refresh=True):
            self.desc = text

        def update(self, k):
            self.n += k

        def close(self):
            pass

    cheap = SimpleNamespace(kind="points", views=((0.1, ""), (1.0, "")), cost=1.0, scene_index=0, key="a")
    dear = SimpleNamespace(kind="points", views=((10.0, ""),), cost=8.0, scene_index=0, key="b")
    bar = _Progress([cheap, dear], 3, 0, [], Bar)
    for v in (0.1, 1.0):
        bar.update(cheap, SimpleNamespace(velocity=v, line=""), 1)
    assert bar.bar.desc == "2/3 pt" and bar.fraction == pytest.approx(1.0 / 9.0)   # 2 of 3 points, 1/9 of the work
    bar.update(dear, SimpleNamespace(velocity=10.0, line=""), 1)
    assert bar.fraction == pytest.approx(1.0) and bar.bar.n == pytest.approx(9.0)
    bar.update(dear, SimpleNamespace(velocity=10.0, line=""), 0)   # a point counted twice adds nothing
    assert bar.fraction == pytest.approx(1.0)
    resumed = _Progress([cheap, dear], 3, 1, [SimpleNamespace(key="b", points=[SimpleNamespace(velocity=10.0, line="")])],
                        Bar)
    assert resumed.fraction == pytest.approx(8.0 / 9.0) and resumed.bar.desc == "1/3 pt"


def test_plot_warns_of_and_marks_a_linear_run_outside_its_range(tmp_path):
    configs = Path(__file__).resolve().parents[1] / "configs"
    proc = softridge("sweep", str(configs / "pdms-water.toml"), "-o", "out.h5", "-q", "--set",
                     "velocity.values=[1e-7, 1e-5]", "--set", "velocity.profiles=[]", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (swept,) = warning_lines(proc.stderr)
    plotted = softridge("plot", "out.h5", "-o", "figs", cwd=tmp_path)
    assert plotted.returncode == 0, plotted.stderr
    (line,) = warning_lines(plotted.stderr)
    assert line.startswith("softridge: warning: out.h5: scene pdms-water: the linear theory is outside its range"), line
    assert line.split("outside its range", 1)[1] == swept.split("outside its range", 1)[1]   # the sweep's words
    small = softridge("sweep", str(write(tmp_path, SMALL.replace("values = [0.01, 1, 100]", "values = [0.01, 1]")
                                         .replace("[output]", '[solver]\nmethod = "linear"\n[output]'))),
                      "-o", "small.h5", "-q", cwd=tmp_path)
    assert small.returncode == 0, small.stderr
    quiet = softridge("plot", "small.h5", "-o", "figs2", cwd=tmp_path)
    assert quiet.returncode == 0 and warning_lines(quiet.stderr) == [], quiet.stderr
