"""Result objects of a solve, in the spirit of scipy's OptimizeResult.

A :class:`PointResult` holds one speed: a status, a message and the outputs for
the front (x̄ = +R) and rear (x̄ = −R) contact lines. Numbers of a point that did
not converge are NaN and must never be read as results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from enum import IntEnum

import numpy as np


class Status(IntEnum):
    """Outcome of one speed point; 0 is the only one that carries results."""

    CONVERGED = 0
    NO_SOLUTION = 1      # the model has no solution here (docs/model.md, "Where the model has no solution")
    NOT_CONVERGED = 2    # the numerics did not reach the requested tolerance
    ERROR = 3            # an unexpected exception or a worker that died; message holds it
    TIMEOUT = 4          # the point ran past the per-point time limit and its worker was stopped

    @classmethod
    def meanings(cls) -> str:
        """Space-separated flag meanings, CF style."""
        return " ".join(s.name.lower() for s in cls)


LINES = ("front", "rear")   # a drop's contact lines


def line_speed(v: float, line: str) -> float:
    """The speed of the front-line problem that ``line`` poses at drop speed v: the rear line at v
    is the front line at −v, mirrored (0.0 at rest)."""
    return v if line == "front" or v == 0.0 else -v


@dataclass
class LineResult:
    """Outputs of one contact line (angles in rad, tensions in units of γ, lengths in γ/G)."""

    theta: float = math.nan               # liquid angle θ, measured through the liquid
    delta_theta: float = math.nan         # θ(v) − θ(0)
    delta_theta_error: float = math.nan   # error estimate of delta_theta (absolute)
    theta_s: float = math.nan             # solid opening angle at the tip, π − (φ⁻ − φ⁺)
    delta_theta_s: float = math.nan       # θ_S(v) − θ_S(0)
    theta_s_error: float = math.nan       # error estimate of theta_s (absolute)
    rotation: float = math.nan            # ridge rotation φ_rot
    delta_rotation: float = math.nan      # φ_rot(v) − φ_rot(0)
    phi_minus: float = math.nan           # surface angle on the left of the line
    phi_plus: float = math.nan            # surface angle on the right of the line
    eps_minus: float = math.nan           # surface strain on the left (NaN where undefined)
    eps_plus: float = math.nan            # surface strain on the right (NaN where undefined)
    upsilon_minus: float = math.nan       # surface stress on the left
    upsilon_plus: float = math.nan        # surface stress on the right
    delta_theta_p: float = math.nan       # Δθ implied by the dissipated power
    delta_theta_p_error: float = math.nan  # error estimate of delta_theta_p

    @classmethod
    def names(cls) -> list[str]:
        """Names of the stored per-line quantities, in file order."""
        return [f.name for f in fields(cls)]


# solver diagnostics stored per speed: name -> (units, meaning)
DIAGNOSTICS = {
    "newton_iterations": ("1", "Newton iterations, summed over the ladder's drops"),
    "gmres_iterations": ("1", "GMRES iterations, summed over the ladder's drops"),
    "residual": ("G", "largest final max-norm residual of the ladder's solves"),
    "mean_traction": ("G", "discarded q = 0 part of the normal balance on the largest drop, less the lines' net pull (O(phi^2/L))"),
    "mean_tangential_traction": ("G", "discarded q = 0 part of the tangential balance on the largest drop"),
    "far_phi": ("rad", "phi farthest from the drop on the largest drop (domain-size check)"),
    "far_eps": ("1", "eps farthest from the drop on the largest drop (domain-size check)"),
    "tip_height_front": ("gamma/G", "front tip height over the mean surface, largest drop (grows like log R)"),
    "tip_height_rear": ("gamma/G", "rear tip height over the mean surface, largest drop (grows like log R)"),
    "tail_front": ("rad", "rotation above the grid's Nyquist wavenumber added by the tail correction, front"),
    "tail_rear": ("rad", "rotation above the grid's Nyquist wavenumber added by the tail correction, rear"),
    "retries": ("1", "0: solved from the last speed; 1: from the static state; 2: by continuation in v"),
    "static_continued": ("1", "drops of the ladder whose static state needed continuation in the parameters "
                         "(0: all solved directly)"),
    "spacing": ("gamma/G", "grid spacing used (the finest of the refinements that met solver.tolerance)"),
    "half_width": ("gamma/G", "half-width R0 of the smallest drop of the ladder used"),
    "grid_points": ("1", "grid points of the largest drop of the ladder used (graded: unknowns of the finest mesh)"),
    "refined_spacings": ("1", "spacings below the ladder's at R0 in the resolution fit (2; 3 after a miss: "
                         "the three-term fit)"),
    "discretisation": ("1", "the nonlinear solver's discretisation: 0 periodic FFT grid (line pairs), 1 graded real-space "
                       "mesh (an isolated line)"),
    "per_decade": ("1", "panels per decade of distance from the line on the finest graded mesh (graded only)"),
    "critical_speed_front": ("v*", "on a point beyond it: the drop speed (signed) at which the front line's travelling "
                             "wave ends (graded mesh)"),
    "critical_speed_front_error": ("v*", "error estimate of critical_speed_front"),
    "critical_speed_rear": ("v*", "on a point beyond it: the drop speed (signed) at which the rear line's travelling "
                            "wave ends (graded mesh)"),
    "critical_speed_rear_error": ("v*", "error estimate of critical_speed_rear"),
    "root_gap_front": ("1", "distance from eps+ to the next root of the chemical-potential condition, front "
                       "(inf: none; Shuttleworth scenes)"),
    "root_gap_rear": ("1", "distance from eps+ to the next root of the chemical-potential condition, rear"),
    "passive_strain_amplitude": ("1", "a Shuttleworth effect on one surface only: the amplitude of the passive side's "
                                 "mode at the line (docs/model.md, decision 19): at rest A of A|x|^(-1/2) (units "
                                 "(gamma/G)^(1/2); pi A^2 = mu of the active side), moving into the passive side 0, "
                                 "moving away B of B (x/|v|)^(n-1/2)/(1 + x/|v|)^2"),
}


@dataclass
class PointResult:
    """One speed v (units of v* = γ/(Gτ)); front and rear contact lines."""

    velocity: float
    status: Status = Status.CONVERGED
    message: str = "converged"
    front: LineResult = field(default_factory=LineResult)
    rear: LineResult = field(default_factory=LineResult)
    delta_theta_asymptote: float = math.nan  # small-speed power law for the front line
    nfev: int = 0                            # integrand evaluations or Newton iterations
    diagnostics: dict = field(default_factory=dict)  # solver-specific numbers, see DIAGNOSTICS
    wall_time: float = 0.0                   # seconds spent on this point
    line: str = ""   # "": the drop's point; "front" or "rear": one line's half, solved apart (merge_lines)

    @property
    def success(self) -> bool:
        """True when the point converged and its numbers are results."""
        return self.status == Status.CONVERGED

    @property
    def line_results(self) -> list[LineResult]:
        """The contact lines this point holds: both, or a half's one line."""
        return [self.front, self.rear] if not self.line else [getattr(self, self.line)]

    def failed(self, status: Status, message: str) -> "PointResult":
        """Turn this point into a failure: every number is dropped, the reason kept."""
        self.status = Status(status)
        self.message = message
        self.front = LineResult()
        self.rear = LineResult()
        return self


