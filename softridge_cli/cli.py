"""The ``softridge`` command line: sweep, fit, rheology, converge, plot, info. Thin: parsing, terminal, exit codes.

Exit status: 0 when every point has the model's answer (a converged result, or no_solution: the
model has none there, e.g. beyond a critical speed), 1 when some points failed numerically
(not_converged, error, timeout: their status and message say why), 2 for bad input (nothing is
written), 130 when interrupted by Ctrl-C, 143 by SIGTERM.
"""

from __future__ import annotations

import math
import shlex
import sys
from pathlib import Path

from .worker import pin_single_thread

# the numerics run one thread per process, here as in the workers, so that every scheduler
# gives the same bits and N workers use N cores (set before numpy is first imported)
pin_single_thread()

import click  # noqa: E402

from . import __version__  # noqa: E402
from .results import PointResult  # noqa: E402
from .scene import Scene, SceneError, load_scenes  # noqa: E402

EXIT_OK, EXIT_POINTS_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class BadInput(click.ClickException):
    """One-line error for unusable input; exit status 2, no traceback."""

    exit_code = EXIT_BAD_INPUT

    def show(self, file=None) -> None:
        click.echo(f"softridge: error: {self.format_message()}", err=True)


def _warn(lines) -> None:
    """Warnings, not errors (the exit status stays): one line each on stderr, each once."""
    for line in dict.fromkeys(lines):
        click.echo(f"softridge: warning: {line}", err=True)


def _load(scene_file: str, overrides, warn: bool = True) -> list[Scene]:
    """The scenes of a file (bad input: exit 2), their implausible values warned about on stderr."""
    try:
        scenes = load_scenes(scene_file, overrides)
    except SceneError as exc:
        raise BadInput(str(exc)) from None
    if warn:
        _warn(w for s in scenes for w in s.warnings)
    return scenes


def _output(output: str | None, scene_file: str, suffix: str) -> Path:
    """The output file: --output, or runs/<SCENE><suffix>; never a folder, and one this process can
    write, checked before any work."""
    from .outputs import unwritable

    out = Path(output) if output else Path("runs") / (Path(scene_file).stem + suffix)
    if out.is_dir():
        raise BadInput(f"--output: {out} is a directory; allowed: a file path such as {out / ('run' + suffix)}")
    why = unwritable(out)
    if why:
        raise BadInput(f"--output: {why}; allowed: a file in a folder you can write")
    return out


def _points_verdict(points, total: int) -> int:
    """The exit status of a sweep's points, with a line on stderr for each kind of point without a
    result: the model's own answer (no_solution) is a result of the sweep, a numerical failure is not."""
    from .results import Status

    physics = sum(p.status == Status.NO_SOLUTION for p in points)
    failed = sum(not p.success and p.status != Status.NO_SOLUTION for p in points)
    if physics:
        click.echo(f"{physics} of {total} points have no solution: the model has none there (see status/message)",
                   err=True)
    if failed:
        click.echo(f"{failed} of {total} points have no result: the numerics failed (see status/message)", err=True)
    return EXIT_POINTS_FAILED if failed else EXIT_OK


_NO_ARGS = getattr(click.exceptions, "NoArgsIsHelpError", ())


class _Group(click.Group):
    """Usage errors as one line, like every other bad input."""

    def main(self, *args, **kwargs):
        kwargs["standalone_mode"] = False
        try:
            rv = super().main(*args, **kwargs)
        except _NO_ARGS as exc:  # bare `softridge`: show the help
            click.echo(exc.ctx.get_help() if exc.ctx else exc.format_message())
            sys.exit(EXIT_OK)
        except click.UsageError as exc:
            hint = f" (see 'softridge {exc.ctx.info_name} --help')" if exc.ctx and exc.ctx.parent else \
                " (see 'softridge --help')"
            click.echo(f"softridge: error: {exc.format_message()}{hint}", err=True)
            sys.exit(EXIT_BAD_INPUT)
        except click.ClickException as exc:
            exc.show()
            sys.exit(exc.exit_code)
        except click.exceptions.Abort:
            click.echo("softridge: interrupted", err=True)
            sys.exit(EXIT_INTERRUPTED)
        sys.exit(rv if isinstance(rv, int) else EXIT_OK)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="softridge")
