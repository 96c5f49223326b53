"""The case file's schema: every table, key, type, default, allowed range and meaning.

One table (``SCHEMA``) that the reader validates against
(:func:`read_table`) and that the reference in ``docs/case_reference.md`` is
generated from (:func:`schema_reference`), so neither can drift from the other.
SI units, angles in degrees, compression positive.

Example
-------
>>> from fem_hopper.case.schema import SCHEMA, read_table
>>> read_table("<dict>", {"filling": {"steps": 8}}, "filling", SCHEMA["filling"])
{'steps': 8}
"""

from __future__ import annotations

from ..errors import CaseError

REQUIRED = object()
MODEL_KINDS = ("theory", "1d", "2d")
SHAPES = {"wedge": 1, "cone": 2}   # shape -> S, the exponent of the slice's area z^S
LINEAR_SOLVERS = ("auto", "superlu", "pardiso")   # 2D; see fem_hopper.wedge.linear


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _open(lo, hi):
    return (lambda v: lo < v < hi), f"outside ({lo:g}, {hi:g})"


def _halfopen(lo, hi):
    return (lambda v: lo <= v < hi), f"outside [{lo:g}, {hi:g})"


def _positive():
    return (lambda v: v > 0), "not > 0"


def _nonneg():
    return (lambda v: v >= 0), "not >= 0"


def _at_least(n):
    return (lambda v: v >= n), f"not >= {n}"


# table -> key -> (type name, default, (predicate, message) or None, doc)
SCHEMA = {
    "hopper": {
        "shape": ("string", "wedge", None,
                  ("wedge (plane strain) | cone (axisymmetric; the 2D model on its "
                   "meridian half plane)")),
        "theta_w": ("number", REQUIRED, _open(0, 90),
                    "wall inclination from the vertical axis [deg] (the cone's half-angle)"),
        "wall_friction": ("number", REQUIRED, _halfopen(0, 90),
                          "wall friction angle mu [deg]"),
        "z1": ("number", REQUIRED, _positive(), "apex-to-outlet distance [m]"),
        "z2": ("number", REQUIRED, _positive(), "apex-to-free-surface distance [m], > z1"),
        "surcharge": ("number", 0.0, _nonneg(),
                      ("vertical stress on the top surface [Pa] (EN 1991-4 p_vft); "
                       "the slice theory and the 1D model need 0")),
    },
    "material": {
        "E": ("number", REQUIRED, _positive(), "Young's modulus [Pa]"),
        "nu": ("number", REQUIRED, _open(-1, 0.5), "Poisson's ratio [-]"),
        "phi": ("number", REQUIRED, _open(0, 90), "internal friction angle [deg]"),
        "psi": ("number", REQUIRED, _nonneg(), "dilatancy angle [deg], 0 <= psi <= phi"),
        "c": ("number", REQUIRED, _nonneg(), "cohesion [Pa]"),
        "gamma": ("number", REQUIRED, _positive(), "unit weight [N/m^3]"),
    },
    "filling": {
        "steps": ("integer", 5, _at_least(1), "gravity ramp increments"),
    },
    "discharge": {
        "u1_bar_max": ("number", None, _positive(),
                       "final outlet displacement E*u1/(gamma*z1^2) [-]; default 300"),
        "u1_max": ("number", None, _positive(),
                   "final outlet displacement [m], instead of u1_bar_max"),
        "steps": ("integer", 200, _at_least(1), "discharge increments"),
        "record": ("list", [], None,
                   "normalised outlet displacements written out, each in (0, u1_bar_max]"),
    },
    "model": {
        "kind": ("string", "1d", None, "theory | 1d | 2d"),
        "elements": ("integer", 400, _at_least(1), "1D: elements along z"),
        "order": ("integer", 2, None, "1D: element order, 1 or 2"),
        "intorder": ("integer", 0, _nonneg(),
                     "1D: Gauss integration order; 0 picks the converged default"),
        "grading": ("number", 0.0, (lambda v: 0 <= v < 1, "outside [0, 1)"),
                    "1D: mesh refinement towards both ends, 0 = uniform"),
        "plasticity": ("boolean", True, None, "false: linear elastic (yield disabled)"),
        "deformation_theory": ("boolean", False, None,
                               ("theory: the paper's deformation-theory displacements "
                                "in the plastic zones (psi = 0) instead of the flow rule")),
        "mesh": ("string", "", None, "2D: path of a gmsh mesh, relative to the case file"),
        "wall_law": ("string", "full", None,
                     ("2D: full (friction fully mobilised against downward slip) | "
                     "regularised (stick-slip Coulomb, tanh of the slip)")),
        "slip_scale": ("number", 1e-2, _positive(),
                       "2D: slip [w_bar units] over which regularised friction mobilises"),
        "outlet": ("string", "smooth", None,
                   "2D: smooth (u_x free on the gate) | fixed (u_x = 0 on the gate)"),
    },
    "solver": {
        "max_iterations": ("integer", 25, _at_least(1), "Newton iterations per increment"),
        "tolerance": ("number", 1e-10, _open(0, 1),
                      "relative residual and displacement-increment tolerance"),
        "max_cutbacks": ("integer", 10, _nonneg(), "halvings of a failing increment"),
        "apex_stiffness": ("number", None, _open(0, 1),
                           ("apex tangent as a fraction of the elastic one; default: the "
                            "model's (1D 1e-6; 2D 1e-2 while filling, 1e-4 after)")),
        "cohesion_2d": ("number", None, _open(0, 1),
                        ("2D: cohesion [gamma z1] given to a cohesionless material; "
                         "default 1e-3")),
        "viscosity_2d": ("number", None, _nonneg(),
                         ("2D: Duvaut-Lions relaxation length [u1_bar] in discharge; "
                          "default 0.004, 0 = rate independent")),
        "filling_viscosity_2d": ("number", None, _nonneg(),
                                 ("2D: Duvaut-Lions relaxation length [gravity factor] in "
                                  "filling; default 1e-5, 0 = rate independent")),
        "linear_solver": ("string", "auto", None,
                          ("2D: auto | superlu | pardiso (the optional fast extra); auto "
                           "takes pardiso where installed for 1000 unknowns or more")),
        "solver_threads": ("integer", 1, _at_least(1), "2D: threads of the pardiso solver"),
    },
}
TOP_LEVEL = {"title": ("string", "", None, "free text")}



