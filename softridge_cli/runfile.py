"""Run files: self-describing HDF5 with named dimensions and units.

Layout (one group per scene; see docs/file-format.md)::

    /<scene>/velocity                 v/v*, dimension scale
    /<scene>/{status, message, wall_time, nfev, delta_theta_asymptote, speed (m/s; velocity_si)}
    /<scene>/front/<quantity>         one per LineResult field, and speed; rear/ likewise
    /<scene>/profiles/{velocity, x, phi, eps, h, ...}

Files are written to a temporary name beside the target and renamed, so an
interrupted run never leaves a truncated file under the final name.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from . import __version__
from .linear import EPS_UNDEFINED
from .nonlinear import EPS_UNDEFINED_CONSTANT
from .nonlinear.graded.onesided import EPS_UNDEFINED_PASSIVE
from .outputs import temporary_beside
from .results import DIAGNOSTICS, LineResult, Status
from .sweep import SceneRun

FORMAT = "softridge-run"
FORMAT_VERSION = 1

# units and meaning of each per-line quantity
LINE_QUANTITIES: dict[str, tuple[str, str]] = {
    "theta": ("rad", "liquid angle, measured through the liquid"),
    "delta_theta": ("rad", "theta(v) - theta(0)"),
    "delta_theta_error": ("rad", "absolute error estimate of delta_theta"),
    "theta_s": ("rad", "solid opening angle at the tip, pi - (phi_minus - phi_plus)"),
    "delta_theta_s": ("rad", "theta_s(v) - theta_s(0)"),
    "theta_s_error": ("rad", "absolute error estimate of theta_s"),
    "rotation": ("rad", "ridge rotation: front -(phi_minus+phi_plus)/2, rear +(phi_minus+phi_plus)/2"),
    "delta_rotation": ("rad", "rotation(v) - rotation(0)"),
    "phi_minus": ("rad", "surface angle just left of the line"),
    "phi_plus": ("rad", "surface angle just right of the line"),
    "eps_minus": ("1", "surface strain just left of the line"),
    "eps_plus": ("1", "surface strain just right of the line"),
    "upsilon_minus": ("gamma", "solid surface stress just left of the line"),
    "upsilon_plus": ("gamma", "solid surface stress just right of the line"),
    "delta_theta_p": ("rad", "angle change implied by the dissipated power"),
    "delta_theta_p_error": ("rad", "absolute error estimate of delta_theta_p"),
}
assert list(LINE_QUANTITIES) == LineResult.names()


class RunFileError(ValueError):
    """A file that is not a softridge run or cannot be read."""


def _scale(group: h5py.Group, name: str, data, units: str, long_name: str) -> h5py.Dataset:
    ds = group.create_dataset(name, data=np.asarray(data, dtype=float))
    ds.make_scale(name)
    ds.attrs["units"] = units
    ds.attrs["long_name"] = long_name
    return ds


def _data(group, name, data, dims, units=None, long_name=None, **attrs) -> h5py.Dataset:
    data = np.asarray(data)
    kwargs: dict[str, Any] = {}
    if data.dtype.kind == "f":
        kwargs["fillvalue"] = np.nan
    ds = group.create_dataset(name, data=data, **kwargs)
    if data.dtype.kind == "f":
        ds.attrs["_FillValue"] = np.nan
    for i, scale in enumerate(dims):
        ds.dims[i].attach_scale(scale)
    if units is not None:
        ds.attrs["units"] = units
    if long_name is not None:
        ds.attrs["long_name"] = long_name
    for key, value in attrs.items():
        ds.attrs[key] = value
    return ds


def _strings(group, name, values, dims, long_name) -> h5py.Dataset:
    ds = group.create_dataset(name, data=np.array(values, dtype=object), dtype=h5py.string_dtype())
    for i, scale in enumerate(dims):
        ds.dims[i].attach_scale(scale)
    ds.attrs["long_name"] = long_name
    return ds


def _status(group, name, values, dims) -> h5py.Dataset:
    ds = _data(group, name, np.asarray(values, dtype=np.int32), dims, units="1",
               long_name="0 = converged; others carry no results, see message")
    ds.attrs["flag_values"] = np.array([int(s) for s in Status], dtype=np.int32)
    ds.attrs["flag_meanings"] = Status.meanings()
    return ds


def _write_scene(root: h5py.File, run: SceneRun) -> None:
    scene = run.scene
    g = root.create_group(scene.name)
    for key, value in scene.si_attributes().items():
        g.attrs[key] = value
    if scene.method == "nonlinear" and math.isfinite(scene.thickness):
        from .sweep import kernel_thickness

        g.attrs["kernel_thickness"] = kernel_thickness(scene) * scene.ell   # inf: the half-space kernel served
        g.attrs["kernel_thickness_units"] = "m"
    g.attrs["wall_time"] = run.wall_time
    g.attrs["wall_time_units"] = "s"
    g.attrs["wall_time_note"] = "the sum of the points' wall times (points may run in parallel)"
    g.attrs["velocity_units_scene"] = scene.velocity_units   # "v*" or "m/s": the units figures show speeds in
    v = _scale(g, "velocity", [p.velocity for p in run.points], "v*", "contact-line speed v/v*, drop moving towards +x")
    v.attrs["v_star"] = scene.v_star
    v.attrs["v_star_units"] = "m/s"
    speed = _data(g, "speed", np.array([p.velocity for p in run.points]) * scene.v_star, [v], "m/s",
                  "contact-line speed v in SI, drop moving towards +x (auxiliary coordinate along velocity)")
    g["velocity_si"] = speed   # the same dataset under its earlier name (a hard link)
    _status(g, "status", [int(p.status) for p in run.points], [v])
    _strings(g, "message", [p.message for p in run.points], [v], "status message per speed")
    _data(g, "wall_time", [p.wall_time for p in run.points], [v], "s", "wall time per speed")
    _data(g, "nfev", np.array([p.nfev for p in run.points], dtype=np.int64), [v], "1",
          "integrand or residual evaluations")
    law = _data(g, "delta_theta_asymptote", [p.delta_theta_asymptote for p in run.points], [v], "rad",
                "small-speed power law of the front line's delta_theta (docs/model.md, \"Linear theory\")")
    if scene.method == "nonlinear":
        law.attrs["note"] = ("the linear theory's law with Upsilon = mean zero-strain stress and theta = "
                             "the static angle of the largest drop: a reference, not a limit of this solver")
    no_strain = _no_passive_strain(scene)   # why Δθ_P is NaN at the graded points, or ""
    graded_points = any(p.diagnostics.get("discretisation") == 1.0 for p in run.points)
    for line in ("front", "rear"):
        lg = g.create_group(line)
        lg["velocity"] = v  # the same dimension scale, so the group opens labelled on its own
        lg.attrs["line"] = line
        lg.attrs["position"] = "x = +R (advancing for v > 0)" if line == "front" else "x = -R (receding for v > 0)"
        for name, (units, meaning) in LINE_QUANTITIES.items():
            values = [getattr(getattr(p, line), name) for p in run.points]
            ds = _data(lg, name, np.asarray(values, dtype=float), [v], units, meaning)
            if name in ("eps_minus", "eps_plus") and scene.method == "linear":
                ds.attrs["undefined"] = EPS_UNDEFINED
            elif name in ("eps_minus", "eps_plus") and not scene.has_shuttleworth:
                ds.attrs["undefined"] = EPS_UNDEFINED_CONSTANT
            elif name in ("eps_minus", "eps_plus") and scene.one_sided and _passive_limit(scene, line) == name:
                ds.attrs["undefined"] = EPS_UNDEFINED_PASSIVE
            elif name in ("delta_theta_p", "delta_theta_p_error") and no_strain and graded_points:
                ds.attrs["undefined"] = no_strain + ": NaN at the points solved on the graded mesh (discretisation = 1)"
            if name == "theta_s_error" and scene.method == "linear":
                ds.attrs["note"] = "closed form in the linear theory: exact up to rounding"
        if scene.method == "nonlinear":
            _critical_speed(lg, run.critical_speed(line))
        lg["speed"] = speed
        _coordinate(lg, "speed", "velocity")
    if any(p.diagnostics for p in run.points):
        dg = g.create_group("diagnostics")
        dg["velocity"] = v
        for name, (units, meaning) in DIAGNOSTICS.items():
            values = [p.diagnostics.get(name, math.nan) for p in run.points]
            _data(dg, name, np.asarray(values, dtype=float), [v], units, meaning)
        dg["speed"] = speed
        _coordinate(dg, "speed", "velocity")
    _coordinate(g, "speed", "velocity")
    if run.profiles:
        _write_profiles(g, run)
        _coordinate(g["profiles"], "profile_speed", "profile_velocity")


def _coordinate(group: h5py.Group, name: str, dim: str) -> None:
    """Name ``name`` (a dataset along the dimension scale ``dim`` in ``group``) as an auxiliary coordinate
    (CF `coordinates`) of every other dataset of the group whose first dimension is ``dim``: xarray opens
    it as a coordinate, and ``.set_xindex(name).sel(...)`` selects on it."""
    for key, ds in group.items():
        if key in (name, dim, "velocity_si") or not isinstance(ds, h5py.Dataset) or ds.ndim == 0:
            continue
        if ds.is_scale or dim not in ds.dims[0].keys():
            continue
        ds.attrs["coordinates"] = name


def _passive_limit(scene, line: str) -> str:
    """The one-sided limit (eps_minus or eps_plus) of ``line`` on a one-sided scene's passive surface: SV is
    right of the front line and left of the rear one."""
    sv_right = line == "front"
    passive_sv = not scene.sv.has_shuttleworth
    return "eps_plus" if sv_right == passive_sv else "eps_minus"


def _no_passive_strain(scene) -> str:
    """Why the graded mesh did not solve a constant-tension scene's passive strain (whose dissipation is
    part of P), or "" where it did or the scene has a Shuttleworth effect."""
    from .nonlinear.graded.solver import PASSIVE_N_MAX

    if scene.has_shuttleworth:
        return ""
    if scene.gel is not None:
        return ("rheology.table: the graded mesh does not solve the passive strain of constant tensions for a "
                "tabulated gel (its share of P needs the table's loss part, not the power law's viscous kernel)")
    if not scene.passive_strain:
        return "output.passive_strain = false: the graded mesh did not solve the passive strain of constant tensions"
    if scene.n > PASSIVE_N_MAX:
        return (f"the graded mesh solves the passive strain of constant tensions for n <= {PASSIVE_N_MAX} only (its "
                "closure is singular on some meshes beyond, docs/method.md)")
    return ""


def _critical_speed(lg: h5py.Group, found) -> None:
    """``critical_speed`` of one line over the sign of the drop's speed, with its error and why."""
    d = _scale(lg, "direction", [1.0, -1.0], "1", "sign of the drop's speed")
    _data(lg, "critical_speed", [c[0] for c in found], [d], "v*",
          "drop speed beyond which the line has no travelling wave (NaN: none found, see critical_speed_reason)")
    _data(lg, "critical_speed_error", [c[1] for c in found], [d], "v*", "absolute error estimate of critical_speed")
    _strings(lg, "critical_speed_reason", [c[2] for c in found], [d], "what happens there, or why there is no value")


