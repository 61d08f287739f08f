"""The graded mesh: panels growing geometrically from the line, the levels of a ladder."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace


@dataclass(frozen=True)
class GradedMesh:
    """A mesh graded geometrically away from the line on both sides (lengths in γ/G)."""

    per_decade: int = 2        # panels per decade of distance from the line
    nodes: int = 4             # Gauss collocation nodes per panel (polynomials of degree nodes − 1)
    tip_digits: float = 8.0    # the first panel ends at x_min, where x_min^(1−n) = 10^−tip_digits (≤ 1e-14)
    decades_far: float = 10.0  # the mesh reaches x_max = 10^decades_far · max(1, Υ, v_max)
    levels: int = 2            # per_decade, 2·per_decade, …: the finest is the result, the change the error
    v_max: float = 0.0         # the largest speed solved on it (the wake's extent, |v| γ/G)

    def __post_init__(self) -> None:
        if self.levels < 2:
            raise ValueError(f"levels = {self.levels}: the error estimate needs two levels or more")

    def x_min(self, n: float) -> float:
        """End of the first panel at the line: what lies below it, ∝ x_min^{1−n} of the tip's
        |x|^{−n} cusp, is a part in 10^tip_digits (n = 0.5: 1e-16; 0.75: 1e-32; 0.9: 1e-80)."""
        return min(1e-14, 10.0 ** (-self.tip_digits / (1.0 - n)))

    def x_max(self, upsilon: float) -> float:
        """Outer end of the mesh: far beyond the ridge (Υ) and the viscoelastic wake (v_max)."""
        return 10.0**self.decades_far * max(1.0, upsilon, self.v_max)

    @property
    def finest_per_decade(self) -> int:
        """Panels per decade of the finest level, the one whose values are stored."""
        return self.per_decade * 2 ** (self.levels - 1)

    def unknowns(self, n: float, upsilon: float, strain: bool = False) -> int:
        """Unknowns of the finest level (both sides of the line): φ′ at the nodes, θ and c; with
        ``strain`` (a Shuttleworth effect) ε′ at the nodes and c_x too."""
        pd = self.finest_per_decade
        nodes = 2 * self.nodes * (1 + math.ceil(pd * math.log10(self.x_max(upsilon) / self.x_min(n))))
        return 2 * nodes + 3 if strain else nodes + 2

    @property
    def middle_per_decade(self) -> int | None:
        """Panels per decade of the level between the two finest (¾ of the finest), where the order
        test (:func:`order_bound`) solves a third mesh; None where it is not a whole number."""
        finest = self.finest_per_decade
        return 3 * finest // 4 if finest % 4 == 0 else None

    def finer(self) -> "GradedMesh":
        """The mesh with twice the panels per decade."""
        return replace(self, per_decade=2 * self.per_decade)

    def deeper(self) -> "GradedMesh":
        """The mesh whose first panel ends TIP_DEEPER digits closer to the line (what lies below it
        100× less at n = ½; the same panels above the old x_min, a few more below)."""
        return replace(self, tip_digits=self.tip_digits + TIP_DEEPER)


TIP_DEEPER = 4.0   # digits a deeper mesh adds to tip_digits
