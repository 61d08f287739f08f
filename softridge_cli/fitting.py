"""Least-squares fits of a scene's parameters to what a ridge experiment measures, θ(v), θ_S(v)
and the ridge rotation, one joint χ² over all of them: the reverse of a sweep. The model curve is the scene's own solver (the linear theory, or the nonlinear solver); the
free parameters are scene keys, in the scene file's units; the result carries standard errors and
correlations from the Jacobian (scaled by the residual variance when the data have no errors), χ²,
and warnings where the data cannot tell a parameter or a bound holds it. Knows nothing of files or
the terminal: the scene text and the measurements come in, a :class:`FitResult` goes out."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from .linear import LinearTheory
from .measurements import Measurements
from .scene import Scene, SceneError, implausible, scenes_from_text
from .warmspeeds import NoResult, WarmSpeeds

SCALAR_KEYS = ("linear.upsilon", "linear.theta_eq", "rheology.n", "rheology.tau", "rheology.G")
SURFACE_KEY = re.compile(r"^surface\.(SV|SL)\[([012])\]$")
ALLOWED = "linear.upsilon, linear.theta_eq, rheology.n, rheology.tau, rheology.G, surface.SV[0..2], surface.SL[0..2]"
CORRELATED = 0.99        # |correlation| above this: the data hardly tell the two apart
UNIDENTIFIABLE = 1e-10   # smallest/largest singular value of the weighted Jacobian below this: not identifiable


class FitError(ValueError):
    """A fit that cannot be set up: a free key the model has not, or data that cannot constrain it."""


@dataclass(frozen=True)
class FreeParameter:
    """A scene key the fit varies, with its units and the interval the scene allows."""

    key: str
    units: str
    lower: float
    upper: float


@dataclass
class FitResult:
    """The outcome of a fit, in the spirit of scipy's OptimizeResult."""

    success: bool
    status: int
    message: str
    parameters: list[FreeParameter]
    value: np.ndarray
    error: np.ndarray
    correlation: np.ndarray
    chi2: float
    dof: int
    n_points: int                       # measured values (rows times the observables each measures)
    weighted: bool                      # True: χ² from the data's errors; False: errors scaled by χ²/dof
    nfev: int
    scene: Scene | None = None          # the scene at the fitted values
    residuals: np.ndarray | None = None  # θ_model − θ_data at the data points, rad (NaN where θ is not measured)
    warnings: list[str] = field(default_factory=list)
    observables: tuple[str, ...] = ("theta",)   # the observables fitted (measurements.OBSERVABLES)
    residual_parts: dict = field(default_factory=dict)   # observable -> model − data at every row (rad, NaN: not
    #                                                     measured); empty for theta-only data (see residuals)
    chi2_parts: dict = field(default_factory=dict)       # observable -> its share of chi2; empty for theta-only data
    neumann: str | None = None          # a line when the fitted tensions close no Neumann triangle
    curve: dict = field(default_factory=dict)   # the fitted θ(v) and the small-speed law over the data's range
    alerts: list[str] = field(default_factory=list)   # implausible data or fitted values, one line each (the CLI's
    #                                                    stderr warnings; the linear-range one is in warnings too)


def _one_scene(text: str, where: str, overrides) -> Scene:
    scenes = scenes_from_text(text, where, overrides)
    if len(scenes) != 1:
        raise FitError(f"{where}: the file makes {len(scenes)} scenes ([[scene]] or [sweep]); allowed: one scene to fit")
    return scenes[0]


