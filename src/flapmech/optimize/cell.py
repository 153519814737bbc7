"""A co-designed vehicle on its battery, from full charge to cutoff (``codesign.power_source = "battery"``).

The cell behind the motor driver (:func:`flapmech.vehicle.vehicle_at`) gives the motor d V_oc(s)
behind the driver's resistance: about 4.17 V at full charge, falling towards 3.2 V. A vehicle
designed at one voltage may run off its resonance at full charge (the fast branch of the drive
train) or lift too little near cutoff. Each candidate is therefore checked (:func:`cell_checks`) at
full throttle

- on the branch it flies on: switched on at full charge (its start-up), then followed as the cell
  discharges, each solve warm from the one before, at the states of charge
  :data:`CHECKED_STATES_OF_CHARGE` and at cutoff;
- switched on at cutoff (its start-up again: a vehicle switched on with a nearly empty cell).

Cutoff is where the terminal voltage at the full-throttle current falls to the cell's cutoff
voltage (``Battery.state_of_charge_at_cutoff``), found by fixed-point iteration on that current:
below it a climb would pull the cell under its cutoff. The hover itself goes on a little further at
its smaller current; :func:`flapmech.solvers.drivetrain.hover_flight` flies the whole discharge for
the optimum.

The requirements (:func:`cell_requirement_values`, each >= 0 when it holds): ``hover``, the least
full-throttle lift on the flown branch >= ``lift_margin`` x weight (a throttle <= 1 holds the
hover); ``startup_cutoff``, the start-up at cutoff reaches a branch lifting >= ``lift_margin`` x
weight (the start-up at full charge is the ``lift`` requirement); ``climb``, the full-throttle
lift / weight >= ``codesign.climb_margin`` (default ``lift_margin``) at every point checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flapmech.errors import ConvergenceError, InputError
from flapmech.solvers.drivetrain import Warm, drivetrain_steady_state
from flapmech.vehicle import vehicle_at

#: States of charge from full (1) down at which the flown branch is checked, before cutoff.
CHECKED_STATES_OF_CHARGE = (1.0, 0.5)
#: The state of charge of the flight-time estimate during the search (the middle of the discharge).
HOVER_STATE_OF_CHARGE = 0.5
#: A relative change of the mean crank speed between neighbouring checks that marks another branch
#: (as ``flight.BRANCH_JUMP``): the flown branch folded between them.
BRANCH_JUMP = 0.2
#: Fixed-point iterations of the cutoff's state of charge on the full-throttle current.
CUTOFF_ITERATIONS = 2
#: ... stopped when the state of charge moves less than this.
CUTOFF_TOL = 2e-3


@dataclass(frozen=True)
class CellPoint:
    """The vehicle at full throttle at one state of charge (SI)."""

    state_of_charge: float
    how: str  # "flown": warm from the previous point; "start-up": switched on there
    steady: object  # DriveTrainSteadyState, None when the crank stalls
    on_branch: bool  # converged, and (flown) without a jump of the crank speed from the previous point

    @property
    def lift_N(self) -> float:
        """The total lift (N) the vehicle has here, on whatever branch the solve followed it to (a
        jump of the crank speed is where the flown branch ended); 0 without a periodic operating point."""
        return self.steady.total_lift_N if self.steady is not None and self.steady.converged else 0.0

    def to_dict(self, weight_N: float) -> dict:
        st = self.steady
        return dict(state_of_charge=self.state_of_charge, how=self.how, on_branch=self.on_branch,
                    total_lift_N=None if st is None else st.total_lift_N,
                    lift_to_weight=None if st is None else st.total_lift_N / weight_N,
                    mean_crank_speed_hz=None if st is None else st.mean_crank_speed_hz,
                    mean_current_A=None if st is None else st.mean_current_A,
                    stable=None if st is None else bool(st.stable))


@dataclass(frozen=True)
class CellChecks:
    """The checks of :func:`cell_checks`: the flown branch from full charge to cutoff and the
    start-up at cutoff, every point at full throttle."""

    flown: tuple  # CellPoints, full charge first, cutoff last
    cutoff_start: CellPoint
    cutoff_state_of_charge: float
    weight_N: float
    hover_state_of_charge: float = HOVER_STATE_OF_CHARGE

    @property
    def points(self) -> tuple:
        return (*self.flown, self.cutoff_start)

    @property
    def min_lift_N(self) -> float:
        """The least full-throttle lift (N) of every point checked: the worst climb."""
        return min(p.lift_N for p in self.points)

    def to_dict(self) -> dict:
        w = self.weight_N
        return dict(cutoff_state_of_charge=self.cutoff_state_of_charge, min_lift_to_weight=self.min_lift_N / w,
                    full_charge_startup_lift_to_weight=self.flown[0].lift_N / w,
                    cutoff_startup_lift_to_weight=self.cutoff_start.lift_N / w,
                    points=[p.to_dict(w) for p in self.points])


def _solve(parts, start):
    try:
        return drivetrain_steady_state(parts, start=start)
    except ConvergenceError:
        return None


def _point(soc: float, how: str, st, previous=None) -> CellPoint:
    ok = st is not None and bool(st.converged)
    if ok and previous is not None:
        f0 = previous.mean_crank_speed_hz
        ok = abs(st.mean_crank_speed_hz - f0) <= BRANCH_JUMP * f0
    return CellPoint(float(soc), how, st, ok)


def _cutoff_soc(vehicle, st) -> float:
    """The state of charge where the terminal voltage at ``st``'s full-throttle current meets the cutoff."""
    return vehicle.battery.state_of_charge_at_cutoff(vehicle.driver.cell_current_A(1.0, st.mean_current_A))


