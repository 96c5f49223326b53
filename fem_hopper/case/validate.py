"""Read and validate a case file into an immutable :class:`Case` (the schema is
:mod:`.schema`).

A case file is TOML with the tables ``[hopper]``, ``[material]``,
``[filling]``, ``[discharge]``, ``[model]`` and ``[solver]`` (SI units, angles
in degrees, compression positive). Every later piece of the package takes a
:class:`Case`, never raw TOML. Unknown tables or keys, wrong types and
out-of-range values raise :class:`~fem_hopper.errors.CaseError` with a
one-line message naming the file, the field, the value and the allowed range.

Example
-------
>>> from fem_hopper.case import case_from_dict
>>> case = case_from_dict({
...     "hopper": {"theta_w": 15.0, "wall_friction": 30.0, "z1": 1.0, "z2": 15.0},
...     "material": {"E": 1e7, "nu": 1 / 3, "phi": 30.0, "psi": 0.0, "c": 0.0,
...                  "gamma": 1e4}})
>>> round(case.alpha1, 6), case.N
(3.732051, 15.0)
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import CaseError
from .schema import (
    LINEAR_SOLVERS,
    MODEL_KINDS,
    SCHEMA,
    SHAPES,
    TOP_LEVEL,
    fail,
    is_number,
    read_table,
)

DEFAULT_U1_BAR_MAX = 300.0


@dataclass(frozen=True)
class Case:
    """One hopper, one material, one loading programme (SI units, degrees).

    Compression is positive throughout; ``w`` is the downward displacement.
    Derived quantities follow docs/theory.md.
    """

    title: str
    theta_w: float
    wall_friction: float
    z1: float
    z2: float
    E: float
    nu: float
    phi: float
    psi: float
    c: float
    gamma: float
    surcharge: float = 0.0
    shape: str = "wedge"
    filling_steps: int = 5
    u1_bar_max: float = DEFAULT_U1_BAR_MAX
    discharge_steps: int = 200
    record: tuple = ()
    kind: str = "1d"
    elements: int = 400
    order: int = 2
    intorder: int = 0
    grading: float = 0.0
    plasticity: bool = True
    deformation_theory: bool = False
    mesh: str = ""
    outlet: str = "smooth"
    wall_law: str = "full"
    slip_scale: float = 1e-2
    max_iterations: int = 25
    tolerance: float = 1e-10
    max_cutbacks: int = 10
    linear_solver: str = "auto"
    solver_threads: int = 1
    # None: the model's own default (a model tells a given value from a default
    # by this, never by the raw TOML)
    apex_stiffness: float | None = None
    cohesion_2d: float | None = None
    viscosity_2d: float | None = None
    filling_viscosity_2d: float | None = None
    source: str = field(default="<dict>", compare=False)
    # the parsed input as given, echoed into summary.json and nothing else
    raw: dict = field(default_factory=dict, compare=False, repr=False)

    # -- derived quantities -------------------------------------------------
    @property
    def N(self):
        """Normalised height z2/z1."""
        return self.z2 / self.z1

    @property
    def S(self):
        """The exponent of the slice's area, z^S: 1 for the wedge, 2 for the cone."""
        return SHAPES[self.shape]

    @property
    def tan_mu(self):
        return math.tan(math.radians(self.wall_friction))

    @property
    def tan_theta(self):
        return math.tan(math.radians(self.theta_w))

    @property
    def alpha1(self):
        """Wall factor of the slice equilibrium, tan(mu + theta_w)/tan(theta_w)."""
        return (self.tan_mu + self.tan_theta) / ((1 - self.tan_mu * self.tan_theta)
                                                 * self.tan_theta)

    @property
    def k(self):
        """Passive coefficient (1 + sin phi)/(1 - sin phi)."""
        s = math.sin(math.radians(self.phi))
        return (1 + s) / (1 - s)

    @property
    def wall_factor(self):
        """sigma_n / sigma_x = 1/(1 - tan mu tan theta_w)."""
        return 1.0 / (1 - self.tan_mu * self.tan_theta)

    @property
    def stress_scale(self):
        """gamma*z1 [Pa]: sigma_bar = sigma / stress_scale."""
        return self.gamma * self.z1

    @property
    def displacement_scale(self):
        """gamma*z1^2/E [m]: w_bar = w / displacement_scale."""
        return self.gamma * self.z1 ** 2 / self.E

    @property
    def c_bar(self):
        """Normalised cohesion c/(gamma z1)."""
        return self.c / self.stress_scale

    @property
    def u1_max(self):
        return self.u1_bar_max * self.displacement_scale

    def discharge_schedule(self) -> np.ndarray:
        """Normalised outlet displacements u1_bar of the discharge increments.

        ``discharge_steps`` equal increments up to ``u1_bar_max``; an increment
        that straddles a ``record`` value is split there, so every record value is
        hit exactly and none is skipped.
        """
        u = np.linspace(0.0, self.u1_bar_max, self.discharge_steps + 1)[1:]
        tol = 1e-12 * max(self.u1_bar_max, 1.0)
        extra = []
        for r in self.record:
            i = int(np.argmin(np.abs(u - r)))
            if abs(u[i] - r) <= tol:
                u[i] = r  # land on the record value itself, not a rounding of it
            else:
                extra.append(r)
        return np.unique(np.concatenate([u, extra]))

    def is_recorded(self, u1_bar):
        return any(abs(u1_bar - r) <= 1e-12 * max(self.u1_bar_max, 1.0) for r in self.record)

    def theory_validity(self) -> tuple[bool, str]:
        """Return ``(ok, reason)`` for the slice theory's assumptions."""
        reasons = []
        if not self.plasticity:
            return True, ""  # the elastic closed form holds for any admissible case
        if self.c != 0:
            reasons.append(f"c = {self.c:g} Pa but the slice theory is cohesionless")
        if self.nu * (1 + self.k) < 1:
            reasons.append(
                f"k = {self.k:.6g} < (1 - nu)/nu = {(1 - self.nu) / self.nu:.6g}: the outlet"
                " is active after filling" + (" and sigma_y leaves the intermediate position"
                                              if self.shape == "wedge" else ""))
        return (not reasons), "; ".join(reasons)

    def derived(self) -> dict:
        """The case's own derived quantities as a plain dict.

        :func:`fem_hopper.theory.derived` adds what the theories say of the case
        (EN 1991-4); that is what ``check`` and ``summary.json`` show.
        """
        ok, reason = self.theory_validity()
        return {
            "shape": self.shape,
            "S": self.S,
            "alpha1": self.alpha1,
            "k": self.k,
            "wall_factor": self.wall_factor,
            "N": self.N,
            "stress_scale": self.stress_scale,
            "displacement_scale": self.displacement_scale,
            "u1_max": self.u1_max,
            "u1_bar_max": self.u1_bar_max,
            "theory_valid": ok,
            "theory_invalid_reason": reason,
        }


