"""The verification suite: the FE models against independent references.

Lives here: ``fem-hopper verify --out DIR [--quick]`` (:mod:`.suite`), one module
per check (constitutive law, elastic and plastic 1D against the slice theory,
Newton convergence, dilatancy, the paper's figures, the plane-strain element, the
radial stress field, the conical hopper, the axisymmetric elastic checks),
the thresholds and row records (:mod:`.rows`) and the report (:mod:`.report`).

May import: everything but :mod:`fem_hopper.cli`.
"""