def main() -> None:
    """Moving contact lines on soft viscoelastic solids: wetting ridges and dynamic contact angles."""


@main.command()
@click.argument("scene_file", metavar="SCENE.toml")
@click.option("-o", "--output", metavar="OUT.h5", help="Run file to write [default: runs/<SCENE>.h5].")
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE",
              help="Override a scene key, e.g. --set rheology.n=0.5 (TOML value; repeatable).")
@click.option("-w", "--workers", type=click.IntRange(min=1), default=None, metavar="N",
              help="Worker processes (or LocalCluster workers) [default: the cores available].")
@click.option("--scheduler", default="processes", metavar="WHERE",
              help='"processes" (a local pool) [default], "serial" (this process, no isolation), "local" '
                   "(a Dask LocalCluster), or a Dask scheduler address or scheduler file (.json).")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True), default=600.0, metavar="SECONDS",
              show_default=True, help="Per-point time limit; a worker past it is stopped and the point recorded.")
@click.option("--overwrite", is_flag=True,
              help="Replace an output, or partial results, of a different scene instead of refusing.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no summary table.")
def sweep(scene_file: str, output: str | None, overrides: tuple[str, ...], workers: int | None, scheduler: str,
          time_limit: float, overwrite: bool, quiet: bool) -> None:
    """Run the velocity sweeps of SCENE.toml and write them to an HDF5 run file.

    A sweep killed at any point is resumed by running the same command again.
    """
    from .executors import SCHEDULERS, available_cores, check_scheduler

    scenes = _load(scene_file, overrides)
    out = _output(output, scene_file, ".h5")
    workers = workers or available_cores()
    why = check_scheduler(scheduler)
    if why:
        raise BadInput(f"--scheduler: {scheduler}: {why}; allowed: {SCHEDULERS}")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"--output: cannot create {out.parent}: {exc.strerror or exc}") from None
    text = Path(scene_file).read_text(encoding="utf-8")
    command = shlex.join(["softridge", *sys.argv[1:]])
    _Sweep(scenes, out, workers, scheduler, time_limit, overwrite, quiet, scene_file, text, command).run()


class _Tally:
    """Speeds done: a whole point, or both lines' halves of one (the graded mesh's lines are solved
    apart); ``scenes``: the scene index of each task key."""

    def __init__(self, scenes: dict[str, int]):
        self.scenes, self.done, self._halves = scenes, 0, set()

    def add(self, key: str, point: PointResult) -> int:
        """Count a task's point (or half); 1 where it completes a speed, else 0 (also for a task this
        sweep does not plan: a journal's record of another plan is not reused)."""
        if key not in self.scenes:
            return 0
        if point.line:
            other = (self.scenes[key], point.velocity, "rear" if point.line == "front" else "front")
            if other not in self._halves:
                self._halves.add((self.scenes[key], point.velocity, point.line))
                return 0
            self._halves.discard(other)
        self.done += 1
        return 1

    def count(self, records) -> int:
        """The speeds the task records complete."""
        return sum(self.add(rec.key, p) for rec in records for p in rec.points)