def free_parameters(scene: Scene, keys) -> list[FreeParameter]:
    """The free parameters for ``keys``, checked against what the scene's model depends on."""
    if not keys:
        raise FitError("--free: no parameter given; allowed: one or more of " + ALLOWED)
    surf = "N/m" if scene.settings.get("surface", {}).get("units") == "N/m" else "gamma"
    vunits = scene.settings.get("velocity", {}).get("units", "v*")
    lin = scene.settings.get("linear", {})
    out = []
    for key in keys:
        if key in out:
            raise FitError(f"--free: {key} given twice")
        m = SURFACE_KEY.match(key)
        if key not in SCALAR_KEYS and not m:
            raise FitError(f"--free: {key} is not a fit parameter; allowed: {ALLOWED}")
        ignored = None
        if key.startswith("linear.") and scene.method == "nonlinear":
            ignored = "the nonlinear solver takes its tensions and angle from [surface]"
        elif key.startswith("rheology.") and scene.gel is not None:
            ignored = "rheology.table sets G, tau and n"
        elif key in ("rheology.tau", "rheology.G") and vunits == "v*":
            ignored = 'with velocity.units = "v*" the data speeds are in v* = gamma/(G tau) already'
        elif m and scene.method == "linear":
            index = int(m.group(2))
            if index == 2:
                ignored = "the linear theory uses the zero-strain stress g0 + g1 only"
            elif "upsilon" in lin and (index == 1 or "theta_eq" in lin):
                ignored = "linear.upsilon (and linear.theta_eq) are set, so [surface] does not enter"
        if ignored:
            raise FitError(f"--free: {key}: the model does not depend on it ({ignored}); allowed: a key it uses")
        if key == "linear.upsilon":
            out.append(FreeParameter(key, surf, 0.0, math.inf))
        elif key == "linear.theta_eq":
            out.append(FreeParameter(key, "deg", 0.0, 180.0))
        elif key == "rheology.n":
            out.append(FreeParameter(key, "1", 0.0, 1.0))
        elif key == "rheology.tau":
            out.append(FreeParameter(key, "s", 0.0, math.inf))
        elif key == "rheology.G":
            out.append(FreeParameter(key, "Pa", 0.0, math.inf))
        else:
            out.append(FreeParameter(key, surf, -math.inf, math.inf))
    return out


def current_value(scene: Scene, key: str) -> float:
    """The scene's value of a fit key, in the scene file's units."""
    gamma_units = scene.settings.get("surface", {}).get("units") == "N/m"
    scale = scene.gamma if gamma_units else 1.0
    m = SURFACE_KEY.match(key)
    if m:
        surface = scene.sv if m.group(1) == "SV" else scene.sl
        return (surface.g0, surface.g1, surface.g2)[int(m.group(2))] * scale
    return {"linear.upsilon": scene.upsilon * scale, "linear.theta_eq": math.degrees(scene.theta_eq),
            "rheology.n": scene.n, "rheology.tau": scene.tau, "rheology.G": scene.G}[key]


def overrides_for(scene: Scene, params: list[FreeParameter], x) -> list[str]:
    """``--set`` overrides that put the values x into the scene."""
    out = []
    lists: dict[str, list[float]] = {}
    for p, value in zip(params, x):
        m = SURFACE_KEY.match(p.key)
        if m:
            name = m.group(1)
            if name not in lists:
                lists[name] = [current_value(scene, f"surface.{name}[{i}]") for i in range(3)]
            lists[name][int(m.group(2))] = float(value)
        else:
            out.append(f"{p.key}={float(value)!r}")
    out += [f"surface.{name}=[{', '.join(repr(c) for c in coeffs)}]" for name, coeffs in lists.items()]
    return out


