"""Scene files: TOML parameter sets, validated up front and resolved into
:class:`Scene` objects (SI at the edges, natural units for the solvers).

A file holds top-level keys, optionally ``[[scene]]`` tables that inherit and
override them, and an optional ``[sweep]`` table of key paths to lists that is
expanded as a Cartesian product. ``--set key.path=value`` overrides apply to
every scene. Any problem raises :class:`SceneError` with a one-line message
naming the file, the key and what is allowed.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .results import LINES
from .surfaces import SurfaceEnergy, neumann_triangle_closes, young_angle


class SceneError(ValueError):
    """A scene file or override that cannot be used; the message is one line."""


# ---------------------------------------------------------------------------
# schema: table -> key -> Spec
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Spec:
    """One key: a checker that returns the cleaned value or raises ValueError(allowed)."""

    check: Callable[[Any], Any]
    allowed: str
    default: Any = None
    required: bool = False


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(x) -> float:
    if not _is_number(x) or not math.isfinite(float(x)):
        raise ValueError
    return float(x)


def _positive(x) -> float:
    x = _number(x)
    if not x > 0.0:
        raise ValueError
    return x


def _exponent(x) -> float:
    x = _number(x)
    if not 0.0 < x < 1.0:
        raise ValueError
    return x


def _choice(*options):
    def check(x):
        if x not in options:
            raise ValueError
        return x
    return check


def _boolean(x) -> bool:
    if not isinstance(x, bool):
        raise ValueError
    return x


def _string(x) -> str:
    if not isinstance(x, str) or not x.strip():
        raise ValueError
    return x


def _text(x) -> str:
    if not isinstance(x, str):
        raise ValueError
    return x


def _scene_name(x) -> str:
    x = _string(x)
    if "/" in x or x.startswith("."):
        raise ValueError
    return x


def _triple(x) -> tuple[float, float, float]:
    if not isinstance(x, list) or len(x) != 3:
        raise ValueError
    return tuple(_number(v) for v in x)


def _thickness(x):
    if x == "inf" or (_is_number(x) and x == math.inf):  # the string, or TOML's bare inf (as --set gives it)
        return math.inf
    return _positive(x)


def _number_list(x) -> list[float]:
    if not isinstance(x, list):
        raise ValueError
    return [_number(v) for v in x]


def _nonempty_number_list(x) -> list[float]:
    x = _number_list(x)
    if not x:
        raise ValueError
    return x


def _int_at_least(lo, hi=None):
    def check(x):
        if not isinstance(x, int) or isinstance(x, bool) or x < lo or (hi is not None and x > hi):
            raise ValueError
        return x
    return check


MAX_SPEEDS = 100_000        # speeds of one scene (velocity.values or velocity.range.num)
MAX_PROFILES = 100          # velocity.profiles of one scene
MAX_PROFILE_POINTS = 100_000
MAX_SCENES = 10_000         # scenes one file makes with [[scene]] tables and [sweep] axes


def _bounded_list(check, most: int):
    def bounded(x):
        x = check(x)
        if len(x) > most:
            raise ValueError
        return x
    return bounded


def _rtol(x) -> float:
    x = _number(x)
    if not 1e-14 <= x < 1e-1:
        raise ValueError
    return x


def _tolerance(x) -> float:
    x = _number(x)
    if not 1e-8 <= x <= 1.0:
        raise ValueError
    return x


def _theta(x) -> float:
    x = _number(x)
    if not 0.0 < x < 180.0:
        raise ValueError
    return x


def _window(x):
    if x == "auto":
        return None
    return _positive(x)


_RANGE = {
    "min": Spec(_number, "a number", required=True),
    "max": Spec(_number, "a number", required=True),
    "num": Spec(_int_at_least(1, MAX_SPEEDS), f"an integer from 1 to {MAX_SPEEDS}", required=True),
    "spacing": Spec(_choice("log", "linear"), '"log" or "linear"', default="log"),
}

SCHEMA: dict[str, Any] = {
    "name": Spec(_scene_name, "a non-empty string without '/'", required=True),
    "description": Spec(_text, "a string", default=""),
    "liquid": {
        "gamma": Spec(_positive, "a positive number (liquid-vapour tension, N/m)", required=True),
    },
    "rheology": {   # either G, tau, n (the power-law gel) or table (rheometer data), checked in _resolve
        "G": Spec(_positive, "a positive number (static shear modulus, Pa)"),
        "tau": Spec(_positive, "a positive number (rheological time, s)"),
        "n": Spec(_exponent, "a number in (0, 1) (for n >= 1 the contact-line stress is not integrable)"),
        "table": Spec(_text, "a path to a CSV file with columns omega (rad/s), G1, G2 (Pa), relative to the "
                      "scene file's folder or absolute"),
    },
    "surface": {
        "units": Spec(_choice("gamma", "N/m"), '"gamma" or "N/m"', default="gamma"),
        "SV": Spec(_triple, "a list of three numbers [g0, g1, g2]", required=True),
        "SL": Spec(_triple, "a list of three numbers [g0, g1, g2]", required=True),
    },
    "substrate": {
        "thickness": Spec(_thickness, '"inf" or a positive layer thickness in m', default="inf"),
    },
    "velocity": {
        "units": Spec(_choice("v*", "m/s"), '"v*" or "m/s"', default="v*"),
        "values": Spec(_bounded_list(_nonempty_number_list, MAX_SPEEDS),
                       f"a non-empty list of at most {MAX_SPEEDS} numbers"),
        "range": _RANGE,
        "profiles": Spec(_bounded_list(_number_list, MAX_PROFILES),
                         f"a list of at most {MAX_PROFILES} numbers (speeds whose profiles are stored)", default=[]),
        "lines": Spec(_choice("both", "front"), '"both" (the drop\'s two lines) or "front" (the front line alone: '
                      "advancing at v > 0, receding at v < 0)", default="both"),
    },
    "solver": {
        "method": Spec(_choice("linear", "nonlinear"), '"linear" or "nonlinear"', default="linear"),
        "fft": Spec(_choice("pyfftw", "numpy"), '"pyfftw" or "numpy" (FFT backend of the nonlinear solver)',
                    default="pyfftw"),
        "rtol": Spec(_rtol, "a number in [1e-14, 0.1) (relative tolerance)", default=1e-10),
        "tolerance": Spec(_tolerance, "a number in [1e-8, 1] (relative error allowed on delta_theta and theta_s "
                          "by the nonlinear solver; an estimate below 1e-7 rad meets any tolerance)", default=1e-2),
        "chain": Spec(_int_at_least(1),
                      "an integer >= 1 (moving speeds per continuation chain of the nonlinear solver, on average)",
                      default=4),
        "discretisation": Spec(_choice("auto", "graded", "periodic"),
                               '"auto", "graded" or "periodic" (the nonlinear solver\'s discretisation)', default="auto"),
    },
    "linear": {
        "theta_eq": Spec(_theta, "a number in (0, 180) (static liquid angle, degrees)"),
        "upsilon": Spec(_positive, "a positive number (solid tension, surface units)"),
    },
    "output": {
        "profile_window": Spec(_window, '"auto" or a positive half-width in units of gamma/G', default="auto"),
        "profile_points": Spec(_int_at_least(8, MAX_PROFILE_POINTS), f"an integer from 8 to {MAX_PROFILE_POINTS}",
                               default=400),
        "passive_strain": Spec(_boolean, "true or false (solve the passive strain of constant tensions on the graded "
                               "mesh, for eps(x) and its share of delta_theta_p)", default=True),
    },
}

# keys that replace each other when one is given (by --set, a [[scene]] table or a sweep axis)
_ALTERNATIVES = {"velocity.values": "velocity.range", "velocity.range": "velocity.values"}


# ---------------------------------------------------------------------------
# the resolved scene
# ---------------------------------------------------------------------------

GRADED_N_MAX = 0.97     # up to this n on a half-space with constant tensions: above 0.95 an enriched first panel
                        # (GradedMesh.enriched); at 0.99 it cannot reach deep enough
GRADED_N_PLAIN = 0.95   # up to this n elsewhere (layers, Shuttleworth lines): their polynomial first panel ends at
                        # 10^(-8/(1-n)) gamma/G, which needs ~7 GiB at n = 0.97


def table_on_layer(gel) -> bool:
    """Whether the graded mesh takes the tabulated gel on a layer: its low-frequency law's exponent b in
    (0, 1), the range of the layer kernels F_b it is built of (nonlinear/graded/table_layer.py)."""
    return 0.0 < gel.n_low < 1.0


def graded_n_limit(half_space: bool, shuttleworth: bool) -> float:
    """The largest n the graded mesh takes: GRADED_N_MAX where its first panel carries the tip's cusp (a
    half-space with constant tensions), GRADED_N_PLAIN elsewhere."""
    return GRADED_N_MAX if half_space and not shuttleworth else GRADED_N_PLAIN


@dataclass(frozen=True)
class Scene:
    """One resolved parameter set; SI values and the natural-unit quantities the solvers use."""

    name: str
    gamma: float                 # liquid–vapour tension, N/m
    G: float                     # static shear modulus, Pa
    tau: float                   # rheological time, s
    n: float                     # rheological exponent
    sv: SurfaceEnergy            # solid–vapour energy, units of γ
    sl: SurfaceEnergy            # solid–liquid energy, units of γ
    thickness: float             # layer thickness, m (inf: half-space)
    velocities: np.ndarray       # v / v*
    profile_velocities: np.ndarray  # v / v*
    method: str = "linear"
    rtol: float = 1e-10
    theta_eq: float = math.nan   # static liquid angle of the linear theory, rad
    upsilon: float = math.nan    # solid tension of the linear theory, units of γ
    profile_window: float | None = None  # half-width, units of γ/G (None: automatic)
    profile_points: int = 400
    passive_strain: bool = True  # constant tensions on the graded mesh: their passive strain, ε(x) and its share of Δθ_P
    #                              (a dense solve a level, line and speed: about twice a constant-tension sweep's time)
    description: str = ""
    source: str = ""             # the scene file's path
    settings: dict = field(default_factory=dict, compare=False)  # the merged table, as given
    fft: str = "pyfftw"          # FFT backend of the nonlinear solver
    chain: int = 4               # moving speeds per continuation chain, on average (the nonlinear solver's unit of
    #                              work; on the graded mesh a chain of front-line solves, twice as long: sweep.LINE_CHAIN)
    tolerance: float = 1e-2      # relative error the nonlinear solver must reach on Δθ and θ_S
    discretisation: str = "auto"  # the nonlinear solver's: "graded", "periodic", or chosen by the scene
    lines: tuple[str, ...] = LINES  # the lines solved and written: both, or ("front",), the front line alone
    gel: Any = None              # rheology.TabulatedGel from rheology.table (G, tau, n are then its own); None: power law
    warnings: tuple[str, ...] = field(default=(), compare=False)  # implausible values, one line each (not errors)

    @property
    def v_star(self) -> float:
        """Characteristic speed v* = γ/(G τ), m/s."""
        return self.gamma / (self.G * self.tau)

    @property
    def ell(self) -> float:
        """Elastocapillary length γ/G, m."""
        return self.gamma / self.G

    @property
    def thickness_hat(self) -> float:
        """Layer thickness in units of γ/G (inf on a half-space)."""
        return self.thickness / self.ell

    @property
    def upsilon_sv0(self) -> float:
        """Zero-strain solid–vapour surface stress Υ_SV(0), units of γ."""
        return float(self.sv.stress(0.0))

    @property
    def upsilon_sl0(self) -> float:
        """Zero-strain solid–liquid surface stress Υ_SL(0), units of γ."""
        return float(self.sl.stress(0.0))

    @property
    def young_angle(self) -> float | None:
        """Young's angle from the zero-strain energies (None: no partial wetting)."""
        return young_angle(self.sv, self.sl)

    @property
    def velocity_units(self) -> str:
        """The units the scene file gives its speeds in ("v*" or "m/s"): the terminal shows them so."""
        return (self.settings.get("velocity") or {}).get("units", "v*")

    def speed_text(self, v: float) -> str:
        """A speed (in v*) as a person reads it: in the scene's units, with v/v* beside m/s."""
        if self.velocity_units == "m/s":
            return f"{v * self.v_star:.4g} m/s ({v:.4g} v*)"
        return f"{v:.4g} v*"

    @property
    def nonlinear_discretisation(self) -> str:
        """The nonlinear solver's discretisation: as set, or with "auto" the graded real-space mesh where
        it applies (:attr:`graded_mesh_applies`), which resolves the tip at every slope (checked against
        the linear theory, the periodic path and brute force, docs/accuracy.md); the periodic FFT grid
        otherwise (n → 1, tabulated gels with a Shuttleworth effect) and, for now, on layers with a
        Shuttleworth effect, where the graded mesh agrees with it but costs more on thin layers (its
        strain line's layer kernels, assembled per solver: docs/method.md, "A Shuttleworth effect on
        layers"). The periodic grid does not resolve the strain at the tip, nor, at 1e3 v*, its own error
        (docs/method.md, "Choice")."""
        if self.discretisation != "auto":
            return self.discretisation
        strained_layer = math.isfinite(self.thickness) and self.has_shuttleworth
        return "graded" if self.graded_mesh_applies and not strained_layer else "periodic"

    @property
    def graded_mesh_applies(self) -> bool:
        """Whether the graded mesh can solve the scene: the power-law gel on a half-space, or on a layer
        (its kernels: nonlinear/graded/layer.py; a Shuttleworth effect on one surface only on a half-space
        alone, decision 19), a tabulated gel with constant tensions (its kernel: nonlinear/graded/table.py;
        on a layer table_layer.py, whose low-frequency exponent must lie in (0, 1)), with n up to
        :func:`graded_n_limit`."""
        half_space = math.isinf(self.thickness)
        if self.gel is not None and (self.has_shuttleworth or not (half_space or table_on_layer(self.gel))):
            return False
        return self.n <= graded_n_limit(half_space, self.has_shuttleworth) and (half_space or not self.one_sided)

    @property
    def neumann_closes(self) -> bool:
        """Whether Υ_SV(0), Υ_SL(0) and γ close a Neumann triangle."""
        return neumann_triangle_closes(self.upsilon_sv0, self.upsilon_sl0, 1.0)

    @property
    def has_shuttleworth(self) -> bool:
        """Whether either solid surface stress depends on strain."""
        return self.sv.has_shuttleworth or self.sl.has_shuttleworth

    @property
    def one_sided(self) -> bool:
        """Whether exactly one solid surface stress depends on strain (docs/model.md, decision 19)."""
        return self.sv.has_shuttleworth != self.sl.has_shuttleworth

    def fingerprint(self) -> str:
        """SHA-256 of every resolved parameter that can change a result (not the file's path or the
        description): two scenes with the same fingerprint give the same numbers."""
        skip = {"source", "settings", "description", "warnings"} | ({"lines"} if self.lines == LINES else set())
        data = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}   # (both lines: as before the key)

        def plain(x):
            if isinstance(x, np.ndarray):
                return [float(v) for v in x]
            if is_dataclass(x):
                return {f.name: plain(getattr(x, f.name)) for f in fields(x)}
            return x

        text = json.dumps({k: plain(v) for k, v in data.items()}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def si_attributes(self) -> dict[str, Any]:
        """Every resolved parameter, in SI, with a units entry beside each."""
        g = self.gamma
        attrs: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "method": self.method,
            "rtol": self.rtol,
            "gamma": g, "gamma_units": "N/m",
            "G": self.G, "G_units": "Pa",
            "tau": self.tau, "tau_units": "s",
            "n": self.n, "n_units": "1",
            "gamma_SV": np.array([self.sv.g0, self.sv.g1, self.sv.g2]) * g, "gamma_SV_units": "N/m",
            "gamma_SL": np.array([self.sl.g0, self.sl.g1, self.sl.g2]) * g, "gamma_SL_units": "N/m",
            "thickness": self.thickness, "thickness_units": "m",
            "v_star": self.v_star, "v_star_units": "m/s",
            "ell": self.ell, "ell_units": "m",
            "upsilon_SV0": self.upsilon_sv0 * g, "upsilon_SV0_units": "N/m",
            "upsilon_SL0": self.upsilon_sl0 * g, "upsilon_SL0_units": "N/m",
            "neumann_triangle_closes": int(self.neumann_closes),
        }
        attrs["rheology"] = "power-law" if self.gel is None else "table"
        if self.gel is not None:   # the data, and what they became: n is the top decade's exponent
            attrs.update({
                "rheology_table": self.gel.source, "rheology_description": self.gel.describe(),
                "rheology_table_omega": self.gel.omega, "rheology_table_omega_units": "rad/s",
                "rheology_table_G1": self.gel.g1, "rheology_table_G1_units": "Pa",
                "rheology_table_G2": self.gel.g2, "rheology_table_G2_units": "Pa",
                "n_low": self.gel.n_low, "n_low_units": "1",
            })
        if self.method == "nonlinear":
            attrs["discretisation"] = self.nonlinear_discretisation
        if self.lines != LINES:   # (written only where a scene sets it: run files of both lines as before)
            attrs["lines"] = ",".join(self.lines)
        if self.method == "linear":
            attrs.update({
                "theta_eq": self.theta_eq, "theta_eq_units": "rad",
                "upsilon": self.upsilon * g, "upsilon_units": "N/m",
            })
        return attrs