class _Progress:
    """The progress bar, weighed by the tasks' expected costs (Task.cost, the chain planner's estimate,
    shared evenly by a task's points or halves) rather than by points alone: a sweep's slow speeds
    cost little and its fast ones much, so a count of points runs ahead of the time. Shows the
    share of the expected work done, the speeds done of all, and the time left at the work's pace."""

    FORMAT = "{percentage:3.0f}%|{bar}| {desc} [{elapsed}<{remaining}]"

    def __init__(self, tasks, total: int, resumed: int, records, tqdm, disable: bool = False):
        self.weight: dict = {}   # (scene index, speed, line) -> its share of its task's cost
        for t in tasks:
            if t.kind == "points" and t.views:
                for v, line in t.views:
                    self.weight[(t.scene_index, v, line)] = t.cost / len(t.views)
        index = {t.key: t.scene_index for t in tasks}
        self.work = sum(self.weight.values()) or 1.0
        self.total, self.points = total, resumed
        self.done = sum(self._share(index[rec.key], p) for rec in records if rec.key in index for p in rec.points)
        self.bar = tqdm(total=self.work, initial=self.done, disable=disable, leave=False, bar_format=self.FORMAT)
        self.bar.set_description_str(self._text(), refresh=False)

    def _share(self, scene_index: int, point) -> float:
        return self.weight.pop((scene_index, point.velocity, point.line), 0.0)   # each once (a remainder's too)

    def _text(self) -> str:
        return f"{self.points}/{self.total} pt"

    @property
    def fraction(self) -> float:
        """The share of the expected work done."""
        return self.done / self.work

    def update(self, task, point, points: int) -> None:
        """A task's point (or half) is done; ``points``: the speeds it completes (0 or 1)."""
        share = self._share(task.scene_index, point)
        self.done += share
        self.points += points
        self.bar.set_description_str(self._text(), refresh=False)
        self.bar.update(share)

    def write(self, line: str, file=None) -> None:
        self.bar.write(line, file=file)

    def close(self) -> None:
        self.bar.close()


class _Interrupted(Exception):
    def __init__(self, signum: int):
        self.signum = signum


class _Sweep:
    """One `softridge sweep`: lock, journal, executor, progress, run file."""

    def __init__(self, scenes, out, workers, scheduler, time_limit, overwrite, quiet, scene_file, text, command):
        self.scenes, self.out, self.workers, self.scheduler = scenes, out, workers, scheduler
        self.time_limit, self.overwrite, self.quiet = time_limit, overwrite, quiet
        self.scene_file, self.text, self.command = scene_file, text, command

    def run(self) -> None:
        from .journal import LockedError, OutputLock

        lock = OutputLock(self.out)
        try:
            lock.acquire()
        except LockedError as exc:
            raise BadInput(f"--output: {self.out} is being written by another sweep ({exc}); allowed: wait for "
                           "it to finish, or another --output") from None
        except OSError as exc:
            raise BadInput(f"--output: cannot lock {self.out}: {exc.strerror or exc}") from None
        try:
            self._locked()
        finally:
            lock.release()

    def _locked(self) -> None:
        import signal
        import time

        from tqdm import tqdm

        from .executors import SCHEDULERS, execute, make_executor
        from .journal import Journal, JournalError
        from .runfile import code_version, fingerprint_of, sweep_fingerprint, write_run
        from .sweep import assemble, plan

        fingerprint = sweep_fingerprint(self.scenes)
        if self.out.exists() and not self.overwrite and fingerprint_of(self.out) != fingerprint:
            raise BadInput(f"--output: {self.out} holds a run of a different scene; allowed: --overwrite to "
                           "replace it, or another --output")
        journal_path = Path(str(self.out) + ".journal")
        try:
            executor = make_executor(self.scheduler, self.workers, self.time_limit)
        except (RuntimeError, OSError, ValueError, TimeoutError) as exc:
            raise BadInput(f"--scheduler: {self.scheduler}: {exc}; allowed: {SCHEDULERS}") from None
        try:
            journal = Journal(journal_path, fingerprint, code_version(), discard=self.overwrite)
        except JournalError as exc:
            executor.kill()
            raise BadInput(f"--output: {exc}; allowed: --overwrite to discard it, or another --output") from None
        tasks = plan(self.scenes)
        records: dict = {}
        for rec in journal.records:
            records.setdefault(rec.key, []).append(rec)
        total = sum(len(s.velocities) for s in self.scenes)
        scene_of = {t.key: t.scene_index for t in tasks}
        resumed = _Tally(scene_of).count(journal.records)
        tally = _Tally(scene_of)
        if resumed:
            click.echo(f"softridge: resuming: {resumed} of {total} points from {journal_path}", err=True)
        bar = _Progress(tasks, total, resumed, journal.records, tqdm,
                        disable=self.quiet or not sys.stderr.isatty())

        told: set = set()   # (scene, speed) whose failure was shown: a speed's two lines may both fail

        def on_point(task, point: PointResult) -> None:
            bar.update(task, point, tally.add(task.key, point))
            where = (task.scene.name, point.velocity)
            if not point.success and not self.quiet and where not in told:
                told.add(where)
                line = (f"{task.scene.name}: v = {task.scene.speed_text(point.velocity)}: "
                        f"{point.status.name.lower()}: {point.message}")
                bar.write(line, file=sys.stderr)

        def on_signal(signum, frame):
            raise _Interrupted(signum)

        previous = signal.signal(signal.SIGTERM, on_signal)
        started = time.time()
        try:
            execute(tasks, executor, records, on_record=lambda task, rec: journal.append(rec), on_point=on_point)
            executor.close()
        except (KeyboardInterrupt, _Interrupted) as exc:
            bar.close()
            executor.kill()
            journal.close()
            done = _Tally(scene_of).count(r for recs in records.values() for r in recs)
            click.echo(f"softridge: interrupted; {done} of {total} points are saved in {journal_path}: "
                       "run the same command again to resume", err=True)
            sys.exit(EXIT_INTERRUPTED if isinstance(exc, KeyboardInterrupt) else 128 + exc.signum)
        finally:
            signal.signal(signal.SIGTERM, previous)
        bar.close()
        runs = [assemble(scene, [t for t in tasks if t.scene_index == i], records)
                for i, scene in enumerate(self.scenes)]
        info = {"executor": executor.name, "scheduler": self.scheduler, "workers": executor.workers,
                "time_limit": self.time_limit, "started": _iso(started), "ended": _iso(time.time()),
                "resumed_points": resumed}
        try:
            write_run(self.out, runs, command_line=self.command, scene_file=str(self.scene_file),
                      scene_text=self.text, fingerprint=fingerprint, run_info=info)
        except OSError as exc:
            raise BadInput(f"--output: cannot write {self.out}: {exc.strerror or exc}") from None
        journal.remove()
        if not self.quiet:
            for run in runs:
                click.echo(_summary(run))
        # a warning, not noise: also with -q
        _warn(f"scene {run.scene.name}: {why}" for run in runs if (why := run.linear_range_issue()))
        click.echo(f"wrote {self.out}")
        code = _points_verdict([p for r in runs for p in r.points], total)
        if code:
            sys.exit(code)


