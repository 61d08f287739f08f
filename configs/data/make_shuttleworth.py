"""Writes pdms-water-shuttleworth-synthetic.csv: the liquid angle theta and the solid's opening angle
theta_s of water on PDMS with a Shuttleworth effect on both surfaces (configs/pdms-water-shuttleworth.toml,
SL = [0.0536, 0.0044, 0.3] N/m), made by the nonlinear solver itself (the model `softridge fit` uses,
softridge_cli.fitting.Model) at 8 speeds a direction over 3e-7 ... 1e-4 m/s, advancing and receding,
with Gaussian noise of 0.3 deg on theta and 0.5 deg on theta_s (seed 3). Synthetic data for
`make fit-shuttleworth`, not measurements.
Usage: python configs/data/make_shuttleworth.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from softridge_cli.fitting import Model, current_value, free_parameters
from softridge_cli.scene import load_scenes

HERE = Path(__file__).resolve().parent
SCENE = HERE.parent / "pdms-water-shuttleworth.toml"
THETA_NOISE_DEG, THETA_S_NOISE_DEG = 0.3, 0.5
KEYS = ["surface.SL[1]", "surface.SL[2]"]


def main() -> None:
    (scene,) = load_scenes(SCENE)
    params = free_parameters(scene, KEYS)
    truth = [current_value(scene, k) for k in KEYS]
    speeds = np.geomspace(3e-7, 1e-4, 8)
    v = np.concatenate([speeds, -speeds])
    got = Model(SCENE.read_text(encoding="utf-8"), str(SCENE), [], params).lines(truth, v)
    rng = np.random.default_rng(3)
    theta = np.degrees(got["theta"]) + THETA_NOISE_DEG * rng.standard_normal(v.size)
    theta_s = np.degrees(got["theta_s"]) + THETA_S_NOISE_DEG * rng.standard_normal(v.size)
    lines = ["# SYNTHETIC data, not measurements: water on PDMS with a Shuttleworth effect on both surfaces",
             "# (configs/pdms-water-shuttleworth.toml: n = 0.58, G = 390 Pa, tau = 0.54 s, SV = [0.035, 0.007, 0.1],",
             "# SL = [0.0536, 0.0044, 0.3] N/m), theta and theta_s of the nonlinear solver plus Gaussian noise of",
             f"# {THETA_NOISE_DEG} deg (theta) and {THETA_S_NOISE_DEG} deg (theta_s), seed 3; written by "
             "configs/data/make_shuttleworth.py.",
             "# v in m/s (negative: receding), angles and their errors in degrees.",
             "v,theta,theta_error,theta_s,theta_s_error"]
    lines += [f"{a:.6e},{b:.4f},{THETA_NOISE_DEG},{c:.4f},{THETA_S_NOISE_DEG}" for a, b, c in zip(v, theta, theta_s)]
    (HERE / "pdms-water-shuttleworth-synthetic.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