# diagnostics that add up over a point's two halves (the rest: the larger of the two)
SUMMED_DIAGNOSTICS = ("newton_iterations", "gmres_iterations")


def merge_lines(front: PointResult, rear: PointResult) -> PointResult:
    """The drop's point at one speed from its lines' halves, solved apart (``line`` "front" and
    "rear"). Each half's delta_theta_p is its line's share of the drop's Δθ_P: the point's is their
    sum (front; the rear line has its negative), with the sum of their errors. A failed half fails
    the point: a no_solution first (no travelling wave of one line is none of the drop; of two, the
    rear's only where its critical speed is clearly the smaller), else the front's failure; the
    diagnostics are summed or the larger taken."""
    point = PointResult(velocity=front.velocity, nfev=front.nfev + rear.nfev,
                        wall_time=front.wall_time + rear.wall_time, diagnostics=dict(front.diagnostics))
    for key, value in rear.diagnostics.items():
        mine = point.diagnostics.get(key, math.nan)
        if math.isnan(mine) or math.isnan(value):   # a number where only one half has it
            point.diagnostics[key] = value if math.isnan(mine) else mine
        else:
            point.diagnostics[key] = mine + value if key in SUMMED_DIAGNOSTICS else max(mine, value)
    failed = [h for h in (front, rear) if not h.success]
    if failed:   # a line proven to have no travelling wave has none for the drop: that first
        proven = [h for h in failed if h.status == Status.NO_SOLUTION] or failed
        first = proven[0]
        if len(proven) == 2 and _ends_before(proven[1], proven[0]):   # the drop's waves end at the rear's v_c
            first = proven[1]
        return point.failed(first.status, first.message)
    point.front, point.rear = replace(front.front), replace(rear.rear)
    share = (front.front.delta_theta_p, rear.rear.delta_theta_p)
    error = front.front.delta_theta_p_error + rear.rear.delta_theta_p_error
    point.front.delta_theta_p, point.rear.delta_theta_p = share[0] + share[1], -(share[0] + share[1])
    point.front.delta_theta_p_error = point.rear.delta_theta_p_error = error
    return point


