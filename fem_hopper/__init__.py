"""fem-hopper: wall pressure in a plane wedge hopper during filling and discharge.

Slice theory (Sielamowicz & Mroz) and a 1D finite-element model with a
Mohr-Coulomb return map. Compression is positive throughout.
"""

__version__ = "0.1.0"
