"""``fem-hopper check CASE [--mesh M]``: the derived quantities, the references beside
the models, and per model whether it runs the case (exit 2 on the case's own
model's refusal). Reading a 2D mesh loads scikit-fem, so it is imported only there.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..admission import check_case
from ..case import load_case, with_overrides
from ..errors import CaseError, TheoryInvalidError
from ..theory.derived import derived
from .common import err, mesh_argument


def main(args):
    """``fem-hopper check``: print the case's derived quantities and per model whether
    it runs; the exit status (2 on the case's own model's refusal)."""
    case = load_case(args.case)
    if args.mesh:
        problem = mesh_argument(args.mesh)
        if problem:
            return err(problem)
        case = with_overrides(case, mesh=str(Path(args.mesh).resolve()))
    d = derived(case)
    print(f"case: {args.case}  ({case.title})")
    print(f"  {'shape':40s} {case.shape} (the slice's area grows as z^{case.S})")
    rows = [("alpha1", d["alpha1"]), ("k = (1+sin phi)/(1-sin phi)", d["k"]),
            ("wall factor 1/(1 - tan mu tan theta_w)", d["wall_factor"]), ("N = z2/z1", d["N"]),
            ("stress scale gamma*z1 [Pa]", d["stress_scale"]),
            ("displacement scale gamma*z1^2/E [m]", d["displacement_scale"]),
            ("u1_max [m]", d["u1_max"]), ("u1_bar_max", d["u1_bar_max"])]
    for name, value in rows:
        print(f"  {name:40s} {value:.10g}")
    _print_references(d)
    refusals = {}
    for kind in ("theory", "1d", "2d"):
        line, refusal = _will_run(with_overrides(case, kind=kind), read_mesh=(
            kind == "2d" and (case.kind == "2d" or bool(args.mesh))))
        print(f"  --model {kind}: {line}")
        if refusal:
            refusals[kind] = refusal
        elif "; mesh " in line:
            print(f"  2D mesh effect: {_density_words()}")
    # the case's own model, or the 2D model of a mesh asked about, decides the status
    asked = case.kind if case.kind in refusals else ("2d" if args.mesh and "2d" in refusals
                                                     else None)
    if asked:
        return err(refusals[asked])
    for warning in check_case(case):
        print(f"warning: {warning}", file=sys.stderr)
    return 0


def _print_references(d):
    """The EN 1991-4 loads, the theory's validity, the radial field and the flow."""
    en = d["en1991_4"]
    if "error" in en:
        print(f"  EN 1991-4 hopper loads: not available ({en['error']})")
    else:
        print(f"  EN 1991-4 hopper: {'steep' if en['steep'] else 'shallow'}, K = {en['K']:.6g}, "
              f"F_f = {en['F_filling']:.6g}, F_e = {en['F_discharge']:.6g}, "
              f"n_f = {en['n_filling']:.6g}, n_e = {en['n_discharge']:.6g}")
    rsf, fp = d["radial_stress_field"], d["flow_pattern"]
    if not d["theory_valid"]:
        print(f"  slice theory assumptions hold: no ({d['theory_invalid_reason']})")
    elif not fp["mass_flow"]:
        print("  slice theory assumptions hold: partly (its solution exists, but outside "
              "mass flow the material would not slide along the whole wall, as it assumes: "
              "see the flow pattern)")
    else:
        print("  slice theory assumptions hold: yes")
    shape = rsf["geometry"]
    if rsf["exists"]:
        print(f"  radial stress field ({shape}): sigma_n/(gamma z) = "
              f"{rsf['sigma_n_over_gamma_z']:.6g} along the wall, S_n = {rsf['S_n']:.6g}, "
              f"omega = {rsf['omega']:.4g} deg, axis sigma_z/(gamma z) = "
              f"{rsf['axis_sigma_z']:.6g}")
    else:
        print(f"  radial stress field ({shape}): none (no passive wall root at this "
              "wall_friction, phi and theta_w)")
    flow = "mass flow" if fp["mass_flow"] else "FUNNEL FLOW"
    if shape == "cone" and math.isnan(fp["limit_theta_w"]):
        print(f"  flow pattern: {flow} (Jenike's criterion gives no limiting half-angle "
              f"here; a wall below {fp['limit_wall_friction']:.4g} deg at this theta_w)")
    elif shape == "cone":
        print(f"  flow pattern: {flow} (Jenike: theta_w < {fp['limit_theta_w']:.4g} deg, "
              f"or wall_friction < {fp['limit_wall_friction']:.4g} deg at this theta_w)")
    else:
        print(f"  flow pattern: {flow} "
              f"(plane flow needs wall_friction < {fp['limit_wall_friction']:.4g} deg)")


def _will_run(case, read_mesh=False):
    """('runs' with its warnings and, read_mesh, the mesh, or 'refused: why'; the
    refusal's one-line message or "") for the case under case.kind. The 2D line reads
    the mesh (the case's file or the generated one) only where ``read_mesh``: it loads
    scikit-fem."""
    mesh = ""
    try:
        warnings = check_case(case)
        if read_mesh:
            mesh = _mesh_line(case)
    except (CaseError, TheoryInvalidError) as exc:
        return "refused: " + str(exc).split(": ", 1)[-1], str(exc)
    extra = [w for w in warnings if "outside mass flow" not in w]
    return "runs" + (f" (warning: {'; '.join(extra)})" if extra else "") + mesh, ""


def _density_words():
    """What the robustness grid measured of the default mesh density (loads the
    studies, as reading the mesh loads scikit-fem: only where a 2D line reads it)."""
    from ..checks.mesh import default_density_words
    return default_density_words()


def _mesh_line(case):
    """'; mesh FILE: N triangles, ...' of the mesh the 2D model would take."""
    from ..wedge.mesh import element_size_ratio, load_mesh
    try:
        mesh = load_mesh(case)
    except ValueError as exc:
        raise CaseError(f"{case.source}: {exc}") from None
    where = case.mesh or "generated"
    half = "half" if mesh.p[0].min() > -1e-9 else "whole"
    return (f"; mesh {where}: {mesh.t.shape[1]} triangles ({half} wedge, "
            f"{mesh.p.shape[1]} vertices, element size "
            f"{element_size_ratio(mesh, case):.2g} x the default (z2 - z1)/24)")