def _float_or_none(v):
    return None if v is None else float(v)


def case_from_dict(data: dict, source: str = "<dict>", base_dir=None) -> Case:
    """Validate a parsed case (a dict as from ``tomllib``) into a :class:`Case`.

    Raises
    ------
    CaseError
        On any unknown table or key, wrong type or out-of-range value.
    """
    tables = [t for t in SCHEMA]
    for key, value in data.items():
        if key in TOP_LEVEL:
            continue
        if key not in SCHEMA:
            if key == "sweep" and isinstance(value, dict):
                fail(source, "has a [sweep] table: it is a sweep file for `fem-hopper "
                              "chart`, not a case file")
            if isinstance(value, dict):
                fail(source, f"unknown table [{key}] (allowed: {', '.join(tables)})")
            fail(source, f"unknown key '{key}' (allowed at top level: title)")
    top = read_table(source, {"": {k: v for k, v in data.items() if k in TOP_LEVEL}},
                      "", TOP_LEVEL)
    t = {name: read_table(source, data, name, schema) for name, schema in SCHEMA.items()}
    h, m, d, mo = t["hopper"], t["material"], t["discharge"], t["model"]
    _cross_checks(source, h, m, d, mo, base_dir)
    if d["u1_max"] is not None:
        u1_bar_max = d["u1_max"] / (m["gamma"] * h["z1"] ** 2 / m["E"])
    else:
        u1_bar_max = d["u1_bar_max"] if d["u1_bar_max"] is not None else DEFAULT_U1_BAR_MAX
    _check_record(source, d["record"], u1_bar_max)
    mesh = mo["mesh"]
    if mesh and base_dir is not None and not Path(mesh).is_absolute():
        mesh = str(Path(base_dir) / mesh)
    s = t["solver"]
    if s["linear_solver"] not in LINEAR_SOLVERS:
        fail(source, f"[solver] linear_solver = {s['linear_solver']!r} is not one of "
                      f"{', '.join(LINEAR_SOLVERS)}")
    return Case(
        title=top["title"], theta_w=float(h["theta_w"]),
        wall_friction=float(h["wall_friction"]), z1=float(h["z1"]), z2=float(h["z2"]),
        surcharge=float(h["surcharge"]), shape=h["shape"],
        E=float(m["E"]), nu=float(m["nu"]), phi=float(m["phi"]), psi=float(m["psi"]),
        c=float(m["c"]), gamma=float(m["gamma"]),
        filling_steps=t["filling"]["steps"], u1_bar_max=float(u1_bar_max),
        discharge_steps=d["steps"], record=tuple(sorted(float(r) for r in d["record"])),
        kind=mo["kind"], elements=mo["elements"], order=mo["order"],
        intorder=mo["intorder"], grading=float(mo["grading"]),
        plasticity=mo["plasticity"], deformation_theory=mo["deformation_theory"],
        mesh=mesh, outlet=mo["outlet"], wall_law=mo["wall_law"],
        slip_scale=float(mo["slip_scale"]),
        max_iterations=s["max_iterations"], tolerance=float(s["tolerance"]),
        max_cutbacks=s["max_cutbacks"], linear_solver=s["linear_solver"],
        solver_threads=s["solver_threads"], apex_stiffness=_float_or_none(s["apex_stiffness"]),
        cohesion_2d=_float_or_none(s["cohesion_2d"]), viscosity_2d=_float_or_none(s["viscosity_2d"]),
        filling_viscosity_2d=_float_or_none(s["filling_viscosity_2d"]),
        source=source, raw=data)


