"""What every command of the command line shares: the one-line error."""

from __future__ import annotations

import sys
from pathlib import Path


def err(msg, code=2):
    """Print ``error: msg`` on stderr and return the exit status (2: bad input)."""
    print(f"error: {msg}", file=sys.stderr)
    return code


def mesh_argument(mesh):
    """Why a --mesh path cannot be a mesh ("" when it is a file)."""
    return "" if Path(mesh).is_file() else f"--mesh {mesh} is not a readable file"