def front_alone(front: PointResult) -> PointResult:
    """The point of a scene that solves its front line alone (velocity.lines = "front"), from that
    line's half: its status, message and outputs; the rear line's are NaN (not solved), and so is
    Δθ_P, the drop's dissipation, which needs both lines (the half holds its line's share only)."""
    point = replace(front, line="", rear=LineResult())
    if point.success:
        point.front = replace(front.front, delta_theta_p=math.nan, delta_theta_p_error=math.nan)
    return point


def _ends_before(a: PointResult, b: PointResult) -> bool:
    """Whether half a's line ends its travelling waves at a critical speed clearly (beyond both errors)
    smaller in |v| than half b's line."""
    def end(h):
        c = h.diagnostics.get(f"critical_speed_{h.line}", math.nan)
        err = h.diagnostics.get(f"critical_speed_{h.line}_error", 0.0)
        return (abs(c), err) if math.isfinite(c) else (math.inf, 0.0)

    (ca, ea), (cb, eb) = end(a), end(b)
    return ca + ea < cb - eb


@dataclass
class Profile:
    """Surface fields of one contact line at one speed, x measured from the line (liquid at x < 0)."""

    velocity: float
    x: np.ndarray
    phi: np.ndarray
    h: np.ndarray
    eps: np.ndarray
    phi_error: np.ndarray
    h_error: np.ndarray
    phi_minus: float = math.nan   # one-sided limits of φ at the line
    phi_plus: float = math.nan
    status: Status = Status.CONVERGED
    message: str = "converged"
    extra: dict = field(default_factory=dict)  # further named arrays (rear line, whole period), by group
    line: str = ""   # "": the drop's profile; "front" or "rear": one line's half, solved apart (merge_profiles)


def merge_profiles(front: Profile, rear: Profile) -> Profile:
    """The drop's profile at one speed from its lines' halves, solved apart (``line`` "front" and
    "rear", each with its fields about its own line): the front half's fields and one-sided limits,
    the rear half's fields under ``extra["rear"]``, the finer of the two meshes in the attributes;
    a half whose point is not a result gives the profile its status and message (the front's first)."""
    attrs = {**rear.extra.get("attrs", {}), **front.extra.get("attrs", {})}
    if "per_decade" in attrs:   # the finer mesh of the two
        attrs["per_decade"] = max(h.extra["attrs"].get("per_decade", 0) for h in (front, rear))
    r = rear
    extra = {"rear": dict(x=r.x, phi=r.phi, h=r.h, eps=r.eps, phi_error=r.phi_error, h_error=r.h_error,
                          eps_error=r.extra["eps_error"]),
             "front_eps_error": front.extra["eps_error"], "attrs": attrs}
    failed = [h for h in (front, rear) if h.status != Status.CONVERGED]
    return Profile(front.velocity, front.x, front.phi, front.h, front.eps, front.phi_error, front.h_error,
                   phi_minus=front.phi_minus, phi_plus=front.phi_plus, extra=extra,
                   status=failed[0].status if failed else Status.CONVERGED,
                   message=failed[0].message if failed else "converged")
