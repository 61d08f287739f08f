"""The nonlinear solver (docs/model.md, "The model"), one module per concept:

- ``periodic``: the line pair on a periodic FFT grid with explicit jumps (constant tensions and the
  Shuttleworth effect), Newton–Krylov, continuation in the parameters;
- ``balance``: the contact line's conditions and the surface stresses Υ(ε), for both discretisations;
- ``estimates``: the powers of Δ and 1/R in that grid's errors and the fits that remove them;
- ``isolated``: isolated-line limits from ladders of line pairs (tail correction, R → ∞, Δ → 0);
- ``continuation``: the order of a sweep's speeds and the retries of a failed speed, for both;
- ``discretisation``: the two discretisations behind one interface (`PeriodicLinePairs`,
  `GradedIsolatedLine`): domains, solvers, points, refinement, cost; one solve's `SolveResult`;
- ``graded`` (a package, a module per concept): an isolated line solved directly in real space on a
  mesh graded geometrically towards the line, with product integration of the travelling-wave
  kernel: no tail model, no drop ladder.
"""

from .balance import *  # noqa: F401,F403
from .discretisation import *  # noqa: F401,F403
from .balance import _sides  # noqa: F401
from .continuation import *  # noqa: F401,F403
from .continuation import _attempt  # noqa: F401
from .estimates import *  # noqa: F401,F403
from .isolated import *  # noqa: F401,F403
from .isolated import _root_gap  # noqa: F401
from .periodic import *  # noqa: F401,F403
from .periodic import _homotopy  # noqa: F401
