"""Calibrate a design to measurements: weighted least squares on periodic steady states.

The residual of a measured value y_i with standard uncertainty s_i is (model_i - y_i) / s_i,
the model being the steady state (:func:`flapmech.steady_state`) at that row's frequency of the
design with the fitted keys changed; for a vehicle's rows at supply voltages, the drive train's
steady state at that row's voltage (:mod:`flapmech.calibrate.drive_train`, which says how its
orbits are started). The keys are scaled by their start values (x = value /
start), so inertias of 1e-6 kg m^2 and stiffnesses of 1e-2 N m/rad take steps of the same size,
and bounded by their fields' allowed ranges. Steady states are warm-started: at the first
evaluation along the sorted frequencies, each from its neighbour's orbit; afterwards each
frequency from its own orbit at the last parameters evaluated.

At the optimum the weighted Jacobian J (central differences of 1 %) gives the covariance
(J^T J)^-1 of the scaled keys. It is scaled by the residual variance chi^2 / (m - n) when any
quantity took the default uncertainty (then only the relative weights were stated, not the noise
level), and when every quantity came with its uncertainty but the residuals exceed them
(chi^2 > m - n: the stated uncertainties, or the model, fall short by Birge's ratio
sqrt(chi^2 / (m - n)); where they are smaller the stated uncertainties are kept, never scaled
down). The 95 % interval uses Student's t with m - n degrees of freedom where the covariance was
so scaled (the noise level is then estimated from the residuals), else the normal quantile.

A key is reported not identifiable when (i) it takes part (|component| >= 0.1) in a direction of
J whose singular value is below 1e-3 of the largest (the data change 1000 times less along it),
(ii) its correlation with another key exceeds 0.99 in magnitude, or (iii) its standard error
exceeds its value (the data do not fix it to within 100 %). Its ``std`` and interval are then not
given (NaN), and a sentence says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from flapmech.calibrate.drive_train import DriveTrainModel
from flapmech.calibrate.keys import bounds, fit_keys, is_drive_train_key, start_value, with_values
from flapmech.calibrate.measurements import DRIVE_TRAIN_QUANTITIES, SUPPLY_COLUMN, Measurements
from flapmech.calibrate.result import Calibration
from flapmech.dynamics.model import Oscillator
from flapmech.errors import InputError
from flapmech.solvers.drivetrain import DriveTrainShooting
from flapmech.solvers.shooting import Shooting, steady_state
from flapmech.vehicle import Vehicle

TWO_PI = 2.0 * math.pi

#: Identifiability thresholds (see the module docstring).
MIN_SINGULAR_RATIO = 1e-3
MAX_CORRELATION = 0.99
NULL_COMPONENT = 0.1

#: Residual of each value at a frequency whose steady state did not converge: large, so that the
#: trust region steps back from parameters where the orbit is lost.
LOST_RESIDUAL = 1e3


@dataclass(frozen=True)
class LeastSquares:
    """Settings of the calibration (an immutable strategy object).

    shooting : the steady-state solver at each measured frequency (period-1 orbits).
    drive_train : the drive train's periodic solver at each measured supply voltage (a vehicle's rows).
    max_evaluations : model evaluations (every measured frequency once) the optimizer may take,
    besides those of its finite-difference Jacobians.
    diff_step : forward-difference step of the optimizer's Jacobian, relative to the start values.
    Where the wing grazes its lock the steady state is only piecewise smooth in the keys: a step
    of a few tenths of a percent (the size of the intervals a good measurement gives) sees the
    trend, where 1e-4 sees the kinks and stalls the trust region.
    covariance_step : central-difference step of the Jacobian the standard errors come from.
    xtol, ftol : scipy.optimize.least_squares's tolerances: stop when a step changes the scaled keys
    by less than ``xtol`` (1e-4: a small fraction of any standard error a measurement gives) or the
    cost by less than ``ftol`` of itself (1e-4 of chi^2 / 2 ~ m / 2: a move of a few hundredths of a
    standard error). Tighter ones chase the noise of the steady states' tolerance.
    restarts : times the optimizer starts again from where it stopped (each time on the orbits,
    followed or solved afresh, that fit the data best), while that lowers the cost.
    """

    shooting: Shooting = Shooting(max_periods=1)
    drive_train: DriveTrainShooting = DriveTrainShooting()
    max_evaluations: int = 40
    diff_step: float = 2e-3
    covariance_step: float = 1e-2
    xtol: float = 1e-4
    ftol: float = 1e-4
    restarts: int = 3


def predict(ss, quantity: str) -> float:
    """The measured ``quantity`` of a steady state (one wing; ``total_lift_N`` two)."""
    if quantity == "flap_amplitude_deg":
        return ss.flap_amplitude_deg
    if quantity == "flap_amplitude_pp_deg":
        if ss.symmetric_orbit:
            return 2.0 * ss.flap_amplitude_deg
        return math.degrees(float(np.ptp(ss.theta_rad)))
    if quantity in ("rotation_max_deg", "max_rotation_deg"):
        return ss.max_rotation_deg
    if quantity == "mean_lift_N":
        return ss.mean_lift_N
    if quantity == "total_lift_N":
        return 2.0 * ss.mean_lift_N
    if quantity == "mean_input_power_W":
        return ss.mean_input_power_W
    raise InputError(f"{quantity} needs the drive train (a vehicle's motor and supply): give each row's "
                     f"{SUPPLY_COLUMN}", key=quantity)


class _Model:
    """Predictions of the measured quantities at scaled keys ``x``, warm-started; counts its solves."""

    def __init__(self, design, keys, scale, data: Measurements, shooting: Shooting):
        self.design, self.keys, self.scale, self.data, self.shooting = design, keys, scale, data, shooting
        self.known: dict = {}  # frequency -> (drive phase, section state, symmetric) of its last orbit
        self.solves = 0
        self.evaluations = 0
        self._last = (None, None)  # the optimizer asks again for the point it ended on

    def design_at(self, x):
        return with_values(self.design, self.keys, np.asarray(x) * self.scale)

    def solve(self, osc_design, osc, f, warm):
        """The steady state at ``f``: from ``warm`` (phase, y0, symmetric) if that gives a stable orbit
        (a prototype shows its attractor, not an orbit Newton found beside it), else afresh."""
        if warm is not None:
            phase, y0, symmetric = warm
            method = replace(self.shooting, symmetric=symmetric)
            ss = self.steady(osc_design, f, method, osc, initial=(phase / (TWO_PI * f), y0))
            if ss is not None and ss.converged and ss.stable:
                return ss
        return self.steady(osc_design, f, self.shooting, osc)

    def steady(self, osc_design, f, method, osc, initial=None):
        """One steady-state solve, counted; None where the integrator stopped on a division by zero
        (an event met tangentially on a trial Newton orbit): that orbit is lost, as an unconverged one."""
        self.solves += 1
        try:
            return steady_state(osc_design, f, method=method, oscillator=osc, initial=initial)
        except ZeroDivisionError:
            return None

    def __call__(self, x) -> tuple[dict, np.ndarray]:
        """(quantity -> predicted array over the points, converged per point)."""
        x = np.asarray(x, float)
        if self._last[0] == x.tobytes():
            return self._last[1]
        self.evaluations += 1
        d = self.design_at(x)
        wing = getattr(d, "design", d)  # a vehicle's wing part
        osc = Oscillator.from_design(wing)
        freqs = self.data.frequency_hz
        pred = {q: np.full(freqs.size, np.nan) for q in self.data.quantities}
        ok = np.zeros(freqs.size, bool)
        prev = None
        for i, f in enumerate(freqs):
            warm = self.known.get(float(f), prev)
            ss = self.solve(wing, osc, float(f), warm)
            if ss is None or not ss.converged:
                continue
            ok[i] = True
            state = ((TWO_PI * f * ss.section_time_s) % TWO_PI, np.asarray(ss.section_state, float).copy(),
                     bool(ss.symmetric_orbit))
            self.known[float(f)] = prev = state
            for q in pred:
                pred[q][i] = predict(ss, q)
        self._last = (x.tobytes(), (pred, ok))
        return pred, ok


    def reseed(self, x) -> int:
        """Solve every frequency afresh at ``x``; where that orbit fits the data better than the one
        followed so far (two stable orbits coexist, e.g. where the wing grazes its lock), follow it
        thereafter. Returns how many frequencies changed orbit."""
        d = self.design_at(x)
        wing = getattr(d, "design", d)
        osc = Oscillator.from_design(wing)
        followed, _ = self(x)
        changed = 0
        for i, f in enumerate(self.data.frequency_hz):
            ss = self.steady(wing, float(f), self.shooting, osc)
            if ss is None or not ss.converged:
                continue
            fresh = {q: predict(ss, q) for q in self.data.quantities}
            if self.data.misfit(i, fresh) < self.data.misfit(i, {q: v[i] for q, v in followed.items()}) - 1e-6:
                self.known[float(f)] = ((TWO_PI * f * ss.section_time_s) % TWO_PI,
                                        np.asarray(ss.section_state, float).copy(), bool(ss.symmetric_orbit))
                changed += 1
        if changed:
            self._last = (None, None)
        return changed


def _residuals(data: Measurements, pred: dict) -> np.ndarray:
    out = []
    for q in data.quantities:
        y, s = data.values[q], data.std[q]
        m = np.isfinite(y)
        r = (pred[q][m] - y[m]) / s[m]
        out.append(np.where(np.isfinite(r), r, LOST_RESIDUAL))
    return np.concatenate(out)


def calibrate(design, data: Measurements, keys, *, method: LeastSquares = LeastSquares()) -> Calibration:
    """Fit the dotted ``keys`` of ``design`` (or a vehicle) to the measurements ``data``.

    Parameters
    ----------
    design : Design or Vehicle
        The start; its other keys stay as they are. Rows at supply voltages need a vehicle.
    data : Measurements
        From :func:`flapmech.calibrate.load_measurements`,
        :func:`~flapmech.calibrate.measurements_from_table` (a wing's rows at drive frequencies)
        or :func:`~flapmech.calibrate.measurements_at_voltages` (a vehicle's at supply voltages).
    keys : sequence of str
        Dotted keys with a unit, e.g. ``("springs.K_f1_Nm_per_rad", "wing.holder_inertia_kg_m2")``;
        for a vehicle's rows also drive-train keys such as ``motor.resistance_ohm`` (unset in the
        file: the start is the motor preset's value).
    method : LeastSquares
        Solver settings.

    Returns
    -------
    Calibration
        Estimates (SI), standard errors, 95 % intervals, correlation, identifiability, residuals,
        the calibrated design, and the predictions before and after. ``converged`` is False when the
        optimizer stopped without meeting its tolerances or an orbit was lost at the optimum.
    """
    from scipy import optimize, stats

    if not isinstance(method, LeastSquares):
        raise InputError("must be a strategy object such as LeastSquares(...)", key="method")
    keys = fit_keys(keys, design)
    _check_rows(design, data, keys)
    m, n = data.n_values, len(keys)
    if m < n:
        raise InputError(f"{m} measured values cannot fix {n} parameters; measure more or fit fewer keys",
                         source=data.source)
    start = np.array([start_value(design, k) for k in keys], float)
    scale = np.array([abs(v) if v != 0 else 1.0 for v in start])
    lo, hi = bounds(keys, start, scale, design)
    pad = 1e-4 * np.maximum(np.abs(start / scale), 1.0)  # least_squares starts strictly inside its bounds
    x0 = np.minimum(np.maximum(start / scale, lo + pad), hi - pad)
    if data.at_supply:
        model = DriveTrainModel(design, keys, scale, data, method.drive_train)
    else:
        model = _Model(design, keys, scale, data, method.shooting)
    pred0, _ = model(x0)

    def fun(x):
        return _residuals(data, model(x)[0])

    def solve(z):
        return optimize.least_squares(fun, z, jac=lambda z: _jacobian(fun, z, lo, hi, method.diff_step, False),
                                      bounds=(lo, hi), method="trf", x_scale=1.0, xtol=method.xtol, ftol=method.ftol,
                                      gtol=1e-10, max_nfev=method.max_evaluations)

    res = solve(x0)
    # Where two stable orbits coexist at a frequency, the one followed from the start may not be
    # the one measured, and the fit stops at the edge of the jump between them; a trial step into
    # parameters where an orbit is lost shrinks the trust region until steps meet xtol short of
    # the minimum. So: switch to orbits solved afresh where they fit better, start again (a fresh
    # trust region), while that lowers the cost.
    for _ in range(method.restarts):
        switched = model.reseed(res.x)
        if switched:
            res.cost = 0.5 * float(np.sum(fun(res.x) ** 2))
        again = solve(res.x)
        better = again.cost < res.cost * (1 - method.ftol)
        if again.cost <= res.cost:
            res = again
        if not better:
            break
    x = res.x
    pred, ok = model(x)
    frequency = _frequency(model, ok, data)
    r = _residuals(data, pred)
    J = _jacobian(fun, x, lo, hi, method.covariance_step, True)
    chi2 = float(r @ r)
    dof = m - n
    scaled = not all(data.std_given.values())
    # Default uncertainties: the noise level is the residuals'. Stated ones: trusted unless the
    # residuals exceed them, then scaled up (never down) by chi^2 / (m - n), the square of Birge's ratio.
    by_residuals = dof > 0 and (scaled or chi2 > dof)
    s2 = chi2 / dof if by_residuals else 1.0
    cov, corr, ratio, null = _covariance(J)
    cov = cov * s2
    std_x = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    value = x * scale
    std = std_x * scale
    z = float(stats.t.ppf(0.975, dof)) if by_residuals else float(stats.norm.ppf(0.975))
    identifiable, notes = _identifiability(keys, value, std, corr, null, J)
    std = np.where(identifiable, std, np.nan)
    lost = int((~ok).sum())
    converged = bool(res.status > 0 and lost == 0)
    msg = res.message.rstrip(".")
    if lost:
        msg += f"; the steady state was lost at {lost} of {ok.size} frequencies at the optimum"
    n_id = int(identifiable.sum())
    if not scaled and dof > 0 and stats.chi2.sf(chi2, dof) < 1e-3:
        msg += (f"; the residuals exceed what the stated uncertainties allow (reduced chi-square {chi2 / dof:.3g}): "
                "the model misses something, or the fit stopped short of the minimum (near a graze of the lock)")
    msg = (f"{'fitted' if converged else 'NOT converged'}: {msg}; {n_id} of {n} parameters identifiable"
           + ("" if not notes else "; " + "; ".join(notes)))
    return Calibration(
        converged=converged, message=msg, keys=keys, start=start, value=value, std=std,
        ci95_low=value - z * std, ci95_high=value + z * std, identifiable=identifiable, notes=tuple(notes),
        correlation=corr, singular_value_ratio=ratio, residual_rms=_rms(data, pred),
        residual_rms_start=_rms(data, pred0), reduced_chi_square=chi2 / dof if dof > 0 else float("nan"),
        std_scaled_by_residuals=bool(by_residuals), points_used=int(np.sum(ok)), values_used=m,
        evaluations=model.evaluations, steady_solves=model.solves,
        frequency_hz=frequency,
        supply_voltage_V=None if not data.at_supply else data.supply_voltage_V.copy(),
        measured={q: data.values[q].copy() for q in data.quantities},
        measured_std={q: data.std[q].copy() for q in data.quantities},
        predicted_start=pred0, predicted=pred, design=model.design_at(x))


def _check_rows(design, data: Measurements, keys) -> None:
    """A vehicle's rows at supply voltages need a vehicle; a drive-train key needs such rows."""
    if data.at_supply and not isinstance(design, Vehicle):
        raise InputError(f"the rows are a vehicle's operating points at its supply voltages, and {design.name} is a "
                         "design without a drive train: calibrate a vehicle file (flapmech vehicle export writes one)",
                         key=SUPPLY_COLUMN, source=data.source)
    if not data.at_supply:
        for q in data.quantities:
            if q in DRIVE_TRAIN_QUANTITIES:
                raise InputError(f"{q} needs the drive train: give each row's {SUPPLY_COLUMN}", key=q,
                                 source=data.source)
        for k in keys:
            if is_drive_train_key(k):
                raise InputError(f"{k} acts on the drive train, which these rows at drive frequencies leave out: "
                                 f"measure at supply voltages (a {SUPPLY_COLUMN} column)", key="--fit")


def _frequency(model, ok, data: Measurements) -> np.ndarray:
    """Each point's drive frequency (Hz): the rows' own, or a vehicle's crank speed in the orbits
    ``model`` solved last (NaN where not ``ok``)."""
    if not data.at_supply:
        return data.frequency_hz.copy()
    return np.array([model.known[i].mean_crank_speed_hz if ok[i] else np.nan for i in range(ok.size)])


def _jacobian(fun, x, lo, hi, h, central):
    """d residuals / d x by finite differences of relative step ``h`` (one-sided inside the bounds,
    or central). A residual whose orbit is lost on one side (it reads LOST_RESIDUAL there) takes the
    difference on the other side; lost on both, or at ``x`` itself, its row is 0: the penalty does
    not depend on the keys."""
    f0 = fun(x)
    cols = []
    for j in range(x.size):
        step = h * max(abs(x[j]), 1e-3)
        b, a = min(x[j] + step, hi[j]), max(x[j] - step, lo[j])
        e = np.zeros_like(x)
        e[j] = 1.0
        fp = fun(x + (b - x[j]) * e) if b > x[j] else None
        need_down = central or fp is None or bool(np.any(_lost(fp) & ~_lost(f0)))
        fm = fun(x - (x[j] - a) * e) if need_down and a < x[j] else None
        up = None if fp is None else (fp - f0) / (b - x[j])
        down = None if fm is None else (f0 - fm) / (x[j] - a)
        if up is not None and down is not None:
            col = (fp - fm) / (b - a) if central else up
            col = np.where(_lost(fp) & ~_lost(fm), down, col)
            col = np.where(_lost(fm) & ~_lost(fp), up, col)
            col = np.where(_lost(fm) & _lost(fp), 0.0, col)
        elif up is not None:
            col = np.where(_lost(fp), 0.0, up)
        elif down is not None:
            col = np.where(_lost(fm), 0.0, down)
        else:
            col = np.zeros_like(f0)
        cols.append(np.where(_lost(f0), 0.0, col))
    return np.column_stack(cols)


def _lost(r):
    return r == LOST_RESIDUAL


def _covariance(J):
    """(J^T J)^-1 by the SVD with singular values floored at 1e-12 of the largest (a null direction
    gets a huge variance, and the keys in it correlations near +-1), the correlation matrix, the
    ratio of the smallest singular value to the largest and the near-null right singular vectors."""
    n = J.shape[1]
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    if s.size == 0 or s[0] <= 0:
        nan = np.full((n, n), np.nan)
        return nan, nan, 0.0, np.eye(n)
    sf = np.maximum(s, 1e-12 * s[0])
    cov = (vt.T / sf ** 2) @ vt
    d = np.sqrt(np.diag(cov))
    corr = cov / np.outer(d, d)
    np.fill_diagonal(corr, 1.0)
    ratio = float(s[-1] / s[0])
    null = vt[s < MIN_SINGULAR_RATIO * s[0]]
    return cov, np.clip(corr, -1.0, 1.0), ratio, null


def _identifiability(keys, value, std, corr, null, J):
    n = len(keys)
    ok = np.ones(n, bool)
    notes = []
    col = np.linalg.norm(J, axis=0)
    flat = col <= 1e-6 * max(col.max(), 1e-300)
    for j in np.flatnonzero(flat):
        ok[j] = False
        notes.append(f"{keys[j]} has no measurable effect on these quantities at these frequencies")
    for j in range(n):
        for k in range(j + 1, n):
            if not (flat[j] or flat[k]) and abs(corr[j, k]) > MAX_CORRELATION:
                ok[j] = ok[k] = False
                notes.append(f"{keys[j]} and {keys[k]} act on these data together (correlation "
                             f"{corr[j, k]:+.3f}): the data fix a combination of the two, not each one")
    for v in null:
        part = [j for j in range(n) if abs(v[j]) >= NULL_COMPONENT and ok[j]]
        if part:
            for j in part:
                ok[j] = False
            notes.append(f"{', '.join(keys[j] for j in part)} form a combination these data cannot tell apart")
    for j in range(n):
        if ok[j] and not (std[j] < abs(value[j])):
            ok[j] = False
            notes.append(f"{keys[j]} is fixed by these data to no better than its own size "
                         f"(standard error {std[j] / abs(value[j]):.0%} of the value)" if value[j] else
                         f"{keys[j]} is not fixed by these data")
    return ok, notes


def _rms(data: Measurements, pred: dict) -> dict:
    """Root-mean-square of predicted - measured per quantity, in the quantity's unit (NaN if lost)."""
    out = {}
    for q in data.quantities:
        mask = np.isfinite(data.values[q])
        d = pred[q][mask] - data.values[q][mask]
        out[q] = float(np.sqrt(np.mean(d * d))) if d.size else float("nan")
    return out
