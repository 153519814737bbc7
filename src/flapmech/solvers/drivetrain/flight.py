"""Hovering flight on the vehicle's cell, from full charge to cutoff.

At each state of charge s the throttle d that holds the total lift equal to the weight, on the
branch of periodic operating points the vehicle is on: the first state (s = 1, d = 1) is solved
from the vehicle's ``[startup]`` (or given), every later solve starts warm from the one before
(:class:`~flapmech.solvers.drivetrain.Warm`), so the branch is followed, not sought again. The
throttle is root-found with :func:`flapmech.roots.illinois` on lift(d) - weight, the bracket found
by stepping d from the previous state's throttle towards more (or less) lift.

The cell delivers I = d i (the driver's ``cell_current_A``, i the mean motor current); the flight
ends where the terminal voltage V_oc(s) - R_i I falls to the cutoff voltage at the hover current,
or where the cell is empty (s = 0). The flight time is the integral of dQ / I(Q) over the charge
delivered, Q = capacity (1 - s), by the trapezoid rule on 1 / I between the samples
(:func:`discharge_time_s`): exact for a constant current, capacity (1 - s_end) / I.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flapmech.errors import ConvergenceError, InputError, check_range
from flapmech.results import Result, draw_panels, jsonable
from flapmech.roots import illinois
from flapmech.solvers.drivetrain.results import DriveTrainSteadyState
from flapmech.solvers.drivetrain.solve import DriveTrainShooting, drivetrain_steady_state
from flapmech.solvers.drivetrain.startup import Warm, vehicle_start
from flapmech.vehicle import Vehicle, vehicle_at

#: The lift's tolerance of the throttle's root, a fraction of the weight.
LIFT_RTOL = 1e-5
#: Throttle steps (first, largest) while bracketing the hover throttle.
THROTTLE_STEP = 0.02
THROTTLE_STEP_MAX = 0.08
#: The least throttle searched (below it the motor barely turns the crank).
THROTTLE_MIN = 0.05
#: A relative change of the mean crank speed between neighbouring solves that marks another branch.
BRANCH_JUMP = 0.2
#: Fixed-point iterations placing the last sample at the cutoff.
CUTOFF_ITERATIONS = 4


def discharge_time_s(states_of_charge, currents_A, capacity_C: float) -> float:
    """The time (s) to deliver the charge between the samples: the integral of dQ / I(Q).

    Q = capacity_C (1 - s) is the charge delivered (C) at state of charge s; the integrand 1 / I
    (A^-1) is taken piecewise linear in Q between the samples (the trapezoid rule). Samples from
    full to empty, currents > 0 A.
    """
    s = np.asarray(states_of_charge, dtype=float)
    i = np.asarray(currents_A, dtype=float)
    if s.size < 2:
        return 0.0
    dq = -np.diff(s) * capacity_C
    return float(np.sum(dq * 0.5 * (1.0 / i[:-1] + 1.0 / i[1:])))


@dataclass(frozen=True)
class HoverSample:
    """The hover at one state of charge (SI): what the motor, the wings and the cell do there."""

    state_of_charge: float
    open_circuit_voltage_V: float
    throttle: float
    mean_crank_speed_hz: float
    total_lift_N: float
    electrical_power_W: float
    current_A: float  # the cell's, d times the mean motor current
    terminal_voltage_V: float
    stable: bool

    def to_dict(self) -> dict:
        return jsonable(self.__dict__)


@dataclass(frozen=True, repr=False)
class HoverFlight(Result):
    """Hovering flight from full charge to cutoff (module docstring); SI, times in s.

    Attributes
    ----------
    feasible : bool
        The vehicle hovers at every sample, on a converged and stable operating point.
    message : str
        One line: the flight, or where and why it cannot hover.
    weight_N : float
        The weight held (N).
    battery : Battery
        The cell.
    hover : tuple of HoverSample
        From full charge down; for an infeasible flight, the samples before the failure.
    time_s : tuple of float
        Flight time at each sample (s), 0 at the first.
    flight_time_s : float
        The whole flight (s): :func:`discharge_time_s` over the samples; NaN when infeasible.
    end : str
        "cutoff" (the terminal voltage reaches the cutoff voltage) or "empty" (s = 0).
    """

    feasible: bool
    message: str
    weight_N: float
    battery: object
    hover: tuple
    time_s: tuple
    flight_time_s: float
    end: str
    status_name = "feasible"

    @property
    def converged(self) -> bool:
        """Whether every sample was solved (the flight is feasible)."""
        return self.feasible

    @property
    def reason(self) -> str:
        """Why the flight is infeasible ("" when feasible)."""
        return "" if self.feasible else self.message

    def _record(self) -> dict:
        b = self.battery
        return dict(feasible=self.feasible, converged=self.feasible, reason=self.reason, message=self.message,
                    flight_time_s=self.flight_time_s, weight_N=self.weight_N, end=self.end,
                    battery=dict(name=b.name, capacity_mAh=b.capacity_mAh, internal_resistance_ohm=b.internal_resistance_ohm,
                                 cutoff_voltage_V=b.cutoff_voltage_V, mass_kg=b.mass_kg),
                    hover=[dict(h.to_dict(), time_s=t) for h, t in zip(self.hover, self.time_s)])

    def _repr_title(self) -> str:
        return f"HoverFlight on {self.battery.name}"

    def _repr_figures(self) -> dict:
        return dict(flight_time_s=self.flight_time_s, samples=len(self.hover), weight_N=self.weight_N)

    def to_xarray(self):
        """The samples against flight time (s)."""
        import xarray as xr

        t = np.asarray(self.time_s, dtype=float)
        data = {k: ("time_s", np.array([getattr(h, k) for h in self.hover], dtype=float))
                for k in ("state_of_charge", "open_circuit_voltage_V", "terminal_voltage_V", "throttle",
                          "mean_crank_speed_hz", "total_lift_N", "electrical_power_W", "current_A")}
        return xr.Dataset(data, coords={"time_s": t}, attrs=dict(feasible=int(self.feasible), message=self.message))

    def plot(self, ax=None):
        """Throttle, crank speed, cell voltage (open-circuit and terminal) and cell current against
        flight time (min); the main panel is the throttle."""
        t = np.asarray(self.time_s, dtype=float) / 60.0

        def series(name):
            return np.array([getattr(h, name) for h in self.hover], dtype=float)

        def throttle(a):
            a.plot(t, series("throttle"), "o-", ms=3)
            a.set_ylabel("throttle")

        def speed(a):
            a.plot(t, series("mean_crank_speed_hz"), "o-", ms=3)
            a.set_ylabel("crank speed (Hz)")
            a.ticklabel_format(axis="y", useOffset=False)

        def voltage(a):
            a.plot(t, series("open_circuit_voltage_V"), "o-", ms=3, label="open circuit")
            a.plot(t, series("terminal_voltage_V"), "s-", ms=3, label="terminal")
            a.axhline(self.battery.cutoff_voltage_V, color="0.5", ls="--", lw=1, label="cutoff")
            a.set_ylabel("cell voltage (V)")
            a.legend(fontsize=8)

        def current(a):
            a.plot(t, series("current_A"), "o-", ms=3)
            a.set_ylabel("cell current (A)")

        fig, axes = draw_panels(ax, [throttle, speed, voltage, current], figsize=(6.5, 7.5), sharex=True)
        axes[-1].set_xlabel("flight time (min)")
        title = (f"hover on {self.battery.name}: {self.flight_time_s / 60.0:.3g} min" if self.feasible
                 else "does not hover")
        axes[0].set_title(title, fontsize=10)
        return fig


def full_throttle_cutoff(vehicle: Vehicle, near: DriveTrainSteadyState, *, iterations: int = 2,
                         tol: float = 2e-3) -> tuple[float, DriveTrainSteadyState | None]:
    """Where the cell reaches its cutoff at full throttle: (state of charge, operating point there).

    The terminal voltage V_oc(s) - R_i I meets the cutoff voltage at the current I the vehicle draws
    there, so the state of charge is a fixed point on that current: from ``near``'s current, each
    iterate solved warm from ``near`` (the branch the vehicle flies on), at most ``iterations`` times,
    stopped when the state of charge moves less than ``tol``. The operating point is None where a
    solve raised, or not converged where it stopped so.
    """

    def solve(soc):
        try:
            return drivetrain_steady_state(vehicle_at(vehicle, soc, 1.0), start=Warm(near))
        except ConvergenceError:
            return None

    def at_cutoff(st):
        return vehicle.battery.state_of_charge_at_cutoff(vehicle.driver.cell_current_A(1.0, st.mean_current_A))

    soc, cut = at_cutoff(near), None
    for _ in range(iterations):
        cut = solve(soc)
        if cut is None or not cut.converged:
            break
        again = at_cutoff(cut)
        if abs(again - soc) < tol:
            break
        soc, cut = again, None
    if cut is None:  # the last iterate moved: solve where it points
        cut = solve(soc)
    return float(soc), cut


def _sample(vehicle: Vehicle, soc: float, d: float, st: DriveTrainSteadyState) -> HoverSample:
    b = vehicle.battery
    current = vehicle.driver.cell_current_A(d, st.mean_current_A)
    v_oc = b.open_circuit_voltage_V(soc)
    return HoverSample(state_of_charge=soc, open_circuit_voltage_V=v_oc, throttle=d,
                       mean_crank_speed_hz=st.mean_crank_speed_hz, total_lift_N=st.total_lift_N,
                       electrical_power_W=st.electrical_power_W, current_A=current,
                       terminal_voltage_V=v_oc - b.internal_resistance_ohm * current, stable=bool(st.stable))


class _NoHover(Exception):
    """The vehicle cannot hover at a state of charge; the message says why."""


def hover_throttle(vehicle: Vehicle, weight_N: float, state_of_charge: float, warm: DriveTrainSteadyState,
                   throttle_guess: float, slope_sign: float = 1.0, method: DriveTrainShooting | None = None):
    """The throttle that holds lift = ``weight_N`` at ``state_of_charge`` on the branch of ``warm``.

    From ``throttle_guess`` the throttle steps towards more lift (the way ``slope_sign``, the sign
    of d lift / d throttle, says) until lift - weight changes sign, every solve warm from the one
    nearest it; then :func:`~flapmech.roots.illinois` to |lift - weight| <= ``LIFT_RTOL`` weight.

    Returns (throttle, steady state, slope sign). Raises :class:`_NoHover` where full throttle
    lifts less than the weight, the branch ends (a solve does not converge, or lands on another
    branch: the crank speed jumps by more than ``BRANCH_JUMP``) or the throttle falls below
    ``THROTTLE_MIN``.
    """
    ftol = LIFT_RTOL * weight_N
    best = [warm.total_lift_N]  # the most lift seen on the branch

    def solve(d, near):
        st = drivetrain_steady_state(vehicle_at(vehicle, state_of_charge, d), start=Warm(near), method=method)
        if not st.converged:
            raise _NoHover(f"at state of charge {state_of_charge:.3g} the branch ends near throttle {d:.3g} "
                           f"(no periodic operating point: {st.message})")
        f_from, f_to = near.mean_crank_speed_hz, st.mean_crank_speed_hz
        if abs(f_to - f_from) > BRANCH_JUMP * f_from:
            raise _NoHover(f"at state of charge {state_of_charge:.3g} the branch folds near throttle {d:.3g} (the "
                           f"crank speed jumps from {f_from:.3g} to {f_to:.3g} Hz) before the lift reaches the weight; "
                           f"on it the lift reaches {best[0] / weight_N:.3g} x the weight")
        best[0] = max(best[0], st.total_lift_N)
        return st.total_lift_N - weight_N, st

    d0 = min(max(throttle_guess, THROTTLE_MIN), 1.0)
    f0, st0 = solve(d0, warm)
    if abs(f0) <= ftol:
        return d0, st0, slope_sign
    step = THROTTLE_STEP
    while True:
        direction = slope_sign if f0 < 0.0 else -slope_sign  # towards lift = weight
        d1 = min(max(d0 + direction * step, THROTTLE_MIN), 1.0)
        if d1 == d0:
            if d0 == 1.0:
                raise _NoHover(f"at state of charge {state_of_charge:.3g} full throttle lifts "
                               f"{(f0 + weight_N) / weight_N:.3g} x the weight")
            raise _NoHover(f"at state of charge {state_of_charge:.3g} even throttle {THROTTLE_MIN:g} lifts "
                           f"{(f0 + weight_N) / weight_N:.3g} x the weight")
        f1, st1 = solve(d1, st0)
        if abs(f1) <= ftol:
            return d1, st1, slope_sign
        if (f1 > 0.0) != (f0 > 0.0):
            break
        if (abs(f1) > abs(f0)) and step == THROTTLE_STEP:  # the lift moved away: the slope is the other way
            slope_sign = -slope_sign
        d0, f0, st0 = d1, f1, st1
        step = min(2.0 * step, THROTTLE_STEP_MAX)
    evals, _ = illinois(solve, d0, f0, d1, f1, ftol=ftol, xrtol=1e-12, max_evaluations=30,
                        payload_a=st0, payload_b=st1)
    d, f, st = min([(d0, f0, st0), (d1, f1, st1)] + evals, key=lambda e: abs(e[1]))
    if abs(f) > ftol:
        raise _NoHover(f"at state of charge {state_of_charge:.3g} the throttle's root was not found to "
                       f"{ftol:.2g} N (|lift - weight| = {abs(f):.2g} N at throttle {d:.6g})")
    return d, st, float(np.sign((f1 - f0) / (d1 - d0)))


def hover_flight(vehicle: Vehicle, weight_N: float, *, samples: int = 12, initial: DriveTrainSteadyState | None = None,
                 method: DriveTrainShooting | None = None) -> HoverFlight:
    """Hovering flight of ``vehicle`` holding ``weight_N`` from full charge to cutoff (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        Its ``[battery]`` and ``[driver]`` power the motor (:func:`flapmech.vehicle.vehicle_at`).
    weight_N : float
        The weight to hold (N, > 0), e.g. the built mass budget's.
    samples : int
        States of charge, >= 10: 1, then spaced evenly down to the cutoff as estimated from the
        latest hover current, the last placed at the cutoff (or at 0).
    initial : DriveTrainSteadyState, optional
        The vehicle at full charge and full throttle (default: solved from its ``[startup]``).
    method : DriveTrainShooting, optional
        The periodic solve's settings.

    Returns
    -------
    HoverFlight
        Infeasible (``feasible`` False, the reason in ``message``) where no throttle <= 1 holds
        the weight, the branch ends, or the hover is unstable.
    """
    weight_N = check_range(weight_N, "weight_N", 0.0, lo_open=True, unit="N")
    samples = int(check_range(samples, "samples", 10, 10000))
    battery = vehicle.battery
    if initial is None:
        try:
            initial = drivetrain_steady_state(vehicle_at(vehicle, 1.0, 1.0), start=vehicle_start(vehicle, 1.0),
                                              method=method)
        except ConvergenceError as err:
            initial = None
            first_failure = f"at full charge and full throttle the crank does not turn ({err})"
    hover: list[HoverSample] = []

    def result(feasible: bool, message: str, end: str = "") -> HoverFlight:
        s = [h.state_of_charge for h in hover]
        i = [h.current_A for h in hover]
        times = [discharge_time_s(s[:k + 1], i[:k + 1], battery.capacity_C) for k in range(len(hover))]
        total = times[-1] if feasible and times else math.nan
        return HoverFlight(feasible, message, weight_N, battery, tuple(hover), tuple(times), total, end)

    if initial is None:
        return result(False, first_failure)
    if not initial.converged:
        return result(False, f"at full charge and full throttle no periodic operating point ({initial.message})")
    lift_full = initial.total_lift_N
    # the slope's sign from one small step down from full throttle
    try:
        probe = drivetrain_steady_state(vehicle_at(vehicle, 1.0, 1.0 - THROTTLE_STEP), start=Warm(initial),
                                        method=method)
    except ConvergenceError as err:
        return result(False, f"at full charge the branch ends just below full throttle ({err})")
    slope = 1.0 if probe.total_lift_N <= lift_full else -1.0
    guess = math.sqrt(weight_N / lift_full) if slope > 0 and lift_full > weight_N else 1.0 - THROTTLE_STEP
    warm, soc = (probe if guess < 1.0 else initial), 1.0
    placing_last, iterations = False, 0
    try:
        while True:
            d, st, slope = hover_throttle(vehicle, weight_N, soc, warm, guess, slope, method)
            h = _sample(vehicle, soc, d, st)
            if not h.stable:
                raise _NoHover(f"at state of charge {soc:.3g} the hover (throttle {d:.3g}, "
                               f"{h.mean_crank_speed_hz:.3g} Hz) is unstable")
            if not hover and h.terminal_voltage_V < battery.cutoff_voltage_V:
                raise _NoHover(f"at full charge the hover current {h.current_A:.3g} A pulls the cell to "
                               f"{h.terminal_voltage_V:.3g} V, below its cutoff {battery.cutoff_voltage_V:g} V")
            # where the terminal voltage reaches the cutoff at this sample's current (0: the cell empties first)
            soc_cut = battery.state_of_charge_at_cutoff(h.current_A)
            past_cutoff = h.terminal_voltage_V < battery.cutoff_voltage_V
            if not placing_last and len(hover) < samples - 1 and not past_cutoff:
                hover.append(h)
                soc_next = soc - (soc - soc_cut) / (samples - len(hover))
            else:  # the last sample: moved to the cutoff at its own current until it stays there
                if placing_last:
                    hover[-1] = h
                else:
                    hover.append(h)
                    placing_last = True
                iterations += 1
                if abs(soc_cut - soc) <= 1e-4 or iterations >= CUTOFF_ITERATIONS:
                    break
                soc_next = soc_cut
            guess = min(1.0, d * float(h.open_circuit_voltage_V / battery.open_circuit_voltage_V(soc_next)))
            warm, soc = st, max(soc_next, 0.0)
    except _NoHover as why:
        return result(False, f"does not hover: {why}")
    except (ConvergenceError, InputError) as err:
        return result(False, f"does not hover: at state of charge {soc:.3g} the solve failed ({err})")
    last = hover[-1]
    end = "empty" if last.state_of_charge == 0.0 and last.terminal_voltage_V > battery.cutoff_voltage_V else "cutoff"
    out = result(True, "")
    minutes = out.flight_time_s / 60.0
    msg = (f"hovers {minutes:.3g} min from full charge to {'empty' if end == 'empty' else 'cutoff'} at state of "
           f"charge {last.state_of_charge:.3g}: throttle {hover[0].throttle:.3g} to {last.throttle:.3g}, "
           f"cell current {hover[0].current_A:.3g} to {last.current_A:.3g} A")
    return HoverFlight(True, msg, weight_N, battery, out.hover, out.time_s, out.flight_time_s, end)