# ---------------------------------------------------------------------------
# plausibility: values accepted, but orders of magnitude from any liquid or gel (a unit slip)
# ---------------------------------------------------------------------------

# quantity -> (low, high, SI units, what the range is); a value outside [low, high] is warned about
PLAUSIBLE = {
    "gamma": (1e-3, 1.0, "N/m", "the liquid-vapour tension of liquids (about 0.01 to 0.5 N/m; water: 0.072 N/m)"),
    "G": (1.0, 1e9, "Pa", "the shear modulus of gels and soft solids (about 1 Pa to 1 GPa)"),
    "tau": (1e-9, 1e6, "s", "the rheological time of gels (about 1e-9 to 1e6 s)"),
    "thickness": (1e-9, 0.1, "m", "gel layers (nanometres to some centimetres)"),
    "upsilon": (1e-3, 0.5, "N/m", "the surface stress of gels (about 0.001 to 0.5 N/m)"),
}
SMALL_IN_GAMMA = 0.2   # surface coefficients all below this many gamma (units not given): they look like N/m


def implausible(quantity: str, value: float) -> str | None:
    """Why an SI value of ``quantity`` (a PLAUSIBLE key) is far from any liquid or gel, or None: the
    value, the range warned outside, what real values are, and the likely slip of units."""
    low, high, units, span = PLAUSIBLE[quantity]
    if low <= value <= high:
        return None
    hint = ""
    if quantity == "gamma" and low <= value * 1e-3 <= high:
        hint = f"; is it in mN/m? {value:g} mN/m = {value * 1e-3:g} N/m"
    elif quantity == "thickness" and low <= value * 1e-3 <= high:
        hint = f"; is it in mm? {value:g} mm = {value * 1e-3:g} m"
    elif quantity == "G" and value < low <= value * 1e3 <= high:
        hint = f"; is it in kPa? {value:g} kPa = {value * 1e3:g} Pa"
    return f"{value:g} {units} is outside {low:g} to {high:g} {units}, far from {span}{hint}"


