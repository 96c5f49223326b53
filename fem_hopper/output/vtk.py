"""The VTU/PVD files of a run, for ParaView: one VTU per recorded State, the 2D wall
as its own polyline (the two joined by a multiblock .vtm, blocks ``hopper`` and
``wall``), and the collection (``fields.pvd``) with u1_bar as time.

Compression positive in every field; ``stress_tension_positive`` is the same tensor
negated, for ParaView's tensor filters. Fields without ``_bar`` are SI (m, Pa).

Example
-------
The 2D wall's file sits beside its state's:

>>> from fem_hopper.output.vtk import wall_vtu_name
>>> wall_vtu_name("fields/state_0003.vtu").as_posix()
'fields/wall_0003.vtu'
"""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np

# the 1D zone labels as numbers, for a VTU's point data
ZONE_CODES = {"elastic": 0, "passive": 1, "active": 2}


def write_vtu(path, case, state, cols):
    """A line mesh along z (x = y = 0) with the profile fields ``cols`` (name ->
    values at ``state.z_bar``: :func:`fem_hopper.output.writer.wall_values`) as point data,
    or for the 2D model its triangles with the whole-domain fields (dimensional and
    _bar; ``cols`` unused)."""
    if state.fields is not None:
        return _write_vtu_2d(path, case, state.fields)
    n = len(state.z_bar)
    points = np.zeros((n, 3))
    points[:, 2] = cols["z"]
    cells = [("line", np.column_stack([np.arange(n - 1), np.arange(1, n)]))]
    data = {k: np.asarray(v, dtype=float) for k, v in cols.items()}
    data["zone"] = np.array([ZONE_CODES[z] for z in state.zone], dtype=float)
    if state.plastic_strain is not None:
        data["plastic_strain"] = np.asarray(state.plastic_strain, dtype=float)
    meshio.write(str(path), meshio.Mesh(points, cells, point_data=data))


def _write_vtu_2d(path, case, fields):
    sc, dsc = case.stress_scale, case.displacement_scale
    data = {}
    for name, v in fields["point_data"].items():
        v = np.asarray(v, dtype=float)
        if name == "plastic_strain":
            data[name] = v
            continue
        scale = dsc if name == "displacement" else sc
        data[name] = v * scale
        data[name + "_bar"] = v
        if name == "stress":
            # ParaView's tensor filters take tension positive: the same tensor, negated
            data["stress_tension_positive"] = -v * scale
    cells = {k: [np.asarray(v, dtype=float)] for k, v in fields.get("cell_data", {}).items()}
    meshio.write(str(path), meshio.Mesh(np.asarray(fields["points"]) * case.z1,
                                        fields["cells"], point_data=data, cell_data=cells))
    if "wall" in fields:
        write_wall_vtu(wall_vtu_name(path), case, fields["wall"])
        write_blocks(Path(path).with_suffix(".vtm"), Path(path).name,
                     wall_vtu_name(path).name)


def write_blocks(path, hopper, wall):
    """A multiblock file (.vtm) of one 2D state: block ``hopper`` (the triangles' VTU)
    and block ``wall`` (the wall polyline's), so that ParaView and pyvista name them."""
    Path(path).write_text("\n".join([
        '<?xml version="1.0"?>',
        '<VTKFile type="vtkMultiBlockDataSet" version="1.0" byte_order="LittleEndian">',
        "  <vtkMultiBlockDataSet>",
        f'    <DataSet index="0" name="hopper" file="{hopper}"/>',
        f'    <DataSet index="1" name="wall" file="{wall}"/>',
        "  </vtkMultiBlockDataSet>", "</VTKFile>", ""]))


def wall_vtu_name(path):
    """The wall polyline's file beside a 2D state's: state_NNNN.vtu -> wall_NNNN.vtu."""
    path = Path(path)
    return path.with_name(path.name.replace("state_", "wall_", 1))


def one_sided(values, z_bar):
    """``values`` with each NaN (the 2D outlet corner, whose node carries the outlet's
    reaction too, so that no wall pressure is read there) replaced by the value at the
    nearest wall point that has one: the one-sided value the files show at the corner.
    The wall forces leave the corner out instead (:mod:`fem_hopper.post.wall_forces`)."""
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    if ok.all() or not ok.any():
        return values
    z_bar = np.asarray(z_bar, dtype=float)
    near = np.flatnonzero(ok)[np.abs(z_bar[ok][None, :] - z_bar[~ok][:, None]).argmin(1)]
    out = values.copy()
    out[~ok] = values[near]
    return out


def write_wall_vtu(path, case, wall):
    """The 2D wall as a quadratic polyline: sigma_n and tau in Pa and _bar
    (compression positive, the wall pressure and the friction drag on the wall; the
    outlet corner shows its one-sided value, :func:`one_sided`)."""
    sc = case.stress_scale
    pd = wall["point_data"]
    sn, tw = (one_sided(pd[k], pd["z_bar"]) for k in ("sigma_n_bar", "tau_w_bar"))
    data = {"sigma_n": sn * sc, "sigma_n_bar": sn, "tau_w": tw * sc, "tau_w_bar": tw,
            "z_bar": pd["z_bar"]}
    meshio.write(str(path), meshio.Mesh(np.asarray(wall["points"]) * case.z1, wall["cells"],
                                        point_data=data))


def write_pvd(path, records, out=None):
    """The collection of the recorded states, one timestep (u1_bar) each: the
    state's VTU, or in 2D (``out`` given, where :func:`write_blocks` wrote one) its
    multiblock file, blocks ``hopper`` and ``wall``."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for u, name in records:
        blocks = Path(name).with_suffix(".vtm")
        if out is not None and (Path(out) / blocks).exists():
            name = blocks.as_posix()
        lines.append(f'    <DataSet timestep="{u:.12g}" group="" part="0" file="{name}"/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    Path(path).write_text("\n".join(lines))
