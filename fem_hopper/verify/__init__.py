"""The verification suite: the FE models against independent references.

``fem-hopper verify --out DIR [--quick]``; see :mod:`fem_hopper.verify.suite`.
"""