def _plausibility(t: dict, merged: dict, where: str, gamma: float, rheo: dict, gel) -> list[str]:
    """Warnings, one line each, for values accepted but orders of magnitude from any liquid or gel."""
    out = []

    def check(key, quantity, value):
        why = implausible(quantity, value)
        if why:
            out.append(f"{where}: {key} = {why}")

    check("liquid.gamma", "gamma", gamma)
    if gel is None:
        check("rheology.G", "G", rheo["G"])
        check("rheology.tau", "tau", rheo["tau"])
    else:
        check("rheology.table (its G)", "G", rheo["G"])
        check("rheology.table (its tau)", "tau", rheo["tau"])
    if math.isfinite(t["substrate"]["thickness"]):
        check("substrate.thickness", "thickness", t["substrate"]["thickness"])
    surf = t["surface"]
    given = "units" in (merged.get("surface") or {})
    coeffs = [*surf["SV"], *surf["SL"]]
    if not given and max(surf["SV"][0], surf["SL"][0]) > 0.0 and max(abs(c) for c in coeffs) < SMALL_IN_GAMMA:
        sv, sl = (", ".join(f"{c:g}" for c in surf[k]) for k in ("SV", "SL"))
        out.append(f"{where}: surface.units: not given, so surface.SV = [{sv}] and surface.SL = [{sl}] are read as "
                   f"multiples of gamma ({surf['SV'][0]:g} gamma = {surf['SV'][0] * gamma:.3g} N/m), far below any "
                   f"solid's (of order gamma); they look like N/m: set surface.units = \"N/m\"")
    return out


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------

