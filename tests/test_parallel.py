"""Sweeps that scale and survive: the process pool, Dask, resuming after kill -9, isolated faults,
the output lock, refusal to overwrite another scene's run, provenance, and determinism."""

from __future__ import annotations

import itertools
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import astuple
from pathlib import Path

import h5py
import numpy as np
import pytest

from softridge_cli.journal import Journal, OutputLock
from softridge_cli.results import PointResult, Status
from softridge_cli.runfile import read_run
from softridge_cli.scene import load_scenes
from softridge_cli.sweep import ChainWork, TaskRecord, chain_cut, discretisation_of, plan_scene
from scenes import scene_toml

# Upsilon = 10 gamma, constant tensions: ~0.3 s per nonlinear point; chains of two speeds
SPEEDS = "values = [-10.0, -1.0, -0.1, 0.0, 0.1, 1.0, 10.0, 100.0]"
# constant tensions on the periodic grid: chains of line pairs from a shared ladder's static tasks
NONLINEAR = scene_toml("chains", velocity=(SPEEDS, "profiles = [0.0, 10.0]"),
                       extra='\n[solver]\nmethod = "nonlinear"\ndiscretisation = "periodic"\nchain = 2\n')
# the working asymmetric Shuttleworth scene on the graded mesh: chains of front-line solves, ±1 v* sharing
# theirs (and giving the profile's halves), the other speeds each line's own
GRADED_SPEEDS = "values = [-3.0, -1.0, -0.3, 0.0, 0.1, 1.0, 10.0]"
GRADED = scene_toml("lines", sv="[5.5, 5.5, 10.0]", sl="[5.0, 4.5, 10.0]",
                    velocity=(GRADED_SPEEDS, "profiles = [1.0]"),
                    extra='\n[solver]\nmethod = "nonlinear"\ndiscretisation = "graded"\nchain = 1\n')
LINEAR = scene_toml("lin", velocity=("range = {min = 1e-3, max = 1e3, num = 40}", "profiles = [1.0]"),
                    extra="\n[output]\nprofile_points = 16\n")


def run_cli(*args, cwd: Path, env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "softridge_cli.cli", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout, env=None if env is None else {**os.environ, **env})


def values(path: Path) -> dict[str, np.ndarray]:
    """Every dataset of a run file but the wall times (which are measurements, not results)."""
    out = {}
    with h5py.File(path) as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and not name.endswith("wall_time"):
                out[name] = obj[()]
        f.visititems(visit)
    return out


def assert_same_values(a: Path, b: Path) -> None:
    va, vb = values(a), values(b)
    assert va.keys() == vb.keys()
    for key in va:
        x, y = va[key], vb[key]
        if x.dtype.kind in "fc":
            assert np.array_equal(x, y, equal_nan=True), key   # bitwise, NaN where NaN
        else:
            assert np.array_equal(x, y), key


@pytest.fixture(scope="module")
def clean_run(tmp_path_factory) -> tuple[Path, Path]:
    """The nonlinear test scene swept once with 2 workers: the reference of the determinism tests."""
    d = tmp_path_factory.mktemp("clean")
    scene = d / "chains.toml"
    scene.write_text(NONLINEAR)
    r = run_cli("sweep", str(scene), "-o", str(d / "clean.h5"), "-q", "-w", "2", cwd=d)
    assert r.returncode == 0, r.stderr
    return scene, d / "clean.h5"


def test_the_scene_is_several_chains():
    scene = load_scenes_text(NONLINEAR)
    tasks = plan_scene(scene)
    chains = [t.speeds for t in tasks if t.kind == "points"]
    assert sorted(v for c in chains for v in c) == sorted(scene.velocities)
    assert [t.kind for t in tasks[:2]] == ["static", "static"]   # the chains' shared ladder
    # 2 moving speeds a chain on average, an even number of chains per sign, of about equal cost
    # (v = 0, the static state, rides with the first)
    assert sorted(chains) == sorted([(0.0, 0.1, 1.0), (10.0, 100.0), (-0.1, -1.0), (-10.0,)])
    for c in chains:   # continuation order: growing |v|, one sign per chain
        assert list(c) == sorted(c, key=abs) and len({np.sign(v) for v in c if v}) <= 1
    # the profiles at 0 and 10 v*, swept speeds: no task of their own; their chains' solves give them
    assert not [t for t in tasks if t.kind == "profile"]
    assert sorted((p, t.speeds) for t in tasks for p in t.profiles) == [(0.0, (0.0, 0.1, 1.0)), (10.0, (10.0, 100.0))]