def _iso(t: float) -> str:
    import time

    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


def _summary(run) -> str:
    si = run.scene.velocity_units == "m/s"   # the scene's own units first, v/v* beside them
    head = ((f"{'v [m/s]':>11} " if si else "") + f"{'v/v*':>11} {'dtheta_adv':>12} {'dtheta_rec':>12} "
            f"{'err_adv':>8} {'thetaS_adv':>10} {'thetaS_rec':>10}  status")
    units = f"v* = {run.scene.v_star:.4g} m/s; " if si else ""
    rows = [f"scene {run.scene.name}  ({run.scene.method}, {run.wall_time:.2f} s; {units}angles in rad, theta_S in deg)",
            head]
    for p in run.points:
        adv, rec = (p.front, p.rear) if p.velocity >= 0 else (p.rear, p.front)
        speed = (f"{p.velocity * run.scene.v_star:>11.4g} " if si else "") + f"{p.velocity:>11.4g}"
        if p.success:   # (a line not solved, velocity.lines = "front": "-")
            rows.append(f"{speed} {_cell(adv.delta_theta, 12, '.5e')} {_cell(rec.delta_theta, 12, '.5e')} "
                        f"{_cell(adv.delta_theta_error, 8, '.1e')} {_cell(math.degrees(adv.theta_s), 10, '.4f')} "
                        f"{_cell(math.degrees(rec.theta_s), 10, '.4f')}  ok")
        else:
            rows.append(f"{speed} {'-':>12} {'-':>12} {'-':>8} {'-':>10} {'-':>10}  "
                        f"{p.status.name.lower()}: {p.message}")
    return "\n".join(rows)


