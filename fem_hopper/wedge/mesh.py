"""Triangular meshes of the plane wedge hopper, with named boundaries (meshio, gmsh 2.2).

The trapezoid |x| <= z tan(theta_w), z1 <= z <= z2 (z up from the apex), or its
right half 0 <= x <= z tan(theta_w). A structured triangulation of the unit
square is mapped onto it: the width shrinks towards the outlet with z, and the
rows are graded in z towards the outlet, so the elements are smallest at the
outlet corner. Boundaries: ``wall``, ``outlet``, ``surface`` and, for a half
model, ``axis``; the triangles are the physical surface ``hopper``.
:func:`load_mesh` reads a case's mesh (or generates one) for the 2D model and
refuses, by name, a file without triangles or without the boundaries it needs.

Example
-------
>>> from fem_hopper.wedge.mesh import wedge_mesh
>>> m = wedge_mesh(theta_w=30.0, z1=1.0, z2=5.0, h=0.5, half=True)
>>> sorted(m.field_data)
['axis', 'hopper', 'outlet', 'surface', 'wall']
"""

from __future__ import annotations

import contextlib
import io
import math
import tempfile
from pathlib import Path

import meshio
import numpy as np
from skfem import MeshTri

from ..case import Case

TAGS = {"wall": 1, "outlet": 2, "surface": 3, "axis": 4, "hopper": 10}
# first row height relative to a uniform row: rows grow linearly from the outlet
OUTLET_ROW_FRACTION = 0.4


def _rows(z1, z2, n):
    """n + 1 row heights from z1 to z2, the first row OUTLET_ROW_FRACTION of uniform."""
    t = np.linspace(0.0, 1.0, n + 1)
    a = OUTLET_ROW_FRACTION
    return z1 + (z2 - z1) * (a * t + (1 - a) * t * t)


def _triangles(nx, nz):
    """Two triangles per cell of an (nx, nz) grid, diagonals alternating (no bias)."""
    i, j = np.meshgrid(np.arange(nx), np.arange(nz), indexing="ij")
    i, j = i.ravel(), j.ravel()
    n00 = j * (nx + 1) + i
    n10, n01, n11 = n00 + 1, n00 + nx + 1, n00 + nx + 2
    flip = (i + j) % 2 == 1
    a = np.where(flip[:, None], np.c_[n00, n10, n01], np.c_[n00, n10, n11])
    b = np.where(flip[:, None], np.c_[n10, n11, n01], np.c_[n00, n11, n01])
    return np.vstack([a, b])


def wedge_mesh(theta_w: float, z1: float, z2: float, h: float,
               half: bool = False) -> meshio.Mesh:
    """A meshio.Mesh of the hopper with element size about ``h`` at mid-height."""
    tan_w = math.tan(math.radians(theta_w))
    z_mid = 0.5 * (z1 + z2)
    width = z_mid * tan_w * (1 if half else 2)
    nx = max(2, math.ceil(width / h))
    nz = max(2, math.ceil((z2 - z1) / h))
    z = _rows(z1, z2, nz)
    s = np.linspace(0.0, 1.0, nx + 1) if half else np.linspace(-1.0, 1.0, nx + 1)
    S, Z = np.meshgrid(s, z)                      # (nz + 1, nx + 1), row-major in z
    X = S * Z * tan_w
    points = np.c_[X.ravel(), Z.ravel(), np.zeros(X.size)]
    tri = _triangles(nx, nz)
    # orient counter-clockwise
    p = points[:, :2]
    a, b = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    area = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    tri[area < 0] = tri[area < 0][:, [0, 2, 1]]
    idx = np.arange((nz + 1) * (nx + 1)).reshape(nz + 1, nx + 1)
    lines, tags = [], []

    def edge(nodes, name):
        lines.append(np.c_[nodes[:-1], nodes[1:]])
        tags.append(np.full(len(nodes) - 1, TAGS[name]))

    edge(idx[0, :], "outlet")
    edge(idx[-1, :], "surface")
    edge(idx[:, -1], "wall")
    edge(idx[:, 0], "axis" if half else "wall")
    lines, tags = np.vstack(lines), np.concatenate(tags)
    names = ["wall", "outlet", "surface"] + (["axis"] if half else [])
    field_data = {n: np.array([TAGS[n], 1]) for n in names}
    field_data["hopper"] = np.array([TAGS["hopper"], 2])
    phys = [np.full(len(tri), TAGS["hopper"]), tags]
    return meshio.Mesh(points, [("triangle", tri), ("line", lines)],
                       cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
                       field_data=field_data)


def write_mesh(mesh: meshio.Mesh, path) -> None:
    """gmsh 2.2 ASCII: read by gmsh, ParaView (through meshio) and skfem."""
    meshio.write(str(path), mesh, file_format="gmsh22", binary=False)


def wedge_mesh_for_case(case, h: float | None = None, half: bool = True) -> meshio.Mesh:
    """The case's hopper in metres; h defaults to (z2 - z1)/24. A cone's is always the
    half: its axisymmetric model's meridian half plane r >= 0."""
    h = (case.z2 - case.z1) / 24 if h is None else h
    return wedge_mesh(case.theta_w, case.z1, case.z2, h, half or case.shape == "cone")


def element_size_ratio(mesh: MeshTri, case: Case) -> float:
    """The mesh's element size over the default's, h = (z2 - z1)/24: the square root
    of the default mesh's triangle count over this one's on the same (half or whole)
    wedge, both graded alike; 0.5 for a mesh of half the default element size."""
    half = bool(mesh.p[0].min() > -1e-9)
    default = wedge_mesh_for_case(case, half=half)
    return math.sqrt(len(default.cells_dict["triangle"]) / mesh.t.shape[1])