def cell_checks(vehicle, full, start, weight_N: float) -> CellChecks:
    """Full throttle on the flown branch and from the start-up at cutoff (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        Its ``[battery]`` and ``[driver]`` power the motor.
    full : DriveTrainSteadyState
        The vehicle at full charge and full throttle, reached from its start-up.
    start : Rest, Ramp or Resonant
        The start-up (a start strategy) used again at cutoff.
    weight_N : float
        The built weight (N).
    """
    flown = [_point(1.0, "flown", full)]
    last = full
    for soc in CHECKED_STATES_OF_CHARGE[1:]:
        pt = _point(soc, "flown", _solve(vehicle_at(vehicle, soc, 1.0), Warm(last)), last)
        flown.append(pt)
        if pt.steady is not None and pt.steady.converged:
            last = pt.steady
    soc_cut = _cutoff_soc(vehicle, last)
    cut = None
    for _ in range(CUTOFF_ITERATIONS):
        cut = _solve(vehicle_at(vehicle, soc_cut, 1.0), Warm(last))
        if cut is None or not cut.converged:
            break
        again = _cutoff_soc(vehicle, cut)
        if abs(again - soc_cut) < CUTOFF_TOL:
            break
        soc_cut, cut = again, None
    if cut is None:  # the last iterate moved: solve where it points
        cut = _solve(vehicle_at(vehicle, soc_cut, 1.0), Warm(last))
    flown.append(_point(soc_cut, "flown", cut, last))
    started = _point(soc_cut, "start-up", _solve(vehicle_at(vehicle, soc_cut, 1.0), start))
    return CellChecks(tuple(flown), started, float(soc_cut), float(weight_N))


def cell_requirement_values(mission, checks: CellChecks) -> dict:
    """``hover``, ``startup_cutoff`` and ``climb`` (module docstring), each >= 0 when it holds."""
    margin = mission.requirements.lift_margin
    w = checks.weight_N
    climb = margin if mission.codesign.climb_margin is None else mission.codesign.climb_margin

    def rel(lift, factor):
        return lift / (factor * w) - 1.0 if factor > 0 else 1.0

    return dict(hover=min(rel(p.lift_N, margin) for p in checks.flown),
                startup_cutoff=rel(checks.cutoff_start.lift_N, margin),
                climb=min(rel(p.lift_N, climb) for p in checks.points))


def cell_hover(vehicle, checks: CellChecks, required_lift_N: float):
    """The hover (lift = ``required_lift_N``) at ``checks.hover_state_of_charge`` on the flown branch:
    (steady state, throttle), or (None, nan) where none is found
    (:func:`flapmech.solvers.drivetrain.flight.hover_throttle`)."""
    from flapmech.solvers.drivetrain.flight import _NoHover, hover_throttle

    soc = checks.hover_state_of_charge
    near = min(checks.flown, key=lambda p: abs(p.state_of_charge - soc))
    if not near.on_branch or near.steady.total_lift_N < required_lift_N:
        return None, math.nan
    guess = math.sqrt(required_lift_N / near.steady.total_lift_N)  # lift ~ V^2 near a resonance held by the motor
    try:
        d, st, _ = hover_throttle(vehicle, required_lift_N, soc, near.steady, guess)
    except (_NoHover, ConvergenceError, InputError):
        return None, math.nan
    return st, float(d)


def estimated_flight_time_s(vehicle, hover, throttle: float, state_of_charge: float) -> float:
    """The flight (s) at the cell current of one hover (``hover`` at ``throttle`` and
    ``state_of_charge``) held constant: capacity x (1 - s_end) / I, s_end where the terminal
    voltage at that current meets the cutoff. The search's estimate; ``hover_flight`` integrates it."""
    if hover is None:
        return math.nan
    b = vehicle.battery
    i = vehicle.driver.cell_current_A(throttle, hover.mean_current_A)
    if i <= 0:
        return math.nan
    return b.capacity_C * (1.0 - b.state_of_charge_at_cutoff(i)) / i