def _cell(x: float, width: int, spec: str) -> str:
    """A number of the summary table, "-" where it is NaN (a line not solved)."""
    return f"{'-':>{width}}" if math.isnan(x) else f"{x:>{width}{spec}}"


def _speeds(value: str | None) -> list[float] | None:
    if value is None:
        return None
    try:
        speeds = [float(x) for x in value.split(",") if x.strip()]
    except ValueError:
        speeds = []
    if not speeds or not all(math.isfinite(x) for x in speeds):
        raise BadInput(f"--speeds: {value!r}; allowed: a comma-separated list of numbers in v*, e.g. 1,100")
    return speeds


@main.command()
@click.argument("scene_file", metavar="SCENE.toml")
@click.option("--speeds", metavar="V1,V2,...", help="Speeds in v* [default: the scene's].")
@click.option("--levels", type=click.IntRange(min=2, max=6), default=4, show_default=True,
              help="Resolution levels: spacing = automatic spacing x 2^(2-k), k < LEVELS.")
@click.option("-o", "--output", metavar="OUT.h5", help="Study file [default: runs/<SCENE>-converge.h5].")
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE", help="Override a scene key.")
def converge(scene_file: str, speeds: str | None, levels: int, output: str | None, overrides) -> None:
    """Error against run time: solve speeds at a ladder of resolutions by each method (plain truncation,
    tail-corrected, isolated line) and measure the actual errors against the finest level."""
    from .converge import converge_scene, table
    from .runfile import write_converge

    scenes = _load(scene_file, overrides)
    for sc in scenes:
        if sc.method != "nonlinear":
            raise BadInput(f"{scene_file}: solver.method: {sc.method!r} in scene {sc.name}; allowed: "
                           '"nonlinear" (the linear theory is a quadrature with its own error control)')
    wanted = _speeds(speeds)
    out = _output(output, scene_file, "-converge.h5")
    studies = []
    try:
        for sc in scenes:
            vs = wanted if wanted is not None else [float(v) for v in sc.velocities]
            studies.append(converge_scene(sc, vs, levels))
            click.echo(table(studies[-1]))
    except KeyboardInterrupt:
        click.echo("softridge: interrupted; nothing was written", err=True)
        sys.exit(EXIT_INTERRUPTED)
    text = Path(scene_file).read_text(encoding="utf-8")
    try:
        write_converge(out, studies, command_line=shlex.join(["softridge", *sys.argv[1:]]),
                       scene_file=str(scene_file), scene_text=text)
    except OSError as exc:
        raise BadInput(f"--output: cannot write {out}: {exc.strerror or exc}") from None
    click.echo(f"wrote {out}")
    if any(st.failures for st in studies):
        sys.exit(EXIT_POINTS_FAILED)


@main.command()
@click.argument("scene_file", metavar="SCENE.toml")
@click.argument("data_files", metavar="DATA.csv...", nargs=-1, required=True)
@click.option("--free", "free", multiple=True, metavar="KEY", required=True,
              help="A scene key to fit (repeatable): linear.upsilon, linear.theta_eq, rheology.n, rheology.tau, "
                   "rheology.G, surface.SV[i], surface.SL[i].")
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE", help="Override a scene key.")
@click.option("-o", "--output", metavar="FIT.json", help="Fit file to write [default: runs/<SCENE>-fit.json].")
@click.option("-w", "--workers", type=click.IntRange(min=1), default=None, metavar="N",
              help="Worker processes for the nonlinear solver's speeds [default: the cores available]; "
                   "the fit is the same whatever N.")
