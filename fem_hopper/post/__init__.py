"""What is read off converged States: wall forces, transitions, key results.

Lives here: the normal and tangential force on equal wall segments of a State
(:mod:`.wall_forces`), the transitions read off FE samples (:mod:`.estimators`:
the outlet's yield gap, the switch) and the slice theory's key results read off a
1D run's States (:mod:`.key_results`). Normalised units, compression positive.

May import: :mod:`fem_hopper.state`; nothing that runs a model.
"""

from .estimators import at_outlet, at_switch, u1_first_passive
from .key_results import FEKeyResults
from .wall_forces import SEGMENTS, segment_forces, segment_means, wall_forces, wall_totals

__all__ = [
           "SEGMENTS",
           "FEKeyResults",
           "at_outlet",
           "at_switch",
           "segment_forces",
           "segment_means",
           "u1_first_passive",
           "wall_forces",
           "wall_totals",
]
