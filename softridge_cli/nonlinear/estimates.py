"""Error estimates of the line-pair (FFT) path: the known powers of the spacing Δ and of 1/R in
its resolution and drop-size errors, the fits that extrapolate them away, and the test of whether a
sequence of levels is in its asymptotic regime at all."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class LineEstimate(NamedTuple):
    """A quantity with its error estimate (``value, error = est`` unpacks it)."""

    value: float
    error: float


def resolution_orders(n: float) -> tuple[float, float]:
    """Powers of Δ in the tail-corrected resolution error: the tip cusp's 1 − n (what the tail model
    leaves of it) and the next of 2(1 − n) (its square, the nonlinearity) and 1 (the smooth part),
    the smaller one at least a quarter above the first."""
    p1 = 1.0 - n
    p2 = min(x for x in (2.0 * p1, 1.0, 2.0) if x >= 1.25 * p1)
    return p1, p2


POWER_GAP = 0.25   # powers of Δ closer than this: spacings a factor 2 apart do not tell them apart


def resolution_separable(n: float) -> bool:
    """Whether the two powers (p₁, p₂) lie POWER_GAP apart or more (n ≤ ¾), so that the exact
    two-power fit is well conditioned."""
    p1, p2 = resolution_orders(n)
    return p2 - p1 >= POWER_GAP


def resolution_third(n: float) -> tuple[float, bool] | None:
    """The third term of the resolution error, (power, with ln Δ): the next of 2(1 − n), 1, 3(1 − n),
    2 at least a quarter above p₂; where another of them lies within a quarter of p₂ (they coincide
    at n = ½: the cusp's square and the smooth part), the pair acts as Δ^{p₂} ln Δ, and that is the
    term (measured at 100 v*, docs/method.md: with Δ^{3/2} instead the fits drift). None where the
    powers lie closer than ¼ to each other (n > ¾: 1 − n, 2(1 − n), 3(1 − n) → 0), which no fit
    on four spacings a factor 2 apart tells apart."""
    p1, p2 = resolution_orders(n)
    powers = sorted((2.0 * p1, 1.0, 3.0 * p1, 2.0))
    others = list(powers)
    others.remove(min(powers, key=lambda x: abs(x - p2)))   # the one p₂ is
    if any(abs(x - p2) < 0.25 * p2 for x in others):
        third = (p2, True)
    else:
        third = (min(x for x in powers if x >= 1.25 * p2), False)
    if not resolution_separable(n) or (not third[1] and third[0] - p2 < POWER_GAP):
        return None
    return third


def resolution_correction(values, orders, exact: bool = False,
                          third: tuple[float, bool] | None = None) -> tuple[float, float]:
    """Correction Q* − Q(Δ) and its error from Q(Δ), Q(Δ/2)[, Q(Δ/4)[, Q(Δ/8)]] with the known powers
    (p₁, p₂) and, on four spacings, the ``third`` term (:func:`resolution_third`).

    With three spacings Q = Q* + aΔ^{p₁} + bΔ^{p₂} is solved exactly, and the error is the change
    against the one-power fit of the two finest, |b|-sized. That holds only where the expansion does:
    the differences shrinking monotonically with the second power smaller than the first on the
    finest grid. Otherwise (and with two spacings) the first power alone gives the correction, and
    its error is the larger of the step, the last difference and (separable powers, three spacings)
    the change against the two-power solution. ``exact`` takes the two-power
    solution whatever the checks say: the common ground on which two tail models are compared.
    With four spacings the three terms are solved exactly and the error is the change against the
    two-power fit of the finest three; where that change exceeds the two-power fit's own error, or
    the third term outweighs the first on the finest grid, the two-power fit stands.
    """
    q = [float(x) for x in values]
    if len(q) < 2:
        return 0.0, 0.0
    if len(q) >= 4 and third is not None:
        two, err2 = resolution_correction(q[-3:], orders, exact)
        two += q[-3] - q[0]
        sc = 2.0 ** -np.arange(4.0)   # Δ_j / Δ of the finest four
        t3 = sc ** third[0] * (np.log(sc) if third[1] else 1.0)
        c = np.linalg.solve(np.column_stack([np.ones(4), sc ** orders[0], sc ** orders[1], t3]), q[-4:])
        three = float(c[0]) - q[0]
        first, last = c[1] * sc[-1] ** orders[0], c[3] * t3[-1]
        if exact or (abs(last) < abs(first) and abs(three - two) <= err2):
            return three, abs(three - two)
        return two, err2
    p1, p2 = orders
    r1, r2 = 2.0 ** -p1, 2.0 ** -p2
    d = np.diff(q)
    one = d[-1] / (2.0**p1 - 1.0)          # the first power alone, from the finest two
    if len(q) == 2:
        return q[-1] + one - q[0], abs(one)
    d1, d2 = d[-2], d[-1]
    monotone = d1 != 0.0 and d2 != 0.0 and np.sign(d1) == np.sign(d2) and abs(d2) < abs(d1)
    # differences of aΔ^p₁ + bΔ^p₂ on Δ, Δ/2, Δ/4 (Δ = 1): d_j = a r₁^j (r₁ − 1) + b r₂^j (r₂ − 1)
    A = np.array([[r1 - 1.0, r2 - 1.0], [r1 * (r1 - 1.0), r2 * (r2 - 1.0)]])
    a, b = np.linalg.solve(A, [d1, d2])
    first, second = a * r1**2, b * r2**2   # the two terms on the finest grid
    if exact or (monotone and abs(second) < abs(first)):
        return -first - second + q[-1] - q[0], abs(first + second + one)
    # a fallback; where the powers are separable its error spans the two-power fit too: checks can fail
    # where that fit is right (n = 0.7: the weighted tail takes most of the cusp's Δ^{1−n}, and what is
    # left cancels at these spacings; the fallback lay 1.7 of its estimate from the graded mesh)
    span = abs(first + second + (one if monotone else 0.0)) if p2 - p1 >= POWER_GAP else 0.0
    if monotone:
        return q[-1] + one - q[0], max(abs(one), abs(d2), span)
    return q[-1] - q[0], max(abs(d1), abs(d2), span)


STRAIN_UNRESOLVED = 0.5   # share of itself the strain's dissipation may still miss on the grid (docs/accuracy.md)


def strain_resolution_correction(values, n: float) -> tuple[float, float]:
    """Correction Q* − Q(Δ) and its error for the passive strain's share of Δθ_P of constant tensions,
    from Q(Δ), Q(Δ/2)[, Q(Δ/4), …]. The strain diverges like ln|x| at the line and its right-hand side
    is sampled there, so the truncated, aliased spectral sum converges like Δ^{1−n} (a + b ln Δ): solved
    exactly on the finest three, the error is the change against Δ^{1−n} alone on the finest two (on
    two spacings that fit and its own step). That the grid resolves this at all is not assumed: the
    caller adds STRAIN_UNRESOLVED of the value."""
    q = [float(x) for x in values]
    if len(q) < 2:
        return 0.0, 0.0
    p = 1.0 - n
    one = q[-1] + (q[-1] - q[-2]) / (2.0**p - 1.0)
    if len(q) == 2:
        return one - q[0], abs(one - q[-1])
    sc = 2.0 ** -np.arange(3.0)   # Δ_j / Δ of the finest three (a scale of Δ goes into a)
    c = np.linalg.solve(np.column_stack([np.ones(3), sc**p, sc**p * np.log(sc)]), q[-3:])
    return float(c[0]) - q[0], abs(float(c[0]) - one)


CARRY_POWER = 1.0   # the resolution correction's drop-size dependence: 1/R (R scans, docs/method.md)


def correction_at_large_r(cross: tuple[float, float], n: float) -> tuple[float, float]:
    """The change of the resolution correction C from R₀ to R → ∞ and its error, from ``cross`` = the
    resolution fit (:func:`resolution_correction`, with its error) of the cross differences
    X_j = Q(2R₀, Δ/2^j) − Q(R₀, Δ/2^j): they tend to C(2R₀) − C(R₀) + X_0 with the resolution error's own
    powers, so the fit measures C(2R₀) − C(R₀). C varies like 1/R (in three R scans its change from 2R₀
    to 4R₀ was 0.46–0.51 of that from R₀ to 2R₀), which gives the step on to R → ∞; its error spans the
    step in the drops' leading far-field power 1 + n instead, and the fit's error twice."""
    change, err = cross
    step = change / (2.0**CARRY_POWER - 1.0)
    other = change / (2.0 ** far_field_exponents(n)[0] - 1.0)
    return change + step, err * 2.0**CARRY_POWER / (2.0**CARRY_POWER - 1.0) + abs(step - other)


def far_field_exponents(n: float) -> tuple[float, ...]:
    """Powers of 1/R in the error of a drop without the drop's own traction, at L = 4R: the odd
    (elastic) parts of the other line's field and of the images cancel at each line, which leaves the
    viscoelastic wake's R^{−(1+n)}, R^{−(1+2n)}, … and the lines' dipoles' R^{−2}; powers closer than
    a quarter to the one before are folded into it."""
    out = [1.0 + n]
    for p in sorted((1.0 + 2.0 * n, 2.0, 1.0 + 3.0 * n, 2.0 + n, 3.0)):
        if len(out) < 3 and p >= out[-1] + 0.25:
            out.append(p)
    return tuple(out)


def far_field_terms(n: float) -> tuple[tuple[float, bool], ...]:
    """The far field's terms as (power of 1/R, with ln R): :func:`far_field_exponents`, except where
    the wake's next power 1 + 2n lies within a quarter of its first 1 + n (n < ¼): there R^{−(1+n)},
    R^{−(1+2n)}, … (= R^{−(1+n)} e^{−kn ln R}) are one cluster that drops a factor 2 apart cannot
    tell apart, and it acts as R^{−(1+n)}(a + b ln R), the next power at least a quarter above
    following (n = 0.05: R^{−1.05}, R^{−1.05} ln R, R^{−2}; folded into R^{−1.05} alone, the limit
    fell short by 5 estimates, docs/method.md)."""
    exps = far_field_exponents(n)
    if 1.0 + 2.0 * n >= exps[0] + 0.25:
        return tuple((p, False) for p in exps)
    return ((exps[0], False), (exps[0], True)) + tuple((p, False) for p in exps[1:2])


def extrapolate_in_r(radii, values, n: float) -> LineEstimate:
    """Q(R) = Q∞ + Σ c_k R^{−p_k} (ln R)^{0|1} (:func:`far_field_terms`): fit on all levels; the error is
    the change against the fit with one term fewer on the largest drops."""
    R = np.asarray(radii, dtype=float)
    Q = np.asarray(values, dtype=float)
    terms = far_field_terms(n)

    def fit(r, q, terms):
        cols = [(r / r[0]) ** -p * (np.log(r / R[0]) if log else 1.0) for p, log in terms]
        A = np.column_stack([np.ones_like(r)] + cols)
        return float(np.linalg.solve(A, q)[0]) if A.shape[0] == A.shape[1] else float(
            np.linalg.lstsq(A, q, rcond=None)[0][0])

    m = min(len(R) - 1, len(terms))
    best = fit(R, Q, terms[:m])
    lower = fit(R[1:], Q[1:], terms[: m - 1]) if m >= 2 else Q[-1]
    return LineEstimate(best, abs(best - lower))


REGIME_FLOOR = 1e-7   # rad: differences below this say nothing about the regime (rounding, any tolerance met)


def regime_issue(values, floor: float = REGIME_FLOOR) -> str | None:
    """None when Q(Δ), Q(Δ/2), … shrink towards a limit as an expansion in powers of Δ does (the
    last two differences of one sign, the last the smaller); else why the sequence is not in its
    asymptotic regime, where neither its fit nor its last difference bounds the error."""
    q = np.asarray(values, dtype=float)
    if q.size < 3:
        return None
    d1, d2 = np.diff(q)[-2:]
    if max(abs(d1), abs(d2)) <= floor:
        return None
    if np.sign(d1) != np.sign(d2):
        return f"its differences change sign ({d1:.2g}, {d2:.2g})"
    if abs(d2) >= abs(d1):
        return f"its differences grow ({d1:.2g}, {d2:.2g})"
    return None