def test_a_periodic_profile_from_its_chain_is_the_profile_tasks():
    """The periodic grid's profile at a swept speed, drawn from its chain's solve (continued from the
    speed before), is the one a profile task draws from a solve from rest, to Newton's tolerance, on
    the same drops; one at a speed the sweep does not solve is a task of its own."""
    from softridge_cli.sweep import SolverCache, Task, run_task, run_scene

    text = NONLINEAR.replace(SPEEDS, "values = [0.0, 0.1, 1.0, 10.0]").replace("profiles = [0.0, 10.0]",
                                                                            "profiles = [1.0, 3.0]")
    scene = load_scenes_text(text)
    tasks = plan_scene(scene)
    assert [t.speeds for t in tasks if t.kind == "profile"] == [(3.0,)]
    chain = next(t for t in tasks if 1.0 in t.profiles)
    assert chain.speeds.index(1.0) > 0   # continued from a speed before it
    run = run_scene(scene)
    assert [p.velocity for p in run.profiles] == [1.0, 3.0]
    from_chain = run.profiles[0]
    alone = next(p for kind, p in run_task(Task(scene, 0, "profile", (1.0,), chain.domain), SolverCache())
                 if kind == "profile")
    a, b = from_chain.extra["attrs"], alone.extra["attrs"]   # the same drops; their tip heights are solved
    assert {k: a[k] for k in ("half_width", "period", "spacing")} == {k: b[k] for k in ("half_width", "period", "spacing")}
    assert abs(a["tip_height_front"] - b["tip_height_front"]) < 1e-9
    for a, b in ((from_chain.phi, alone.phi), (from_chain.extra["rear"]["phi"], alone.extra["rear"]["phi"]),
                 (from_chain.h, alone.h)):
        assert 0.0 < np.max(np.abs(b)) and np.max(np.abs(a - b)) < 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_a_branch_is_cut_into_an_even_number_of_chains_of_least_largest_cost(seed):
    # against every contiguous cut with that many chains (brute force), on costs that grow along the
    # branch and noisy ones, with the chain start of the graded mesh and of the periodic grid
    rng = np.random.default_rng(seed)
    size = int(rng.integers(5, 14))
    speeds = sorted(rng.uniform(0.01, 100.0, size)) if seed % 2 else list(np.geomspace(0.01, 100.0, size))
    work = ChainWork(graded=bool(seed % 3), start=float(rng.uniform(0.2, 1.5)), unit=1.0)
    chain = int(rng.integers(2, 5))
    chains = chain_cut([0.0] + speeds, chain, work)
    count = math.ceil(size / chain)
    assert len(chains) == (count + count % 2 if count > 1 else 1)
    assert [v for c in chains for v in c] == [0.0] + speeds   # neighbouring speeds, in order
    best = min(max(work.cost(speeds[i:j]) for i, j in zip((0,) + cut, cut + (size,)))
               for cut in itertools.combinations(range(1, size), len(chains) - 1))
    assert max(work.cost(c) for c in chains) <= best * (1.0 + 1e-8)


def load_scenes_text(text: str, tmp=Path("/tmp")):
    path = tmp / f"softridge-test-{os.getpid()}.toml"
    path.write_text(text)
    try:
        return load_scenes(str(path))[0]
    finally:
        path.unlink()