def fit(scene_file: str, data_files: tuple[str, ...], free: tuple[str, ...], overrides, output: str | None,
        workers: int | None) -> None:
    """Fit scene parameters to measured contact lines: DATA.csv has columns v (the scene's velocity
    units; negative = receding) and any of theta (the liquid angle), theta_s (the solid's opening
    angle), rotation (the ridge rotation), in degrees, each optionally with its error column
    theta_error, theta_s_error, rotation_error (degrees, 1 sigma; for all of them or none). An empty
    cell is a value not measured. The fit minimises the joint chi2 of all values given."""
    from .executors import available_cores
    from .fitfile import fit_document, write_fit
    from .fitting import FitError, fit as run_fit
    from .measurements import DataError, read_measurements
    from .runfile import provenance

    _load(scene_file, overrides)   # the scene file's own errors first, one line each
    text = Path(scene_file).read_text(encoding="utf-8")
    out = _output(output, scene_file, "-fit.json")
    try:
        data = read_measurements(data_files)
        method = _load(scene_file, overrides, warn=False)[0].method

        def progress(n, x):
            if method == "nonlinear":
                click.echo(f"  model evaluation {n}: " + ", ".join(f"{k} = {v:.6g}" for k, v in zip(free, x)),
                           err=True)

        result = run_fit(text, scene_file, overrides, list(free), data, progress,
                         workers=(workers or available_cores()) if method == "nonlinear" else 1)
    except (DataError, FitError, SceneError) as exc:
        raise BadInput(str(exc)) from None
    click.echo(_fit_table(result))
    _warn(result.alerts)
    if not result.success:
        click.echo(f"softridge: the fit did not converge ({result.message}); nothing was written", err=True)
        sys.exit(EXIT_POINTS_FAILED)
    doc = fit_document(result, data, provenance(command_line=shlex.join(["softridge", *sys.argv[1:]]),
                                                      scene_file=str(scene_file), scene_file_text=text))
    try:
        write_fit(out, doc)
    except OSError as exc:
        raise BadInput(f"--output: cannot write {out}: {exc.strerror or exc}") from None
    click.echo(f"wrote {out}")


@main.command()
@click.argument("data_file", metavar="GEL.csv")
@click.option("-o", "--output", metavar="RHEO.json", help="Fit file to write [default: runs/<GEL>-rheology.json].")
def rheology(data_file: str, output: str | None) -> None:
    """Fit the power-law gel mu = G[1 + (i omega tau)^n] to rheometer data: GEL.csv has columns omega
    (rad/s), G1 = G' and G2 = G'' (Pa). The result's keys rheology.G, rheology.tau, rheology.n go into a scene."""
    from .fitfile import rheology_document, write_fit
    from .measurements import DataError, read_rheometry
    from .rheology import fit_power_law
    from .runfile import provenance

    out = _output(output, data_file, "-rheology.json")
    try:
        omega, g1, g2 = read_rheometry(data_file)
    except DataError as exc:
        raise BadInput(str(exc)) from None
    r = fit_power_law(omega, g1, g2)
    lines = [f"power-law gel fitted to {r.n_points} frequencies: {r.message}"]
    for (key, units), v, e in zip((("rheology.G", "Pa"), ("rheology.tau", "s"), ("rheology.n", "")), r.value, r.error):
        lines.append(f"  {key:<12}  {v:.6g} ± {e:.2g} {units}")
    lines.append(f"  rms residual of ln G', ln G'': {math.sqrt(r.chi2 / (2 * r.n_points)):.3g} "
                 f"(chi2 = {r.chi2:.3g}, dof = {r.dof})")
    click.echo("\n".join(lines))
    if not r.success:
        click.echo(f"softridge: the fit did not converge ({r.message}); nothing was written", err=True)
        sys.exit(EXIT_POINTS_FAILED)
    doc = rheology_document(r, data_file, omega, g1, g2,
                            provenance(command_line=shlex.join(["softridge", *sys.argv[1:]])))
    try:
        write_fit(out, doc)
    except OSError as exc:
        raise BadInput(f"--output: cannot write {out}: {exc.strerror or exc}") from None
    click.echo(f"wrote {out}")