class Model:
    """The front line's θ(v), θ_S(v) and rotation of a scene text at parameter values x: the scene's
    own solver, evaluations cached; the nonlinear solver's speeds on ``workers`` processes (1: this
    one), the same bits whatever their number (:mod:`~softridge_cli.warmspeeds`)."""

    def __init__(self, text: str, where: str, overrides, params: list[FreeParameter], progress=None,
                 workers: int = 1):
        self.text, self.where, self.overrides, self.params = text, where, list(overrides), params
        self.base = _one_scene(text, where, overrides)
        self.progress = progress
        self.workers = workers
        self.nfev = 0
        self._cache: dict = {}
        self._warm: WarmSpeeds | None = None

    def close(self) -> None:
        """Let the nonlinear solver's worker processes exit (if it started any)."""
        if self._warm is not None:
            self._warm.close()

    def scene(self, x) -> Scene:
        """The scene at x; SceneError where x leaves what the scene allows."""
        return _one_scene(self.text, self.where, self.overrides + overrides_for(self.base, self.params, x))

    def speeds(self, scene: Scene, v) -> np.ndarray:
        """The data's speeds in v* (they are in the scene's velocity units)."""
        units = scene.settings.get("velocity", {}).get("units", "v*")
        return np.asarray(v, dtype=float) / (scene.v_star if units == "m/s" else 1.0)

    def theta(self, x, v) -> np.ndarray:
        """θ of the front line at the data speeds v (negative: receding), rad."""
        return self.lines(x, v)["theta"]

    def lines(self, x, v) -> dict[str, np.ndarray]:
        """The front line's θ, θ_S and rotation (rad; keys of measurements.OBSERVABLES) at the data
        speeds v, one solve for all three. At v < 0 the front line recedes: it is the run file's
        rear line at |v|, with the rear line's sign of the rotation (docs/model.md, "Outputs").
        SceneError where x leaves what the scene allows, FitError where the solver has no result."""
        self.evaluate([x], v)
        got = self._cache[self._key(x, v)]
        if isinstance(got, Exception):
            raise got
        return got

    def evaluate(self, xs, v, keep: bool = True) -> None:
        """Solve the model at each parameter vector of ``xs`` not solved yet, together (the nonlinear
        solver's speeds of all of them on the workers at once). ``keep``: the nonlinear solver's next
        evaluation starts from these states (a step of the fit); else from those it had (a
        Jacobian's finite differences: each from the same point, whatever the order)."""
        todo: dict = {}
        for x in xs:
            key = self._key(x, v)
            if key in self._cache or key in todo:
                continue
            try:
                todo[key] = self.scene(x)
            except SceneError as exc:
                self._cache[key] = exc
        if not todo:
            return
        scenes = list(todo.values())
        speeds = [self.speeds(scene, v) for scene in scenes]
        if self.base.method != "nonlinear":
            got = [_linear_lines(scene, vhat) for scene, vhat in zip(scenes, speeds)]
        else:
            if self._warm is None:
                from .executors import ProcessExecutor, SerialExecutor

                self._warm = WarmSpeeds(ProcessExecutor(self.workers) if self.workers > 1 else SerialExecutor())
            got = [FitError(str(r)) if isinstance(r, NoResult) else r
                   for r in self._warm.lines(scenes, speeds, keep)]
        for key, result in zip(todo, got):
            self._cache[key] = result
            if not isinstance(result, Exception):   # (a failure is reported by whoever reads it)
                self.nfev += 1
                if self.progress is not None:
                    self.progress(self.nfev, np.array(key[0]))

    @staticmethod
    def _key(x, v) -> tuple:
        return tuple(float(a) for a in x), tuple(float(a) for a in v)


def _linear_lines(scene: Scene, vhat) -> dict[str, np.ndarray]:
    """θ, θ_S and the rotation of the front line by the linear theory at the speeds vhat (v*)."""
    from .sweep import linear_problem

    theory = LinearTheory(linear_problem(scene))
    rotation = np.array([theory.delta_theta(float(w)).value for w in vhat])
    return {"theta": np.array([scene.theta_eq + d for d in rotation]),
            "theta_s": np.full(rotation.size, theory.theta_s), "rotation": rotation}


def _check_data(model: Model, data: Measurements, params) -> None:
    k = len(params)
    size, weighted = data.n_values, data.weighted
    if size < k or (not weighted and size <= k):
        need = k if weighted else k + 1
        what = "points" if data.theta_only else "measured values"
        raise FitError(f"{data.files[0]}: {size} {what} for {k} free parameters; allowed: at least {need} "
                       f"{what} (one more than the parameters without {'theta_error' if data.theta_only else 'errors'}, "
                       "to estimate the scatter)")
    theta0 = model.theta(np.array([current_value(model.base, p.key) for p in params]), np.zeros(1))[0]
    moving = (data.v != 0.0) & np.isfinite(data.theta)
    if moving.any() and np.all(np.sign(data.theta[moving] - theta0) == -np.sign(data.v[moving])):
        raise FitError(f"{data.files[0]}: every angle lies on the wrong side of the static angle "
                       f"{math.degrees(theta0):.4g} deg for its speed's sign; allowed: v > 0 for advancing lines "
                       "(theta above the static angle), v < 0 for receding ones")


# scipy.optimize.least_squares's status: why a converged fit stopped, in the fit's words
_STOPPED = {1: "converged (the gradient vanishes to gtol)", 2: "converged (chi2 changes by less than ftol)",
            3: "converged (the parameters change by less than xtol)",
            4: "converged (chi2 and the parameters both stopped changing)"}


def _stopped(res) -> str:
    """Why a converged least-squares fit stopped, in words a user reads (not scipy's raw message)."""
    return _STOPPED.get(int(res.status), str(res.message))


