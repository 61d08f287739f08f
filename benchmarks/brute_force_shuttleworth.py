"""The strained isolated line at order-one slopes by brute force, beside the graded mesh's value and
estimates: the stress scene shuttleworth-strong (n = ½, γ_SV = 3 + 3ε + 5ε²/2, γ_SL = 2.5 − ε + 5ε²/2
in units of γ) at v*, front and rear Δθ.

Raw periodic line pairs (ShuttleworthSolver, no tail model, no drop traction), so none of the graded
mesh's formulation and none of the periodic path's tail model enter:
- Δ → 0 at R = 160 γ/G on spacings 0.01 … 3.1e-4 γ/G, fits in the powers (½, 1), (½, 1, 3/2),
  (½, 1, 3/2, 2) and (½, 1, Δ ln Δ) on the finest four or five; their spread is the uncertainty;
- R → ∞ by steps R → 2R up to 1280 γ/G, each step's difference itself taken to Δ → 0 (the R and Δ
  dependences do not separate at this level: the step 80 → 160 is −8.0e-5 at Δ = 0.01 and −1.25e-4
  at Δ → 0), then a geometric tail with the last steps' ratio.
Here R₀ = 10 or 20 γ/G, as for constant tensions (brute_force.py), would be wrong by 3e-4: the front's
R-dependence rises, peaks near R = 80 γ/G and then falls.

Usage: python benchmarks/brute_force_shuttleworth.py   (about 7 minutes, up to 2e6 points)
"""

from __future__ import annotations

import math
import time

from softridge_cli.worker import pin_single_thread

pin_single_thread()

import numpy as np  # noqa: E402

from brute_force import FITS, fit  # noqa: E402   (the constant-tension brute force's Δ → 0 fits)
from softridge_cli.nonlinear import NonlinearProblem  # noqa: E402
from softridge_cli.nonlinear.graded import GradedMesh, GradedSolver, graded_point  # noqa: E402
from softridge_cli.nonlinear.periodic import ShuttleworthSolver  # noqa: E402
from softridge_cli.surfaces import SurfaceEnergy  # noqa: E402

N_EXP = 0.5
SV, SL = SurfaceEnergy(3.0, 3.0, 5.0), SurfaceEnergy(2.5, -1.0, 5.0)
V = 1.0
R0 = 160.0
SPACINGS = [0.01 / 2**k for k in range(6)]          # 0.01 … 3.1e-4 at R₀
STEPS = {320.0: [0.005 / 2**k for k in range(4)],     # the R-steps' spacings (0.005 … 6.25e-4)
         640.0: [0.005, 0.0025], 1280.0: [0.005]}


def raw(R: float, dx: float) -> tuple[float, float]:
    """(front, rear) Δθ of a raw line pair (L = 4R), continued from rest through 0.01, 0.1, 0.3 v*."""
    N = int(round(4 * R / dx))
    N += N % 2
    s = ShuttleworthSolver(NonlinearProblem(N_EXP, SV, SL, R, 4 * R, N, "pyfftw", drop_traction=False))
    st = s.solve(0.0)
    if not st.success:
        raise RuntimeError(f"static, R = {R}, dx = {dx}: {st.message}")
    u, res = st.state, st
    for w in (0.01, 0.1, 0.3, V):
        res = s.solve(w, u)
        if not res.success:
            raise RuntimeError(f"R = {R}, dx = {dx}, v = {w}: {res.message}")
        u = res.state
    return res.theta_f - st.theta_f, res.theta_r - st.theta_r


def to_zero(dx, q) -> tuple[float, float]:
    """(limit, uncertainty) of q(Δ) at Δ → 0: the fits on the finest points where there are four or
    more (their spread, and the move of the window by one spacing), Δ^{1/2} through two, else the value
    itself, its correction taken as a tenth of it (the step's Δ-dependence is below 10 %)."""
    dx, q = np.asarray(dx), np.asarray(q)
    if dx.size >= 4:
        limits = [fit(dx[-(len(p) + 2):], q[-(len(p) + 2):], p) for p in FITS.values() if len(p) + 2 <= dx.size]
        limits += [fit(dx[-(len(p) + 3):-1], q[-(len(p) + 3):-1], p) for p in FITS.values() if len(p) + 3 <= dx.size]
        return float(np.median(limits)), float(np.ptp(limits)) + 1e-7
    if dx.size >= 2:
        r = math.sqrt(dx[-1] / dx[-2])
        return float((q[-1] - r * q[-2]) / (1.0 - r)), abs(q[-1] - q[-2]) * 0.1 + 1e-7
    return float(q[0]), 0.1 * abs(q[0])


def main() -> None:
    t0 = time.perf_counter()
    print(f"shuttleworth-strong at v = {V:g} v*: brute force (raw line pairs) against the graded mesh")
    at_r0 = [raw(R0, dx) for dx in SPACINGS]
    for dx, (f, r) in zip(SPACINGS, at_r0):
        print(f"  R = {R0:g}, dx = {dx:.3g}: front {f:.7f}, rear {r:.7f}", flush=True)
    total = {}
    for k, name in enumerate(("front", "rear")):
        total[name] = list(to_zero(SPACINGS, [x[k] for x in at_r0]))
    prev, last_steps = R0, {"front": [], "rear": []}
    cache = {(R0, dx): v for dx, v in zip(SPACINGS, at_r0)}
    for R, spacings in STEPS.items():
        for dx in spacings:
            for rr in (prev, R):
                if (rr, dx) not in cache:
                    cache[(rr, dx)] = raw(rr, dx)
        for k, name in enumerate(("front", "rear")):
            diffs = [cache[(R, dx)][k] - cache[(prev, dx)][k] for dx in spacings]
            step, err = to_zero(spacings, diffs)
            if len(spacings) == 1 and last_steps[name]:   # scaled like the previous step's Δ-dependence
                step = diffs[0] * last_steps[name][-1][1]
            last_steps[name].append((step, step / diffs[0]))
            total[name][0] += step
            total[name][1] += err
            print(f"  {prev:g} -> {R:g}: {name} {step:+.3e} (at dx = {spacings[0]:g}: {diffs[0]:+.3e})", flush=True)
        prev = R
    for name in ("front", "rear"):
        (a, _), (b, _) = last_steps[name][-2:]
        ratio = b / a
        tail = b * ratio / (1.0 - ratio) if 0.0 < ratio < 1.0 else math.nan
        total[name][0] += tail
        total[name][1] += 0.3 * abs(tail)
        print(f"  tail beyond {prev:g} ({name}): {tail:+.2e} (ratio {ratio:.2f})")
    s = GradedSolver(N_EXP, float(SV.stress(0.0)), float(SL.stress(0.0)), GradedMesh(v_max=V), (SV, SL))
    assert s.prepare() is None
    graded_point(s, 0.1)
    plain, tested = graded_point(s, V), graded_point(s, V, tested=True)
    for name in ("front", "rear"):
        value, err = total[name]
        g, t = getattr(plain, name), getattr(tested, name)
        print(f"{name}: brute force {value:.6f} ± {err:.1e}; graded {g.delta_theta:.7f} ± {g.delta_theta_error:.1e}"
              f" (order-tested ± {t.delta_theta_error:.1e}): {abs(g.delta_theta - value) / err:.2f} brute-force"
              " uncertainties apart")
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
