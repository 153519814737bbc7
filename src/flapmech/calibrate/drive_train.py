"""The model of a vehicle's bench measurements: its drive train's periodic steady state at each
measured supply voltage (:func:`flapmech.drivetrain_steady_state`).

A row of measurements at a supply voltage V is the operating point the vehicle settles at with
``[supply] voltage_V = V``: its crank speed (``frequency_hz``), the wings' amplitude, rotation and
lift, the electrical power V I the supply delivers. Where the vehicle has more than one stable
operating point at a voltage (the default vehicle has two near 3.3 V), which one the bench shows
depends on how it got there. The model takes the rows as one sweep up the measured voltages: at
the lowest the vehicle is switched on as its ``[startup]`` says
(:func:`~flapmech.solvers.drivetrain.vehicle_start`), at each next one it goes on from the orbit
at the voltage below (the supply turned up step by step), and where that orbit is lost (not
converged, or not stable: a prototype shows its attractor, not an orbit Newton found beside
it) it is switched on again at that voltage. Later evaluations of the fit start each row from
its own orbit at the parameters evaluated last; :meth:`DriveTrainModel.reseed` switches a row
to the orbit its start-up reaches where that fits the data better (the vehicle switched on at
each voltage).
"""

from __future__ import annotations

import math

import numpy as np

from flapmech.calibrate.keys import with_values
from flapmech.calibrate.measurements import Measurements
from flapmech.errors import ConvergenceError, InputError
from flapmech.solvers.drivetrain import DriveTrainShooting, Warm, drivetrain_steady_state, vehicle_start


def predict_drive_train(ss, quantity: str) -> float:
    """The measured ``quantity`` of a drive-train steady state ``ss``. A quantity of one wing
    (``flap_amplitude_deg``, ``mean_lift_N``, ...) is the mean of the two mirror-image wings."""
    wings = (ss.left, ss.right)
    if quantity == "frequency_hz":
        return ss.mean_crank_speed_hz
    if quantity == "electrical_power_W":
        return ss.electrical_power_W
    if quantity == "flap_amplitude_deg":
        return 0.5 * sum(w.flap_amplitude_deg for w in wings)
    if quantity == "flap_amplitude_pp_deg":
        return 0.5 * math.degrees(float(np.ptp(ss.theta_left_rad)) + float(np.ptp(ss.theta_right_rad)))
    if quantity in ("rotation_max_deg", "max_rotation_deg"):
        return 0.5 * sum(w.max_rotation_deg for w in wings)
    if quantity == "mean_lift_N":
        return 0.5 * ss.total_lift_N
    if quantity == "total_lift_N":
        return ss.total_lift_N
    if quantity == "mean_input_power_W":
        return 0.5 * ss.total_input_power_W
    raise InputError(f"{quantity} is not a quantity of the drive train's steady state", key=quantity)


class DriveTrainModel:
    """Predictions of a vehicle's measured quantities at its supply voltages for scaled keys ``x``
    (see the module docstring for the starts); counts its evaluations and its steady-state solves.

    The interface of the wing's model in :mod:`flapmech.calibrate.fit`: calling it gives
    (quantity -> predicted array over the points, converged per point); ``design_at(x)`` the
    vehicle at ``x``; ``reseed(x)`` the number of rows switched to their start-up's orbit.
    """

    def __init__(self, vehicle, keys, scale, data: Measurements, method: DriveTrainShooting):
        self.design, self.keys, self.scale, self.data, self.method = vehicle, keys, scale, data, method
        self.known: dict = {}  # row -> its last steady state
        self.solves = 0
        self.evaluations = 0
        self._last = (None, None)  # the optimizer asks again for the point it ended on

    def design_at(self, x):
        return with_values(self.design, self.keys, np.asarray(x) * self.scale)

    def _parts(self, x):
        """(the vehicle's parts, its start-up) at ``x``."""
        v = self.design_at(x)
        return v.parts(), vehicle_start(v)

    def steady(self, parts, voltage_V: float, start):
        """One steady-state solve at ``voltage_V``, counted; None where the crank stalls or the
        integrator stopped on a division by zero (the orbit is lost, as an unconverged one)."""
        self.solves += 1
        at = parts._replace(motor=parts.motor.with_voltage(voltage_V))
        try:
            return drivetrain_steady_state(at, start=start, method=self.method)
        except (ConvergenceError, ZeroDivisionError):
            return None

    def solve(self, parts, voltage_V: float, warm, start):
        """From the solved orbit ``warm`` where that gives a stable orbit, else by ``start``."""
        if warm is not None:
            ss = self.steady(parts, voltage_V, Warm(warm))
            if ss is not None and ss.converged and ss.stable:
                return ss
        return self.steady(parts, voltage_V, start)

    def _lost(self):
        n = self.data.supply_voltage_V.size
        return {q: np.full(n, np.nan) for q in self.data.quantities}, np.zeros(n, bool)

    def __call__(self, x) -> tuple[dict, np.ndarray]:
        x = np.asarray(x, float)
        if self._last[0] == x.tobytes():
            return self._last[1]
        self.evaluations += 1
        pred, ok = self._lost()
        try:
            parts, start = self._parts(x)
        except InputError:
            if self.evaluations == 1:
                raise
            # a trial point the motor refuses (e.g. K_m above 1.1 K_b): every orbit lost there
            self._last = (x.tobytes(), (pred, ok))
            return pred, ok
        prev = None
        for i, v in enumerate(self.data.supply_voltage_V):
            ss = self.solve(parts, float(v), self.known.get(i, prev), start)
            if ss is None or not ss.converged:
                continue
            ok[i] = True
            self.known[i] = prev = ss
            for q in pred:
                pred[q][i] = predict_drive_train(ss, q)
        self._last = (x.tobytes(), (pred, ok))
        return pred, ok

    def reseed(self, x) -> int:
        """Solve every row by the vehicle's start-up at ``x``; where that orbit fits the data better
        than the one followed so far, follow it thereafter. Returns how many rows changed orbit."""
        followed, _ = self(x)
        try:
            parts, start = self._parts(x)
        except InputError:
            return 0
        changed = 0
        for i, v in enumerate(self.data.supply_voltage_V):
            ss = self.steady(parts, float(v), start)
            if ss is None or not ss.converged:
                continue
            fresh = {q: predict_drive_train(ss, q) for q in self.data.quantities}
            if self.data.misfit(i, fresh) < self.data.misfit(i, {q: p[i] for q, p in followed.items()}) - 1e-6:
                self.known[i] = ss
                changed += 1
        if changed:
            self._last = (None, None)
        return changed