def _write_profiles(g: h5py.Group, run: SceneRun) -> None:
    pg = g.create_group("profiles")
    pg.attrs["line"] = "front"
    pg.attrs["x_origin"] = "the front contact line; liquid at x < 0"
    # its own dimension name, so that xarray's DataTree aligns it with the parent's `velocity`
    pv = _scale(pg, "profile_velocity", [p.velocity for p in run.profiles], "v*", "speed of the stored profile")
    _data(pg, "velocity", [p.velocity for p in run.profiles], [pv], "v*", "speed of the stored profile")
    _data(pg, "profile_speed", np.array([p.velocity for p in run.profiles]) * run.scene.v_star, [pv], "m/s",
          "speed of the stored profile in SI (auxiliary coordinate along profile_velocity)")
    x = _scale(pg, "x", run.profiles[0].x, "gamma/G", "position from the contact line")
    dims = [pv, x]
    stack = lambda name: np.vstack([getattr(p, name) for p in run.profiles])  # noqa: E731
    _data(pg, "phi", stack("phi"), dims, "rad", "surface angle")
    _data(pg, "phi_error", stack("phi_error"), dims, "rad", "absolute error estimate of phi")
    _data(pg, "h", stack("h"), dims, "gamma/G", "ridge height relative to the contact line, h(0) = 0")
    _data(pg, "h_error", stack("h_error"), dims, "gamma/G", "absolute error estimate of h")
    eps = _data(pg, "eps", stack("eps"), dims, "1", "surface strain")
    pg.attrs["method"] = run.scene.method
    if run.scene.method == "linear":
        eps.attrs["undefined"] = EPS_UNDEFINED
    _data(pg, "phi_minus", [p.phi_minus for p in run.profiles], [pv], "rad", "surface angle just left of the line")
    _data(pg, "phi_plus", [p.phi_plus for p in run.profiles], [pv], "rad", "surface angle just right of the line")
    _status(pg, "status", [int(p.status) for p in run.profiles], [pv])
    _strings(pg, "message", [p.message for p in run.profiles], [pv], "status message per profile")
    extra = run.profiles[0].extra
    if extra:
        graded = extra["attrs"].get("discretisation") == "graded"
        if not run.scene.has_shuttleworth:
            eps.attrs["long_name"] = "passive surface strain of constant tensions (no one-sided limits at the line)"
        _data(pg, "eps_error", np.vstack([p.extra["front_eps_error"] for p in run.profiles]), dims, "1",
              "change of eps from the next coarser mesh" if graded else "change of eps from the next smaller drop")
        for key, value in extra["attrs"].items():   # per_decade: the finest mesh any profile's line is from
            pg.attrs[key] = max(p.extra["attrs"][key] for p in run.profiles) if key == "per_decade" else value
        if graded:
            pg.attrs["note"] = ("nonlinear profiles of the isolated line on the finest graded mesh; phi_error and "
                                "h_error are the change from the next coarser mesh")
            if no_strain := _no_passive_strain(run.scene):
                eps.attrs["undefined"] = pg.attrs["eps_undefined"] = no_strain
        else:
            pg.attrs["note"] = ("nonlinear profiles are those of the largest drop of the ladder, without the "
                                "tail correction; phi_error includes the rotation the grid cannot carry")
        xr_ = _scale(pg, "x_rear", extra["rear"]["x"], "gamma/G", "position from the rear line; liquid at x > 0")
        for key, units, meaning in (("phi", "rad", "surface angle at the rear line"),
                                    ("eps", "1", "surface strain at the rear line"),
                                    ("h", "gamma/G", "height relative to the rear line"),
                                    ("phi_error", "rad", "error estimate of phi_rear"),
                                    ("h_error", "gamma/G", "error estimate of h_rear")):
            _data(pg, f"{key}_rear", np.vstack([p.extra["rear"][key] for p in run.profiles]), [pv, xr_], units,
                  meaning)
        if "period" not in extra:
            return
        xp = _scale(pg, "x_period", extra["period"]["x"], "gamma/G", "drop-frame position over one period, thinned")
        for key, units, meaning in (("phi", "rad", "surface angle"), ("eps", "1", "surface strain"),
                                    ("h", "gamma/G", "height, zero mean over the period")):
            _data(pg, f"{key}_period", np.vstack([p.extra["period"][key] for p in run.profiles]), [pv, xp], units,
                  meaning)


