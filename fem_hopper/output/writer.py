"""Write States to the output contract: summary.json, history.csv, profiles.csv, VTU
(:mod:`fem_hopper.output.vtk`).

The writer knows nothing of how a State was computed. Files are written as the
run goes (one history row per converged increment, flushed; the profiles and a
VTU file per recorded state), so a run that stops part way leaves everything
it finished readable; :meth:`RunWriter.finish` then writes ``summary.json``
with the status and where and why it stopped.

Units: CSV columns without ``_bar`` are SI (m, Pa), with ``_bar`` the paper's
normalised values (forces per unit thickness over gamma z1^2). ``wall_forces.csv``
has the normal and tangential force of 10 equal wall segments of every recorded
state (:mod:`fem_hopper.post.wall_forces`); history.csv their totals and the largest
segment mean pressure of every increment. Compression positive, w positive downward,
sigma_n = sigma_x/(1 - tan mu tan theta_w), tau_w = tan(mu) sigma_n.

Example
-------
The passive share of a wall sampled at z = 1, 1.5, ..., 5 with P'' on [1, 2]:

>>> from fem_hopper.output.writer import passive_fraction
>>> z = [1.0 + 0.5 * i for i in range(9)]
>>> passive_fraction(z, ["passive"] * 3 + ["elastic"] * 6)   # the straddle counts half
0.3125
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import time
from pathlib import Path

import numpy as np

from ..post.key_loads import key_loads
from ..post.wall_forces import SEGMENTS, wall_forces, wall_totals
from ..theory.derived import derived
from .vtk import one_sided, write_pvd, write_vtu

HISTORY_COLUMNS = ("step", "stage", "u1", "u1_bar", "load_factor", "iterations", "residual",
                   "eta_bar", "xi_bar", "sigma_n_max_bar", "z_bar_at_sigma_n_max",
                   "sigma_n_xi_bar", "sigma_z_bottom_bar", "passive_fraction",
                   "N_bar_wall", "T_bar_wall", "sigma_n_segment_max_bar",
                   "z_bar_at_sigma_n_segment_max", "plastic_fraction")
WALL_FORCE_COLUMNS = ("step", "u1_bar", "segment", "z_bar_lo", "z_bar_hi", "N_bar", "T_bar")
AXIS_COLUMNS = ("step", "u1_bar", "z", "z_bar", "sigma_z", "sigma_x", "tau_xz", "sigma_z_bar",
                "sigma_x_bar", "tau_xz_bar")
PROFILE_COLUMNS = ("step", "u1_bar", "z", "z_bar", "w", "w_bar", "sigma_z", "sigma_x",
                   "sigma_y", "sigma_n", "tau_w", "sigma_z_bar", "sigma_x_bar", "sigma_y_bar",
                   "sigma_n_bar", "tau_w_bar", "zone")
OWN_OUTPUTS = ("summary.json", "history.csv", "profiles.csv", "axis.csv", "wall_forces.csv",
               "fields.pvd", "fields")


def prepare_out_dir(out, force, own=None):
    """Create ``out``; refuse a non-empty one unless ``force`` (then clear our files:
    ``own``, by default a run's outputs, and every PNG at the top level).

    Returns an error message, or None when the folder is ready.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        return f"--out {out} exists and is not a folder"
    if out.is_dir() and any(out.iterdir()):
        if not force:
            return f"--out {out} is not empty (use --force to overwrite)"
        for name in OWN_OUTPUTS if own is None else own:
            p = out / name
            if p.is_dir():
                shutil.rmtree(p)
            elif p.exists():
                p.unlink()
        for png in out.glob("*.png"):
            png.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return None


def wall_values(case, state):
    """Dimensional and normalised profile columns of one State (dict of arrays); the
    2D outlet corner's sigma_n and tau_w are the one-sided values (:func:`one_sided`)."""
    sc, dsc = case.stress_scale, case.displacement_scale
    sn = one_sided(state.wall_pressure(case.wall_factor), state.z_bar)
    tw = case.tan_mu * sn
    return {
        "z": state.z_bar * case.z1, "z_bar": state.z_bar,
        "w": state.w_bar * dsc, "w_bar": state.w_bar,
        "sigma_z": state.sigma_z_bar * sc, "sigma_x": state.sigma_x_bar * sc,
        "sigma_y": state.sigma_y_bar * sc, "sigma_n": sn * sc, "tau_w": tw * sc,
        "sigma_z_bar": state.sigma_z_bar, "sigma_x_bar": state.sigma_x_bar,
        "sigma_y_bar": state.sigma_y_bar, "sigma_n_bar": sn, "tau_w_bar": tw,
    }


def history_row(case, state):
    sn = state.wall_pressure(case.wall_factor)
    # the 2D wall pressure is NaN at the outlet corner and singular next to it:
    # its maximum is read above the State's corner height, as the comparison does
    ok = state.wall_mask(case.wall_factor)
    i = int(np.flatnonzero(ok)[np.argmax(sn[ok])])
    xi = state.xi_bar
    # the wall pressure at the moving interface (stage 2 only)
    sn_xi = (float(np.interp(xi, state.z_bar[ok], sn[ok])) if np.isfinite(xi)
             else float("nan"))
    return {
        "step": state.step, "stage": state.stage,
        "u1": state.u1_bar * case.displacement_scale, "u1_bar": state.u1_bar,
        "load_factor": state.load_factor, "iterations": state.iterations,
        "residual": state.residual, "eta_bar": state.eta_bar, "xi_bar": state.xi_bar,
        "sigma_n_max_bar": float(sn[i]), "z_bar_at_sigma_n_max": float(state.z_bar[i]),
        "sigma_n_xi_bar": sn_xi, "sigma_z_bottom_bar": state.sigma_z_bottom_bar,
        "passive_fraction": passive_fraction(state.z_bar[ok], state.zone[ok]),
        **dict(zip(("N_bar_wall", "T_bar_wall", "sigma_n_segment_max_bar",
                    "z_bar_at_sigma_n_segment_max"),
                   wall_totals(case, state))),
        # 2D: of the section's area; slice models: of the wall length (passive or active)
        "plastic_fraction": state.plastic_fraction if math.isfinite(state.plastic_fraction)
        else 1.0 - fraction_of(state.z_bar[ok], state.zone[ok], "elastic"),
    }


def passive_fraction(z, zone):
    """Share of the wall length [z[0], z[-1]] whose zone is passive (fraction_of)."""
    return fraction_of(z, zone, "passive")


def fraction_of(z, zone, label):
    """Share of the wall length [z[0], z[-1]] whose zone is ``label``.

    The integral of the indicator over z by the trapezoid rule (a sample spacing
    that straddles an interface counts half), over the whole length. In 2D it is
    read above the outlet corner, where the passive zone comes in patches: the
    passive share is the measure of the climbing passive zone that stays
    meaningful there (2D states carry no slice-theory stage).
    """
    z = np.asarray(z, float)
    if z.size < 2 or z[-1] <= z[0]:
        return float("nan")
    ind = (np.asarray(zone) == label).astype(float)
    return float(np.sum(0.5 * (ind[1:] + ind[:-1]) * np.diff(z)) / (z[-1] - z[0]))


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return "nan" if math.isnan(v) else repr(float(v))
    return str(v)


class RunWriter:
    """Streams one run's States to ``out``; see the module docstring.

    ``kind`` is the model's name ("theory", "1d" or "2d"). What it has written
    so far, for the plots and the summary: ``history`` (the history.csv rows as
    dicts), ``recorded`` ((State, VTU path relative to ``out``) of every
    recorded state) and ``last`` (the last State).
    """

    def __init__(self, out, case, kind: str, resume: dict | None = None):
        self.out, self.case, self.kind = Path(out), case, kind
        self.t0 = time.perf_counter()
        self.recorded = []
        self.history = []
        self.newton = {"increments": 0, "iterations": 0, "max_iterations": 0, "cutbacks": 0}
        self.last = None
        # streams kept open for the whole run (rows are flushed as they come), closed
        # in finish(): a context manager cannot span the run
        self._hist, self._hist_csv = self._stream("history.csv", HISTORY_COLUMNS, resume)
        self._prof, self._prof_csv = self._stream("profiles.csv", PROFILE_COLUMNS, resume)
        self._forces, self._forces_csv = self._stream("wall_forces.csv", WALL_FORCE_COLUMNS,
                                                      resume)
        (self.out / "fields").mkdir(exist_ok=True)
        if resume is not None:
            self._resume(resume)

    def _stream(self, name, columns, resume):
        """An open CSV stream: a new file with its header, or on resume the file cut
        back to what the checkpoint had written (a row written after it goes)."""
        path = self.out / name
        if resume is None:
            f = open(path, "w", newline="")  # noqa: SIM115
            writer = csv.writer(f)
            writer.writerow(columns)
            return f, writer
        f = open(path, "r+", newline="")  # noqa: SIM115
        f.truncate(resume["offsets"][name])
        f.seek(0, 2)
        return f, csv.writer(f)

    def _resume(self, snap):
        self.history = list(snap["history"])
        self.recorded = list(snap["recorded"])
        self.newton = dict(snap["newton"])
        self.last = snap["last"]
        self.t0 -= snap["elapsed"]
        # what the stopped run wrote after its checkpoint: the last converged state's
        # fields and the plots (all written again at the end)
        for f in [*self.out.glob("fields/state_*.vtu"), *self.out.glob("fields/wall_*.vtu")]:
            if int(f.stem.split("_")[1]) >= len(self.recorded):
                f.unlink()
        for png in self.out.glob("*.png"):
            png.unlink()
        write_pvd(self.out / "fields.pvd", [(s.u1_bar, n) for s, n in self.recorded], self.out)
        axis = self.out / "axis.csv"
        if axis.exists():
            with open(axis, "r+") as f:
                f.truncate(snap["offsets"].get("axis.csv", 0))

    def snapshot(self) -> dict:
        """What a resumed writer needs (with the recorded States): the rows so far,
        the Newton counts, the elapsed time and how far each file was written."""
        offsets = {}
        for name, f in (("history.csv", self._hist), ("profiles.csv", self._prof),
                        ("wall_forces.csv", self._forces)):
            f.flush()
            offsets[name] = f.tell()
        axis = self.out / "axis.csv"
        offsets["axis.csv"] = axis.stat().st_size if axis.exists() else 0
        return {"history": list(self.history), "recorded": list(self.recorded),
                "newton": dict(self.newton), "last": self.last, "offsets": offsets,
                "elapsed": time.perf_counter() - self.t0}

    def add(self, state, recorded, cutbacks=0):
        row = history_row(self.case, state)
        self.history.append(row)
        self._hist_csv.writerow([_fmt(row[c]) for c in HISTORY_COLUMNS])
        self._hist.flush()
        self.last = state
        self.newton["increments"] += 1
        self.newton["iterations"] += state.iterations
        self.newton["max_iterations"] = max(self.newton["max_iterations"], state.iterations)
        self.newton["cutbacks"] += cutbacks
        if recorded:
            self._record(state)

    def record_last(self):
        """Record the last converged state too (a run that stopped: its fields and
        profile then show where it got to); True if it was not recorded already."""
        if self.last is None or (self.recorded and self.recorded[-1][0] is self.last):
            return False
        self._record(self.last)
        return True

    def _record(self, state):
        cols = wall_values(self.case, state)
        for i in range(len(state.z_bar)):
            self._prof_csv.writerow([state.step, _fmt(state.u1_bar)]
                                    + [_fmt(cols[c][i]) for c in PROFILE_COLUMNS[2:-1]]
                                    + [state.zone[i]])
        self._prof.flush()
        for k, row in enumerate(zip(*wall_forces(self.case, state))):
            self._forces_csv.writerow([state.step, _fmt(state.u1_bar), k + 1]
                                      + [_fmt(float(v)) for v in row])
        self._forces.flush()
        if state.fields is not None and "axis" in state.fields:
            self._write_axis(state)
        name = f"fields/state_{len(self.recorded):04d}.vtu"
        write_vtu(self.out / name, self.case, state, cols)
        self.recorded.append((state, name))
        write_pvd(self.out / "fields.pvd", [(s.u1_bar, n) for s, n in self.recorded], self.out)

    def _write_axis(self, state):
        """axis.csv (2D model): sigma_z and sigma_x on the symmetry axis x = 0."""
        path = self.out / "axis.csv"
        new = not path.exists()
        ax = state.fields["axis"]
        sc = self.case.stress_scale
        with open(path, "a", newline="") as f:
            out = csv.writer(f)
            if new:
                out.writerow(AXIS_COLUMNS)
            for i in range(len(ax["z_bar"])):
                out.writerow([state.step, _fmt(state.u1_bar), _fmt(ax["z_bar"][i] * self.case.z1),
                              _fmt(ax["z_bar"][i]), _fmt(ax["sigma_z_bar"][i] * sc),
                              _fmt(ax["sigma_x_bar"][i] * sc), _fmt(ax["tau_xz_bar"][i] * sc),
                              _fmt(ax["sigma_z_bar"][i]), _fmt(ax["sigma_x_bar"][i]),
                              _fmt(ax["tau_xz_bar"][i])])

    def finish(self, status, reason="", where="", key_results=None, extra=None):
        """Close the CSVs and write summary.json; returns the summary dict."""
        self._hist.close()
        self._prof.close()
        self._forces.close()
        n = max(self.newton["increments"], 1)
        newton = dict(self.newton, mean_iterations=self.newton["iterations"] / n)
        summary = {
            "title": self.case.title, "model": self.kind, "status": status,
            "reason": reason, "stopped_at": where,
            # what a user reads first: the loads, in SI and _bar (of the increments
            # written, when the run stopped)
            "results": key_loads(self.case, self.kind, self.history),
            "elapsed_seconds": time.perf_counter() - self.t0,
            "case": _echo(self.case, self.kind), "derived": derived(self.case),
            # the theory is closed form: no Newton iterations to count
            "newton": newton if self.kind != "theory" else None,
            "last_converged": self.history[-1] if self.history else None,
            "recorded_u1_bar": [s.u1_bar for s, _ in self.recorded],
            "key_results": key_results or {},
            "wall_forces": _wall_force_summary(self.history),
            "sign_convention": "compression positive; w and u1 positive downward",
        }
        if extra:
            summary.update(extra)
        text = json.dumps(strict_json(summary), indent=2, default=_json, allow_nan=False)
        (self.out / "summary.json").write_text(text)
        return summary


def _echo(case, kind):
    """The case as given, with [model] kind set to the model that ran (--model)."""
    raw = dict(case.raw)
    raw["model"] = dict(raw.get("model", {}), kind=kind)
    return raw


def _wall_force_summary(history):
    """The largest segment mean wall pressure of the run and where it came."""
    if not history:
        return {}
    best = max(history, key=lambda r: r["sigma_n_segment_max_bar"])
    return {"segments": SEGMENTS, "sigma_n_segment_max_bar": best["sigma_n_segment_max_bar"],
            "at_u1_bar": best["u1_bar"], "at_step": best["step"],
            "N_bar_wall_last": history[-1]["N_bar_wall"],
            "T_bar_wall_last": history[-1]["T_bar_wall"]}


def strict_json(x):
    """``x`` with NaN and infinities as None (null): strict JSON has no such numbers."""
    if isinstance(x, dict):
        return {k: strict_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [strict_json(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _json(obj):
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)
