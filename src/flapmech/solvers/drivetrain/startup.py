"""Where the drive train's periodic solve starts: the start strategies and the states they give.

The default vehicle has two stable operating points at 3.3 V (docs/paper-discrepancies.md, the
constant-speed assumption); the start says which one is sought. Each is a small frozen object,
validated when it is made:

- :class:`Rest`: switched on from rest at full supply (full throttle on the cell), integrated
  revolution by revolution until it settles, then Newton from there;
- :class:`Ramp`: switched on from rest with the supply raised linearly in time, d(t) = min(1,
  t / ramp_s) of the full supply (a soft start; on the cell, the throttle raised from 0 to its
  target through the driver, :func:`ramp_supply`), integrated by the one hybrid integrator up to
  ``ramp_s`` and on to the next section, then as :class:`Rest`;
- :class:`Resonant`: a solver's seed, not a way to switch a vehicle on: the orbit nearest the
  wings' flapping resonance (:func:`wing_resonance_hz`): the wings on the ideal drive there by
  one-harmonic balance, ``SEED_REVOLUTIONS`` revolutions of the coupled model, then Newton; kept
  when it lands within 25 % of the resonance, else the constant-speed estimate (the lowest crank
  speed where the motor's output power, Eq. 30, falls to what both wings absorb on the ideal
  drive) is the seed;
- :class:`Warm`: from an already solved state (a continuation step, another flywheel).

A vehicle's ``[startup]`` section names one of the first two (:func:`vehicle_start`); any of the
first three is named by :func:`start_from` (``--start``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Union

import numpy as np

from flapmech.actuator.battery import PwmDriver
from flapmech.actuator.drivetrain.kinematics import LK_STOP, TWO_PI, lever_kinematics
from flapmech.actuator.drivetrain.model import MINV_I1, MR_OHM, MV, SUPPLY_V, TH1, W1
from flapmech.design import Design
from flapmech.dynamics.model import KF1, Oscillator, flap_inertia_at_lock
from flapmech.dynamics.springs import lock_state
from flapmech.errors import ConvergenceError, InputError, check_range
from flapmech.hybrid.integrator import STATUS_NO_STOP, STATUS_OK, STATUS_TEXT, integrate
from flapmech.hybrid.systems import TRAIN
from flapmech.roots import illinois
from flapmech.solvers.drivetrain.results import DriveTrainSteadyState
from flapmech.solvers.drivetrain.section import SECTION_UNKNOWNS, Train, next_state
from flapmech.vehicle import DEFAULT_RAMP_S, STARTS, Vehicle

SEED_REVOLUTIONS = 3  # revolutions marched from the one-harmonic seed before Newton


@dataclass(frozen=True)
class Rest:
    """Switched on from rest at full supply: the crank at theta_1 = 0, the wings still."""

    label: ClassVar[str] = "rest"


@dataclass(frozen=True)
class Ramp:
    """Switched on from rest with the supply raised linearly in time over ``ramp_s`` (a soft start).

    ramp_s : duration of the ramp (s), in (0, 600].
    throttle : the driver's target throttle d (in (0, 1]) the ramp ends at, on a cell.
    internal_resistance_ohm : the cell's internal resistance R_i (ohm, >= 0) behind ``driver``.
    driver : the :class:`~flapmech.actuator.battery.PwmDriver` between the cell and the motor; None
        (the default): a bench supply, whose voltage rises while its series resistance stays.

    At time t the throttle is u d with u = min(1, t / ramp_s): the motor sees u V behind
    R + (J(u d) - J(d)) R_i (:func:`ramp_supply`), V and R what it sees at the end of the ramp.
    """

    ramp_s: float = DEFAULT_RAMP_S
    throttle: float = 1.0
    internal_resistance_ohm: float = 0.0
    driver: PwmDriver | None = None
    label: ClassVar[str] = "ramp"

    def __post_init__(self):
        object.__setattr__(self, "ramp_s", check_range(self.ramp_s, "ramp_s", 0.0, 600.0, lo_open=True, unit="s"))
        object.__setattr__(self, "throttle", check_range(self.throttle, "throttle", 0.0, 1.0, lo_open=True))
        object.__setattr__(self, "internal_resistance_ohm",
                           check_range(self.internal_resistance_ohm, "internal_resistance_ohm", 0.0, unit="ohm"))
        if self.driver is not None and not isinstance(self.driver, PwmDriver):
            raise InputError(f"must be a PwmDriver or None, got {type(self.driver).__name__}", key="driver")


@dataclass(frozen=True)
class Resonant:
    """Near the wings' flapping resonance (the module docstring).

    crank_speed_hz : the constant-speed guess at this crank speed (Hz, in (0, 1000]) instead of the
        one-harmonic seed and the power balance; picks another periodic orbit where there are several.
    transient_revolutions : revolutions of the coupled model integrated after the constant-speed
        guess, in [0, 10000]. Few: marching on from there may run away from the resonance to the
        fast operating point.
    """

    crank_speed_hz: float | None = None
    transient_revolutions: int = 3
    label: ClassVar[str] = "resonant"

    def __post_init__(self):
        if self.crank_speed_hz is not None:
            object.__setattr__(self, "crank_speed_hz", check_range(self.crank_speed_hz, "crank_speed_hz", 0.0, 1000.0,
                                                                   lo_open=True, unit="Hz"))
        object.__setattr__(self, "transient_revolutions",
                           int(check_range(self.transient_revolutions, "transient_revolutions", 0, 10000)))


@dataclass(frozen=True)
class Warm:
    """From a solved state (its section state and lock states, its period).

    initial : the solved :class:`DriveTrainSteadyState`.
    reuse_jacobian : where only the supply voltage differs from the initial's parts (the same
        design, linkage, flywheel and other motor fields; a step of at most ``PREDICT_BELOW`` in
        the scaled unknowns), Newton starts from the orbit predicted along the initial's voltage
        tangent (``solve.voltage_prediction``, from its ``section_map_voltage_derivative``) with
        chord steps on its section-map derivative: one revolution without the variational
        equations (at rtol 1e-5), the next with them (the multipliers' source, a Newton step from
        there), then as a cold solve. Elsewhere (another part changed, an initial without the
        voltage column) Newton starts with chord steps on the initial orbit's section-map
        derivative, refreshed where a chord step contracts poorly, unless the initial is more than
        0.1 (scaled residual) from the orbit; the first iterate predicted within 100 ``tol`` of the
        orbit carries the variational equations (its Floquet multipliers: as accurate as a cold
        solve's). The histories are the last iterate's samples, over the previous iterate's period
        (to 1 % of a spacing). The orbit agrees with the default's to ``tol``, not to the last
        digits a Newton step lands on; False (the default): a Jacobian of its own on every
        iteration and the histories from a retraced revolution.
    """

    initial: DriveTrainSteadyState
    reuse_jacobian: bool = False

    def __post_init__(self):
        if not isinstance(self.initial, DriveTrainSteadyState):
            raise InputError(f"must be a DriveTrainSteadyState, got {type(self.initial).__name__}", key="initial")
        object.__setattr__(self, "reuse_jacobian", bool(self.reuse_jacobian))

    @property
    def label(self) -> str:
        """The start the initial was sought from."""
        return self.initial.start


Start = Union[Rest, Ramp, Resonant, Warm]
START_TYPES = (Rest, Ramp, Resonant, Warm)


def start_from(mode: str, ramp_s: float = DEFAULT_RAMP_S) -> Rest | Ramp | Resonant:
    """The start ``mode`` names: "rest", "ramp" (over ``ramp_s`` seconds, on a bench supply) or the
    solver's seed "resonant" (``--start``)."""
    if mode == "resonant":
        return Resonant()
    if mode == "rest":
        return Rest()
    if mode == "ramp":
        return Ramp(ramp_s)
    raise InputError(f"must be one of {', '.join(('resonant',) + STARTS)}, got {mode!r}", key="start")


def vehicle_start(vehicle: Vehicle, throttle: float | None = None, mode: str | None = None) -> Rest | Ramp:
    """How ``vehicle``'s ``[startup]`` switches it on: on its bench ``[supply]`` (``throttle`` None),
    or on its cell through its driver up to ``throttle`` (the parts :func:`flapmech.vehicle.vehicle_at`
    gives at that throttle). ``mode`` ("rest" or "ramp") replaces the section's; its ``ramp_s`` stays."""
    if not isinstance(vehicle, Vehicle):
        raise InputError(f"must be a Vehicle, got {type(vehicle).__name__}", key="vehicle")
    mode = vehicle.startup.mode if mode is None else mode
    if mode not in STARTS:
        raise InputError(f"must be one of {', '.join(STARTS)}, got {mode!r}", key="mode")
    if mode == "rest":
        return Rest()
    if throttle is None:
        return Ramp(vehicle.startup.ramp_s)
    return Ramp(vehicle.startup.ramp_s, throttle, vehicle.battery.internal_resistance_ohm, vehicle.driver)


# ------------------------------------------------------------------------------ from rest, a ramp

#: The ramp's supply is held over slices of at most this (s), each at the ramp's value at its middle:
#: the supply steps by V / n between slices (n >= 1000 per second of ramp) and, without inductance,
#: the motor's current with it; halving the slices moves the state after a 2 s ramp by ~1e-6
#: (tests/test_drivetrain_operating_points.py).
RAMP_SLICE_S = 1e-3


#: A march from rest has settled when the crank speed changes by less than this (relative) over a revolution.
SETTLED_CHANGE = 1e-5


def settle(train: Train, x, s, revolutions: int, *, rtol: float = 1e-6, change_tol: float = SETTLED_CHANGE,
           changes: list | None = None):
    """March the train revolution by revolution from section state ``x``; stop once it settles
    (the crank speed's relative change over a revolution below ``change_tol``).

    Returns (x, s, revolutions integrated); ``changes``, a list, gets each revolution's change. A
    march stopped at a larger ``change_tol`` and resumed from where it stopped passes through the
    same states as one march.
    """
    n = 0
    for _ in range(revolutions):
        rev = train.revolution(x, s, rtol=rtol)
        x_new = next_state(train, x, rev)
        n += 1
        change = abs(x_new[0] - x[0]) / max(abs(x_new[0]), 1.0)
        if changes is not None:
            changes.append(change)
        x, s = x_new, rev.s_end
        if change < change_tol:
            break
    return x, s, n


def ramp_supply(train: Train, ramp: Ramp, fraction: float) -> tuple[float, float]:
    """(V, R): the supply voltage (V) and the total resistance of Eq. (28) (ohm, the motor's own
    included) at ``fraction`` u in [0, 1] of ``ramp``.

    V = u V_end; R = R_end + (J(u d) - J(d)) R_i, with V_end, R_end the ``train``'s motor's (the
    end of the ramp), d the ramp's throttle and J the driver's resistance factor
    (:meth:`PwmDriver.resistance_factor`: the cell's internal resistance appears as J(d) R_i,
    d^2 R_i behind a smoothing bus capacitor); a bench supply (no driver) keeps R_end.
    """
    m = train.motor
    r = m.total_resistance_ohm
    if ramp.driver is not None:
        d, r_i = ramp.throttle, ramp.internal_resistance_ohm
        r += (ramp.driver.resistance_factor(fraction * d, r_i) - ramp.driver.resistance_factor(d, r_i)) * r_i
    return fraction * m.voltage_V, r


def _integrate_for(train: Train, P, y, sv, t0: float, t1: float, rtol: float):
    """y at t1 from y at t0 (``sv`` updated in place) with parameters ``P``; ConvergenceError on failure."""
    w_ref = max(abs(float(y[W1])), 1.0)
    h = min(t1 - t0, TWO_PI / w_ref / 200.0)
    empty = np.zeros(0)
    none = np.zeros(0, dtype=np.int64)
    y_end, t_end, status, *_ = integrate(
        TRAIN, P, y, sv, float(t0), float(t1), float(rtol), train.atol(w_ref, rtol), h, TWO_PI / w_ref / 40.0,
        empty, np.zeros((0, y.size)), np.zeros((0, 2), dtype=np.int64), empty, none, none, 5_000_000,
        float(train.capture), False, np.zeros((0, 0)), train.kinks)
    if status not in (STATUS_OK, STATUS_NO_STOP):
        raise ConvergenceError(f"drive train: the integration of the start-up ramp failed "
                               f"({STATUS_TEXT.get(int(status), 'unknown')} at t = {t_end:.4g} s)")
    return y_end, int(status), float(t_end)


def ramped_from_rest(train: Train, ramp: Ramp, x, s, rtol: float = 1e-6):
    """(x, s, revolutions) at the first section theta_1 = 0 (mod 2 pi) after ``ramp`` from (x, s).

    The supply follows the ramp (:func:`ramp_supply`) in time, held over slices of at most
    ``RAMP_SLICE_S`` at its value in the middle of each, integrated by the one hybrid integrator
    without a section to stop at; then at the full supply on to the next section. A crank held at
    constant speed (an infinite flywheel) is not ramped: its speed does not follow the supply.
    """
    if train.mp[MINV_I1] == 0.0:
        return np.asarray(x, dtype=float), tuple(s), 0
    n = max(1, math.ceil(ramp.ramp_s / RAMP_SLICE_S - 1e-9))
    dt = ramp.ramp_s / n
    y = train.start_state(x)
    sv = np.array(s, dtype=np.int64)
    lk = train.lk.copy()
    lk[LK_STOP] = math.inf  # no section during the ramp
    for k in range(n):
        mp = train.mp.copy()
        mp[MV], mp[MR_OHM] = ramp_supply(train, ramp, (k + 0.5) / n)
        y[SUPPLY_V] = mp[MV]
        y, _, _ = _integrate_for(train, train.P[:4] + (mp, lk), y, sv, k * dt, (k + 1) * dt, rtol)
    turns = math.floor(y[TH1] / TWO_PI)
    lk = train.lk.copy()
    lk[LK_STOP] = TWO_PI * (turns + 1)  # on to the next section at the full supply
    y[SUPPLY_V] = train.mp[MV]
    y, status, t_end = _integrate_for(train, train.P[:5] + (lk,), y, sv, ramp.ramp_s, ramp.ramp_s + 60.0, rtol)
    if status != STATUS_OK:
        raise ConvergenceError(f"drive train: after the start-up ramp the crank did not reach the section "
                               f"within {t_end - ramp.ramp_s:.3g} s (it stalls)")
    return y[SECTION_UNKNOWNS].copy(), (int(sv[0]), int(sv[1])), turns + 1


def settled_from_rest(train: Train, start: Rest | Ramp, settle_revolutions: int, change_tol: float = SETTLED_CHANGE,
                      changes: list | None = None):
    """(x, s, revolutions) where a start from rest (after the ramp of a :class:`Ramp`) settles
    within ``settle_revolutions`` (:func:`settle` with ``change_tol`` and ``changes``)."""
    # the crank at theta_1 = 0 with a small speed (the section needs omega > 0), the wings still
    x = np.zeros(9)
    x[0] = 1e-3
    s = (0, 0)
    n = 0
    if isinstance(start, Ramp):
        x, s, n = ramped_from_rest(train, start, x, s)
    x, s, m = settle(train, x, s, settle_revolutions, change_tol=change_tol, changes=changes)
    return x, s, n + m


# --------------------------------------------------------------------------- near the resonance

def wing_resonance_hz(train: Train) -> float:
    """The wings' flapping resonance (Hz) with the rotation at the lock: sqrt(K_f1 / J(psi*)) / 2 pi,
    J(psi*) the flapping inertia of Eq. (18) at the lock (``dynamics.model.flap_inertia_at_lock``;
    the seed of the resonant operating point)."""
    p = train.osc.params
    return math.sqrt(max(p[KF1], 1e-12) / flap_inertia_at_lock(p)) / TWO_PI


def section_phase(train: Train) -> float:
    """The ideal drive's phase (rad, in [0, 2 pi)) that the lever has at the section theta_1 = 0:
    phi = Phi_o sin(tau) and d phi / d theta_1 = Phi_o cos(tau) for the sinusoid, the closest
    sinusoid for the four-bar."""
    phi_l, g_l, _, _ = lever_kinematics(0.0, train.lk)
    return math.atan2(phi_l, g_l) % TWO_PI


def harmonic_wing_state(train: Train, f_hz: float):
    """A wing state at the section's drive phase from one-harmonic balance, after two periods of
    the ideal drive at rtol 1e-5."""
    from flapmech.solvers.shooting import harmonic_guess
    from flapmech.solvers.simulate import run

    osc = train.osc.at_frequency(f_hz)
    t0, y0 = harmonic_guess(osc)
    T = 1.0 / f_hz
    t1 = T * (math.ceil(t0 / T - 1e-9) + 2 + section_phase(train) / TWO_PI)
    tr = run(osc, y0, t0, t1, rtol=1e-5, atol=1e-8)
    return tr.y_end[:4] if tr.ok else y0


def resonant_seed(train: Train, f_h: float):
    """(x, s, revolutions): both wings on the ideal drive at the resonance ``f_h`` (one-harmonic
    balance), then ``SEED_REVOLUTIONS`` revolutions of the coupled model (the crank's speed profile
    settles within a revolution)."""
    x = np.concatenate([[TWO_PI * f_h], *(2 * [harmonic_wing_state(train, f_h)])])
    s = (int(lock_state(x[2], train.psi_star)),) * 2
    for _ in range(SEED_REVOLUTIONS):
        rev = train.revolution(x, s, rtol=1e-5)
        x, s = next_state(train, x, rev), rev.s_end
    return x, s, SEED_REVOLUTIONS


#: The constant-speed guess needs the wings' power to ~1e-4, not to the orbit's accuracy.
_GUESS_SHOOTING = dict(rtol=1e-5, coarse_rtol=1e-5, tol=1e-4, samples=16, max_periods=1)  # a period-1 guess


def _ideal_wing_state(design: Design, frequency_hz: float, warm, phase: float = 0.0):
    """One wing on the ideal drive at ``frequency_hz``: (mean input power W, state at drive phase
    ``phase`` (rad), warm)."""
    from flapmech.solvers.shooting import Shooting, steady_state
    from flapmech.solvers.simulate import Transient, run, simulate

    method = Shooting(**_GUESS_SHOOTING)
    ss = steady_state(design, frequency_hz, initial=warm, method=method)
    if not ss.converged and warm is not None:
        ss = steady_state(design, frequency_hz, method=method)
    if ss.converged:
        osc = Oscillator.from_design(design, frequency_hz=frequency_hz)
        T = 1.0 / frequency_hz
        t0 = float(ss.section_time_s)
        t1 = T * (math.ceil(t0 / T - phase / TWO_PI - 1e-9) + phase / TWO_PI)
        y = np.asarray(ss.section_state, dtype=float)[:4]
        if t1 > t0:
            tr = run(osc, y, t0, t1, rtol=1e-7)
            y = tr.y_end[:4] if tr.ok else np.full(4, np.nan)
        if np.all(np.isfinite(y)):
            return float(ss.mean_input_power_W), np.array(y), (t0, np.asarray(ss.section_state)[:4].copy())
    y0 = None if warm is None else warm[1]
    cycles = (20 if y0 is None else 12) + phase / TWO_PI
    sim = simulate(design, frequency_hz, cycles, initial=y0, method=Transient(samples_per_cycle=16))
    y = np.array([sim.theta_rad[-1], sim.psi_rad[-1], sim.theta_dot_rad_s[-1], sim.psi_dot_rad_s[-1]])
    if not np.all(np.isfinite(y)):
        raise ConvergenceError(f"the constant-speed guess at {frequency_hz:.4g} Hz failed ({sim.solver_message})")
    return float(sim.mean_input_power_W), y, (0.0, y)


def constant_speed_guess(train: Train, f_guess_hz: float | None):
    """Crank speed (Hz) and wing state (theta, psi, theta_d, psi_d) at theta_1 = 0 from the ideal drive.

    The wings run on the ideal sinusoid at the linkage's amplitude and a constant speed. Without
    ``f_guess_hz`` the speed is where the motor's output power (Eq. 30) first falls to what both
    wings absorb, sweeping up from low speed with warm starts and refined by regula falsi
    (``flapmech.roots``) to 1e-3 (a guess: Newton on the coupled map does the rest).
    """
    from flapmech.actuator.motor import crank_speed_for_load_rad_s, output_power_W

    design, motor = train.design, train.motor
    phase = section_phase(train)

    def surplus(f, warm):
        pw, y, warm = _ideal_wing_state(design, f, warm, phase)
        return float(output_power_W(motor, TWO_PI * f)) - 2.0 * pw, y, warm

    if f_guess_hz is not None:
        _, y, _ = _ideal_wing_state(design, f_guess_hz, None, phase)
        return f_guess_hz, y
    f_nl = crank_speed_for_load_rad_s(motor, 0.0) / TWO_PI
    grid = f_nl * np.arange(1, 17) / 16.0
    prev = None
    warm = None
    for f in grid:
        s_k, y_k, w_k = surplus(f, warm)
        if s_k <= 0.0:
            if prev is None:  # the wings absorb more than the motor gives even at low speed
                lo, s_lo, w_lo = 0.0, float(output_power_W(motor, 0.0)), None
            else:
                lo, s_lo, w_lo = prev
            hi, s_hi, w_hi, y_hi = f, s_k, w_k, y_k
            break
        prev = (f, s_k, w_k)
        warm = w_k
    else:  # cannot happen: at the no-load speed the motor gives nothing
        return grid[-1], y_k
    p_scale = float(output_power_W(motor, TWO_PI * hi)) + 2.0 * abs(s_hi)

    def balance(f, near):  # the power balance, warm-started from the nearer end of the bracket
        s_f, y_f, w_f = surplus(f, near[1])
        return s_f, (y_f, w_f)

    evals, _ = illinois(balance, lo, s_lo, hi, s_hi, ftol=1e-3 * p_scale, xrtol=1e-3, max_evaluations=8,
                        payload_a=None if w_lo is None else (None, w_lo), payload_b=(y_hi, w_hi))
    f_best, _, (y_best, _) = min([(hi, s_hi, (y_hi, w_hi))] + evals, key=lambda e: abs(e[1]))
    return f_best, y_best


def constant_speed_start(train: Train, start: Resonant):
    """(x, s, revolutions): both wings at the constant-speed guess (:func:`constant_speed_guess`,
    at ``start.crank_speed_hz`` where given), then ``start.transient_revolutions`` revolutions of the
    coupled model (a few only: marching on may run away from the resonance)."""
    f0, y0 = constant_speed_guess(train, start.crank_speed_hz)
    x = np.concatenate([[TWO_PI * f0], y0, y0])
    s = (int(lock_state(y0[1], train.psi_star)),) * 2
    for _ in range(start.transient_revolutions):
        rev = train.revolution(x, s, rtol=1e-6)
        x, s = next_state(train, x, rev), rev.s_end
    return x, s, start.transient_revolutions