def sweep_fingerprint(scenes) -> str:
    """The name of a sweep's content: its scenes' fingerprints, in order."""
    return hashlib.sha256("|".join(s.fingerprint() for s in scenes).encode()).hexdigest()


def fingerprint_of(path: str | Path) -> str | None:
    """The sweep fingerprint stored in a run file; None if it has none or is no run file."""
    try:
        with h5py.File(path, "r") as f:
            value = f.attrs.get("sweep_fingerprint")
    except (OSError, ValueError):
        return None
    return _attr(value) if value is not None else None


def _git_commit() -> str:
    import subprocess

    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10)
        if head.returncode != 0:
            return ""
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--", "."], capture_output=True,
                               text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return ""
    return head.stdout.strip() + ("+modified" if dirty.stdout.strip() else "")


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 of the package's Python sources: the code that made a result, where the version number
    does not change with it (a journal written by other code is not resumed: its values would mix two
    methods in one run file)."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(here.rglob("*.py")):
        h.update(path.relative_to(here).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def code_version() -> str:
    """The software version with the sources' digest: what a journal must match to be resumed."""
    return f"{__version__}+{source_digest()[:12]}"


def provenance(**run) -> dict[str, Any]:
    """What made a run: software and package versions, git commit, host, and the given run facts
    (executor, workers, times)."""
    import platform
    import socket
    import sys
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, Any] = {"software_version": __version__, "source_digest": source_digest(),
                           "git_commit": _git_commit(), "python_version": sys.version.split()[0],
                           "host": socket.gethostname(), "platform": platform.platform()}
    for pkg in ("numpy", "scipy", "pyfftw", "h5py", "click"):
        try:
            out[f"{pkg}_version"] = version(pkg)
        except PackageNotFoundError:
            out[f"{pkg}_version"] = ""
    out.update(run)
    return out


