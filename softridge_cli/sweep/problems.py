"""A scene's solver problems: its substrate, its linear-theory problem, the nonlinear solver's
domain at each speed (a graded mesh or a periodic ladder) and the thickness its kernel uses."""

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


def _graded(domain) -> bool:
    """Whether a task's numerical domain is a graded mesh (else a periodic grid's ladder)."""
    from ..nonlinear.graded import GradedMesh

    return isinstance(domain, GradedMesh)


def _coarse_first(domain) -> float:
    """Sort key of domains: ladders by decreasing spacing (a scene's graded mesh is its only one)."""
    return 0.0 if _graded(domain) else -domain.spacing


def _ladder_of(scene: Scene, v: float):
    """The numerical domain of speed v: a graded mesh (one per scene, reaching past the largest
    speed's wake) or the periodic grid's ladder for that speed."""
    if scene.nonlinear_discretisation == "graded":
        from ..nonlinear.graded import GradedMesh

        return GradedMesh(v_max=float(np.max(np.abs(scene.velocities))), thickness=kernel_thickness(scene))
    from ..nonlinear import auto_ladder

    return auto_ladder(scene.n, scene.upsilon_sv0, scene.upsilon_sl0, abs(v), thickness=kernel_thickness(scene))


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