def _cross_checks(source, h, m, d, mo, base_dir):
    if h["shape"] not in SHAPES:
        fail(source, f"[hopper] shape = {h['shape']!r} is not one of {', '.join(SHAPES)}")
    if h["shape"] == "cone" and mo["deformation_theory"]:
        fail(source, "[model] deformation_theory = true needs [hopper] shape = 'wedge' (the "
                      "paper's deformation theory is plane strain), got shape = 'cone'")
    if h["z2"] <= h["z1"]:
        fail(source, f"[hopper] z2 = {h['z2']!r} is not > z1 = {h['z1']!r}")
    if m["psi"] > m["phi"]:
        fail(source, f"[material] psi = {m['psi']!r} is outside [0, phi = {m['phi']!r}]")
    if h["theta_w"] + h["wall_friction"] >= 90:
        fail(source, f"[hopper] theta_w + wall_friction = "
                      f"{h['theta_w'] + h['wall_friction']!r} is not < 90 (the wall element "
                      "cannot be in equilibrium: 1 - tan(mu) tan(theta_w) <= 0)")
    if d["u1_max"] is not None and d["u1_bar_max"] is not None:
        fail(source, "[discharge] u1_max and u1_bar_max are both given; give one")
    if mo["kind"] not in MODEL_KINDS:
        fail(source, f"[model] kind = {mo['kind']!r} is not one of {', '.join(MODEL_KINDS)}")
    if mo["order"] not in (1, 2):
        fail(source, f"[model] order = {mo['order']!r} is not one of 1, 2")
    if mo["wall_law"] not in ("full", "regularised"):
        fail(source, f"[model] wall_law = {mo['wall_law']!r} is not one of full, regularised")
    if mo["outlet"] not in ("smooth", "fixed"):
        fail(source, f"[model] outlet = {mo['outlet']!r} is not one of smooth, fixed")
    if mo["deformation_theory"] and m["psi"] != 0:
        fail(source, f"[model] deformation_theory = true needs [material] psi = 0 (the "
                      f"paper's deformation theory has no dilatancy), got psi = {m['psi']!r}")
    if mo["mesh"]:
        path = Path(mo["mesh"])
        if base_dir is not None and not path.is_absolute():
            path = Path(base_dir) / path
        if not path.is_file():
            fail(source, f"[model] mesh = {mo['mesh']!r} is not a readable file")


def _check_record(source, record, u1_bar_max):
    for r in record:
        if not is_number(r):
            fail(source, f"[discharge] record value {r!r} is not a number")
        if not 0 < r <= u1_bar_max * (1 + 1e-12):
            fail(source, f"[discharge] record value {r!r} is outside (0, u1_bar_max = "
                          f"{u1_bar_max:g}]")


def read_toml(path: str | Path, what: str = "case file") -> dict:
    """The parsed TOML at ``path``; any failure is a one-line CaseError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CaseError(f"{path}: cannot read {what} ({exc.__class__.__name__}: "
                        f"{getattr(exc, 'strerror', None) or exc})") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{path.name}: TOML syntax error: {exc}") from None


def load_case(path: str | Path, mesh_file: bool = True) -> Case:
    """Read and validate the TOML case file at ``path``.

    ``mesh_file=False`` leaves ``[model] mesh`` out (the Case's mesh is None):
    ``fem-hopper mesh`` makes the case's mesh, which need not exist yet.

    Raises
    ------
    CaseError
        Unreadable file, TOML syntax error (with its line) or invalid value.
    """
    path = Path(path)
    data = read_toml(path)
    if not mesh_file and isinstance(data.get("model"), dict):
        data["model"] = {k: v for k, v in data["model"].items() if k != "mesh"}
    return case_from_dict(data, source=path.name, base_dir=path.parent)


def with_overrides(case: Case, **changes) -> Case:
    """A copy of ``case`` with some fields replaced (validated fields only)."""
    return replace(case, **changes)