def fit(text: str, where: str, overrides, keys, data: Measurements, progress=None,
        max_nfev: int | None = None, curve: bool = True, workers: int = 1) -> FitResult:
    """Fit the free ``keys`` of the scene (its text, ``where`` for messages, ``--set`` overrides) to
    ``data``, from the scene's values; least squares in θ, θ_S and the rotation together, each value
    weighted by its error when the data have errors (one common scatter when they have none), at
    most ``max_nfev`` evaluations of the residual (default 2000, nonlinear solver 200). ``curve``:
    also the fitted θ(v) (and θ_S, rotation where measured) over the data's range, for figures.
    ``workers``: processes the nonlinear solver's speeds run on (the same result whatever their number)."""
    base = _one_scene(text, where, overrides)
    params = free_parameters(base, keys)
    model = Model(text, where, overrides, params, progress, workers)
    try:
        return _fit(model, base, params, data, max_nfev, curve, where)
    finally:
        model.close()


def _fit(model: Model, base: Scene, params: list[FreeParameter], data: Measurements, max_nfev, curve: bool,
         where: str) -> FitResult:
    _check_data(model, data, params)
    x0 = np.array([current_value(base, p.key) for p in params])
    lower = np.array([p.lower for p in params])
    upper = np.array([p.upper for p in params])
    names = data.observables
    picks = [data.measured(name) for name in names]
    measured = [getattr(data, name)[pick] for name, pick in zip(names, picks)]
    weighted = data.weighted
    sigmas = [data.error(name)[pick] if weighted else np.ones(int(pick.sum())) for name, pick in zip(names, picks)]
    size = data.n_values
    failure: list[str] = []

    def residual(x):
        try:
            got = model.lines(x, data.v)
            return np.concatenate([(got[name][pick] - value) / sigma
                                   for name, pick, value, sigma in zip(names, picks, measured, sigmas)])
        except (SceneError, FitError) as exc:   # outside what the scene allows: a wall the search turns at
            failure[:] = [str(exc)]
            return np.full(size, 1e6)

    def differences(fun, xs):   # a Jacobian's finite differences: solved together, each from the same states
        xs = [np.array(x, dtype=float) for x in xs]
        model.evaluate(xs, data.v, keep=False)
        return [fun(x) for x in xs]

    nonlinear = base.method == "nonlinear"
    res = least_squares(residual, x0, bounds=(lower, upper), method="trf", x_scale="jac",
                        jac="2-point" if nonlinear else "3-point", diff_step=1e-5 if nonlinear else 1e-7,
                        xtol=1e-8 if nonlinear else 1e-10, ftol=1e-8 if nonlinear else 1e-12, gtol=1e-10,
                        max_nfev=max_nfev or (200 if nonlinear else 2000), workers=differences)
    r = residual(res.x)
    chi2 = float(r @ r)
    dof = size - len(params)
    ok = bool(res.success) and chi2 < 1e10
    message = _stopped(res) if ok else (f"the fit did not converge: {failure[0] if failure else res.message}")
    jac = _jacobian(residual, differences, res.x, lower, upper, 1e-5 if nonlinear else 1e-6)
    u, s, vt = np.linalg.svd(jac, full_matrices=False)
    warnings = []
    if s.size and s[-1] <= UNIDENTIFIABLE * s[0]:
        weak = [params[i].key for i in np.argsort(-np.abs(vt[-1]))[:2]]
        what = "theta(v)" if names == ("theta",) else ", ".join(f"{name}(v)" for name in names)
        null = vt[-1] / vt[-1][np.argmax(np.abs(vt[-1]))]   # the direction the data do not see, largest step 1
        combination = ", ".join(f"{params[i].key} by {null[i]:+.3g}" for i in np.argsort(-np.abs(null)))
        warnings.append(f"not identifiable from these data: {' and '.join(weak)} change {what} the same way "
                        f"(singular values {s[-1]:.2g} of {s[0]:.2g}"
                        + (f"; moving {combination} (scene units) leaves them unchanged" if not data.theta_only
                           else "")
                        + "); fix one or add speeds" + ("" if data.theta_only else " or observables"))
    with np.errstate(divide="ignore", over="ignore"):   # a singular value of 0: not identifiable, said above
        inv = np.where(s > UNIDENTIFIABLE * s[0], 1.0 / np.maximum(s, 1e-300) ** 2, np.inf) if s.size else s
    cov = (vt.T * inv) @ vt if np.all(np.isfinite(inv)) else np.full((len(params),) * 2, np.nan)
    if not weighted and dof > 0:
        cov = cov * chi2 / dof
    err = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(err, err)
    np.fill_diagonal(corr, 1.0)
    for i in range(len(params)):
        for j in range(i):
            if abs(corr[i, j]) > CORRELATED:
                warnings.append(f"{params[j].key} and {params[i].key} are correlated (rho = {corr[i, j]:.3f}): "
                                "the data hardly tell them apart")
    for p, value, a in zip(params, res.x, res.active_mask):
        if a != 0:
            warnings.append(f"{p.key} = {value:.6g} sits on its bound ({p.lower if a < 0 else p.upper:g}); "
                            "its error is not meaningful")
    out = FitResult(ok, int(res.status), message, params, res.x, err, corr, chi2, dof, size, weighted,
                    model.nfev, warnings=warnings, observables=names)
    if ok:
        out.scene = model.scene(res.x)
        got = model.lines(res.x, data.v)
        out.residuals = got["theta"] - data.theta
        if not data.theta_only:
            for name, pick, sigma in zip(names, picks, sigmas):
                full = np.full(data.size, math.nan)
                full[pick] = got[name][pick] - getattr(data, name)[pick]
                out.residual_parts[name] = full
                wr = full[pick] / sigma
                out.chi2_parts[name] = float(wr @ wr)
        out.neumann = neumann_line(out.scene)
        out.curve = _curve(model, res.x, data) if curve else {}
        linear = _linear_range(model, out.scene, data)
        if linear:
            out.warnings.append(linear)
    out.alerts = _plausibility(model, data, params, res.x if ok else x0, ok, where)
    if ok and out.warnings and out.warnings[-1].startswith(LINEAR_RANGE):
        out.alerts.append(f"{where}: {out.warnings[-1]}")
    return out


