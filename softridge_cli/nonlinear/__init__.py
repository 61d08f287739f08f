"""The nonlinear solver (MODEL.md sections 3–6), one module per concept:

- ``periodic``: the line pair on a periodic FFT grid with explicit jumps (constant tensions and the
  Shuttleworth effect), Newton–Krylov, continuation in the parameters;
- ``estimates``: the powers of Δ and 1/R in that grid's errors and the fits that remove them;
- ``isolated``: isolated-line limits from ladders of line pairs (tail correction, R → ∞, Δ → 0),
  chains of speeds, retries;
- ``graded``: an isolated line solved directly in real space on a mesh graded geometrically towards
  the line, with product integration of the travelling-wave kernel: no tail model, no drop ladder;
- ``critical``: the speed where a line's travelling wave stops existing.
"""

from .estimates import *  # noqa: F401,F403
from .isolated import *  # noqa: F401,F403
from .isolated import _attempt, _root_gap  # noqa: F401
from .periodic import *  # noqa: F401,F403
from .periodic import _homotopy, _sides  # noqa: F401