def _fit_table(r) -> str:
    count = len(r.parameters)
    if r.chi2_parts or r.observables != ("theta",):
        lines = [f"joint fit of {r.n_points} measured values ({', '.join(r.observables)}), {count} free "
                 f"parameter{'' if count == 1 else 's'}: {r.message}"]
    else:
        lines = [f"fit of {r.n_points} points, {count} free parameter{'' if count == 1 else 's'}: {r.message}"]
    if r.success:
        width = max(len(p.key) for p in r.parameters)
        for p, v, e in zip(r.parameters, r.value, r.error):
            lines.append(f"  {p.key:<{width}}  {v:.6g} ± {e:.2g} {p.units}")
        red = r.chi2 / r.dof if r.dof > 0 else math.nan
        lines.append(f"  chi2 = {r.chi2:.4g}, dof = {r.dof}, chi2/dof = {red:.3g}"
                     + ("" if r.weighted else " (no theta_error: errors scaled by chi2/dof)" if not r.chi2_parts
                        else " (no errors: errors scaled by chi2/dof, one scatter for all observables)"))
        if r.chi2_parts:
            lines.append("  chi2 by observable: " + ", ".join(f"{k} {v:.4g}" for k, v in r.chi2_parts.items()))
        if len(r.parameters) > 1:
            lines.append("  correlation: " + "; ".join(
                f"{r.parameters[i].key}–{r.parameters[j].key} {r.correlation[i, j]:+.3f}"
                for i in range(len(r.parameters)) for j in range(i)))
    lines += [f"  warning: {w}" for w in r.warnings if not any(a.endswith(w) for a in r.alerts)]  # those: stderr
    if r.neumann:
        lines.append(f"  {r.neumann}")
    return "\n".join(lines)


@main.command()
@click.argument("run_files", metavar="RUN.h5|FIT.json...", nargs=-1, required=True)
@click.option("-o", "--output", "outdir", metavar="DIR",
              help="Folder for the PNG figures [default: beside the first RUN.h5].")
def plot(run_files: tuple[str, ...], outdir: str | None) -> None:
    """Draw the figures of run files (several: one overview of all their scenes), convergence studies and
    fits (FIT.json: data, fitted curve and residuals) as PNG."""
    from .plots import plot_converge, plot_run
    from .runfile import CONVERGE_FORMAT, RunFileError, file_format, read_converge, read_run

    scenes = []
    sources: list = []   # (run file, scene)
    root: dict = {}
    studies: dict = {}
    from .fitfile import FitFileError, read_fit
    from .plots import plot_fit

    fits = []
    try:
        for run_file in run_files:
            if str(run_file).endswith(".json"):
                fits.append((Path(run_file), read_fit(run_file)))
                continue
            if file_format(run_file) == CONVERGE_FORMAT:
                studies.update(read_converge(run_file)[1])
                continue
            root, found = read_run(run_file)
            scenes += found
            sources += [(run_file, s) for s in found]
    except (RunFileError, FitFileError) as exc:
        raise BadInput(str(exc)) from None
    from .outputs import unwritable

    names = [s.name for s in scenes]
    if len(set(names)) != len(names):
        raise BadInput("RUN.h5: the files hold scenes of the same name; allowed: files with distinct scene names")
    first = Path(run_files[0])
    target = Path(outdir) if outdir else first.with_suffix("")
    folders = {Path(outdir) if outdir else path.parent for path, _ in fits}
    if scenes or studies:
        folders.add(target)
    for folder in sorted(folders):   # every figure's folder, before the first figure is drawn
        why = unwritable(folder, folder=True)
        if why:
            raise BadInput(f"--output: {why}; allowed: a folder you can write")
    try:
        for folder in folders:
            folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"--output: cannot create {exc.filename}: {exc.strerror or exc}; allowed: a folder you "
                       "can write") from None
    for path, doc in fits:
        folder = Path(outdir) if outdir else path.parent
        click.echo(str(plot_fit(doc, folder / (path.stem + ".png"))))
    if not scenes and not studies:
        return
    if studies:
        target.mkdir(parents=True, exist_ok=True)
        for name, study in studies.items():
            click.echo(str(plot_converge(name, study, target / f"{name}-work-precision.png")))
    if scenes:
        from .plots import linear_range_issue

        for path in plot_run(root, scenes, target):
            click.echo(str(path))
        _warn(f"{where}: scene {s.name}: {why}" for where, s in sources if (why := linear_range_issue(s)))


