"""The contact line's conditions and the surface stresses, for both discretisations (docs/model.md,
"Field equations" and "Contact-line conditions"): the Neumann vector balance and the
chemical-potential condition at a line and their linearisation, the capillary terms of the normal
and tangential balances with a strain-dependent Υ(ε), and the states that are no solution (a liquid
angle outside (0, π), a surface compressed to 1 + ε ≤ 0, or one that wrinkles)."""

from __future__ import annotations

import math

import numpy as np

from ..results import Status
from ..surfaces import SurfaceEnergy


def neumann_residual(line: str, a: float, b: float, phi_minus: float, phi_plus: float,
                     theta: float) -> tuple[float, float]:
    """Neumann's (x, y) residuals of one line, a = Υ₊ and b = Υ₋ the stresses at its sides:
    Υ₊ t(φ⁺) − Υ₋ t(φ⁻) + γ t_LV, t_LV = (−cos θ, sin θ) at the front and (cos θ, sin θ) at the rear."""
    sgn = -1.0 if line == "front" else 1.0
    return (a * math.cos(phi_plus) - b * math.cos(phi_minus) + sgn * math.cos(theta),
            a * math.sin(phi_plus) - b * math.sin(phi_minus) + math.sin(theta))


def neumann_coefficients(line: str, a: float, b: float, phi_minus: float, phi_plus: float, theta: float,
                         a_e: float = 0.0, b_e: float = 0.0) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """:func:`neumann_residual`'s derivatives, rows x and y, each (∂/∂φ⁻, ∂/∂φ⁺, ∂/∂ε⁻, ∂/∂ε⁺, ∂/∂θ), a_e and
    b_e the sides' dΥ/dε (zero with constant tensions): the Jacobian rows of a discretisation whose
    unknowns give φ^± and ε^± linearly (the graded lines: rows of their integrals)."""
    sgn = 1.0 if line == "front" else -1.0
    cm, sm, cp, sp = math.cos(phi_minus), math.sin(phi_minus), math.cos(phi_plus), math.sin(phi_plus)
    return ((b * sm, -a * sp, -b_e * cm, a_e * cp, sgn * math.sin(theta)),
            (-b * cm, a * cp, -b_e * sm, a_e * sp, math.cos(theta)))


def line_balance(line: str, plus: SurfaceEnergy, minus: SurfaceEnergy, phi_minus: float, phi_plus: float,
                 eps_minus: float, eps_plus: float, theta: float) -> np.ndarray:
    """Neumann (x, y) and chemical-potential residuals of one line: Υ₊ t(φ⁺) − Υ₋ t(φ⁻) + γ t_LV and
    μ₊(ε⁺) − μ₋(ε⁻), with t_LV = (−cos θ, sin θ) at the front and (cos θ, sin θ) at the rear."""
    a, b = float(plus.stress(eps_plus)), float(minus.stress(eps_minus))
    return np.array([*neumann_residual(line, a, b, phi_minus, phi_plus, theta),
                     float(plus.chemical_potential(eps_plus) - minus.chemical_potential(eps_minus))])


def line_balance_linearised(line: str, a: float, b: float, phi_minus: float, phi_plus: float, theta: float,
                            d_phi_minus: float, d_phi_plus: float, d_theta: float, a_e: float = 0.0, b_e: float = 0.0,
                            d_eps_minus: float = 0.0, d_eps_plus: float = 0.0, mu_e_plus: float = 0.0,
                            mu_e_minus: float = 0.0) -> tuple[float, float, float]:
    """The change of :func:`line_balance`'s three residuals for changes of the line's unknowns (its
    Jacobian applied to them): a = Υ₊, b = Υ₋ at the one-sided strains, a_e, b_e their dΥ/dε and
    mu_e_plus, mu_e_minus the sides' dμ/dε (zero, and d_eps zero, with constant tensions, whose
    chemical-potential row is then zero):

        δx = Υ₊_ε δε⁺ cos φ⁺ − Υ₊ sin φ⁺ δφ⁺ − Υ₋_ε δε⁻ cos φ⁻ + Υ₋ sin φ⁻ δφ⁻ ± sin θ δθ (+ front),
        δy = Υ₊_ε δε⁺ sin φ⁺ + Υ₊ cos φ⁺ δφ⁺ − Υ₋_ε δε⁻ sin φ⁻ − Υ₋ cos φ⁻ δφ⁻ + cos θ δθ,
        δμ = μ₊′ δε⁺ − μ₋′ δε⁻."""
    tx = math.sin(theta) * d_theta
    dx = (a_e * d_eps_plus * math.cos(phi_plus) - a * math.sin(phi_plus) * d_phi_plus
          - b_e * d_eps_minus * math.cos(phi_minus) + b * math.sin(phi_minus) * d_phi_minus)
    dy = (a_e * d_eps_plus * math.sin(phi_plus) + a * math.cos(phi_plus) * d_phi_plus
          - b_e * d_eps_minus * math.sin(phi_minus) - b * math.cos(phi_minus) * d_phi_minus + math.cos(theta) * d_theta)
    return (dx + tx if line == "front" else dx - tx), dy, mu_e_plus * d_eps_plus - mu_e_minus * d_eps_minus


def liquid_angle_admissible(theta: float) -> bool:
    """Whether a liquid angle lies in (0, π), where a travelling wave can have it (NaN does not)."""
    return 0.0 < theta < math.pi


def liquid_angle_refusal_of(theta: float) -> str | None:
    """Why a solved line's liquid angle is no travelling wave's (outside (0, π)), or None."""
    if liquid_angle_admissible(theta):
        return None
    return f"no travelling wave: the liquid angle is {math.degrees(theta):.4g} deg, outside (0, 180)"


