"""Δθ of the nonlinear solver over the linear layer theory's, against the layer thickness, at a few
speeds: the figure of docs/accuracy.md ("Layers"). Reads a run of configs/layers-*.toml (one scene
per thickness), writes docs/figures/<run>-ratio.png and prints the table.
Usage: python benchmarks/layers_figure.py runs/layers/large-deformation.h5 [-o docs/figures]"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from softridge_cli.linear import LinearProblem, LinearTheory
from softridge_cli.runfile import read_run
from softridge_cli.substrate import HalfSpace, Layer

SPEEDS = (0.01, 0.1, 1.0, 10.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("-o", "--output", default="docs/figures")
    args = ap.parse_args()
    _, scenes = read_run(args.run)
    rows = []
    for s in scenes:
        a = s.attrs
        h = a["thickness"] / a["ell"]
        upsilon = 0.5 * (a["upsilon_SV0"] + a["upsilon_SL0"]) / a["gamma"]
        v = np.asarray(s.velocity)
        static = s.front["theta"][v == 0.0][0]
        theory = LinearTheory(LinearProblem(a["n"], upsilon, static, Layer(h) if math.isfinite(h) else HalfSpace()))
        for w in SPEEDS:
            i = np.flatnonzero(v == w)
            if not i.size:
                continue
            i = i[0]
            ok = s.status[i] == 0
            lin = theory.delta_theta(w).value
            rows.append((h, w, s.front["delta_theta"][i] / lin if ok else math.nan,
                         s.front["delta_theta_error"][i] / lin if ok else math.nan, str(s.message[i])))
    print(f"{'h0 (gamma/G)':>12} {'v/v*':>6} {'dtheta/linear':>14} {'error':>9}  status")
    for h, w, r, e, m in rows:
        print(f"{h:12.3g} {w:6g} {r:14.6f} {e:9.2g}  {'ok' if math.isfinite(r) else m[:90]}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for w in SPEEDS:
        pts = [(h, r, e) for h, ww, r, e, _ in rows if ww == w and math.isfinite(r)]
        if pts:
            h, r, e = map(np.array, zip(*pts))
            ax.errorbar(h, r, yerr=e, marker="o", ms=4, capsize=2, label=f"v = {w:g} v*")
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel(r"layer thickness $h_0$ ($\gamma/G$)")
    ax.set_ylabel(r"$\Delta\theta_{\rm nonlinear} / \Delta\theta_{\rm linear}$ (advancing)")
    ax.set_title(f"{scenes[0].attrs['name'].rsplit('-thickness', 1)[0]}: nonlinear over linear layer theory", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = Path(args.output) / f"{Path(args.run).stem}-ratio.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