def test_a_graded_scene_is_front_line_solves_each_once_with_the_halves_they_give():
    """Each line is a front-line solve (the rear line at v is the front line at −v): every half a sweep
    needs is in one task, after the one solve it reads, and no solve is in two tasks; a speed and its
    opposite share their solves; a profile at a swept speed comes from its halves' chains."""
    from softridge_cli.sweep import LINE_CHAIN

    text = GRADED.replace(GRADED_SPEEDS, "values = [-1.0, -0.1, 0.0, 0.1, 1.0, 10.0]")
    scene = load_scenes_text(text)
    tasks = plan_scene(scene)
    chains = [t for t in tasks if t.kind == "points"]
    halves = [view for t in chains for view in t.views]
    wanted = [(v, line) for v in (-1.0, -0.1, 0.0, 0.1, 1.0, 10.0) for line in ("front", "rear")]
    assert sorted(halves) == sorted(wanted)   # each half once
    solves = [s for t in chains for s in t.line_speeds]
    assert len(solves) == len(set(solves)) == 7   # 0, ±0.1, ±1 (both lines), ±10 (one each): each once
    for t in chains:
        assert len({s > 0 for s in t.line_speeds if s != 0.0}) == 1   # one sign of the solves a chain
        order = [v if line == "front" or v == 0.0 else -v for v, line in t.views]   # the solve each half reads
        assert order == sorted(order, key=abs)   # in continuation order, a solve's halves together
        work = discretisation_of(scene).work(t.domain)
        assert t.cost == 0.5 * work.cost(t.line_speeds)   # a front-line solve is half a point's work
    # 0.1 and −0.1: one solve gives the front at 0.1 and the rear at −0.1
    shared = next(t for t in chains if (0.1, "front") in t.views)
    assert (-0.1, "rear") in shared.views
    # LINE_CHAIN × chain = 2 halves a chain on average: 5 moving halves of positive solves → 3 chains
    assert LINE_CHAIN == 2 and len([t for t in chains if max(t.line_speeds) > 0.0]) == 3
    # the profile at 1 v*: no task of its own; the chains with its two halves give them
    assert not [t for t in tasks if t.kind == "profile"]
    assert sorted(line for t in chains if 1.0 in t.profiles for v, line in t.views if v == 1.0) == ["front", "rear"]


def test_the_halves_of_shared_solves_are_those_of_each_lines_own_chain():
    """A chain of front-line solves that gives the front line at s and the rear line at −s gives bit
    for bit the halves of each line's own chain of those solves; its profile halves, merged, are the
    profile task's to Newton's tolerance."""
    from softridge_cli.results import LineResult, merge_profiles
    from softridge_cli.sweep import SolverCache, Task, run_task

    text = GRADED.replace(GRADED_SPEEDS, "values = [-1.0, -0.3, 0.0, 0.3, 1.0]")
    scene = load_scenes_text(text)
    tasks = plan_scene(scene)
    shared = [t for t in tasks if t.kind == "points" and len(set(t.lines)) == 2 and 0.0 not in t.speeds]
    assert shared

    def points(task):
        events = list(run_task(task, SolverCache()))
        return ({(p.velocity, p.line): p for kind, p in events if kind == "point"},
                {p.line: p for kind, p in events if kind == "profile"})

    for t in shared:
        both, _ = points(t)
        for line in ("front", "rear"):
            alone = Task(scene, 0, "points", tuple(v for v, ln in t.views if ln == line), t.domain,
                         lines=(line,) * sum(ln == line for _, ln in t.views))
            own, _ = points(alone)
            assert own.keys() <= both.keys() and own
            for key, p in own.items():
                q = both[key]
                assert p.success and q.success and p.diagnostics.keys() == q.diagnostics.keys()
                for name in LineResult.names():
                    a, b = getattr(getattr(p, line), name), getattr(getattr(q, line), name)
                    assert a == b or (math.isnan(a) and math.isnan(b)), (key, name)
    # the profile at 1 v*: its halves come from two chains (the front at 1, the rear at 1 = the solve at −1)
    halves = {}
    for t in tasks:
        if 1.0 in t.profiles:
            halves.update(points(t)[1])
    merged = merge_profiles(halves["front"], halves["rear"])
    ladder = next(t.domain for t in tasks if t.kind == "points")
    task_profile = next(p for kind, p in run_task(Task(scene, 0, "profile", (1.0,), ladder), SolverCache())
                        if kind == "profile")
    for a, b in ((merged.phi, task_profile.phi), (merged.extra["rear"]["phi"], task_profile.extra["rear"]["phi"]),
                 (merged.eps, task_profile.eps)):
        assert np.nanmax(np.abs(a - b)) < 1e-9   # two Newton solves of one problem (1e-11 rad each)
    assert merged.extra["attrs"] == task_profile.extra["attrs"]
    assert np.array_equal(merged.phi_error > 0, task_profile.phi_error > 0)


