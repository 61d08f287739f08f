"""Writes pdms-water-synthetic.csv: contact angles of water on the PDMS gel of configs/pdms-water.toml
made by the linear theory at Upsilon_s = 27 mN/m, theta_eq = 105 deg, with 0.3 deg of Gaussian noise
(seed 1), advancing and receding, 1e-8 ... 3e-5 m/s. Synthetic data for `make fit`, not measurements.
And pdms-rheometry-synthetic.csv: G', G'' of that gel's power law (G = 390 Pa, tau = 0.54 s, n = 0.58)
at 5 frequencies a decade over 1e-3 ... 1e3 rad/s with 1 % of log-normal noise (seed 2), for
`softridge rheology` and the scene configs/pdms-water-table.toml.
Usage: python configs/data/make_synthetic.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from softridge_cli.linear import LinearTheory
from softridge_cli.rheology import power_law_moduli
from softridge_cli.scene import load_scenes
from softridge_cli.sweep import linear_problem

HERE = Path(__file__).resolve().parent
NOISE_DEG = 0.3


def main() -> None:
    (scene,) = load_scenes(HERE.parent / "pdms-water.toml")
    theory = LinearTheory(linear_problem(scene))
    rng = np.random.default_rng(1)
    speeds = np.geomspace(1e-8, 3e-5, 12)
    rows = []
    for v in np.concatenate([speeds, -speeds]):
        theta = math.degrees(scene.theta_eq + theory.delta_theta(v / scene.v_star).value)
        rows.append((v, theta + NOISE_DEG * rng.standard_normal()))
    lines = ["# SYNTHETIC data, not measurements: the linear theory for water on PDMS (configs/pdms-water.toml:",
             "# n = 0.58, G = 390 Pa, tau = 0.54 s) at Upsilon_s = 27 mN/m and theta_eq = 105 deg, plus 0.3 deg of",
             "# Gaussian noise (seed 1); written by configs/data/make_synthetic.py. v in m/s (negative: receding),",
             "# theta and theta_error in degrees.",
             "v,theta,theta_error"]
    lines += [f"{v:.6e},{t:.4f},{NOISE_DEG}" for v, t in rows]
    (HERE / "pdms-water-synthetic.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")

    rng = np.random.default_rng(2)
    omega = np.geomspace(1e-3, 1e3, 31)
    g1, g2 = power_law_moduli(omega, scene.G, scene.tau, scene.n)
    g1, g2 = (g * np.exp(0.01 * rng.standard_normal(omega.size)) for g in (g1, g2))
    lines = ["# SYNTHETIC data, not measurements: G', G'' of the power-law gel of configs/pdms-water.toml",
             "# (G = 390 Pa, tau = 0.54 s, n = 0.58) with 1 % log-normal noise (seed 2); written by",
             "# configs/data/make_synthetic.py. omega in rad/s, G1 = G' and G2 = G'' in Pa.",
             "omega,G1,G2"]
    lines += [f"{w:.6e},{a:.6e},{b:.6e}" for w, a, b in zip(omega, g1, g2)]
    (HERE / "pdms-rheometry-synthetic.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