def _fail(where: str, key: str, problem: str) -> SceneError:
    return SceneError(f"{where}: {key}: {problem}")


def _suggest(key: str, options) -> str:
    if not options:
        return "unknown key: its parent is a value, not a table"
    close = difflib.get_close_matches(key, list(options), n=1, cutoff=0.6)
    allowed = ", ".join(sorted(options))
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return f"unknown key{hint}; allowed: {allowed}"


def _spec_at(path: str):
    """The Spec (or sub-table) for a dotted key path, or raise KeyError with the failing part."""
    node: Any = SCHEMA
    parts = path.split(".")
    for i, part in enumerate(parts):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(".".join(parts[: i + 1]), node if isinstance(node, dict) else {})
        node = node[part]
    return node


def _validate(table: dict, schema: dict, where: str, prefix: str = "") -> dict:
    """Check types and ranges of a merged table; return the cleaned values (defaults filled)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if key not in schema:
            options = [*schema, "scene", "sweep"] if not prefix else list(schema)
            raise _fail(where, path, _suggest(key, options))
        spec = schema[key]
        if isinstance(spec, dict):
            if not isinstance(value, dict):
                raise _fail(where, path, f"must be a table with keys {', '.join(sorted(spec))}")
            out[key] = _validate(value, spec, where, path + ".")
        else:
            try:
                out[key] = spec.check(value)
            except (ValueError, TypeError):
                raise _fail(where, path, f"{_show(value)} is not allowed; allowed: {spec.allowed}") from None
    for key, spec in schema.items():
        if key in out:
            continue
        if isinstance(spec, dict):
            out[key] = None if spec is _RANGE else _validate({}, spec, where, f"{prefix}{key}.")
        elif spec.required:
            raise _fail(where, f"{prefix}{key}", f"missing; required: {spec.allowed}")
        else:
            out[key] = spec.check(spec.default) if spec.default is not None else None
    return out


def _show(value) -> str:
    text = repr(value) if not isinstance(value, str) else f'"{value}"'
    return text if len(text) <= 60 else text[:57] + "..."


def _merge(base: dict, over: dict, prefix: str = "") -> dict:
    """Deep merge; a key of ``over`` that has an alternative (values/range) replaces the inherited other."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value, f"{prefix}{key}.")
        else:
            out[key] = copy.deepcopy(value)
            other = _ALTERNATIVES.get(prefix + key)
            if other and other.rsplit(".", 1)[1] not in over:
                out.pop(other.rsplit(".", 1)[1], None)
    return out


