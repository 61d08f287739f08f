"""A scene's solver problems: its substrate, its linear-theory problem, the nonlinear solver's
discretisation (:func:`discretisation_of`, the one place where a scene's choice of it is read) and
the thickness its kernel uses."""

from __future__ import annotations

import math

import numpy as np

from ..linear import LinearProblem, LinearTheory
from ..scene import Scene
from ..substrate import HalfSpace, Layer


def substrate_of(scene: Scene) -> HalfSpace | Layer:
    """The substrate model of a scene (natural units)."""
    return HalfSpace() if math.isinf(scene.thickness) else Layer(scene.thickness_hat)


def linear_problem(scene: Scene) -> LinearProblem:
    """The linear-theory specification of a scene."""
    return LinearProblem(
        n=scene.n, upsilon=scene.upsilon, theta_eq=scene.theta_eq,
        substrate=substrate_of(scene), rtol=scene.rtol, gel=scene.gel,
    )


def profile_grid(half_width: float, points: int) -> np.ndarray:
    """Points clustered at the contact line, symmetric, never exactly on it (liquid at x < 0)."""
    m = points + (points % 2)  # an even count keeps x = 0 off the grid
    s = np.linspace(-1.0, 1.0, m)
    beta = 4.0
    return half_width * np.sinh(beta * s) / math.sinh(beta)


def discretisation_of(scene: Scene, kind: str | None = None):
    """The nonlinear discretisation of a scene (:mod:`~softridge_cli.nonlinear.discretisation`): the
    scene's own (``Scene.nonlinear_discretisation``), or ``kind`` ("graded" or "periodic": a
    convergence study's other one). The graded mesh is one per scene, reaching past the largest
    speed's wake, its profiles at the linear theory's window and points; the periodic grid has a
    ladder per speed."""
    from ..nonlinear.discretisation import GradedIsolatedLine, PeriodicLinePairs

    kind = kind or scene.nonlinear_discretisation
    layer = math.isfinite(scene.thickness)
    if kind == "graded":
        width = scene.profile_window or 6.0 * max(0.5 * max(scene.upsilon_sv0, scene.upsilon_sl0), 0.5)
        v = np.abs(scene.velocities)
        return GradedIsolatedLine(scene.n, scene.sv, scene.sl, scene.upsilon_sv0, scene.upsilon_sl0, scene.tolerance,
                                  v_max=float(np.max(v)) if v.size else 0.0, thickness=kernel_thickness(scene),
                                  layer=layer, strained=scene.has_shuttleworth, passive_strain=scene.passive_strain,
                                  profile_x=tuple(profile_grid(width, scene.profile_points)), gel=scene.gel)
    return PeriodicLinePairs(scene.n, scene.sv, scene.sl, scene.upsilon_sv0, scene.upsilon_sl0, scene.tolerance,
                             fft=scene.fft, gel=scene.gel, substrate=kernel_substrate(scene),
                             thickness=kernel_thickness(scene), layer=layer)


def discretisations_of(scene: Scene) -> dict:
    """Every nonlinear discretisation that takes the scene, by name: the periodic grid always, the
    graded mesh where it applies (``Scene.graded_mesh_applies``)."""
    kinds = ("periodic", "graded") if scene.graded_mesh_applies else ("periodic",)
    return {kind: discretisation_of(scene, kind) for kind in kinds}


THICK_LAYER_SHARE = 0.1   # a layer whose effect on the linear Δθ is below this share of the tolerance is a half-space
_KERNEL: dict[str, float] = {}


def kernel_thickness(scene: Scene) -> float:
    """The thickness (γ/G) the nonlinear solver's kernel uses: the scene's layer, or inf where the
    half-space kernel serves, because the linear theory (Υ the mean zero-strain tension, θ Young's
    or θ_eq) puts the layer's effect on Δθ below THICK_LAYER_SHARE × solver.tolerance (relative) at
    every speed of the scene. Thick layers then cost what a half-space costs."""
    h = scene.thickness_hat
    if math.isinf(h) or scene.method != "nonlinear":
        return h
    key = scene.fingerprint()
    if key not in _KERNEL:
        upsilon = 0.5 * (scene.upsilon_sv0 + scene.upsilon_sl0)
        theta = scene.theta_eq if math.isfinite(scene.theta_eq) else 0.5 * math.pi
        layer = LinearTheory(LinearProblem(scene.n, upsilon, theta, substrate_of(scene), rtol=1e-8, gel=scene.gel))
        half = LinearTheory(LinearProblem(scene.n, upsilon, theta, rtol=1e-8, gel=scene.gel))
        speeds = [float(v) for v in np.concatenate([scene.velocities, scene.profile_velocities]) if v != 0.0]
        thick = all(abs(layer.delta_theta(v).value - half.delta_theta(v).value)
                    <= THICK_LAYER_SHARE * scene.tolerance * abs(half.delta_theta(v).value) for v in speeds)
        _KERNEL[key] = math.inf if thick else h
    return _KERNEL[key]


def kernel_substrate(scene: Scene) -> HalfSpace | Layer:
    """The substrate of the nonlinear solver's kernel (:func:`kernel_thickness`)."""
    h = kernel_thickness(scene)
    return Layer(h) if math.isfinite(h) else HalfSpace()
