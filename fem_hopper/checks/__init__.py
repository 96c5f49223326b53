"""Studies that run a case again to measure what a 2D run's loads depend on.

Lives here: the comparison of two runs' wall segment forces (:mod:`.runs`), the
discharge viscosity's effect on a run and the run's own branch noise
(:mod:`.regularisation`, ``--check-regularisation``), and the mesh's effect
(:mod:`.mesh`, ``--check-mesh``).

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.case`,
:mod:`fem_hopper.post`, :mod:`fem_hopper.run`; never the writers or the
command line.
"""

from .mesh import default_density_summary, default_density_words, mesh_line, refined_mesh_effect
from .regularisation import (
    CONTROL_FACTOR,
    CRITERION,
    STEPS_FACTOR,
    checks_viscosity,
    effect_line,
    half_viscosity_effect,
    increments_control,
    regularisation_summary,
)
from .runs import force_change, noise_ratio, segment_normal_forces

__all__ = ["CONTROL_FACTOR", "CRITERION", "STEPS_FACTOR", "checks_viscosity", "default_density_summary",
           "default_density_words", "effect_line",
           "force_change", "half_viscosity_effect", "increments_control", "mesh_line",
           "noise_ratio", "refined_mesh_effect", "regularisation_summary",
           "segment_normal_forces"]
