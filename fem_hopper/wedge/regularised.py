"""The 2D model's regularisations and its way into the first increment.

A mixin of :class:`fem_hopper.wedge.model.WedgeFE`: the regularising cohesion
that grows with the gravity factor and the filling apex tangent
(``material_at``), the Duvaut-Lions viscosity of discharge (``material_for``),
the start detour from associated flow (``start_paths``), and what
``summary.json`` says of them (``regularisation_summary``). It needs the model's
``case``, ``material``, ``cohesion``, ``cohesion_scales``, ``apex_filling``,
``viscosity``, ``coef`` and ``prescribed_dofs``. **Compression positive.**
"""

from __future__ import annotations

import copy
from dataclasses import replace

# Duvaut-Lions relaxation length (u1_bar) of discharge when the case does not set
# [solver] viscosity_2d. Rate independent, a cohesionless discharge with psi = 0 has
# no unique incremental solution once a mechanism forms (Newton chatters at
# relative residuals of 1e-8 and the increment is cut back to nothing): 21 of the 48
# default-mesh rows of verification/grid_2d.py stopped, between u1_bar 3.75 and 57.6
# (session 12, with the walks of sessions 8-11: still 8 of 48, and 2 of the 8 h/2
# rows). With 0.004 every row of the grid that finishes filling discharges to the end.
# Filling has no outlet motion and stays rate independent; viscosity_2d = 0
# restores the rate-independent discharge.
VISCOSITY_2D = 4e-3
# Halving it, on the same grid (``--half``): the largest change of a wall segment
# force over the run's peak wall force, and how many of the rows with a half run
# stay within the 1 % criterion (verification/grid_2d.csv, column
# half_segment_over_peak_wall_force; tests/test_grid_2d.py keeps both equal to it)
MEASURED_HALF_VISCOSITY_EFFECT = 0.03476
MEASURED_ROWS_WITHIN_CRITERION = (42, 56)
# the same for each segment's envelope, its largest force over the run (column
# half_envelope_over_peak_wall_force): what the loads reach, not when
MEASURED_HALF_ENVELOPE_EFFECT = 0.02766
MEASURED_ENVELOPE_ROWS_WITHIN_CRITERION = (52, 56)
# changes that are no rate effect, on the 48 default-mesh rows
# (verification/branch_noise.py; tests/test_branch_noise.py keeps these equal to
# verification/branch_noise.csv): the largest change of a segment force over the
# peak wall force with the viscosity 1 % larger or smaller, and with twice the
# increments; and of the default-mesh rows above the criterion, how many see one
# of those changes above it too (the half change there is noise between the answers
# of non-unique increments, not the viscosity's effect)
MEASURED_ONE_PERCENT_EFFECT = 0.04254
MEASURED_TWICE_INCREMENTS_EFFECT = 0.03551
MEASURED_NOISE_ROWS = (10, 11)


# the viscosity walk (``viscous_paths``): the Duvaut-Lions ratio q it starts from,
# and the factor between stages: q = VISCOUS_WALK_START 4^(-8 (1 - s)) at s > 0, in
# steps of s of 1/8 (q from 1 down to 6e-5, then 0). Measured on grid row h/2
# 30/30/30/15/0 (regularised), whose filling stopped at load 0.0104 after 10
# cut-backs: from q = 1 the stages at q/4 each took 3-7 iterations and the
# rate-independent solve at the end converged
VISCOUS_WALK_START = 1.0
VISCOUS_WALK_STAGES = 8
# where the walk's rate-independent solve fails, its last viscous stage stands as
# the increment if its ratio is at most this: 4^-4 = 0.0039, the stage at half the
# way, just below the ratio eta/du = 0.004 that the default discharge viscosity
# takes in every increment of the grid's discharge (du = 1). Rows h/4 15/40/40/5/10
# and 30/30/30/15/0 reached 0.0039 and stalled at 0.00098
VISCOUS_WALK_ACCEPT = 4.0 ** -4


