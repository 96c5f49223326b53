"""A validated case file: the immutable :class:`Case` every later piece takes.

Lives here: the schema of the case file, one table of every key with its type,
default, allowed range and meaning, and the reference generated from it
(:mod:`.schema`); the reader that validates a parsed TOML case against it, the
:class:`Case` with its derived quantities, and the loaders (:mod:`.validate`).
SI units, angles in degrees, compression positive.

May import: :mod:`fem_hopper.errors` only.
"""

from .schema import (
    LINEAR_SOLVERS,
    MODEL_KINDS,
    REQUIRED,
    SCHEMA,
    SHAPES,
    TOP_LEVEL,
    schema_reference,
)
from .validate import (
    DEFAULT_U1_BAR_MAX,
    Case,
    case_from_dict,
    load_case,
    read_toml,
    with_overrides,
)

__all__ = ["DEFAULT_U1_BAR_MAX", "LINEAR_SOLVERS", "MODEL_KINDS", "REQUIRED", "SCHEMA", "SHAPES",
           "TOP_LEVEL", "Case", "case_from_dict", "load_case", "read_toml", "schema_reference",
           "with_overrides"]
