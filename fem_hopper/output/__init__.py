"""The files of a run and what it says on stderr while it goes.

Lives here: the output contract's writer (:mod:`.writer`: summary.json,
history.csv, profiles.csv, axis.csv, wall_forces.csv, the output folder), the
VTU/PVD files for ParaView (:mod:`.vtk`), the PNG plots (:mod:`.plots`) and the
progress lines (:mod:`.progress`). Units: SI columns and the paper's normalised
``_bar`` ones; compression positive.

May import: :mod:`fem_hopper.state`, :mod:`fem_hopper.case`,
:mod:`fem_hopper.theory`, :mod:`fem_hopper.post`; never a model or the solver
(the writers know nothing of how a State was computed).
"""
