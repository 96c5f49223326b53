"""``fem-hopper mesh CASE [-o FILE] [--h H] [--half]``: a structured triangular mesh of
the case's hopper, in gmsh 2.2 format.
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..case import load_case, read_toml
from ..wedge.mesh import wedge_mesh_for_case, write_mesh
from .common import err


def main(args):
    """``fem-hopper mesh``: write the case's mesh; the exit status."""
    # the case's own [model] mesh may be the file this makes: it need not exist
    case = load_case(args.case, mesh_file=False)
    if args.h is not None and not args.h > 0:
        return err(f"--h {args.h:g} is not > 0 (element size in metres)")
    named = (read_toml(Path(args.case)).get("model") or {}).get("mesh")
    if named is not None and not isinstance(named, str):
        return err(f"{args.case}: [model] mesh = {named!r} is not a string (a .msh path)")
    if args.output is None and not named:
        return err(f"{args.case} names no [model] mesh: give the file to write with -o FILE")
    # a named mesh is relative to the case file, as the run reads it
    out = Path(args.output) if args.output is not None else Path(args.case).parent / named
    if out.suffix != ".msh":
        return err(f"-o {out} does not end in .msh (gmsh format)")
    if out.exists() and not args.force:
        return err(f"-o {out} exists (use --force to overwrite)")
    out.parent.mkdir(parents=True, exist_ok=True)
    mesh = wedge_mesh_for_case(case, args.h, args.half)
    write_mesh(mesh, out)
    ntri = len(mesh.cells_dict["triangle"])
    print(f"{out}: {ntri} triangles, {len(mesh.points)} vertices, boundaries "
          f"{', '.join(n for n in mesh.field_data if n != 'hopper')}", file=sys.stderr)
    return 0