@main.command()
@click.argument("scene_file", metavar="SCENE.toml")
@click.option("--set", "overrides", multiple=True, metavar="KEY.PATH=VALUE", help="Override a scene key.")
def info(scene_file: str, overrides: tuple[str, ...]) -> None:
    """Show the resolved parameters and derived numbers of every scene."""
    for scene in _load(scene_file, overrides):
        click.echo(_describe(scene))


def _describe(s: Scene) -> str:
    g = s.gamma
    young = s.young_angle
    lines = [
        f"scene {s.name}" + (f": {s.description}" if s.description else ""),
        f"  liquid      gamma = {g:.6g} N/m",
        f"  rheology    G = {s.G:.6g} Pa, tau = {s.tau:.6g} s, n = {s.n:.6g}"
        + ("" if s.gel is None else f"\n              from the table {s.gel.describe()}"),
        f"  surface SV  gamma0, gamma1, gamma2 = {s.sv.g0:.6g}, {s.sv.g1:.6g}, {s.sv.g2:.6g} gamma",
        f"  surface SL  gamma0, gamma1, gamma2 = {s.sl.g0:.6g}, {s.sl.g1:.6g}, {s.sl.g2:.6g} gamma",
        "  substrate   " + ("half-space" if math.isinf(s.thickness)
                             else f"layer h0 = {s.thickness:.6g} m = {s.thickness_hat:.6g} gamma/G"),
        f"  v*          = gamma/(G tau) = {s.v_star:.6g} m/s",
        f"  gamma/G     = {s.ell:.6g} m",
        f"  Upsilon(0)  SV = {s.upsilon_sv0:.6g} gamma, SL = {s.upsilon_sl0:.6g} gamma",
        "  Neumann     " + ("the zero-strain tensions close a triangle" if s.neumann_closes else
                            "no triangle: Upsilon_SV(0), Upsilon_SL(0) and gamma violate the triangle inequality"
                            + (" (a strained tip may still close it)" if s.has_shuttleworth else "")),
        "  Young angle " + (f"{math.degrees(young):.6g} deg" if young is not None else
                            "none (|gamma_SV0 - gamma_SL0| > gamma)"),
        f"  Shuttleworth {'yes' if s.has_shuttleworth else 'no'}",
        f"  solver      {s.method}" + (f", rtol = {s.rtol:.1e}" if s.method == "linear" else
                                       f", {s.nonlinear_discretisation}, fft = {s.fft}, tolerance = {s.tolerance:.1e}"),
    ]
    if s.method == "nonlinear":
        from .sweep import discretisation_of

        lines += discretisation_of(s).describe(float(abs(s.velocities).max()) if s.velocities.size else 0.0)
    if s.method == "linear":
        lines.append(f"  linear      theta_eq = {math.degrees(s.theta_eq):.6g} deg, Upsilon = {s.upsilon:.6g} gamma"
                     f", static theta_S = {math.degrees(math.pi - math.sin(s.theta_eq) / s.upsilon):.6g} deg")
        from .sweep.assembly import LINEAR_SLOPE_LIMIT

        kink = math.sin(s.theta_eq) / s.upsilon
        if kink > LINEAR_SLOPE_LIMIT:
            lines.append(f"  warning     gamma sin(theta)/Upsilon = {kink:.3g} rad: the slopes are not small, "
                         "the linear theory is outside its range")
    v = s.velocities
    lines.append(f"  speeds      {v.size} from {v.min():.4g} to {v.max():.4g} v*"
                 f" ({v.min() * s.v_star:.4g} to {v.max() * s.v_star:.4g} m/s)")
    if s.profile_velocities.size:
        lines.append("  profiles    at v/v* = " + ", ".join(f"{p:.4g}" for p in s.profile_velocities))
    return "\n".join(lines)


if __name__ == "__main__":  # pragma: no cover
    main()
