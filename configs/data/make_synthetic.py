"""Writes pdms-water-synthetic.csv: contact angles of water on the PDMS gel of configs/pdms-water.toml
made by the linear theory at Upsilon_s = 27 mN/m, theta_eq = 105 deg, with 0.3 deg of Gaussian noise
(seed 1), advancing and receding, 1e-8 ... 3e-5 m/s. Synthetic data for `make fit`, not measurements.
Usage: python configs/data/make_synthetic.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from softridge_cli.linear import LinearTheory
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


if __name__ == "__main__":
    main()