def _set_path(table: dict, path: str, value, where: str) -> None:
    parts = path.split(".")
    node = table
    for i, part in enumerate(parts[:-1]):
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise _fail(where, ".".join(parts[: i + 1]), f"must be a table to set {path}")
    node[parts[-1]] = value
    other = _ALTERNATIVES.get(path)
    if other:  # giving one replaces the other
        node.pop(other.rsplit(".", 1)[1], None)


def parse_override(text: str, where: str = "--set") -> tuple[str, Any]:
    """Parse one ``key.path=value`` override; the value is TOML (bare words are strings)."""
    if "=" not in text:
        raise SceneError(f"{where}: '{text}': expected key.path=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        node = _spec_at(key)
    except KeyError as exc:
        bad, options = exc.args
        raise _fail(where, bad, _suggest(bad.split(".")[-1], options)) from None
    if isinstance(node, dict) and key != "velocity.range":
        raise _fail(where, key, f"is a table; set one of its keys: {', '.join(sorted(node))}")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def _velocities(vel: dict, where: str) -> np.ndarray:
    has_values = vel.get("values") is not None
    has_range = vel.get("range") is not None
    if has_values == has_range:
        raise _fail(where, "velocity", "give exactly one of velocity.values or velocity.range")
    if has_values:
        return np.asarray(vel["values"], dtype=float)
    r = vel["range"]
    lo, hi, num = r["min"], r["max"], r["num"]
    if r["spacing"] == "log":
        if lo == 0.0 or hi == 0.0 or (lo > 0) != (hi > 0):
            raise _fail(where, "velocity.range", "log spacing needs min and max non-zero and of one sign")
        sign = 1.0 if lo > 0 else -1.0
        return sign * np.logspace(math.log10(abs(lo)), math.log10(abs(hi)), num)
    return np.linspace(lo, hi, num)


def _resolve(merged: dict, where: str, source: str) -> Scene:
    t = _validate(merged, SCHEMA, where)
    gamma = t["liquid"]["gamma"]
    rheo, gel = _rheology(t["rheology"], where, source)
    surf = t["surface"]
    scale = 1.0 / gamma if surf["units"] == "N/m" else 1.0
    sv = SurfaceEnergy(*(c * scale for c in surf["SV"]))
    sl = SurfaceEnergy(*(c * scale for c in surf["SL"]))
    method = t["solver"]["method"]
    if method == "nonlinear":
        for key, surface in (("surface.SV", sv), ("surface.SL", sl)):
            found = surface.instability(0.0)   # the far field is flat and unstrained
            if found is not None and found[0] == "stress":
                raise _fail(where, key, f"the zero-strain surface stress g0 + g1 = {float(surface.stress(0.0)):.4g} "
                            "gamma is not positive: the flat surface has no tension to balance the line and "
                            "wrinkles under compression; the nonlinear solver has no solution; allowed: g0 + g1 > 0")
            if found is not None:
                raise _fail(where, key, "the surface stress falls with stretching (dUpsilon/deps = 2 g1 + g2 = "
                            f"{float(surface.stress_derivative(0.0)):.4g} gamma at zero strain): the flat surface "
                            "wrinkles, and the nonlinear solver has no solution; allowed: 2 g1 + g2 > 0")
    limit = graded_n_limit(math.isinf(t["substrate"]["thickness"]), sv.has_shuttleworth or sl.has_shuttleworth)
    if t["solver"]["discretisation"] == "graded" and rheo["n"] > limit:
        why = ("above it the tip's structure lies deeper than 1e-280 gamma/G" if limit == GRADED_N_MAX else
               "on a layer or with a Shuttleworth effect its first panel ends at 10^(-8/(1-n)) gamma/G")
        raise _fail(where, "solver.discretisation", f'"graded" needs n <= {limit} here ({why}; n = {rheo["n"]:g}); '
                    'allowed: "auto" or "periodic"')
    if t["solver"]["discretisation"] == "graded" and gel is not None and (sv.has_shuttleworth or sl.has_shuttleworth):
        raise _fail(where, "solver.discretisation", '"graded" takes rheology.table with constant tensions only '
                    "(the table's kernel is built for the normal balance alone); this scene has strain-dependent "
                    'tensions; allowed: "auto" or "periodic"')
    if (t["solver"]["discretisation"] == "graded" and gel is not None and math.isfinite(t["substrate"]["thickness"])
            and not table_on_layer(gel)):
        raise _fail(where, "solver.discretisation", '"graded" takes rheology.table on a layer where its lowest decade '
                    f"of G'' grows as omega^b with 0 < b < 1 (here b = {gel.n_low:.3g}); allowed: \"auto\" or \"periodic\"")
    if method == "nonlinear" and math.isfinite(t["substrate"]["thickness"]):
        if t["solver"]["discretisation"] == "graded" and sv.has_shuttleworth != sl.has_shuttleworth:
            raise _fail(where, "solver.discretisation", '"graded" solves a Shuttleworth effect on one surface only '
                        "on a half-space (docs/model.md, decision 19); this scene has a finite substrate.thickness; "
                        'allowed: "auto" (which refuses it with the reason) or a half-space')
        from .nonlinear.isolated import thinnest_layer

        h_hat = t["substrate"]["thickness"] * rheo["G"] / gamma
        upsilon_max = max(float(sv.stress(0.0)), float(sl.stress(0.0)))
        h_min = thinnest_layer(upsilon_max)
        if h_hat < h_min:
            raise _fail(where, "substrate.thickness", f"{t['substrate']['thickness']:g} m = {h_hat:.3g} gamma/G is "
                        f"thinner than the nonlinear solver resolves at Upsilon = {upsilon_max:.4g} gamma; allowed: "
                        f"at least {h_min:.3g} gamma/G = {h_min * gamma / rheo['G']:.3g} m (8 grid points a "
                        "thickness within 2^17 points)")
    v_star = gamma / (rheo["G"] * rheo["tau"])
    vel = t["velocity"]
    vunit = 1.0 / v_star if vel["units"] == "m/s" else 1.0
    velocities = _velocities(vel, where) * vunit
    profiles = np.asarray(vel["profiles"], dtype=float) * vunit
    lin = t["linear"]
    upsilon = lin["upsilon"]
    upsilon = 0.5 * (float(sv.stress(0.0)) + float(sl.stress(0.0))) if upsilon is None else upsilon * scale
    if not upsilon > 0.0:
        raise _fail(where, "linear.upsilon", "the mean zero-strain stress is not positive; set a positive value")
    theta_eq = lin["theta_eq"]
    if theta_eq is None and method == "nonlinear":
        theta_eq = young_angle(sv, sl) if young_angle(sv, sl) is not None else math.nan  # solved for, not used
    elif theta_eq is None:
        young = young_angle(sv, sl)
        if young is None:
            raise _fail(
                where, "linear.theta_eq",
                f"missing, and there is no Young angle (|gamma_SV0 - gamma_SL0| = {abs(sv.g0 - sl.g0):.4g} gamma > gamma); "
                "allowed: a number in (0, 180)",
            )
        theta_eq = young
    else:
        theta_eq = math.radians(theta_eq)
    scene = Scene(
        name=t["name"], gamma=gamma, G=rheo["G"], tau=rheo["tau"], n=rheo["n"], sv=sv, sl=sl,
        thickness=t["substrate"]["thickness"], velocities=velocities, profile_velocities=profiles,
        method=method, rtol=t["solver"]["rtol"], theta_eq=theta_eq, upsilon=upsilon,
        profile_window=t["output"]["profile_window"], profile_points=t["output"]["profile_points"],
        passive_strain=t["output"]["passive_strain"],
        description=t["description"] or "", source=source, settings=merged, fft=t["solver"]["fft"],
        chain=t["solver"]["chain"], tolerance=t["solver"]["tolerance"],
        discretisation=t["solver"]["discretisation"], gel=gel,
        lines=LINES if vel["lines"] == "both" else ("front",),
        warnings=tuple(_plausibility(t, merged, where, gamma, rheo, gel)),
    )
    if scene.lines != LINES:
        if method != "nonlinear" or scene.nonlinear_discretisation != "graded":
            raise _fail(where, "velocity.lines", '"front" needs the graded mesh, which solves each line apart '
                        f"(this scene is solved by the {'linear theory' if method != 'nonlinear' else 'periodic grid'}, "
                        'which gives both lines); allowed: "both", or "front" with solver.method = "nonlinear" on '
                        "the graded mesh")
        if profiles.size:
            raise _fail(where, "velocity.profiles", 'a scene of the front line alone (velocity.lines = "front") '
                        "stores no profiles (a profile is the drop's, both lines); allowed: []")
    return scene


def _rheology(rheo: dict, where: str, source: str) -> tuple[dict, Any]:
    """(G, tau, n) and the tabulated gel (None for the power-law gel): exactly one of rheology.table or
    all of G, tau, n; a table's path is relative to the scene file's folder."""
    given = [k for k in ("G", "tau", "n") if rheo.get(k) is not None]
    table = rheo.get("table")
    if table is None:
        missing = [k for k in ("G", "tau", "n") if k not in given]
        if missing:
            raise _fail(where, f"rheology.{missing[0]}", "missing; required: G (Pa), tau (s) and n, or "
                        "rheology.table (rheometer data)")
        return rheo, None
    if given:
        raise _fail(where, f"rheology.{given[0]}", "given with rheology.table, which sets G, tau and n itself; "
                    "allowed: either table or G, tau, n")
    from .measurements import DataError, read_rheometry
    from .rheology import TableError, TabulatedGel

    path = Path(table)
    if not path.is_absolute() and source and not source.startswith("<"):
        path = Path(source).parent / path
    try:
        omega, g1, g2 = read_rheometry(path)
        gel = TabulatedGel(omega, g1, g2, source=str(path))
    except (DataError, TableError) as exc:
        raise _fail(where, "rheology.table", str(exc)) from None
    return {"G": gel.G, "tau": gel.tau, "n": gel.n}, gel


def _label(value) -> str:
    """A short, unique, path-safe label of a swept value."""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return "_".join(_label(v) for v in value)
    if isinstance(value, dict):
        return "_".join(f"{k}{_label(v)}" for k, v in value.items())
    return str(value).replace("/", "_")


def load_scenes(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> list[Scene]:
    """Read, expand and validate every scene of a file; raise SceneError on the first problem."""
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{where}: no such file") from None
    except UnicodeDecodeError as exc:
        head = path.read_bytes()[:8]
        what = ("an HDF5 file (a run file: softridge plot reads it)" if head.startswith(b"\x89HDF")
                else f"not UTF-8 text ({exc.reason} at byte {exc.start})")
        raise SceneError(f"{where}: is {what}, not a scene file; allowed: a TOML scene file") from None
    except OSError as exc:
        raise SceneError(f"{where}: cannot read: {exc}") from None
    return scenes_from_text(text, where, overrides)


def scenes_from_text(text: str, where: str = "<scene>", overrides=()) -> list[Scene]:
    """Like :func:`load_scenes`, from the text of a scene file."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{where}: malformed TOML: {exc}") from None
    sets = [parse_override(o, f"{where}: --set") for o in overrides]
    entries = raw.pop("scene", None)
    if entries is None:
        entries = [{}]
    elif not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries) or not entries:
        raise _fail(where, "scene", "must be an array of tables ([[scene]])")
    base_sweep = raw.pop("sweep", {})
    if not isinstance(base_sweep, dict):
        raise _fail(where, "sweep", "must be a table of key paths to lists")
    scenes: list[Scene] = []
    for i, entry in enumerate(entries):
        entry = dict(entry)
        if "scene" in entry:
            raise _fail(where, f"scene[{i}].scene", "[[scene]] tables cannot nest")
        own_sweep = entry.pop("sweep", {})
        if not isinstance(own_sweep, dict):
            raise _fail(where, f"scene[{i}].sweep", "must be a table of key paths to lists")
        sweep = dict(_flatten(base_sweep)) | dict(_flatten(own_sweep))
        merged = _merge(raw, entry)   # a [[scene]]'s values/range replaces the inherited other
        loc = where if len(entries) == 1 else f"{where}: scene[{i}]"
        for key, value in sets:
            _set_path(merged, key, value, loc)
            sweep.pop(key, None)
            sweep.pop(_ALTERNATIVES.get(key), None)
        axes = _sweep_axes(sweep, loc)
        count = math.prod(len(values) for _, values in axes) * len(entries)
        if count > MAX_SCENES:
            raise _fail(loc, "sweep", f"{count} scenes ({' x '.join(str(len(v)) for _, v in axes)} sweep values"
                        f"{f' x {len(entries)} [[scene]] tables' if len(entries) > 1 else ''}); allowed: at most "
                        f"{MAX_SCENES}")
        combos = list(itertools.product(*(values for _, values in axes))) if axes else [()]
        for combo in combos:
            scene_table = copy.deepcopy(merged)
            suffix = []
            for (key, _), value in zip(axes, combo):
                _set_path(scene_table, key, value, loc)
                suffix.append(f"{key.split('.')[-1]}{_label(value)}")
            if suffix and isinstance(scene_table.get("name"), str):
                scene_table["name"] = "-".join([scene_table["name"], *suffix])
            try:
                scenes.append(_resolve(scene_table, loc, where))
            except SceneError as exc:
                text = str(exc)
                for key, _ in sets:
                    marker = f": {key}: "
                    if marker in text:
                        text = text.replace(marker, f": {key} (from --set): ", 1)
                raise SceneError(text) from None
    names = [s.name for s in scenes]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise _fail(where, "name", f"scene names must be unique; repeated: {', '.join(dupes)}")
    return scenes


def _sweep_axes(sweep: dict, where: str) -> list[tuple[str, list]]:
    axes = []
    for key, values in sweep.items():
        try:
            node = _spec_at(key)
        except KeyError as exc:
            bad, options = exc.args
            raise _fail(where, f"sweep.{bad}", _suggest(bad.split(".")[-1], options)) from None
        if key == "name" or (isinstance(node, dict) and key != "velocity.range"):
            raise _fail(where, f"sweep.{key}", "cannot be swept; allowed: a key path such as rheology.n")
        if not isinstance(values, list) or not values:
            raise _fail(where, f"sweep.{key}", "must be a non-empty list of values")
        axes.append((key, values))
    return axes


def _flatten(table: dict, prefix: str = ""):
    """Key paths of a sweep table: quoted dotted keys and nested tables both work."""
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict) and path != "velocity.range":
            yield from _flatten(value, path + ".")
        else:
            yield path, value