class WedgeRegularised:
    """material_at, material_for, start_paths, viscous_paths, with_viscosity,
    regularisation_summary, failure_hint."""

    # a Duvaut-Lions ratio added to the model's own (0: the model): set on the
    # viscosity walk's copies only
    walk_viscous_ratio = 0.0
    viscous_accept = VISCOUS_WALK_ACCEPT

    # the detour into the first increment starts from associated flow with this
    # factor on the regularising cohesion: what let the first filling increment
    # on 8k triangles converge (10 iterations; without it that stage already
    # failed)
    START_COHESION = 10.0

    @property
    def start_paths(self):
        """The detour into the first increment: ((path, first step), ...), for the driver.

        With non-associated flow (psi < phi) plain Newton wanders on fine meshes
        in the first increment, while with associated flow it converges. So the
        driver solves the first increment, from the virgin state, along these
        paths of model copies, each ``path(s)`` walked from s = 1 to s = 0 (each
        from the last answer, :func:`fem_hopper.walks.start_walk`):
        associated flow with START_COHESION times the regularising cohesion, then
        with the model's, in one step; then psi from phi down to the model's, in
        steps of half the way that the driver halves where one fails (only
        where the fixed steps fail). The last stage is the model's own solve,
        which alone defines the new state. Empty when elastic or already
        associated. (Using the detour on every retried increment as well was
        tried: it made a mu = phi run with the regularised wall law fail.)
        """
        mat = self.material
        if not self.case.plasticity or mat.psi >= mat.phi:
            return ()

        def associated(s):
            return self._variant(mat.phi, 1.0 + s * (self.START_COHESION - 1.0))

        def dilatant(s):
            return self if s == 0.0 else self._variant(mat.psi + s * (mat.phi - mat.psi))

        return ((associated, 1.0), (dilatant, 0.5))

    @property
    def viscous_paths(self):
        """A walk to an increment that Newton cannot find rate independently:
        ((path, first step),), for the driver's last resort.

        ``path(s)`` is this model with a Duvaut-Lions ratio q(s) added to its
        own (q(1) = VISCOUS_WALK_START, a quarter per eighth of the way, q(0) = 0:
        the model itself). The viscous increment has a solution where the rate
        independent one is not found (its stress lies between the trial and the
        return, and so does its tangent), and each stage starts from the last
        one's answer. Only the last stage, the model's own solve, defines the new
        state: the walk changes Newton's path, not the increment's answer. Empty
        when elastic.
        """
        if not self.case.plasticity:
            return ()

        def viscous(s):
            if s == 0.0:
                return self
            other = copy.copy(self)
            other.walk_viscous_ratio = VISCOUS_WALK_START * 4.0 ** (
                -VISCOUS_WALK_STAGES * (1.0 - s))
            return other

        return ((viscous, 1.0 / VISCOUS_WALK_STAGES),)

    def with_viscosity(self, eta):
        """A copy with the discharge viscosity ``eta`` (and a case that says so) on
        the same mesh, for a second run beside this one's (the half-viscosity
        check); it shares the set-up, read only, and has linear solvers of its own."""
        other = self._second_run(viscosity_2d=eta)
        other.viscosity = eta
        return other

    def with_cosserat_length(self, length):
        """A copy with the micro-rotations' internal length ``length`` (> 0; a case
        that says so) on the same mesh and tangent pattern, for the half-length
        check; linear solvers of its own."""
        other = self._second_run(cosserat_length_2d=length)
        other.cosserat_length = length
        other.set_micro_rotation_length(length)
        return other

    def with_discharge_steps(self, steps):
        """A copy whose case discharges in ``steps`` increments, on the same mesh with
        the same settings, for the branch-noise control of the half-value checks."""
        return self._second_run(discharge_steps=steps)

    def _second_run(self, **case_changes):
        """A shallow copy with a changed case and empty linear-solver caches (a
        factorisation belongs to one run's tangents)."""
        other = copy.copy(self)
        other.case = replace(self.case, **case_changes)
        other._linear_cache = {}
        other._linear_evicted = {"analyses": 0, "fallbacks": 0}
        return other

    def _variant(self, psi, c_factor=1.0):
        """A shallow copy with another psi and a factor on the regularising cohesion
        (the mesh, maps and factorisations are shared, read only)."""
        other = copy.copy(self)
        other.material = replace(self.material, psi=psi)
        other.cohesion = self.cohesion * c_factor
        return other

    def regularisation_summary(self):
        """summary.json's ``regularisation``: the discharge viscosity, where it came
        from and its measured effect: this run's own when ``fem-hopper run
        --check-regularisation`` measured it (the caller adds it), else the
        largest found on the shipped grid, named as such."""
        given = self.case.viscosity_2d is not None
        reg = {"viscosity_2d": self.viscosity,
               "viscosity_2d_source": "case [solver]" if given else "model default",
               "rate_independent": self.viscosity == 0 or not self.case.plasticity,
               "applies_to": "discharge only (filling has no outlet motion)",
               # the internal length of the micro-rotations (wedge/cosserat.py), l / z1
               "cosserat_length_2d": self.case.cosserat_length_2d,
               "continuum": ("Cosserat (micro-rotations, skew stress bounded by the "
                             "shear strength), in discharge; filling classical"
                             if self.case.cosserat_length_2d > 0 else "classical")}
        if self.viscosity > 0 and self.case.plasticity:
            within, rows = MEASURED_ROWS_WITHIN_CRITERION
            env_within, env_rows = MEASURED_ENVELOPE_ROWS_WITHIN_CRITERION
            reg["half_value_effect_on_grid"] = {
                "segment_change_over_peak_wall_force": MEASURED_HALF_VISCOSITY_EFFECT,
                "criterion": 0.01,
                "rows_within_criterion": f"{within} of {rows}",
                "envelope_change_over_peak_wall_force": MEASURED_HALF_ENVELOPE_EFFECT,
                "envelope_rows_within_criterion": f"{env_within} of {env_rows}",
                "measured_by": "verification/grid_2d.py --half (verification/grid_2d.csv)",
                "note": "the grid's largest, not this run's: fem-hopper run "
                        "--check-regularisation measures this run's, with a control "
                        "run for its own branch noise"}
            noisy, above = MEASURED_NOISE_ROWS
            reg["noise_on_grid"] = {
                "one_percent_viscosity_change_over_peak_wall_force":
                    MEASURED_ONE_PERCENT_EFFECT,
                "twice_the_increments_change_over_peak_wall_force":
                    MEASURED_TWICE_INCREMENTS_EFFECT,
                "default_mesh_rows_above_criterion_where_these_exceed_it_too":
                    f"{noisy} of {above}",
                "measured_by": "verification/branch_noise.py "
                               "(verification/branch_noise.csv)",
                "note": "changes that are no rate effect move single segment forces of "
                        "N = 5 rows as much as halving the viscosity does: there the "
                        "half-value change is the noise between the answers of "
                        "non-unique increments, not the viscosity's effect"}
        return reg

    def failure_hint(self, filling=False):
        """Advice appended to a failed run's message (``filling``: it failed in
        filling), or ""."""
        c = self.case
        if filling and c.psi == 0 and c.plasticity:
            # measured before the relaxation at the load (verification/sawtooth*.csv):
            # 15/30/40/5/0 stopped in its first increment on 14976 triangles where
            # psi = 10 ran; 30/30/40/5/0 on 2016, and ran on 528. Relaxed, both pass
            # their first increment (docs/models.md)
            return (" (2D filling with psi = 0 can stop on fine meshes, where Newton finds "
                    "no increment of the non-associated flow, even relaxed at the load; the "
                    "discharge viscosity does not act in filling; measured, a coarser mesh "
                    "or psi = 10 ran where psi = 0 stopped: docs/models.md, \"2D on fine "
                    "meshes with psi = 0\")")
        if c.psi == 0 and c.plasticity and self.viscosity == 0:
            # measured: the default viscosity completes the grid's rows that stop
            return (" (2D with psi = 0 and viscosity_2d = 0 has no unique discharge "
                    f"increment once a mechanism forms; the default {VISCOSITY_2D:g} "
                    "lets it run: README, \"2D on fine meshes with psi = 0\")")
        return ""

    def material_at(self, load):
        """The regularising cohesion grows with the gravity factor (c = load c_2d).

        A cohesionless Mohr-Coulomb body under gravity alone is self-similar: the
        state at load l is l times the state at load 1, so the filling increments
        after the first are exact rescalings and the secant predictor lands on
        them. A constant regularising cohesion broke that at small loads (at
        load 0.07 it is 1.4 % of gamma l z1) and filling on 8k triangles failed
        there; scaled with the load it keeps the self-similarity, and at the end of
        filling (load 1, all of discharge) it is the reported cohesion_bar_used.
        A real cohesion ([material] c > 0) is not scaled.

        The apex tangent is APEX_STIFFNESS_2D of the elastic one while the gravity
        ramps (load < 1), where whole free-surface patches sit at the apex and a
        consistent (near-zero) apex tangent leaves Newton near-singular, and
        APEX_STIFFNESS_2D_DISCHARGE from the end of filling on: there only a few
        points are at the apex, and the inconsistent 1e-2 tangent slowed Newton's
        tail to a linear rate of about 0.4 and stalled discharge increments at
        relative residuals of 1e-8. A given [solver] apex_stiffness holds
        throughout. The tangent does not change converged states.
        """
        changes = {}
        if self.cohesion_scales:
            changes["c"] = load * self.cohesion
        if load < 1.0:
            changes["apex_stiffness"] = self.apex_filling
        return replace(self.material, **changes) if changes else self.material

    def material_for(self, u, state, load):
        """material_at(load), with the Duvaut-Lions ratio of the increment.

        With the viscosity eta > 0 (``[solver] viscosity_2d``, default
        VISCOSITY_2D) the outlet displacement is the
        pseudo-time: q = eta/(u1 - u1_old), u1 read from u's outlet dofs and
        u1_old from the converged state (``state["u1"]``, set by the driver).
        Filling (no outlet motion) stays rate independent. Why: with psi = 0 on
        fine meshes the rate-independent discharge has no unique incremental
        solution and Newton chatters (README); the viscosity restores a
        well-posed increment, and its stresses tend to the rate-independent ones
        as eta -> 0 (measured in the README). A copy on the viscosity walk
        (``viscous_paths``) adds its ``walk_viscous_ratio`` to q, in filling too.
        """
        mat = self.material_at(load)
        eta = self.viscosity
        q = self.walk_viscous_ratio
        if eta > 0 and self.case.plasticity:
            du = self.outlet_u1(u) - state.get("u1", 0.0)
            q += eta / du if du > 0 else 0.0
        return replace(mat, viscous_ratio=q) if q > 0 else mat

    def outlet_u1(self, u):
        """u1 of a displacement field, from its prescribed outlet dofs."""
        c = self.coef
        return float(c @ u[self.prescribed_dofs] / (c @ c))