LINEAR_RANGE = "at the fitted values the linear theory is outside its range"
SPEED_HIGH, SPEED_LOW = 1e3, 1e-4   # |v|/v* of every moving data point above / below this: a unit slip?
WRONG_SIDE_SHOWN = 5                # points on the wrong side of the static angle named one by one


def _linear_range(model: Model, scene: Scene, data: Measurements) -> str | None:
    """The sweep's test of the linear theory's range (SceneRun.linear_range_issue: tip slopes or tip
    angles above 0.5 rad) at the data's speeds and the fitted values, or None."""
    if scene.method == "nonlinear":
        return None
    from dataclasses import replace

    from .sweep import run_scene

    speeds = np.unique(model.speeds(scene, data.v))
    issue = run_scene(replace(scene, velocities=speeds, profile_velocities=np.zeros(0))).linear_range_issue()
    if not issue:
        return None
    return f"at the fitted values {issue}"


def _plausibility(model: Model, data: Measurements, params, x, ok: bool, where: str) -> list[str]:
    """Warnings for data and fitted values that are accepted but look wrong: data speeds orders of
    magnitude from v* (a unit slip), single points on the wrong side of the static angle for their
    speed's sign, fitted values far from any gel."""
    out = []
    base = model.base
    units = base.velocity_units
    vhat = np.abs(model.speeds(base, data.v))
    moving = vhat[vhat > 0.0]
    files = ", ".join(data.files)
    if moving.size:
        lo, hi = float(moving.min()), float(moving.max())
        span = (f"{lo * base.v_star:.3g} to {hi * base.v_star:.3g} m/s = " if units == "m/s" else "") + \
            f"{lo:.3g} to {hi:.3g} v* (v* = gamma/(G tau) = {base.v_star:.3g} m/s)"
        if lo > SPEED_HIGH:
            out.append(f"{files}: the data speeds are {span}: every one above {SPEED_HIGH:g} v*, far faster than "
                       f"soft contact lines move; are they in velocity.units = \"{units}\"?")
        elif hi < SPEED_LOW:
            out.append(f"{files}: the data speeds are {span}: every one below {SPEED_LOW:g} v*, where the angles "
                       f"hardly move; are they in velocity.units = \"{units}\"?")
    try:
        theta0 = float(model.theta(np.asarray(x, dtype=float), np.zeros(1))[0])
    except (SceneError, FitError):   # no static state there: no side to be on
        theta0 = math.nan
    tol = data.theta_error if data.theta_error is not None else np.zeros(data.size)
    wrong = [i for i in range(data.size)
             if (data.v[i] > 0 and data.theta[i] < theta0 - tol[i]) or (data.v[i] < 0 and data.theta[i] > theta0 + tol[i])]
    static = f"the {'fitted ' if ok else ''}static angle {math.degrees(theta0):.4g} deg"
    for i in wrong[:WRONG_SIDE_SHOWN]:
        adv = data.v[i] > 0
        out.append(f"{data.where(i)}: v = {data.v[i]:g} {units} ({'advancing' if adv else 'receding'}) has theta = "
                   f"{math.degrees(data.theta[i]):.4g} deg, {'below' if adv else 'above'} {static}"
                   f"{' by more than its theta_error' if data.theta_error is not None else ''}: "
                   f"{'an advancing' if adv else 'a receding'} angle lies {'above' if adv else 'below'} it; "
                   "is the sign of v right?")
    if len(wrong) > WRONG_SIDE_SHOWN:
        out.append(f"{files}: {len(wrong) - WRONG_SIDE_SHOWN} more points on the wrong side of {static}")
    if ok:
        for p, value in zip(params, x):
            m = SURFACE_KEY.match(p.key)
            quantity = {"linear.upsilon": "upsilon", "rheology.G": "G", "rheology.tau": "tau"}.get(p.key)
            if m and m.group(2) == "0":
                quantity = "upsilon"
            if quantity is None:
                continue
            si = float(value) * (base.gamma if p.units == "gamma" else 1.0)
            why = implausible(quantity, si)
            if why:
                shown = f"{float(value):.4g} gamma = " if p.units == "gamma" else ""
                out.append(f"{where}: the fitted {p.key} = {shown}{why}")
    return out


