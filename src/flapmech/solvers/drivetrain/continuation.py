"""Operating points of the coupled drive train against a parameter: ``drivetrain_continuation``.

The paper runs the motor at a constant crank speed (Sec. IV). Coupled to a resonant load the
motor does not: as the supply voltage rises, the crank speed is held near the wings' resonance
(the resonance absorbs the extra power), until that branch folds and the speed jumps to a fast
branch on which the wings barely flap (the Sommerfeld effect, docs/paper-discrepancies.md).
Between the folds both branches are stable, joined by an unstable one.

Pseudo-arclength continuation of the periodic orbit of ``solve.py`` in one parameter lambda
(``voltage_V`` by default, or any field of the motor by name, or ``flywheel_inertia_kg_m2``, or the
``throttle`` of a vehicle's driver at a state of charge of its cell, which sets both the motor's
voltage and its series resistance, ``flapmech.vehicle.cell_supply``):
unknowns u = (z, lambda / lambda_ref), z the section unknowns of ``solve.TrainMap``, followed by
the arclength engine of ``solvers/arclength.py``: tangent = null vector of [F_z | F_lambda] (F_z
from the variational equations, F_lambda by a forward difference of the map, the one finite
difference here: the parameter enters the kernel's vectors, not the state), the bordered
corrector with the previous point's F_lambda, folds where the tangent's lambda component changes
sign (located linearly between the two points). Where the corrector stalls at a kink of the
section map (a lock graze), longer steps step over it, or a natural step at fixed parameter
crosses it. Each point is labelled stable when its Floquet multipliers (the section map's
eigenvalues) lie inside the unit circle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flapmech.errors import InputError, check_range
from flapmech.results import Result, draw_panels
from flapmech.solvers.arclength import Arc, Arclength, ArcPoint
from flapmech.solvers.drivetrain.section import Train, TrainMap, robust_section
from flapmech.solvers.drivetrain.solve import (START_TYPES, DriveTrainShooting, check_start, drivetrain_steady_state,
                                               solve_section, vehicle_parts)
from flapmech.solvers.drivetrain.startup import Resonant, Rest, start_from
from flapmech.vehicle import Vehicle, VehicleParts, cell_supply, vehicle_at
from flapmech.solvers.newton import MapEvaluation, Newton


@dataclass(frozen=True)
class DriveTrainContinuation:
    """Settings of the drive-train continuation (an immutable strategy object).

    max_step, min_step : arclength step bounds in the scaled unknowns (rad, rad/s over omega_ref,
    lambda / lambda_ref).  first_step : the first step.  max_points : points at most.
    tol : corrector tolerance (scaled residual).  max_corrector : Newton iterations per point.
    rtol : integration tolerance.
    """

    max_step: float = 0.08
    min_step: float = 1e-4
    first_step: float = 0.01
    max_points: int = 400
    tol: float = 1e-6
    max_corrector: int = 8
    rtol: float = 1e-7


_FIELDS = ("parameter_value", "mean_crank_speed_hz", "total_lift_N", "electrical_power_W", "speed_ripple",
           "flap_amplitude_deg", "floquet_max_abs", "stable", "branch")


@dataclass(frozen=True, eq=False, repr=False)
class DriveTrainSweep(Result):
    """The drive train's periodic operating points along a parameter, in arclength order (SI).

    Attributes
    ----------
    parameter : str
        The parameter's name (``voltage_V``, a motor field, or ``flywheel_inertia_kg_m2``).
    parameter_value : ndarray
        Its value at each point (its unit: the name's).
    mean_crank_speed_hz, total_lift_N, electrical_power_W, speed_ripple : ndarray
        Mean crank speed (Hz), both wings' mean lift (N), mean V I (W), (max - min) / mean speed.
    flap_amplitude_deg : ndarray
        Mean of the two wings' flapping amplitudes (deg).
    floquet_max_abs : ndarray
        Largest Floquet multiplier modulus; ``stable`` = < 1.
    branch : ndarray of int
        Which traced curve a point is on (one per start and direction, in the order traced).
    fold_values : ndarray
        Parameter values of the folds passed (the tangent's parameter component changes sign).
    converged : bool
        Whether the continuation reached the end of the range.
    message : str
    """

    parameter: str
    parameter_value: np.ndarray
    mean_crank_speed_hz: np.ndarray
    total_lift_N: np.ndarray
    electrical_power_W: np.ndarray
    speed_ripple: np.ndarray
    flap_amplitude_deg: np.ndarray
    floquet_max_abs: np.ndarray
    stable: np.ndarray
    branch: np.ndarray
    fold_values: np.ndarray
    converged: bool
    message: str
    points: list = field(default_factory=list, repr=False)  # (u, s) per point, for warm starts

    def _repr_figures(self) -> dict:
        return dict(parameter=self.parameter, points=int(self.parameter_value.size),
                    stable_points=int(np.sum(self.stable)),
                    folds=", ".join(f"{v:.5g}" for v in self.fold_values) or "none")

    def states_at(self, value: float) -> list[dict]:
        """The operating points where the curve crosses ``value`` (linear between neighbours)."""
        v = self.parameter_value
        out = []
        for i in range(v.size - 1):
            a, b = v[i] - value, v[i + 1] - value
            if a == 0.0 or a * b < 0.0:
                w = 0.0 if a == 0.0 else a / (a - b)
                if self.branch[i] != self.branch[i + 1]:
                    continue
                row = {k: float(getattr(self, k)[i] + w * (getattr(self, k)[i + 1] - getattr(self, k)[i]))
                       for k in _FIELDS[1:-2]}
                row["stable"] = bool(self.stable[i] and self.stable[i + 1])
                out.append(row)
        return out

    def _record(self) -> dict[str, Any]:
        """The points (lists along the curve), the folds and the status: ``to_dict()`` is what
        ``flapmech drivetrain-sweep --json`` prints."""
        out: dict[str, Any] = {"parameter": self.parameter}
        for k in _FIELDS:
            out[k] = getattr(self, k).tolist()
        out.update(fold_values=self.fold_values.tolist(), converged=bool(self.converged), message=self.message)
        return out

    def to_xarray(self):
        import xarray as xr

        data = {k: ("point", getattr(self, k)) for k in _FIELDS}
        return xr.Dataset(data, attrs=dict(parameter=self.parameter, converged=int(self.converged),
                                           message=self.message, fold_values=self.fold_values))

    def plot(self, ax=None, *, value_range=None, weight_N: float | None = None, title: str | None = None):
        """Mean crank speed (the main panel), total lift and electrical power against the parameter;
        unstable stretches dashed, folds marked.

        ``ax``: one Axes (the main panel), three (every panel), or None for a new Figure (no
        pyplot). ``value_range``: (lo, hi) of the axis, the range asked for (default: the points').
        ``weight_N``: the vehicle's weight (N), drawn on the lift panel. ``title``: what the sweep
        is of (a design's name). Returns the Figure.
        """
        from matplotlib.lines import Line2D

        from flapmech.style import legend_outside

        v = self.parameter_value

        def runs():
            """Index ranges [i, j] of neighbouring points on one branch with one stability: a dash
            pattern drawn along a whole stretch shows, one restarted on every short segment does not."""
            i = 0
            while i < v.size - 1:
                st = bool(self.stable[i] and self.stable[i + 1])
                j = i + 1
                while (j < v.size - 1 and self.branch[j] == self.branch[j + 1] == self.branch[i]
                       and bool(self.stable[j] and self.stable[j + 1]) == st):
                    j += 1
                if self.branch[i] == self.branch[i + 1]:
                    yield i, j, st
                i = j

        def panel(y, label, weight=None):
            def draw(ax):
                for i, j, st in runs():
                    ax.plot(v[i:j + 1], y[i:j + 1], color="C0" if st else "C3", ls="-" if st else "--", lw=1.8)
                for fv in self.fold_values:
                    ax.axvline(fv, color="0.6", lw=0.8, ls=":")
                if weight is not None:
                    ax.axhline(weight, color="k", lw=1.0, ls="-.")
                ax.set_ylabel(label)
                ax.grid(alpha=0.3)
            return draw

        fig, axes = draw_panels(ax, (panel(self.mean_crank_speed_hz, "mean crank speed (Hz)"),
                                     panel(1e3 * self.total_lift_N, "total mean lift (mN)",
                                           None if weight_N is None else 1e3 * weight_N),
                                     panel(self.electrical_power_W, "electrical power (W)")),
                                figsize=(7, 7.5), sharex=True)
        if value_range is not None:
            axes[-1].set_xlim(*value_range)
        for k, fv in enumerate(self.fold_values):
            axes[0].annotate(f"fold {k + 1}", xy=(fv, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 3),
                             textcoords="offset points", ha="center", va="bottom", fontsize=8, color="0.4")
        handles = [Line2D([], [], color="C0", lw=1.8), Line2D([], [], color="C3", ls="--", lw=1.8),
                   Line2D([], [], color="0.6", ls=":")]
        labels = ["stable", "unstable", "fold"]
        if weight_N is not None:
            handles.append(Line2D([], [], color="k", ls="-.", lw=1.0))
            labels.append(f"vehicle weight ({1e3 * weight_N:.0f} mN)")
        legend_outside(axes[0], handles, labels)
        names = {"voltage_V": "supply voltage (V)", "flywheel_inertia_kg_m2": "flywheel inertia (kg m^2)",
                 "gear_ratio": "gear ratio (-)", "throttle": "throttle (-)"}
        axes[-1].set_xlabel(names.get(self.parameter, f"{self.parameter} (SI)"))
        axes[0].set_title((f"{title}: " if title else "coupled drive train: ") + "periodic operating points"
                          + ("" if self.converged else " (stopped early)"), pad=16, fontsize="medium")
        return fig


class _Curve:
    """The section map at parameter lambda = mu * lambda_ref, for fixed lock states at the section:
    a curve of the arclength engine (``solvers/arclength.py``)."""

    def __init__(self, design, motor, linkage, flywheel, parameter, lam_ref, s, w_ref, rtol, x_template,
                 section_rad, motor_at=None):
        self.parts = (design, motor, linkage, flywheel)
        self.motor_at = motor_at  # lambda -> the motor, for a parameter that sets several of its fields
        self.section_rad = section_rad
        self.parameter = parameter
        self.lam_ref = lam_ref
        self.s = s
        self.w_ref = w_ref
        self.rtol = rtol
        self.x_template = x_template
        self.period_guess = None
        self._trains = {}

    def train(self, mu):
        key = float(mu)
        tr = self._trains.get(key)
        if tr is None:
            design, motor, linkage, fw = self.parts
            lam = mu * self.lam_ref
            if self.parameter == "flywheel_inertia_kg_m2":
                fw = lam
            elif "." in self.parameter:  # a design key, e.g. springs.K_f1_Nm_per_rad
                section, key = self.parameter.split(".", 1)
                design = design.replace(**{section: {key: lam}})
            elif self.motor_at is not None:
                motor = self.motor_at(lam)
            elif self.parameter == "voltage_V":
                motor = motor.with_voltage(lam)
            else:
                motor = replace(motor, **{self.parameter: lam})
            tr = Train(design, motor, linkage, fw, self.rtol, 1e-3).with_section(self.section_rad)
            if len(self._trains) > 8:
                self._trains.clear()
            self._trains[key] = tr
        return tr

    def map(self, mu) -> TrainMap:
        tm = TrainMap(self.train(mu), self.s, self.w_ref, self.rtol, samples=256)
        tm.x_template = self.x_template.copy()
        if self.period_guess is not None:
            tm.period_guess = self.period_guess
        return tm

    def evaluate(self, u, with_jacobian=True) -> MapEvaluation | None:
        """F and (with ``with_jacobian``) F_z at u, the payload (TrainMap, its MapEvaluation), or
        None; sampled at the last evaluation's period."""
        if self.motor_at is not None and u[-1] <= 0.0:
            return None  # no throttle below 0
        tm = self.map(u[-1])
        ev = tm(u[:-1], with_jacobian, True)
        if ev is None:
            return None
        self.period_guess = ev.payload[1].period_s
        return MapEvaluation(ev.F, ev.J, (tm, ev))

    def parameter_derivative(self, u, ev: MapEvaluation):
        """dF / d mu by a forward difference of the map (one revolution without variational equations);
        backward where the throttle's would step past full throttle (the map's kink, see
        :func:`throttle_motor`)."""
        d = 1e-6 * max(abs(u[-1]), 1.0)
        if self.motor_at is not None and (u[-1] + d) * self.lam_ref > 1.0 >= u[-1] * self.lam_ref:
            d = -d
        out = self.evaluate(np.concatenate([u[:-1], [u[-1] + d]]), False)
        if out is None:
            return None
        return (out.F - ev.F) / d

    @staticmethod
    def residual_weights(u):
        return None  # the section map's residual is scaled already


def _natural_step(cur, u, t, method):
    """From u, a point of the curve at mu + d (d along the tangent's parameter direction, 1 %..4 % of
    the reference value) by Newton at fixed parameter -- marching revolutions where it fails --
    with the same lock states at the section. Returns (u, MapEvaluation, F_mu) or None."""
    sign = 1.0 if t[-1] >= 0.0 else -1.0
    x = cur.map(u[-1]).to_x(u[:-1])
    for d in (0.01, 0.02, 0.04):
        mu = u[-1] + sign * d
        x_new, s_new, nm, _, _ = solve_section(cur.train(mu), x, cur.s, method.tol, 12)
        if nm is None or not nm.converged or tuple(s_new) != tuple(cur.s):
            continue
        tm = cur.map(mu)
        v = np.concatenate([tm.to_z(x_new), [mu]])
        ev = cur.evaluate(v)
        if ev is None:
            continue
        Fm = cur.parameter_derivative(v, ev)
        if Fm is not None:
            return v, ev, Fm
    return None


def _robust_section(res, rtol):
    """A section far from every lock switch (``solve.robust_section``) and the orbit refined there."""
    train = Train(res.design, res.motor, res.linkage, res.flywheel_inertia_kg_m2, rtol, 1e-3)
    angle, x, s = robust_section(train, res.section_state, res.section_lock_states, res.period_s)
    x, s, nm, _, _ = solve_section(train.with_section(angle), x, s, 1e-8, 12)
    return angle, x, tuple(s)


def throttle_motor(vehicle: Vehicle, state_of_charge: float, motor):
    """throttle d -> ``motor`` on the vehicle's cell through its driver at ``state_of_charge``: the
    (voltage, series resistance) of :func:`flapmech.vehicle.cell_supply`, as :func:`vehicle_at` sets them.

    Past full throttle, where only the continuation's predictor and corrector go (to see the
    curve leave the range), the cell is wired straight to the motor (the resistance of d = 1) at
    d V_oc: the map stays continuous, with a kink at d = 1.
    """
    v_oc = vehicle.battery.open_circuit_voltage_V(state_of_charge)
    full = cell_supply(vehicle, state_of_charge, 1.0)

    def at(d: float):
        supply = cell_supply(vehicle, state_of_charge, d) if d <= 1.0 else (d * v_oc, full.series_resistance_ohm)
        return replace(motor, voltage_V=supply[0], battery_resistance_ohm=supply[1])

    return at


def parameter_start_value(design, motor, flywheel_inertia_kg_m2, parameter) -> float:
    """The parameter's own value: the flywheel, a numeric motor field, or a design key ``section.key``."""
    from flapmech.actuator.motor import MotorGearbox

    if parameter == "flywheel_inertia_kg_m2":
        return float(flywheel_inertia_kg_m2)
    if "." in parameter:
        section, key = parameter.split(".", 1)
        value = getattr(getattr(design, section, None), key, None)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif parameter in MotorGearbox.__dataclass_fields__ and isinstance(getattr(motor, parameter), (int, float)):
        return float(getattr(motor, parameter))
    names = sorted(k for k in MotorGearbox.__dataclass_fields__ if isinstance(getattr(motor, k), (int, float)))
    raise InputError(f"must be throttle, flywheel_inertia_kg_m2, a numeric motor field ({', '.join(names)}) or a "
                     f"numeric design key as section.key (e.g. springs.K_f1_Nm_per_rad), got {parameter!r}",
                     key="parameter")


def _point_row(tm, x, rev, value, var_rev=None):
    """The point's quantities from its revolution ``rev``; its multipliers from ``var_rev`` (the
    last revolution with variational equations, ``rev`` itself by default)."""
    T = rev.period_s
    from flapmech.actuator.drivetrain.model import IL, IR, ML, MR, Q_ELEC, W1

    y = rev.y_end
    mu = tm.multipliers(rev if var_rev is None else var_rev)
    Y = rev.samples  # 256 samples over (about) one period
    w = Y[:, W1]
    amp = [math.degrees(float(np.nanmax(np.abs(Y[:, o])))) for o in (ML, MR)]
    mu_max = float(np.max(np.abs(mu)))
    return dict(parameter_value=value, mean_crank_speed_hz=1.0 / T, total_lift_N=(y[IL] + y[IR]) / T,
                electrical_power_W=y[Q_ELEC] / T, speed_ripple=(np.nanmax(w) - np.nanmin(w)) / (2 * math.pi / T),
                flap_amplitude_deg=0.5 * (amp[0] + amp[1]), floquet_max_abs=mu_max, stable=mu_max < 1.0)


def drivetrain_continuation(vehicle: Vehicle | VehicleParts | None = None, *, parameter: str = "voltage_V",
                            value_range: tuple[float, float] | None = None, start=(Resonant(), Rest()),
                            method: DriveTrainContinuation = DriveTrainContinuation(),
                            progress=None, state_of_charge: float = 1.0) -> DriveTrainSweep:
    """Follow the drive train's periodic operating point in ``parameter``, through folds.

    Parameters
    ----------
    vehicle : Vehicle or VehicleParts, optional
        As in :func:`drivetrain_steady_state` (default: the default parts); the curve starts at the
        motor's (or flywheel's) own value of ``parameter``, on the operating point that ``start`` seeks.
    parameter : str
        ``"voltage_V"``, another numeric field of the motor (e.g. ``"gear_ratio"``),
        ``"flywheel_inertia_kg_m2"``, a numeric design key as ``section.key`` (e.g.
        ``"springs.K_f1_Nm_per_rad"``), or ``"throttle"``: the driver's throttle d (-) of a
        :class:`~flapmech.vehicle.Vehicle` flying on its cell at ``state_of_charge``
        (:func:`flapmech.vehicle.vehicle_at`), from full throttle (d = 1, where ``start`` applies)
        down; ``value_range`` within (0, 1].
    value_range : (float, float)
        The range of the parameter. From each start's operating point (at the motor's own value of
        the parameter, which must lie in the range) the curve is followed up and down until it
        leaves the range -- through as many folds as it meets.
    start : start strategy or a sequence of them
        The operating points to start from (``drivetrain_steady_state``'s ``start``: ``Resonant()``,
        ``Rest()``, ``Ramp(ramp_s)``, or their names): by default the resonant one and the one a
        start from rest reaches; a start that reaches an operating point already traced is skipped.
    method : DriveTrainContinuation
    progress : callable, optional
        Called with (points so far, current parameter value).
    state_of_charge : float
        The cell's state of charge (-, in [0, 1]) with ``parameter="throttle"``; unused otherwise.

    Returns
    -------
    DriveTrainSweep
    """
    motor_at = None
    if parameter == "throttle":
        if not isinstance(vehicle, Vehicle):
            raise InputError("the throttle drives a vehicle's cell through its driver: give a Vehicle, got "
                             f"{type(vehicle).__name__}", key="vehicle")
        soc = check_range(state_of_charge, "state_of_charge", 0.0, 1.0)
        design, motor, linkage, flywheel_inertia_kg_m2 = vehicle_parts(vehicle_at(vehicle, soc, 1.0))
        motor_at, lam0 = throttle_motor(vehicle, soc, motor), 1.0
    else:
        design, motor, linkage, flywheel_inertia_kg_m2 = vehicle_parts(vehicle)
        lam0 = parameter_start_value(design, motor, flywheel_inertia_kg_m2, parameter)
    if value_range is None or len(value_range) != 2:
        raise InputError("is needed: (lowest, highest) value of the parameter", key="value_range")
    lo, hi = (check_range(v, "value_range", 0.0, 1.0 if motor_at else None, lo_open=True) for v in value_range)
    if not lo <= lam0 <= hi or hi <= lo:
        raise InputError(f"must contain the start value {lam0:.6g} and not be empty, got ({lo:.6g}, {hi:.6g})",
                         key="value_range")
    starts = (start,) if isinstance(start, (str, *START_TYPES)) else tuple(start)
    lam_ref = lam0 if lam0 > 0 else 1.0
    rows_all, folds_all, pts_all, notes, seen = [], [], [], [], []
    all_done = True
    for branch, st in enumerate(starts):
        how = start_from(st) if isinstance(st, str) else check_start(st)
        st = st if isinstance(st, str) else type(st).__name__.lower()  # its name in the notes
        first = drivetrain_steady_state(VehicleParts(design, motor, linkage, flywheel_inertia_kg_m2),
                                        start=how, method=DriveTrainShooting(rtol=method.rtol))
        if not first.converged:
            notes.append(f"start {st!r}: no periodic operating point ({first.message})")
            all_done = False
            continue
        if any(abs(first.mean_crank_speed_hz - f) <= 1e-4 * f for f in seen):
            notes.append(f"start {st!r} reaches the same operating point as an earlier start")
            continue
        seen.append(first.mean_crank_speed_hz)
        section, x0, s0 = _robust_section(first, method.rtol)
        cur = _Curve(design, motor, linkage, flywheel_inertia_kg_m2, parameter, lam_ref, s0, x0[0], method.rtol,
                     x0, section, motor_at)
        for direction in (1.0, -1.0):
            end = hi if direction > 0 else lo
            if abs(end - lam0) <= 1e-12 * max(abs(lam0), 1.0):
                continue
            others = np.array([(r["parameter_value"], r["mean_crank_speed_hz"]) for r in rows_all]).reshape(-1, 2)
            rows, folds, done, msg, pts = _trace(cur, x0, lam0, lam_ref, direction, lo, hi, method, progress,
                                                 parameter, others)
            key = len(pts_all)
            for r in rows:
                r["branch"] = key
            rows_all += rows
            folds_all += folds
            pts_all.append(pts)
            all_done &= done
            notes.append(f"from the {st} start {'up' if direction > 0 else 'down'}: {msg}")
    folds = []
    for fv in sorted(folds_all):  # the same fold met by two traces
        if not folds or abs(fv - folds[-1]) > 1e-3 * lam_ref:
            folds.append(fv)
    return _sweep(parameter, rows_all, folds, all_done, "; ".join(notes), pts_all)


def _arclength(method: DriveTrainContinuation) -> Arclength:
    """The engine's settings for the section map: steps grown by 1.5 after a corrector of at most
    three iterations, else shrunk by 0.8; the previous point's parameter column; the corrector's
    last iterate without variational equations where it is predicted to converge (its tangent and
    multipliers are those of the iterate before it, within 100 tol); kinks stepped over."""
    return Arclength(first_step=method.first_step, min_step=method.min_step, max_step=method.max_step,
                     grow=1.5, grow_iterations=3, shrink=0.8, shrink_iterations=4,
                     corrector=Newton(tol=method.tol, max_iter=method.max_corrector, max_step=0.05, coarse_until=0.0,
                                      skip_last_variational=True),
                     confine_iterates=False, column="previous", renormalize_tangent=True, fold_evaluations=0)


def _row(p: ArcPoint, value: float, own_multipliers: bool = False) -> dict:
    """The point's quantities; its multipliers from the corrector's last revolution with the
    variational equations (with ``own_multipliers``: from the point's own revolution)."""
    tm, ev = p.evaluation.payload
    var_rev = None if own_multipliers else p.jacobian_evaluation.payload[1].payload[1]
    return _point_row(tm, tm.to_x(p.u[:-1]), ev.payload[1], value, var_rev)


def _trace(cur, x0, lam0, lam_ref, direction, lo, hi, method, progress, parameter, others):
    """One continuation from the orbit at x0 (parameter lam0) in ``direction``, until it leaves [lo, hi]."""
    tm = cur.map(lam0 / lam_ref)
    engine = Arc(cur, _arclength(method))
    p = engine.start(np.concatenate([tm.to_z(x0), [lam0 / lam_ref]]), direction)
    if p is None:
        return [], [], False, "the start point could not be re-evaluated", []
    rows = [_row(p, lam0, own_multipliers=True)]
    pts = [p.u.copy()]
    folds: list[float] = []
    kinks: list[float] = []
    msg, done = f"stopped after {method.max_points} points", False
    steps = engine.trace(p, cross_kink=lambda q: _natural_step(cur, q.u, q.tangent, method))
    for step in steps if len(rows) < method.max_points else ():  # (none when the start fills max_points)
        q = step.point
        lam = float(q.u[-1] * lam_ref)
        if step.kink == "crossed":
            kinks.append(lam)
            rows.append(_row(q, lam, own_multipliers=True))
            pts.append(q.u.copy())
        else:
            if step.kink == "skipped":
                kinks.append(float(step.previous.u[-1] * lam_ref))
            if step.fold is not None:  # the parameter turned back: a fold between the points
                folds.append(float(step.fold * lam_ref))
            rows.append(_row(q, lam))
            pts.append(q.u.copy())
            if progress is not None:
                progress(len(rows), lam)
            if lam > hi * (1 + 1e-12) or lam < lo * (1 - 1e-12):
                msg, done = "reached the end of the range", True
                break
            if len(rows) > 5 and others.size and _joins(others, lam, rows[-1], lam_ref):
                msg, done = f"joined a curve traced before at {parameter} = {lam:.5g}", True
                break
        if len(rows) >= method.max_points:
            break
    else:
        if len(rows) < method.max_points:
            msg = (f"stopped at {parameter} = {pts[-1][-1] * lam_ref:.6g}: the corrector fails on both sides "
                   "of a kink of the section map (a lock graze) that it cannot step over")
    if kinks:
        msg += (f"; stepped over {len(kinks)} kink(s) of the section map (lock grazes) near {parameter} = "
                + ", ".join(f"{k:.5g}" for k in kinks))
    return rows, folds, done, msg, pts


def _joins(others, lam, row, lam_ref) -> bool:
    """Whether the point (lam, row) lies on a curve traced before (points ``others``: value, speed)."""
    gap = np.min(np.abs(others[:, 0] - lam) / lam_ref
                 + np.abs(others[:, 1] - row["mean_crank_speed_hz"]) / row["mean_crank_speed_hz"])
    return bool(gap < 2e-3)


def _sweep(parameter, rows, folds, converged, msg, pts) -> DriveTrainSweep:
    types = {"stable": bool, "branch": int}
    cols = {k: np.array([r[k] for r in rows], dtype=types.get(k, float)) for k in _FIELDS}
    return DriveTrainSweep(parameter=parameter, fold_values=np.array(folds, dtype=float), converged=bool(converged),
                           message=msg, points=pts, **cols)