def liquid_angles_refusal(theta_front: float, theta_rear: float) -> str | None:
    """Why a line pair's liquid angles are no travelling wave's (one outside (0, π)), or None."""
    if liquid_angle_admissible(theta_front) and liquid_angle_admissible(theta_rear):
        return None
    return (f"no travelling wave: liquid angles {math.degrees(theta_front):.4g}, {math.degrees(theta_rear):.4g} deg, "
            "outside (0, 180)")


def liquid_angle_refusal(name: str, theta: float, error: float):
    """(status, why) where an extrapolated liquid angle θ ± error of the ``name`` line lies outside
    (0, π), else None: no_solution where it lies beyond three error estimates, not_converged within
    them (an extrapolation gone astray is no evidence against a solution)."""
    if liquid_angle_admissible(theta):
        return None
    outside = max(-theta, theta - math.pi)
    angle = f"{math.degrees(theta):.4g} ± {math.degrees(error):.2g} deg"
    if outside > 3.0 * error:
        return Status.NO_SOLUTION, f"no travelling wave: the {name} liquid angle is {angle}, outside (0, 180)"
    return (Status.NOT_CONVERGED, f"the {name} liquid angle {angle} is outside (0, 180) by less than three error "
            "estimates: not resolved")


def liquid_angle_margin(theta: float) -> tuple[float, str]:
    """How far a liquid angle is from leaving (0, π) (rad), and which end it nears."""
    return min((theta, "the liquid angle reaches 0"), (math.pi - theta, "the liquid angle reaches 180 deg"))


def _sides(line: str, sv: SurfaceEnergy, sl: SurfaceEnergy) -> tuple[SurfaceEnergy, SurfaceEnergy]:
    """(right, left) surfaces of a line: SV right of the front, SL right of the rear."""
    return (sv, sl) if line == "front" else (sl, sv)


def balance_coefficients(ups, ups_e, ups_ee, cp, sp, dphi, deps, py=0.0, px=0.0):
    """The capillary terms of the normal and tangential balances, A = Υ φ' cos φ + Υ_ε ε' sin φ + P_y and
    B = −Υ φ' sin φ + Υ_ε ε' cos φ + P_x, and their linearised local parts G_y = sin φ δφ A − cos φ δA,
    G_x = sin φ δφ B − cos φ δB as coefficients of δφ, δε, δφ', δε' (δP' apart): δF_y = m ⋆ δφ + G_y,
    δF_x = m_ε ⋆ δε + G_x. Returns A, B, G_y's and G_x's coefficients."""
    A = ups * dphi * cp + ups_e * deps * sp + py
    B = -ups * dphi * sp + ups_e * deps * cp + px
    a_p = -ups * dphi * sp + ups_e * deps * cp          # ∂A/∂φ
    b_p = -ups * dphi * cp - ups_e * deps * sp          # ∂B/∂φ
    gy = (sp * A - cp * a_p, -cp * (ups_e * dphi * cp + ups_ee * deps * sp), -ups * cp * cp, -ups_e * sp * cp)
    gx = (sp * B - cp * b_p, -cp * (-ups_e * dphi * sp + ups_ee * deps * cp), ups * sp * cp, -ups_e * cp * cp)
    return A, B, gy, gx


def surface_stresses(liquid_side, sl: SurfaceEnergy, sv: SurfaceEnergy, eps):
    """Υ, Υ_ε and Υ_εε at strains eps: SL's where ``liquid_side``, SV's elsewhere."""
    return (np.where(liquid_side, sl.stress(eps), sv.stress(eps)),
            np.where(liquid_side, sl.stress_derivative(eps), sv.stress_derivative(eps)),
            np.where(liquid_side, 3.0 * sl.g2, 3.0 * sv.g2))


def inadmissible_strain(sides) -> str | None:
    """Why the strains of ``sides`` = ((surface, strains, name), …), a converged state's on the surface
    and at the lines' one-sided limits, are no solution of the model, or None: the surface compressed
    to 1 + ε ≤ 0, or a surface that wrinkles (docs/model.md, "Where the model has no solution" and
    decision 13)."""
    lowest = min(float(np.min(e)) for _, e, _ in sides)
    if not 1.0 + lowest > 0.0:
        return (f"no solution: the surface is compressed to 1 + eps = {1 + lowest:.3g} <= 0 "
                '(docs/model.md, "Where the model has no solution")')
    soft = wrinkling(sides)
    return None if soft is None else f"no solution: {soft[0]}: {soft[1]} (docs/model.md)"


def wrinkling_hint(sides) -> str:
    """What a failed solve's last iterate says (appended to its message) where its strains would make a
    surface wrinkle, else nothing."""
    soft = wrinkling(sides)
    return "" if soft is None else f"; the last iterate has {soft[0]}, the surface may wrinkle"


def wrinkling(sides) -> tuple[str, str] | None:
    """(what, why) for the first of ``sides`` = ((surface, strains, name), …) whose strains make it
    wrinkle (SurfaceEnergy.instability), else None."""
    for surface, e, name in sides:
        found = surface.instability(e)
        if found is None:
            continue
        kind, j = found
        if kind == "stress":
            return (f"Upsilon_{name} = {float(surface.stress(e[j])):.3g} gamma <= 0 at eps = {e[j]:.3g}",
                    "a surface under compression wrinkles")
        return (f"dUpsilon_{name}/deps = {float(surface.stress_derivative(e[j])):.3g} gamma <= 0 at "
                f"eps = {e[j]:.3g}", "a surface stress that falls with stretching wrinkles")
    return None
