"""A half-wedge mesh for the 2D model made with gmsh's own Python API.

The unstructured alternative to ``fem-hopper mesh``: the trapezoid 0 <= x <= z
tan(theta_w), z1 <= z <= z2 (metres, z up from the apex), with the physical lines
the model needs, ``wall``, ``outlet``, ``surface`` and ``axis``, and the physical
surface ``hopper``. gmsh keeps only the elements of physical groups, so without
the surface the file would hold no triangles (the model then says so). Written as
gmsh 2.2 ASCII, which the model reads through meshio; element size ``h`` at the
free surface, ``h * outlet_ratio`` at the outlet.

    pip install gmsh
    python meshes/make_wedge_gmsh.py --case examples/wedge2d.toml -o wedge.msh
    fem-hopper run examples/wedge2d.toml --mesh wedge.msh --out results/gmsh

``--case CASE`` takes the hopper's theta_w, z1 and z2 from the case file, so that the
mesh fits it (the 2D model refuses a mesh that does not); without it the geometry is
``--theta-w``, ``--z1`` and ``--z2`` (30 deg, 1 m, 5 m).
"""

import argparse
import math
import sys

import gmsh

TAGS = {"wall": 1, "outlet": 2, "surface": 3, "axis": 4, "hopper": 10}


def make(theta_w, z1, z2, h, path, outlet_ratio=0.4):
    """Write the half-wedge mesh to ``path``; returns the number of triangles."""
    t = math.tan(math.radians(theta_w))
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("wedge")
        geo = gmsh.model.geo
        ho = h * outlet_ratio
        p = [geo.addPoint(0.0, z1, 0.0, ho), geo.addPoint(z1 * t, z1, 0.0, ho),
             geo.addPoint(z2 * t, z2, 0.0, h), geo.addPoint(0.0, z2, 0.0, h)]
        lines = {"outlet": geo.addLine(p[0], p[1]), "wall": geo.addLine(p[1], p[2]),
                 "surface": geo.addLine(p[2], p[3]), "axis": geo.addLine(p[3], p[0])}
        loop = geo.addCurveLoop([lines[k] for k in ("outlet", "wall", "surface", "axis")])
        surface = geo.addPlaneSurface([loop])
        geo.synchronize()
        for name, line in lines.items():
            gmsh.model.addPhysicalGroup(1, [line], tag=TAGS[name], name=name)
        gmsh.model.addPhysicalGroup(2, [surface], tag=TAGS["hopper"], name="hopper")
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))
        _, tags, _ = gmsh.model.mesh.getElements(2)
        return sum(len(x) for x in tags)
    finally:
        gmsh.finalize()


# the default element size at the surface, as a fraction of the hopper's height
H_FRACTION = 0.0375
DEFAULTS = {"theta_w": 30.0, "z1": 1.0, "z2": 5.0}


def _geometry(args):
    """theta_w, z1, z2, h from --case or the geometry flags (not both)."""
    flags = {k: getattr(args, k) for k in ("theta_w", "z1", "z2")}
    if args.case:
        given = [k for k, v in flags.items() if v is not None]
        if given:
            print(f"error: --case {args.case} gives the geometry: no "
                  f"--{given[0].replace('_', '-')} with it", file=sys.stderr)
            sys.exit(2)
        from fem_hopper.case import load_case
        from fem_hopper.errors import CaseError
        try:
            case = load_case(args.case, mesh_file=False)
        except CaseError as exc:
            print(f"error: {exc}", file=sys.stderr)
            sys.exit(2)
        flags = {"theta_w": case.theta_w, "z1": case.z1, "z2": case.z2}
    else:
        flags = {k: DEFAULTS[k] if v is None else v for k, v in flags.items()}
    h = args.h if args.h is not None else H_FRACTION * (flags["z2"] - flags["z1"])
    if not h > 0:
        print(f"error: --h {h:g} is not > 0 (element size in metres)", file=sys.stderr)
        sys.exit(2)
    return flags["theta_w"], flags["z1"], flags["z2"], h


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", help="a case file: the mesh takes its theta_w, z1 and z2 "
                    "(then no geometry flags)")
    ap.add_argument("--theta-w", type=float, help="wall angle [deg] (default 30)")
    ap.add_argument("--z1", type=float, help="apex to outlet [m] (default 1)")
    ap.add_argument("--z2", type=float, help="apex to free surface [m] (default 5)")
    ap.add_argument("--h", type=float, help="element size at the surface [m] "
                    f"(default {H_FRACTION:g} (z2 - z1))")
    ap.add_argument("-o", "--output", default="wedge_gmsh.msh")
    args = ap.parse_args()
    theta_w, z1, z2, h = _geometry(args)
    n = make(theta_w, z1, z2, h, args.output)
    print(f"{args.output}: {n} triangles (theta_w {theta_w:g} deg, z1 {z1:g} m, "
          f"z2 {z2:g} m, h {h:g} m)")


if __name__ == "__main__":
    main()