# a mesh fits its case where its outlet, surface and wall lie within this fraction of
# the hopper's height (z2 - z1) of the case's: gmsh and `fem-hopper mesh` put their
# nodes on the geometry to round-off, a mesh for another hopper misses by far more
FIT_TOLERANCE = 1e-3


def _read(path):
    """meshio.Mesh of a gmsh file, or a ValueError that names the file and says in
    words what is wrong with it (meshio's own messages speak of arrays and codecs)."""
    path = Path(path)
    if path.suffix != ".msh":
        raise ValueError(f"mesh {path} is not a gmsh .msh file (the 2D model reads gmsh "
                         "meshes with named physical groups)")
    if path.stat().st_size == 0:
        raise ValueError(f"mesh {path} is empty")
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            raw = meshio.read(str(path), file_format="gmsh")
    # meshio raises anything from IndexError to a codec error, and exits (SystemExit)
    # on a file it cannot parse at all
    except (Exception, SystemExit) as exc:  # noqa: BLE001 (see above)
        raise ValueError(f"mesh {path} cannot be read as a gmsh file: it is truncated, "
                         f"corrupt or not a mesh ({type(exc).__name__})") from None
    if not any(c.type == "triangle" and len(c.data) for c in raw.cells):
        # gmsh keeps only the elements of physical groups, so a mesh saved without a
        # physical surface has its boundary lines and no triangles
        found = ", ".join(sorted({c.type for c in raw.cells})) or "none"
        raise ValueError(f"mesh {path} has no triangles (cells found: {found}); gmsh "
                         "saves only the elements of physical groups: add a physical "
                         "surface for the hopper")
    return raw


def _quiet_load(path):
    """MeshTri of a gmsh file (checked by :func:`_read` first), without the blank
    line meshio's gmsh reader prints."""
    _read(path)
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            return MeshTri.load(str(path))
        # skfem's tag parsing fails in its own ways on a mesh meshio could read
        except Exception as exc:  # noqa: BLE001
            raise ValueError(f"mesh {path} cannot be read as a triangle mesh with "
                             f"boundaries ({type(exc).__name__}: {exc})") from None


def misfit(mesh: MeshTri, case: Case) -> str:
    """How a mesh in metres misses the case's hopper ("" when it fits).

    The mesh has a ``wall`` boundary (:func:`load_mesh` checks the names first).
    The outlet and surface heights must be z1 and z2, every wall node on
    |x| = z tan(theta_w), and the mesh either the whole wedge (symmetric about x = 0)
    or its right half (nothing left of the axis x = 0), each within
    ``FIT_TOLERANCE (z2 - z1)``.
    """
    tol = FIT_TOLERANCE * (case.z2 - case.z1)
    x, z = mesh.p
    out = []
    if abs(z.min() - case.z1) > tol or abs(z.max() - case.z2) > tol:
        out.append(f"z from {z.min():.4g} to {z.max():.4g} m against z1 = {case.z1:g}, "
                   f"z2 = {case.z2:g} m")
    wall = np.unique(mesh.facets[:, mesh.boundaries["wall"]])
    tan_w = math.tan(math.radians(case.theta_w))
    off = np.abs(np.abs(x[wall]) - z[wall] * tan_w)
    if off.max() > tol:
        angle = np.degrees(np.median(np.arctan2(np.abs(x[wall]), z[wall])))
        out.append(f"its wall at {angle:.3g} deg against theta_w = {case.theta_w:g} deg")
    elif x.min() < -tol and abs(x.min() + x.max()) > tol:
        out.append(f"x from {x.min():.4g} to {x.max():.4g} m: neither the whole wedge nor "
                   "its right half")
    if not out:
        return ""
    return (f"it does not fit the case's hopper: {'; '.join(out)} (tolerance "
            f"{FIT_TOLERANCE:g} of z2 - z1 = {tol:.3g} m); make one for this case with "
            "fem-hopper mesh CASE")


def load_mesh(case: Case, h: float | None = None, half: bool = True) -> MeshTri:
    """The case's mesh in normalised coordinates: ``[model] mesh`` or a generated one.

    A file is refused (ValueError naming it) when it cannot be read, lacks a
    boundary the model needs, or does not fit the case (:func:`misfit`). A cone's
    mesh is its meridian half plane r = x >= 0, whose axis is a boundary: the
    generated one is always the half, and a whole-width file is refused.
    """
    if case.mesh:
        mesh = _quiet_load(case.mesh)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "wedge.msh"
            write_mesh(wedge_mesh_for_case(case, h, half), path)
            mesh = _quiet_load(str(path))
    names = {n for n in (mesh.boundaries or {}) if isinstance(n, str)}
    # a half model (nothing left of x = 0) needs its symmetry axis as a boundary
    needed = ["wall", "outlet", "surface"] + (["axis"] if mesh.p[0].min() > -1e-9 else [])
    missing = [n for n in needed if n not in names]
    if missing:
        found = ", ".join(sorted(names)) or "none"
        raise ValueError(f"mesh {case.mesh or '<generated>'} has no boundary named "
                         f"'{missing[0]}' (boundaries found: {found}; needs wall, outlet, "
                         "surface and, for a half model, axis)")
    problem = misfit(mesh, case)
    if not problem and case.shape == "cone" and mesh.p[0].min() < -1e-9:
        problem = (f"x reaches {mesh.p[0].min():.4g} m, but a cone's mesh is its meridian "
                   "half plane r = x >= 0 with the axis as a boundary; make one with "
                   "fem-hopper mesh CASE")
    if problem:
        raise ValueError(f"mesh {case.mesh or '<generated>'}: {problem}")
    return mesh.scaled(1.0 / case.z1) if case.z1 != 1.0 else mesh