def _jacobian(residual, differences, x, lower, upper, rel: float) -> np.ndarray:
    """Central differences of the weighted residual (one-sided at a bound), every point solved
    together by ``differences`` (map-like: the fit's finite differences)."""
    points, steps = [], []
    for i in range(x.size):
        h = rel * max(abs(x[i]), 1e-3)
        up, dn = min(x[i] + h, upper[i]), max(x[i] - h, lower[i])
        a, b = x.copy(), x.copy()
        a[i], b[i] = up, dn
        points += [a, b]
        steps.append(up - dn)
    r = differences(residual, points)
    return np.column_stack([(r[2 * i] - r[2 * i + 1]) / steps[i] for i in range(x.size)])


def neumann_line(scene: Scene) -> str | None:
    """The model paper's observation, where it holds: the fitted solid tensions close no Neumann
    triangle with the liquid's γ (linear theory: one tension Υ on both sides, so 2Υ < γ)."""
    g = scene.gamma
    if scene.method != "nonlinear":
        if 2.0 * scene.upsilon < 1.0:
            return (f"no Neumann triangle closes: 2 Upsilon_s = {2 * scene.upsilon * g * 1e3:.4g} mN/m < gamma = "
                    f"{g * 1e3:.4g} mN/m, so Neumann's law cannot hold at the line with these tensions")
        return None
    if not scene.neumann_closes:
        return (f"no Neumann triangle closes: Upsilon_SV = {scene.upsilon_sv0 * g * 1e3:.4g}, Upsilon_SL = "
                f"{scene.upsilon_sl0 * g * 1e3:.4g} and gamma = {g * 1e3:.4g} mN/m violate the triangle inequality")
    return None


def _curve(model: Model, x, data: Measurements) -> dict:
    """The fitted θ(v) and the linear theory's small-speed law over the data's speeds, for figures;
    θ_S(v) and the rotation too where the data measure them."""
    out = {}
    others = [name for name in data.observables if name != "theta"]
    grids = {}
    for sign, name in ((1.0, "advancing"), (-1.0, "receding")):
        vs = np.abs(data.v[np.sign(data.v) == sign])
        if vs.size:
            grids[name] = sign * np.geomspace(vs.min() / 1.5, vs.max() * 1.5,
                                              9 if model.base.method == "nonlinear" else 60)
    def solved(v):
        try:
            return model.lines(x, v)
        except (SceneError, FitError):
            return None

    # both signs in one evaluation (two groups of speeds, on two workers), each on its own if that fails
    both = solved(np.concatenate(list(grids.values()))) if grids else None
    at = 0
    for name, grid in grids.items():
        got = {k: a[at:at + grid.size] for k, a in both.items()} if both is not None else solved(grid)
        at += grid.size
        if got is None:
            continue
        theta = got["theta"]
        scene = model.scene(x)
        law = np.full(grid.size, np.nan)
        if scene.method != "nonlinear":
            from .sweep import linear_problem

            theory = LinearTheory(linear_problem(scene))
            law = scene.theta_eq + np.array([theory.delta_theta_asymptote(float(w)) for w in model.speeds(scene, grid)])
        out[name] = {"v": grid.tolist(), "theta": theta.tolist(), "law": law.tolist()}
        for other in others:
            out[name][other] = got[other].tolist()
    return out
