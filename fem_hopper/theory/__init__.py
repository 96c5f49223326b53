"""Closed-form and semi-analytic references: what a case gives before any FE run.

Lives here: the paper's slice theory (:mod:`.slice_theory` with its elastic and
plastic zones, stage 2 vectorised in :mod:`.stage2`, the deformation-theory
variant), the theory run as a model that yields States (:mod:`.model`), the
EN 1991-4 design-code loads (:mod:`.en1991`), the radial stress field
(:mod:`.radial`) and the flow pattern its kinematics gives (:mod:`.kinematics`),
and :func:`derived`, the quantities ``check`` and ``summary.json`` show. Normalised units, compression
positive.

May import: :mod:`fem_hopper.errors`, :mod:`fem_hopper.state`,
:mod:`fem_hopper.case`; never the FE models, the driver or the writers.
"""

from .derived import derived
from .en1991 import en_loads, en_profiles
from .model import key_results, recorded_steps, run_theory, state_of
from .slice_theory import SliceTheory

__all__ = ["SliceTheory", "derived", "en_loads", "en_profiles", "key_results",
           "recorded_steps", "run_theory", "state_of"]
