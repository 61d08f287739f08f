"""The table of the stress scenes (`make stress`): per scene, how many points converged, were refused
(no solution) or failed (not converged, error, timeout), and why; the worst relative error estimate
of the converged points. Usage: python benchmarks/stress_table.py runs/stress/*.h5
"""

from __future__ import annotations

import re
import sys

import numpy as np

from softridge_cli.results import Status
from softridge_cli.runfile import read_run


def reason(message: str) -> str:
    """A message without its numbers' details, to group alike failures."""
    text = re.sub(r"\s*\(v = [^)]*\)$", "", message)
    text = re.sub(r"; also failed from the static state.*", " (retries failed)", text)
    text = re.sub(r"error estimate .*?: (.*?); raise solver.tolerance.*", r"estimate above tolerance: \1", text)
    text = re.sub(r"(?<![\w.])-?\d+\.\d+(e[+-]?\d+)?|(?<![\w.])-?\d+e[+-]?\d+|(?<![\w.(])\d{2,}", "#", text)
    text = re.sub(r"(take|iteration) \d+ ", r"\1 # ", text)
    return text


def main(paths: list[str]) -> None:
    print("| scene | points | converged | refused | failed | worst estimate (converged) | why not |")
    print("|---|---|---|---|---|---|---|")
    for path in paths:
        _, scenes = read_run(path)
        for s in scenes:
            st = s.status
            ok = st == int(Status.CONVERGED)
            refused = st == int(Status.NO_SOLUTION)
            rel = [s.front["delta_theta_error"][i] / abs(s.front["delta_theta"][i])
                   for i in np.flatnonzero(ok) if s.velocity[i] != 0.0]
            why = sorted({reason(m) for m, c in zip(s.message, ok) if not c})
            print(f"| {s.name} | {st.size} | {ok.sum()} | {refused.sum()} | {(~ok & ~refused).sum()} | "
                  f"{max(rel):.1e} | {'; '.join(why) or '–'} |" if rel else
                  f"| {s.name} | {st.size} | {ok.sum()} | {refused.sum()} | {(~ok & ~refused).sum()} | – | "
                  f"{'; '.join(why) or '–'} |")


if __name__ == "__main__":
    main(sys.argv[1:])