def test_a_graded_sweep_gives_identical_files_whatever_the_workers_and_resumes(tmp_path):
    """Line tasks with any worker count and scheduler, and after resuming from some of them, give the
    same file; every point is the merge of its two halves."""
    scene_file = tmp_path / "lines.toml"
    scene_file.write_text(GRADED)
    clean = tmp_path / "clean.h5"
    r = run_cli("sweep", str(scene_file), "-o", str(clean), "-q", "-w", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for args in (("-w", "1"), ("--scheduler", "serial")):
        out = tmp_path / f"{args[-1]}.h5"
        r = run_cli("sweep", str(scene_file), "-o", str(out), "-q", *args, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        assert_same_values(clean, out)
    _, runs = read_run(clean)
    assert (runs[0].status == 0).all() and runs[0].profiles is not None
    # resumed: some line tasks' records first (one line of a chain without the other), the rest after;
    # in worker processes, whose numerics are single-threaded as the CLI's (this process's may not be)
    from softridge_cli.executors import ProcessExecutor, execute
    from softridge_cli.sweep import assemble

    def pool_run(some, records):
        pool = ProcessExecutor(2)
        try:
            return execute(some, pool, records)
        finally:
            pool.close()

    scene = load_scenes(str(scene_file))[0]
    tasks = plan_scene(scene)
    chains = [t for t in tasks if t.kind == "points"]
    records = pool_run(chains[:2] + chains[3:], {})
    resumed = assemble(scene, tasks, pool_run(tasks, records))
    whole = assemble(scene, tasks, pool_run(tasks, {}))
    for a, b in zip(resumed.points, whole.points):
        assert a.success and a.line == "" and a.diagnostics == b.diagnostics
        for line in ("front", "rear"):
            assert np.array_equal(np.array(astuple(getattr(a, line))), np.array(astuple(getattr(b, line))))


def test_one_and_two_workers_and_serial_give_identical_files(clean_run, tmp_path):
    """Workers forked from the CLI (the default on Linux), spawned ones, one worker and none."""
    scene, clean = clean_run
    for args, env in ((("-w", "1"), None), (("--scheduler", "serial"), None),
                      (("-w", "2"), {"SOFTRIDGE_WORKER_START": "spawn"})):
        out = tmp_path / f"{args[-1]}-{bool(env)}.h5"
        r = run_cli("sweep", str(scene), "-o", str(out), "-q", *args, cwd=tmp_path, env=env)
        assert r.returncode == 0, r.stderr
        assert_same_values(clean, out)
    _, scenes = read_run(clean)
    assert (scenes[0].status == 0).all() and scenes[0].profiles is not None


def test_dask_local_cluster_gives_the_pools_file(clean_run, tmp_path):
    pytest.importorskip("dask.distributed")
    scene, clean = clean_run
    out = tmp_path / "dask.h5"
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", "--scheduler", "local", "-w", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert_same_values(clean, out)
    with h5py.File(out) as f:
        assert f.attrs["executor"] == "dask" and f.attrs["workers"] == 2


def test_a_local_cluster_runs_without_dasks_profiler_and_with_slow_monitors():
    """The settings that keep Dask's monitors from competing with the solver (QUIET_DASK) reach the
    cluster's workers."""
    pytest.importorskip("dask.distributed")
    import dask
    from dask.distributed import Client

    from softridge_cli.executors import QUIET_DASK, local_cluster

    def settings():
        import dask

        return {key: dask.config.get(key) for key in QUIET_DASK}

    cluster = local_cluster(1)
    try:
        with Client(cluster) as client:
            (got,) = client.run(settings).values()
        assert got == QUIET_DASK
        assert got["distributed.worker.profile.enabled"] is False
        assert dask.utils.parse_timedelta(got["distributed.admin.tick.interval"]) >= 1.0
    finally:
        cluster.close()


def test_kill_minus_9_then_resume_equals_a_clean_run(clean_run, tmp_path):
    scene, clean = clean_run
    out = tmp_path / "killed.h5"
    journal = Path(str(out) + ".journal")
    cmd = [sys.executable, "-m", "softridge_cli.cli", "sweep", str(scene), "-o", str(out), "-q", "-w", "2"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    header = None
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:   # wait until some tasks, not all, are in the journal
        if journal.exists():
            header = header or journal.stat().st_size
            if len(_journal_records(journal)) >= 2:
                break
        assert proc.poll() is None, "the sweep finished before it could be killed"
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not out.exists() and journal.exists()
    done = _journal_records(journal)
    assert 2 <= len(done) < len(plan_scene(load_scenes(str(scene))[0]))
    with open(journal, "ab") as f:   # a record torn by the kill: dropped on resume
        f.write(b"\x10\x00\x00\x00\x00\x00\x00\x00torn")
    time.sleep(1.0)   # the workers notice their parent is gone
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", "-w", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "resuming:" in r.stderr
    assert not journal.exists() and not Path(str(out) + ".lock").exists()
    assert_same_values(clean, out)
    with h5py.File(out) as f:
        assert f.attrs["resumed_points"] > 0


def _journal_records(path: Path) -> list:
    from softridge_cli.journal import _read_frames

    frames, _ = _read_frames(path.read_bytes())
    return frames[1:]


def test_no_orphan_workers_after_kill_minus_9(clean_run, tmp_path):
    scene, _ = clean_run
    proc = subprocess.Popen([sys.executable, "-m", "softridge_cli.cli", "sweep", str(scene), "-o",
                             str(tmp_path / "x.h5"), "-q", "-w", "2"], cwd=tmp_path)
    children: set[int] = set()
    t0 = time.monotonic()
    while len(children) < 2 and time.monotonic() - t0 < 60:
        children = _children(proc.pid)
        time.sleep(0.1)
    assert len(children) == 2
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    t0 = time.monotonic()
    while any(_alive(c) for c in children) and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert not any(_alive(c) for c in children)


def _children(pid: int) -> set[int]:
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _as_in_a_terminal() -> None:
    """Ctrl-C reaches a foreground program; a test run from a background job inherits SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_sigterm_and_ctrl_c_stop_cleanly_and_say_how_to_resume(clean_run, tmp_path):
    scene, clean = clean_run
    for sig, code in ((signal.SIGTERM, 143), (signal.SIGINT, 130)):
        out = tmp_path / f"stopped-{code}.h5"
        proc = subprocess.Popen([sys.executable, "-m", "softridge_cli.cli", "sweep", str(scene), "-o", str(out),
                                 "-q", "-w", "2"], cwd=tmp_path, stderr=subprocess.PIPE, text=True,
                                preexec_fn=_as_in_a_terminal)
        journal = Path(str(out) + ".journal")
        t0 = time.monotonic()
        while not (journal.exists() and _journal_records(journal)) and time.monotonic() - t0 < 120:
            time.sleep(0.05)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == code, err
        assert "Traceback" not in err
        assert "run the same command again to resume" in err
        assert not out.exists() and journal.exists() and not Path(str(out) + ".lock").exists()
    r = run_cli("sweep", str(scene), "-o", str(tmp_path / "stopped-130.h5"), "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert_same_values(clean, tmp_path / "stopped-130.h5")


def test_a_worker_that_raises_hangs_or_dies_is_isolated(clean_run, tmp_path):
    scene, clean = clean_run
    out = tmp_path / "faults.h5"
    r = run_cli("sweep", str(scene), "-o", str(out), "-w", "2", "--time-limit", "3", cwd=tmp_path,
                env={"SOFTRIDGE_FAULTS": "raise@0.1,hang@-1.0,exit@10.0"})
    assert r.returncode == 1, r.stderr   # some points have no result
    assert "Traceback" not in r.stderr
    _, (s,) = read_run(out)
    _, (ref,) = read_run(clean)
    status = dict(zip(s.velocity, s.status))
    message = dict(zip(s.velocity, s.message))
    assert status[0.1] == Status.ERROR and "fault injected at v = 0.1" in message[0.1]
    assert status[-1.0] == Status.TIMEOUT and "time limit of 3 s" in message[-1.0]
    assert status[10.0] == Status.ERROR and "worker process died" in message[10.0]
    for i, v in enumerate(s.velocity):
        if v in (0.1, -1.0, 10.0):
            assert np.isnan(s.front["delta_theta"][i])   # a failed point carries no numbers
            continue
        assert s.status[i] == 0
        # the rest of a broken chain restarts from the static state: the same solution to the
        # solver's tolerance, not the same bits
        a, b = s.front["delta_theta"][i], ref.front["delta_theta"][i]
        assert abs(a - b) <= 1e-9 * abs(b) + 1e-13, v
    for line in ("fault injected", "time limit", "worker process died"):
        assert line in r.stderr


def test_a_worker_that_dies_in_a_static_task_changes_no_bit(clean_run, tmp_path):
    """The chains on a ladder whose static tasks failed solve its static states themselves."""
    scene, clean = clean_run
    out = tmp_path / "static-faults.h5"
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", "-w", "2", cwd=tmp_path,
                env={"SOFTRIDGE_FAULTS": "exit@static"})
    assert r.returncode == 0, r.stderr
    assert_same_values(clean, out)


def test_the_lock_refuses_a_concurrent_writer(tmp_path):
    scene = tmp_path / "lin.toml"
    scene.write_text(LINEAR)
    out = tmp_path / "run.h5"
    with OutputLock(out):
        r = run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path)
    assert r.returncode == 2
    line = r.stderr.strip()
    assert line.startswith("softridge: error: --output:") and "being written by another sweep" in line
    assert f"pid {os.getpid()}" in line and len(r.stderr.splitlines()) == 1
    assert not out.exists()
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path)   # released: it runs
    assert r.returncode == 0, r.stderr


def test_two_sweeps_at_once_on_one_file(clean_run, tmp_path):
    scene, clean = clean_run
    out = tmp_path / "both.h5"
    cmd = [sys.executable, "-m", "softridge_cli.cli", "sweep", str(scene), "-o", str(out), "-q", "-w", "1"]
    first = subprocess.Popen(cmd, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    lock = Path(str(out) + ".lock")
    t0 = time.monotonic()
    while not lock.exists() and time.monotonic() - t0 < 60:
        time.sleep(0.02)
    second = run_cli(*cmd[3:], cwd=tmp_path)
    assert second.returncode == 2 and "being written by another sweep" in second.stderr
    assert first.wait(timeout=300) == 0
    assert_same_values(clean, out)


def test_another_scenes_output_is_not_overwritten(tmp_path):
    scene = tmp_path / "lin.toml"
    scene.write_text(LINEAR)
    out = tmp_path / "run.h5"
    assert run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path).returncode == 0
    assert run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path).returncode == 0  # same scene: fine
    before = out.read_bytes()
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", "--set", "rheology.n=0.6", cwd=tmp_path)
    assert r.returncode == 2 and "holds a run of a different scene" in r.stderr and "--overwrite" in r.stderr
    assert len(r.stderr.splitlines()) == 1 and out.read_bytes() == before
    other = tmp_path / "not-a-run.h5"
    other.write_bytes(b"precious data")
    r = run_cli("sweep", str(scene), "-o", str(other), "-q", cwd=tmp_path)
    assert r.returncode == 2 and other.read_bytes() == b"precious data"
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", "--set", "rheology.n=0.6", "--overwrite", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    _, (s,) = read_run(out)
    assert s.attrs["n"] == 0.6


def test_a_journal_of_another_scene_is_refused(tmp_path):
    scene = tmp_path / "lin.toml"
    scene.write_text(LINEAR)
    out = tmp_path / "run.h5"
    Journal(str(out) + ".journal", "another sweep", "0").close()
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path)
    assert r.returncode == 2 and "partial results of another scene" in r.stderr and not out.exists()
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", "--overwrite", cwd=tmp_path)
    assert r.returncode == 0 and out.exists() and not Path(str(out) + ".journal").exists()


def test_a_journal_of_the_same_sweep_by_other_code_is_refused(tmp_path):
    """The version number does not change with the code, the sources' digest does: a journal written by
    other code would mix two methods' values in one run file, and is refused with the way out."""
    from softridge_cli import __version__
    from softridge_cli.runfile import code_version, source_digest, sweep_fingerprint
    from softridge_cli.scene import load_scenes

    scene = tmp_path / "lin.toml"
    scene.write_text(LINEAR)
    out = tmp_path / "run.h5"
    assert code_version().endswith(source_digest()[:12]) and len(source_digest()) == 64
    fingerprint = sweep_fingerprint(load_scenes(scene))
    for other in (__version__, f"{__version__}+{'0' * 12}"):   # code before the digest, other code
        Journal(str(out) + ".journal", fingerprint, other, discard=True).close()
        r = run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path)
        assert r.returncode == 2 and not out.exists()
        assert f"written by softridge {other}, this is {code_version()}" in r.stderr and "--overwrite" in r.stderr
    assert "Traceback" not in r.stderr
    Journal(str(out) + ".journal", fingerprint, code_version(), discard=True).close()   # this code's own: resumed
    r = run_cli("sweep", str(scene), "-o", str(out), "-q", cwd=tmp_path)
    assert r.returncode == 0 and out.exists() and not Path(str(out) + ".journal").exists()


def test_provenance_is_recorded(clean_run):
    _, clean = clean_run
    with h5py.File(clean) as f:
        a = dict(f.attrs)
        for key in ("software_version", "source_digest", "git_commit", "python_version", "numpy_version", "scipy_version",
                    "pyfftw_version", "h5py_version", "host", "platform", "started", "ended"):
            assert key in a, key
        assert a["workers"] == 2 and a["executor"] == "processes" and a["time_limit"] == 600.0
        assert a["numpy_version"] == np.__version__ and a["started"] <= a["ended"]
        g = f["chains"]
        assert (g["wall_time"][()] > 0).all() and g["wall_time"].attrs["units"] == "s"


def test_the_journal_drops_a_torn_record(tmp_path):
    path = tmp_path / "j"
    j = Journal(path, "fp", "1")
    records = [TaskRecord(f"k{i}", [PointResult(float(i))]) for i in range(3)]
    for rec in records:
        j.append(rec)
    j.close()
    data = path.read_bytes()
    for cut in (len(data) - 1, len(data) - 40):   # a write cut short anywhere in the last record
        path.write_bytes(data[:cut])
        j = Journal(path, "fp", "1")
        assert [r.key for r in j.records] == ["k0", "k1"]
        j.append(records[2])   # appending goes on after the intact prefix
        j.close()
        assert [r.key for r in Journal(path, "fp", "1").records] == ["k0", "k1", "k2"]
        path.write_bytes(data)
    path.write_bytes(data[:-60] + bytes(60))   # a record whose bytes are wrong, not missing
    assert [r.key for r in Journal(path, "fp", "1").records] == ["k0", "k1"]


def test_points_keep_their_values_whatever_the_chain_worker(tmp_path):
    """A solver reused for a second chain restarts from its static state, and static states solved by
    the static tasks (in another cache, in parts) are adopted as they are: the same bits as a new one."""
    from dataclasses import replace

    from softridge_cli.sweep import SolverCache, record_task, run_task

    scene = load_scenes_text(NONLINEAR)
    planned = plan_scene(scene)
    tasks = [t for t in planned if t.kind == "points"][:3]
    shared = SolverCache()
    a = [record_task(t, run_task(t, shared)) for t in tasks]
    b = [record_task(t, run_task(t, SolverCache())) for t in reversed(tasks)][::-1]
    ladder = tasks[0].domain
    parts = [t for t in planned if t.kind == "static" and t.domain == ladder]
    assert len(parts) == 2 and sorted(k for t in parts for k in t.levels) == list(range(len(ladder.grids())))
    outcomes = dict(o for t in parts for _, found in run_task(t, SolverCache()) for o in found)
    statics = tuple(outcomes[k] for k in range(len(outcomes)))
    c = [record_task(t, run_task(replace(t, statics=statics), SolverCache())) if t.domain == ladder else rb
         for t, rb in zip(tasks, b)]
    assert any(t.domain == ladder for t in tasks[1:])
    for ra, rb, rc in zip(a, b, c):
        for pa, pc in zip(ra.points, rc.points):
            for line in ("front", "rear"):
                x, y = (np.array(astuple(getattr(p, line))) for p in (pa, pc))
                assert np.array_equal(x, y, equal_nan=True)
    for ra, rb in zip(a, b):
        for pa, pb in zip(ra.points, rb.points):
            for line in ("front", "rear"):
                x, y = (np.array(astuple(getattr(p, line))) for p in (pa, pb))
                assert np.array_equal(x, y, equal_nan=True)
            assert pa.diagnostics == pb.diagnostics


@pytest.mark.parametrize("scheduler, why", [("foo", "unknown scheduler"), ("nowhere.json", "no such scheduler file"),
                                            ("tcp://127.0.0.1:9", "--scheduler: tcp://127.0.0.1:9:")])
def test_a_bad_scheduler_is_one_line_and_writes_nothing(tmp_path, scheduler, why):
    if scheduler.startswith("tcp"):
        pytest.importorskip("dask.distributed")
    scene = tmp_path / "lin.toml"
    scene.write_text(LINEAR)
    r = run_cli("sweep", str(scene), "-o", str(tmp_path / "run.h5"), "--scheduler", scheduler, cwd=tmp_path)
    assert r.returncode == 2
    assert len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith("softridge: error: --scheduler:") and why in r.stderr
    assert "allowed: processes, serial, local" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lin.toml"]
