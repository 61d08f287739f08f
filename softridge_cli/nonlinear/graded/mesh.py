"""The graded mesh: panels growing geometrically from the line, the levels of a ladder."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class GradedMesh:
    """A mesh graded geometrically away from the line on both sides (lengths in γ/G)."""

    per_decade: int = 2        # panels per decade of distance from the line
    nodes: int = 4             # Gauss collocation nodes per panel (polynomials of degree nodes − 1)
    tip_digits: float = 8.0    # the first panel ends at x_min, where x_min^(1−n) = 10^−tip_digits (≤ 1e-14; enriched: ε = 10^(−tip_digits/4))
    decades_far: float = 10.0  # the mesh reaches x_max = 10^decades_far · max(1, Υ, v_max)
    levels: int = 2            # per_decade, 2·per_decade, …: the finest is the result, the change the error
    v_max: float = 0.0         # the largest speed solved on it (the wake's extent, |v| γ/G)
    thickness: float = math.inf  # a layer's h₀ (γ/G): panels no wider than LAYER_PANEL h₀, to LAYER_ZONE ridges
    enrich: bool | None = None   # first panels carrying the tip's cusp; None: above ENRICHED_N (:meth:`enriched`)

    def __post_init__(self) -> None:
        if self.levels < 2:
            raise ValueError(f"levels = {self.levels}: the error estimate needs two levels or more")

    @property
    def layer(self) -> bool:
        """Whether the mesh is a layer's (a finite thickness)."""
        return math.isfinite(self.thickness)

    def ridge(self, upsilon: float) -> float:
        """A layer's reach: the larger of its thickness and its film ridge (Υ h₀³/3)^¼ (beyond a few of
        them the film's response decays exponentially, docs/method.md)."""
        h = self.thickness
        return max(h, (upsilon * h**3 / 3.0) ** 0.25)

    def enriched(self, n: float) -> bool:
        """Whether the first panels carry the tip's cusp (n > ENRICHED_N on a half-space; GradedLine):
        below x_min = 10^(−tip_digits/(1−n)) nothing is resolved, and at n → 1 that depth is not a double."""
        return (n > ENRICHED_N if self.enrich is None else self.enrich) and not self.layer

    def x_min(self, n: float, upsilon: float = 1.0, enriched: bool = True) -> float:
        """End of the first panel at the line. A polynomial first panel: what lies below it, ∝ x_min^{1−n}
        of the tip's |x|^{−n} cusp, is a part in 10^tip_digits (n = 0.5: 1e-16; 0.75: 1e-32; 0.9: 1e-80).
        An enriched one (:meth:`enriched`, with ``enriched``): where the tip's expansion parameter
        ε = 2Γ(n)|v|ⁿ x^{1−n}/(π Υ (1−n)) (the cusp's content over J) is 10^(−tip_digits/4), so that its
        cubic in x^{1−n} leaves ~ε⁴ (docs/method.md), at v_max (at least v*) and ``upsilon``; no deeper than
        a first node at TIP_FLOOR, no shallower than 1e-14."""
        if not (enriched and self.enriched(n)):   # (a strain line's or a layer's at n > 0.95: no deeper than PLAIN_FLOOR)
            return min(1e-14, max(10.0 ** (-self.tip_digits / (1.0 - n)), PLAIN_FLOOR))
        from scipy.special import gamma

        rate = 2.0 * gamma(n) * max(1.0, self.v_max) ** n / (math.pi * upsilon * (1.0 - n))
        wanted = (-self.tip_digits / 4.0 - math.log10(rate)) / (1.0 - n)
        first = 0.5 * (1.0 + float(np.polynomial.legendre.leggauss(self.nodes)[0][0]))   # its first node's ξ/x_min
        deepest = math.log10(TIP_FLOOR) - math.log10(first) / (1.0 - n)
        return 10.0 ** min(-14.0, max(wanted, deepest))

    def x_max(self, upsilon: float) -> float:
        """Outer end of the mesh: far beyond the ridge (Υ) and the viscoelastic wake (v_max); on a layer
        LAYER_ZONE of its ridges at 4 panels per decade (:meth:`reach`): its elastic response decays
        exponentially beyond a few, the power-law gel's wake algebraically (~x^{−3})."""
        far = 10.0**self.decades_far * max(1.0, upsilon, self.v_max)
        return min(far, LAYER_ZONE * self.ridge(upsilon)) if self.layer else far

    def reach(self, per_decade: int, upsilon: float) -> float:
        """Where a level's mesh ends: x_max, on a layer × √(per_decade/4), so that each finer level also
        reaches √2 farther and the levels' difference measures the truncation of the power-law gel's
        algebraic wake with the resolution (docs/method.md)."""
        x_max = self.x_max(upsilon)
        return x_max * math.sqrt(per_decade / 4.0) if self.layer else x_max

    def edges(self, per_decade: int, n: float, upsilon: float, enriched: bool = True) -> np.ndarray:
        """The panels' edges x > 0 on one side of the line, x_min first: geometric, per_decade a decade,
        up to x_max; on a layer geometric (ratio 10^{1/per_decade}, the coarser levels' edges a subset)
        until a panel would be wider than LAYER_PANEL h₀ × 4/per_decade, then uniform to the level's
        reach (:meth:`reach`). ``enriched``: x_min of an enriched first panel where the mesh has one."""
        x_max, x_min = self.reach(per_decade, upsilon), self.x_min(n, upsilon, enriched)
        k = int(math.ceil(per_decade * math.log10(x_max / x_min)))
        throughout = x_min * ((x_max / x_min) ** (1.0 / k)) ** np.arange(k + 1.0)   # geometric from x_min to x_max
        if not self.layer:
            return throughout
        ratio = 10.0 ** (1.0 / per_decade)
        cap = LAYER_PANEL * self.thickness * 4.0 / per_decade
        k = max(1, int(math.floor(math.log(cap / (x_min * (ratio - 1.0))) / math.log(ratio))) + 1)
        geometric = x_min * ratio ** np.arange(k + 1.0)
        if geometric[-1] >= x_max:   # (a layer so thick that its panels never reach the cap)
            return throughout
        uniform = int(math.ceil((x_max - geometric[-1]) / cap))
        return np.concatenate([geometric, np.linspace(geometric[-1], x_max, uniform + 1)[1:]])

    @property
    def level_per_decades(self) -> list[int]:
        """Panels per decade of each level, coarsest first (doubled from level to level)."""
        return [self.per_decade * 2**k for k in range(self.levels)]

    @property
    def finest_per_decade(self) -> int:
        """Panels per decade of the finest level, the one whose values are stored."""
        return self.level_per_decades[-1]

    def node_count(self, per_decade: int, n: float, upsilon: float, enriched: bool = True) -> int:
        """Nodes of a level with ``per_decade`` panels per decade (both sides of the line; ``enriched``
        False: a strain line's, whose first panel stays polynomial)."""
        return 2 * self.nodes * self.edges(per_decade, n, upsilon, enriched).size

    def unknowns(self, n: float, upsilon: float, strain: bool = False) -> int:
        """Unknowns of the finest level (both sides of the line): φ′ at the nodes, θ and c; with
        ``strain`` (a Shuttleworth effect) ε′ at the nodes and c_x too."""
        nodes = self.node_count(self.finest_per_decade, n, upsilon)
        return 2 * nodes + 3 if strain else nodes + 2

    def solver_bytes(self, n: float, upsilon: float, strain: bool = False) -> float:
        """The most memory a solver on this mesh holds, every level and the order test's mesh: per line
        of M nodes and F fields (2 with ``strain``), four dense M × M doubles (the elastic kernel, the
        viscous one, A at the speed, the integration matrix), single-precision Jacobian
        factors for each sign of v and one being formed (12 F² M² bytes), with F = 1 the passive
        strain's matrix and factors (8 M²), and on a layer its coupling and the strain's tangential
        and coupling kernels (four more doubles, 32 M²)."""
        per_decades = self.level_per_decades + [pd for pd in (self.middle_per_decade,) if pd is not None]
        fields = 2 if strain else 1
        per_node_pair = 32 + 12 * fields**2 + (8 if fields == 1 else 0) + (32 if self.layer else 0)
        return float(sum(per_node_pair * self.node_count(pd, n, upsilon, not strain) ** 2 for pd in per_decades))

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
ENRICHED_N = 0.95  # above this n a half-space's first panels carry the tip's cusp (GradedMesh.enriched)
PLAIN_FLOOR = 1e-300  # the deepest end of a polynomial first panel (n = 0.97, tip_digits 12: 1e-400 is no double)
TIP_FLOOR = 1e-280  # the deepest first node of an enriched first panel (its quadrature reaches 1e-16 below)
LAYER_ZONE = 24.0    # a layer's mesh ends this many ridges (GradedMesh.ridge) from the line at 4 panels per decade
LAYER_PANEL = 1.0    # a layer's panels are at most this × h₀ wide at 4 panels per decade (halved with each level):
#                      the layer's kernels are analytic within 2h₀ of the real axis