def schema_reference() -> str:
    """The case-file reference as Markdown, generated from ``SCHEMA`` (so it cannot drift).

    ``docs/case_reference.md`` is this text; a test keeps the two equal.
    """
    def allowed(check):
        if check is None:
            return ""
        msg = check[1]
        for prefix in ("outside ", "not "):
            if msg.startswith(prefix):
                return msg[len(prefix):]
        return msg

    def default(d):
        if d is REQUIRED:
            return "required"
        if d is None:
            return "(see meaning)"
        if isinstance(d, bool):
            return "true" if d else "false"
        return f"`{d!r}`" if isinstance(d, (str, list)) else f"{d:g}"

    lines = ["# Case file reference", "",
             "Generated from `fem_hopper.case.SCHEMA` by `fem_hopper.case.schema_reference()`;",
             "do not edit by hand. TOML, SI units, angles in degrees, compression positive.",
             "Unknown tables or keys, wrong types and out-of-range values are errors.", "",
             "| key | type | default | allowed | meaning |", "|---|---|---|---|---|"]
    for table, keys in {"": TOP_LEVEL, **SCHEMA}.items():
        for key, (tname, dflt, check, doc) in keys.items():
            name = f"[{table}] {key}" if table else key
            lines.append(f"| `{name}` | {tname} | {default(dflt)} | {allowed(check)} | {doc} |")
    return "\n".join(lines) + "\n"


def fail(source, msg):
    """Raise the one-line CaseError of ``source`` (the file's name) with ``msg``."""
    raise CaseError(f"{source}: {msg}")


def _typed(source, where, value, tname):
    ok = {"number": is_number, "integer": _int, "string": lambda v: isinstance(v, str),
          "boolean": lambda v: isinstance(v, bool),
          "list": lambda v: isinstance(v, list)}[tname](value)
    if not ok:
        article = "an" if tname[0] in "aeiou" else "a"
        fail(source, f"{where} = {value!r} is not {article} {tname}")


def read_table(source, data, name, schema):
    """Table ``name`` of ``data`` checked against ``schema``, defaults filled in.

    Unknown keys, missing required ones, wrong types and values outside their
    range raise :class:`~fem_hopper.errors.CaseError` naming the file and field.
    """
    table = data.get(name, {})
    prefix = f"[{name}] " if name else ""
    if not isinstance(table, dict):
        fail(source, f"[{name}] is not a table")
    out = {}
    for key in table:
        if key not in schema:
            allowed = ", ".join(schema)
            fail(source, f"{prefix}unknown key '{key}' (allowed: {allowed})")
    for key, (tname, default, check, _doc) in schema.items():
        where = f"{prefix}{key}"
        if key not in table:
            if default is REQUIRED:
                fail(source, f"{where} is required")
            out[key] = default
            continue
        value = table[key]
        _typed(source, where, value, tname)
        if check is not None and not check[0](value):
            fail(source, f"{where} = {value!r} is {check[1]}")
        out[key] = value
    return out
