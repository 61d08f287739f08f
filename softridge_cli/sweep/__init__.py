"""Velocity sweeps: turn a :class:`~softridge_cli.scene.Scene` into solver problems, cut them into
tasks, run them and assemble a scene's run.

- :mod:`.problems`: a scene's solver problems (substrate, linear problem, the nonlinear
  discretisation, the kernel's thickness);
- :mod:`.tasks`: tasks, the units of work, and the cut of a scene's speeds into continuation chains;
- :mod:`.solving`: running one task (the solvers a worker keeps, each speed refined to the tolerance
  by one loop for every discretisation);
- :mod:`.assembly`: a scene's run from its tasks' records, and a whole scene in one process.

The package knows the physics' entry points but nothing of files or the terminal; progress is
reported through an optional callback. It asks the nonlinear discretisation of a scene
(:func:`discretisation_of`) for everything that differs between the periodic ladder and the graded
mesh; the refinement caps (``GRADED_MAX_BYTES`` …) live in :mod:`softridge_cli.nonlinear.discretisation`,
where they are read.
"""

from .assembly import Progress, SceneRun, TaskRecord, assemble, follow, record_task, run_scene
from .problems import (discretisation_of, discretisations_of, kernel_substrate, kernel_thickness, linear_problem,
                       profile_grid, substrate_of)
from .solving import Event, SolverCache, run_task, to_tolerance
from .tasks import (LINE_CHAIN, LINEAR_CHUNK, STATIC_PARTS, ChainWork, Task, chain_cut, plan, plan_scene,
                    static_parts)

__all__ = ["ChainWork", "Event", "LINEAR_CHUNK", "LINE_CHAIN", "Progress", "STATIC_PARTS", "SceneRun",
           "SolverCache", "Task", "TaskRecord", "assemble", "chain_cut", "discretisation_of", "discretisations_of",
           "follow", "kernel_substrate", "kernel_thickness", "linear_problem", "plan", "plan_scene", "profile_grid",
           "record_task", "run_scene", "run_task", "static_parts", "substrate_of", "to_tolerance"]