def _fsync(path: str | Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def _atomic_file(path: Path, fmt: str, version: int, scenes: list[str], *, command_line: str,
                 scene_file: str, scene_text: str, run_info: dict | None = None):
    """An HDF5 file under a temporary name beside ``path``, with the root attributes every softridge
    file has; on success flushed to disk and renamed to ``path``, on failure removed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temporary_beside(path)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = fmt
            f.attrs["format_version"] = version
            f.attrs["software"] = "softridge"
            f.attrs["command_line"] = command_line
            f.attrs["scene_file"] = scene_file
            f.attrs["scene_file_text"] = scene_text
            f.attrs["conventions"] = (
                "docs/model.md: f(x) = int f(q) exp(iqx) dq/2pi; drop in |x| < R moving towards +x for v > 0; "
                "angles in rad; lengths in gamma/G; speeds in v* = gamma/(G tau); tensions in gamma"
            )
            f.attrs["scenes"] = np.array(scenes, dtype=object)
            for key, value in provenance(**(run_info or {})).items():
                f.attrs[key] = value
            yield f
        _fsync(tmp)
        os.replace(tmp, path)
        _fsync(path.parent)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_run(path: str | Path, runs: list[SceneRun], *, command_line: str = "",
              scene_file: str = "", scene_text: str = "", fingerprint: str = "",
              run_info: dict | None = None) -> Path:
    """Write all scene runs to ``path`` atomically (temporary file, flushed to disk, then renamed)."""
    path = Path(path)
    with _atomic_file(path, FORMAT, FORMAT_VERSION, [r.scene.name for r in runs], command_line=command_line,
                      scene_file=scene_file, scene_text=scene_text, run_info=run_info) as f:
        f.attrs["sweep_fingerprint"] = fingerprint or sweep_fingerprint([r.scene for r in runs])
        for run in runs:
            _write_scene(f, run)
    return path


# ---------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------

@dataclass
class SceneData:
    """One scene read back from a run file: plain arrays and attributes."""

    name: str
    attrs: dict
    velocity: np.ndarray
    status: np.ndarray
    message: list[str]
    delta_theta_asymptote: np.ndarray
    front: dict[str, np.ndarray]
    rear: dict[str, np.ndarray]
    profiles: dict[str, np.ndarray] | None = None
    profile_attrs: dict = field(default_factory=dict)
    critical: dict[str, np.ndarray] = field(default_factory=dict)   # line → v_c for v > 0, v < 0 (v*)
    velocity_units: str = "v*"   # the units the scene file gave its speeds in ("v*" or "m/s"): figures show them

    @property
    def v_star(self) -> float:
        """v* = γ/(G τ) of the scene, m/s."""
        return float(self.attrs["v_star"])

    @property
    def converged(self) -> np.ndarray:
        """Boolean mask of the speeds that carry results."""
        return self.status == int(Status.CONVERGED)


def read_run(path: str | Path) -> tuple[dict, list[SceneData]]:
    """The root attributes and every scene of a run file."""
    path = Path(path)
    if not path.is_file():
        raise RunFileError(f"{path}: no such file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise RunFileError(f"{path}: not an HDF5 file ({exc})") from None
    with f:
        if f.attrs.get("format") != FORMAT:
            raise RunFileError(f"{path}: not a softridge run file (format attribute missing)")
        root = {k: _attr(v) for k, v in f.attrs.items()}
        scenes = []
        for name in [_attr(s) for s in f.attrs["scenes"]]:
            g = f[name]
            prof = None
            pattrs: dict = {}
            if "profiles" in g:
                pg = g["profiles"]
                prof = {k: (pg[k].asstr()[()] if pg[k].dtype.kind == "O" else pg[k][()]) for k in pg.keys()}
                pattrs = {k: _attr(v) for k, v in pg.attrs.items()}
            attrs = {k: _attr(v) for k, v in g.attrs.items()}
            scenes.append(SceneData(
                name=name,
                attrs=attrs,
                velocity=g["velocity"][()],
                status=g["status"][()],
                message=list(g["message"].asstr()[()]),
                delta_theta_asymptote=g["delta_theta_asymptote"][()],
                front={k: g["front"][k][()] for k in LINE_QUANTITIES},
                rear={k: g["rear"][k][()] for k in LINE_QUANTITIES},
                critical={line: g[line]["critical_speed"][()] for line in ("front", "rear")
                          if "critical_speed" in g[line]},
                profiles=prof,
                profile_attrs=pattrs,
                velocity_units=attrs.get("velocity_units_scene") or _velocity_units_of(root, name),
            ))
    return root, scenes


def _velocity_units_of(root: dict, name: str) -> str:
    """The velocity units of a scene in a file written before `velocity_units_scene`: from the scene file's
    text kept in the root attributes (its [[scene]] table of that name, or of the name a [sweep] expanded
    into ``name-…``, else the top level), or a `--set velocity.units=…` in its command line, which
    overrides every scene; "v*" where none says."""
    import re
    import tomllib

    override = re.findall(r"velocity\.units=\W*(m/s|v\*)", str(root.get("command_line") or ""))
    if override:
        return override[-1]
    try:
        doc = tomllib.loads(str(root.get("scene_file_text") or ""))
    except (tomllib.TOMLDecodeError, TypeError):
        return "v*"

    def units(table) -> str | None:
        vel = table.get("velocity") if isinstance(table, dict) else None
        return vel.get("units") if isinstance(vel, dict) else None

    for table in doc.get("scene") or []:
        own = str(table.get("name", "")) if isinstance(table, dict) else ""
        if own and (name == own or name.startswith(own + "-")) and units(table) in ("v*", "m/s"):
            return str(units(table))
    found = units(doc)
    return str(found) if found in ("v*", "m/s") else "v*"


def _attr(value):
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.ndarray) and value.dtype.kind == "O":
        return [v.decode() if isinstance(v, bytes) else v for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


# ---------------------------------------------------------------------------
# convergence studies
# ---------------------------------------------------------------------------

CONVERGE_FORMAT = "softridge-converge"

# column -> (units, meaning)
CONVERGE_COLUMNS: dict[str, tuple[str, str]] = {
    "velocity": ("v*", "contact-line speed v/v*"),
    "method": ("", "truncated (one drop, no tail), tail (one drop, tail-corrected), isolated (R -> inf), "
                   "graded (the isolated line on the graded mesh)"),
    "level": ("1", "resolution level k: spacing = automatic spacing x 2^(2-k); graded: panels per decade 1, 2, 3, 4"),
    "line": ("", "front or rear"),
    "spacing": ("gamma/G", "grid spacing (NaN for graded: its level k has 1, 2, 3, 4 panels per decade)"),
    "grid_points": ("1", "grid points of the largest drop (graded: unknowns of the finer mesh)"),
    "run_time": ("s", "wall time of the method at this level (static solve included)"),
    "delta_theta": ("rad", "theta(v) - theta(0)"),
    "theta_s": ("rad", "solid opening angle"),
    "error_estimate": ("rad", "the method's error estimate of delta_theta"),
    "theta_s_error_estimate": ("rad", "the method's error estimate of theta_s"),
    "actual_error": ("rad", "|delta_theta - finest level of the same discretisation| (isolated for the periodic "
                            "methods, graded for graded; NaN on that reference)"),
    "theta_s_actual_error": ("rad", "|theta_s - finest level of the same discretisation|"),
    "order": ("1", "observed order log2(|Q_{k-1} - Q_{k-2}| / |Q_k - Q_{k-1}|)"),
    "independent_error": ("rad", "|delta_theta - finest level of the other discretisation| (NaN without a graded mesh)"),
    "theta_s_independent_error": ("rad", "|theta_s - finest level of the other discretisation|"),
}


def write_converge(path: str | Path, studies, *, command_line: str = "", scene_file: str = "",
                   scene_text: str = "") -> Path:
    """Write convergence studies (one group per scene, a table along `row`), atomically."""
    from .converge import as_columns

    path = Path(path)
    with _atomic_file(path, CONVERGE_FORMAT, 1, [s.scene.name for s in studies], command_line=command_line,
                      scene_file=scene_file, scene_text=scene_text) as f:
        for study in studies:
            g = f.create_group(study.scene.name)
            for key, value in study.scene.si_attributes().items():
                g.attrs[key] = value
            c = g.create_group("converge")
            c.attrs["expected_order"] = study.expected_order
            c.attrs["expected_order_note"] = ('plain spectral truncation at the tip: 1 - n '
                                              '(docs/model.md, "Linear theory")')
            c.attrs["reference"] = ("actual_error: the finest converged level of each speed in the same "
                                    "discretisation; independent_error: the other discretisation's finest")
            cols = as_columns(study)
            row = _scale(c, "row", np.arange(len(study.rows)), "1", "row: speed x method x level x line")
            for name, (units, meaning) in CONVERGE_COLUMNS.items():
                if cols[name].dtype.kind in "UO":
                    _strings(c, name, list(cols[name]), [row], meaning)
                else:
                    _data(c, name, cols[name], [row], units or None, meaning)
            c.attrs["failures"] = "; ".join(f"v = {v:g}, level {k}: {m}" for v, k, m in study.failures)
    return path


def read_converge(path: str | Path) -> tuple[dict, dict[str, dict]]:
    """The root attributes and, per scene, the study's columns and attributes."""
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != CONVERGE_FORMAT:
            raise RunFileError(f"{path}: not a softridge convergence study")
        root = {k: _attr(v) for k, v in f.attrs.items()}
        out = {}
        for name in [_attr(s) for s in f.attrs["scenes"]]:
            c = f[name]["converge"]
            rows = c["row"].shape[0]   # (a study written before a column existed reads it as NaN)
            cols = {k: (c[k].asstr()[()] if c[k].dtype.kind == "O" else c[k][()]) if k in c else np.full(rows, np.nan)
                    for k in CONVERGE_COLUMNS}
            out[name] = {"columns": cols, "attrs": {k: _attr(v) for k, v in c.attrs.items()},
                         "scene": {k: _attr(v) for k, v in f[name].attrs.items()}}
    return root, out


def file_format(path: str | Path) -> str | None:
    """The `format` attribute of an HDF5 file (None if unreadable)."""
    try:
        with h5py.File(path, "r") as f:
            return _attr(f.attrs.get("format"))
    except (OSError, ValueError):
        return None
