"""Periodic steady state of the coupled drive train: ``drivetrain_steady_state``.

The orbit is a fixed point of the section map (:mod:`.section`: one revolution of the hybrid
integrator from the section theta_1 = 0 back to it, with its variational equations); the one
periodic-orbit Newton (``solvers/newton.py``) finds it from where a start (:mod:`.startup`) puts
it, and the result is assembled from the converged orbit. The entry point takes a vehicle (or its
parts), a start strategy and a method (:class:`DriveTrainShooting`, the numerical settings):

    drivetrain_steady_state(vehicle, start=Rest() | Ramp(ramp_s=2.0) | Resonant() | Warm(initial),
                            method=DriveTrainShooting(rtol=1e-7))

With the voltage column of the map's derivative (the supply voltage rides along as a constant
variational coordinate), the implicit function theorem gives the orbit's voltage tangent
(:func:`voltage_tangent`), from which a warm start at another voltage predicts its orbit
(:func:`voltage_prediction`, second order in the step: 3.31 V from 3.3 V starts at residual
2e-3 instead of 2e-2).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from flapmech.actuator.drivetrain.kinematics import LK_STOP, TWO_PI, lever_kinematics
from flapmech.actuator.drivetrain.model import (IL, IR, ML, MR, MV, NV, Q_COPPER, Q_ELEC, Q_FRICTION, Q_LIMITER,
                                                Q_LOAD_TORQUE, Q_MOTOR_TORQUE, Q_SHAFT, TH1, W1, motor_current,
                                                outputs_along)
from flapmech.design import Design
from flapmech.errors import ConvergenceError, InputError, check_range
from flapmech.solvers.drivetrain.results import DriveTrainSteadyState, WingCycle
from flapmech.solvers.drivetrain.section import (SECTION_UNKNOWNS, Train, TrainMap, cached_linkage_vector,
                                                 next_state, robust_section)
from flapmech.solvers.drivetrain.startup import (SETTLED_CHANGE, START_TYPES, Resonant, Start, Warm,
                                                 constant_speed_start, resonant_seed, settle, settled_from_rest,
                                                 vehicle_start, wing_resonance_hz)
from flapmech.solvers.newton import Newton, newton
from flapmech.vehicle import Vehicle, VehicleParts


@dataclass(frozen=True)
class DriveTrainShooting:
    """Settings of the drive train's periodic solver (an immutable strategy object).

    rtol : integration tolerance of the converged orbit, in [1e-13, 1e-3].
    tol : Newton tolerance on the infinity norm of the scaled section residual, in (0, 1].
    max_iterations : Newton iterations at most (per restart), in [1, 1000].
    samples : time-history samples over the period, in [16, 1e6].
    capture : bounce-capture threshold of the paper-law lock, a fraction of psi* in [0, 1]
        (``model.lock_transition``).
    settle_revolutions : revolutions at most that a start from rest (or after a ramp) marches to
        settle before Newton, in [0, 1e6].
    settle_change : the crank speed's relative change over a revolution below which that march
        has settled, in [1e-12, 0.1]. Above ``SETTLED_CHANGE`` (the default, 1e-5) Newton starts
        earlier on the march, and its orbit is kept only where the start-up goes there: the orbit
        is stable and the march's last state within ``SETTLED_NEAR`` of it; elsewhere the march
        goes on to ``SETTLED_CHANGE`` and Newton starts again, as with the default.
    """

    rtol: float = 1e-7
    tol: float = 1e-6
    max_iterations: int = 25
    samples: int = 720
    capture: float = 1e-3
    settle_revolutions: int = 400
    settle_change: float = SETTLED_CHANGE

    def __post_init__(self):
        for name, value in (("rtol", check_range(self.rtol, "rtol", 1e-13, 1e-3)),
                            ("tol", check_range(self.tol, "tol", 0.0, 1.0, lo_open=True)),
                            ("max_iterations", int(check_range(self.max_iterations, "max_iterations", 1, 1000))),
                            ("samples", int(check_range(self.samples, "samples", 16, 1e6))),
                            ("capture", check_range(self.capture, "capture", 0.0, 1.0)),
                            ("settle_revolutions",
                             int(check_range(self.settle_revolutions, "settle_revolutions", 0, 1e6))),
                            ("settle_change", check_range(self.settle_change, "settle_change", 1e-12, 0.1))):
            object.__setattr__(self, name, value)


# ----------------------------------------------------------------------------------- the parts

@lru_cache(maxsize=1)
def _default_motor():
    from flapmech.actuator.motor import load_motor

    return load_motor("kp00")


@lru_cache(maxsize=1)
def _default_linkage():
    from flapmech.actuator.linkage import synthesize_double_fourbar

    return synthesize_double_fourbar()


def resolve_parts(design, motor, linkage):
    """The defaults (default design, ``kp00``, the 30 deg double four-bar) and type checks."""
    from flapmech.actuator.motor import MotorGearbox, load_motor
    from flapmech.design import default_design

    design = default_design() if design is None else design
    if not isinstance(design, Design):
        raise InputError(f"must be a Design, got {type(design).__name__}", key="design")
    motor = _default_motor() if motor is None else motor
    if isinstance(motor, str):
        motor = load_motor(motor)
    if not isinstance(motor, MotorGearbox):
        raise InputError(f"must be a MotorGearbox or a preset name, got {type(motor).__name__}", key="motor")
    linkage = _default_linkage() if linkage is None else linkage
    cached_linkage_vector(linkage)  # validates
    return design, motor, linkage


def vehicle_parts(vehicle: Vehicle | VehicleParts | None) -> VehicleParts:
    """The parts of ``vehicle`` resolved and checked: a part a :class:`VehicleParts` leaves None is
    the default (the default design, ``kp00``, the 30 deg double four-bar), as are all of them for
    ``vehicle=None``. The flywheel inertia is >= 0 kg m^2, or ``math.inf`` (a constant crank speed)."""
    if isinstance(vehicle, Vehicle):
        vehicle = vehicle.parts()
    elif vehicle is None:
        vehicle = VehicleParts()
    elif not isinstance(vehicle, VehicleParts):
        raise InputError(f"must be a Vehicle or VehicleParts, got {type(vehicle).__name__}", key="vehicle")
    design, motor, linkage = resolve_parts(vehicle.design, vehicle.motor, vehicle.linkage)
    fw = vehicle.flywheel_inertia_kg_m2
    fw = float(fw) if isinstance(fw, (int, float)) else fw
    if not (isinstance(fw, float) and math.isinf(fw) and fw > 0):
        fw = check_range(fw, "flywheel_inertia_kg_m2", 0.0, unit="kg m^2")
    return VehicleParts(design, motor, linkage, fw)


def check_start(start) -> Start:
    """``start`` itself if it is a start strategy, else an InputError keyed ``start``."""
    if not isinstance(start, START_TYPES):
        raise InputError(f"must be Rest(), Ramp(ramp_s), Resonant(...) or Warm(initial), got "
                         f"{type(start).__name__}", key="start")
    return start


def check_method(method) -> DriveTrainShooting:
    """``method``, ``DriveTrainShooting()`` for None, an InputError keyed ``method`` for anything else."""
    if method is None:
        return DriveTrainShooting()
    if not isinstance(method, DriveTrainShooting):
        raise InputError(f"must be a DriveTrainShooting, got {type(method).__name__}", key="method")
    return method


# ------------------------------------------------------------------------------- warm starts

#: A chord step on an old Jacobian (a warm start's) whose residual fell by this factor is followed by another.
CHORD_CONTRACTION = 0.2
#: ... and an iterate reached by such a step converges at this fraction of tol (where a Newton step
#: typically lands; the section map's slow mode, the crank speed under a heavy flywheel, needs it).
CHORD_ACCEPT = 0.01
#: A warm start farther than this (scaled residual) from its orbit gets a Jacobian of its own and
#: Newton steps: chord steps on the initial orbit's Jacobian may wander off to another orbit (a flywheel sizing's
#: jumps in inertia; the default vehicle has several orbits near its resonance).
CHORD_START_BELOW = 0.1
#: A warm start at another voltage starts from the orbit predicted along its tangent where that
#: moves the (scaled) section unknowns by at most this; the corrector stays within it too.
PREDICT_BELOW = 0.1


def voltage_tangent(train: Train, result: DriveTrainSteadyState):
    """d x* / dV: how ``result``'s orbit moves with the supply voltage (section unknowns per volt:
    rad/s/V, rad/V, ...), or None where ``result`` carries no voltage column or F_z is singular.

    The implicit function theorem on F(z, V) = 0 (``TrainMap``'s residual, on ``train``'s map):
    F_z dz/dV = -F_V, both from ``result``'s section-map derivative and its voltage column. A
    wing held at its stop keeps its pinned psi, psi_dot (zero).
    """
    Phi, col = result.section_map_derivative, result.section_map_voltage_derivative
    if Phi is None or col is None:
        return None
    tm = TrainMap(train, result.section_lock_states, max(float(result.section_state[0]), 1.0), train.rtol)
    try:
        dz = -np.linalg.solve(tm.jacobian(Phi), tm.voltage_derivative(col))
    except np.linalg.LinAlgError:
        return None
    dx = np.zeros(9)
    dx[tm.mask] = dz
    dx /= tm.sc
    return dx if np.all(np.isfinite(dx)) else None


def voltage_prediction(train: Train, initial: DriveTrainSteadyState, s):
    """The section state of the orbit at ``train``'s supply voltage predicted along ``initial``'s
    tangent (:func:`voltage_tangent`): x* + dx*/dV (V - V*), its error second order in the step.

    None where it does not apply: the same voltage, other lock states at the section, another
    part changed (design, linkage, flywheel, another motor field), no tangent, or a step longer
    than ``PREDICT_BELOW`` in the scaled unknowns.
    """
    dV = train.motor.voltage_V - initial.motor.voltage_V
    if dV == 0.0 or tuple(s) != tuple(initial.section_lock_states):
        return None
    try:
        same = (initial.flywheel_inertia_kg_m2 == train.flywheel_inertia_kg_m2 and initial.linkage == train.linkage
                and initial.motor.with_voltage(train.motor.voltage_V) == train.motor
                and initial.design == train.design)
    except (TypeError, ValueError):  # parts that do not compare
        same = False
    dx = voltage_tangent(train, initial) if same else None
    if dx is None:
        return None
    x = np.array(initial.section_state, dtype=float)
    sc = TrainMap(train, s, max(float(x[0]), 1.0), train.rtol).sc
    if np.max(np.abs(dx * dV * sc)) > PREDICT_BELOW:
        return None
    return x + dx * dV


def solve_section(train: Train, x, s, tol: float, max_iterations: int, coarse_rtol: float = 1e-5,
                  restarts: int = 8, samples: int = 0, warm: bool = False, Phi0=None,
                  period_s: float | None = None, predicted: bool = False):
    """Newton on the section map from (x, s); where the lock states at the section change, march
    one revolution and start again. Returns (x, s, NewtonResult, TrainMap, revolutions).

    ``Phi0``: a neighbouring orbit's variational matrix (``DriveTrainSteadyState.section_map_derivative``)
    with the same lock states at the section: the first attempt starts with chord steps on it
    (revolutions without the variational equations). ``period_s``: the period expected (the
    first iterate's samples are taken over it). ``samples``: each iterate's revolution is sampled
    at that many times, equally spaced over the previous iterate's period (the result's histories,
    without retracing the last revolution, where the period moved by less than 1 % of a spacing).
    ``predicted``: x is a tangent prediction (:func:`voltage_prediction`) and ``Phi0`` the derivative
    it was predicted with: the first iterate is integrated at ``coarse_rtol`` (its residual, ~1e-3
    on a small voltage step, is only needed to ~5 %: measured 2.0e-3 at rtol 1e-7 against 1.95e-3
    at 1e-5), after the chord step on ``Phi0`` the next iterate carries the variational equations
    (the multipliers' source, a Newton step from there), and the iteration stops where it leaves
    the prediction's neighbourhood (``PREDICT_BELOW``).
    The maps carry the voltage column (the result's ``section_map_voltage_derivative``).
    """
    n_rev = 0
    nm = tm = None
    for attempt in range(restarts):
        tm = TrainMap(train, s, max(float(x[0]), 1.0), coarse_rtol, samples, voltage_column=True)
        if period_s is not None:
            tm.period_guess = float(period_s)
        J0 = tm.jacobian(Phi0) if (Phi0 is not None and attempt == 0) else None
        nm = newton(tm, tm.to_z(x), Newton(tol=tol, max_iter=max_iterations, backtrack=True, coarse_until=3e-2,
                                           chord_contraction=CHORD_CONTRACTION if J0 is not None else 0.0,
                                           fresh_jacobian_within=PREDICT_BELOW if predicted else 100.0 * tol,
                                           chord_accept=CHORD_ACCEPT, chord_start_below=CHORD_START_BELOW,
                                           radius=PREDICT_BELOW if predicted else math.inf),
                    fine_from_start=(warm or J0 is not None) and not predicted, jacobian0=J0)
        n_rev += nm.evaluations
        if nm.converged:
            return tm.to_x(nm.z), s, nm, tm, n_rev
        # march one revolution from the best point and try again with the lock states it has there
        x0 = tm.to_x(nm.z) if nm.evaluation is not None else x
        try:
            rev = train.revolution(x0, s)
        except ConvergenceError:
            break
        n_rev += 1
        x, s = next_state(train, x0, rev), rev.s_end
    return (tm.to_x(nm.z) if nm is not None else x), s, nm, tm, n_rev


# ------------------------------------------------------------------------------ the entry point

def drivetrain_steady_state(vehicle: Vehicle | VehicleParts | None = None, start: Start | None = None,
                            method: DriveTrainShooting | None = None) -> DriveTrainSteadyState:
    """Periodic steady state of motor, crank, double four-bar and both wings, coupled.

    Parameters
    ----------
    vehicle : Vehicle or VehicleParts, optional
        A :class:`~flapmech.vehicle.Vehicle` gives every part, its flywheel and its start-up; a
        :class:`~flapmech.vehicle.VehicleParts` (design, motor, linkage, flywheel inertia) gives
        the parts (one left None is the default: the default design, ``kp00``, the 30 deg double
        four-bar ``synthesize_double_fourbar()``; no flywheel); None: all the defaults. Both wings
        are the design's, mirror images. Its ``drive.amplitude_rad`` is replaced by the linkage's
        rocker amplitude (``linkage.amplitude_rad``) and ``drive.frequency_hz`` is not used: the
        crank speed is whatever the motor settles at. A flywheel of ``math.inf`` holds the crank
        speed constant at the speed where the mean torques balance; a finite one adds n^2 I_fw to
        I_1 (Eq. 26).
    start : Rest, Ramp, Resonant or Warm, optional
        Which operating point to seek (:mod:`flapmech.solvers.drivetrain.startup`): where a start
        from rest at full supply or a linear ramp of the supply in time settles, near the wings'
        resonance (the solver's seed), or from a solved state. Default: a Vehicle's ``[startup]``
        on its bench supply (:func:`~flapmech.solvers.drivetrain.startup.vehicle_start`), else
        ``Resonant()``.
    method : DriveTrainShooting, optional
        The numerical settings (default ``DriveTrainShooting()``).

    Returns
    -------
    DriveTrainSteadyState
        ``converged`` says whether the residual reached ``method.tol``; a non-converged result is
        still returned (the caller decides; the CLI raises ``ConvergenceError`` unless ``--json``).

    Raises
    ------
    InputError
        Bad arguments.
    ConvergenceError
        The integration itself failed (e.g. the crank stalls and never completes a revolution).
    """
    t_start = time.perf_counter()
    parts = vehicle_parts(vehicle)
    if start is None:
        start = vehicle_start(vehicle) if isinstance(vehicle, Vehicle) else Resonant()
    else:
        start = check_start(start)
    method = check_method(method)
    design, motor, linkage, fw = parts
    if motor.crank_inertia_with_flywheel_kg_m2(fw) <= 0.0:
        raise InputError("the crank inertia I_1 (Eq. 26) is 0; give the motor an inertia or a flywheel",
                         key="crank_inertia_kg_m2")
    train = Train(design, motor, linkage, fw, method.rtol, method.capture)
    if isinstance(start, Warm):
        solved = _from_warm(train, start, method)
    elif isinstance(start, Resonant):
        solved = _from_resonance(train, start, method)
    else:
        solved = _from_rest(train, start, method)
    return _result(train, solved.x, solved.s, solved.nm, solved.tm, solved.revolutions, method.samples,
                   time.perf_counter() - t_start, start.label, solved.Phi0, own_samples=solved.own_samples)


class _Solved(NamedTuple):
    """A section solve: the section state and lock states, Newton's result and map, the revolutions
    integrated; ``Phi0`` a warm start's derivative valid for this orbit, ``own_samples`` whether the
    last iterate's samples may serve as the histories (``_result``)."""

    x: np.ndarray
    s: tuple
    nm: object
    tm: TrainMap | None
    revolutions: int
    Phi0: np.ndarray | None = None
    own_samples: bool = False


#: A march from rest stopped early is heading to Newton's (stable) orbit from within this (scaled
#: section unknowns: crank speed and wing rates over the orbit's crank speed, angles in rad); the
#: default vehicle's and a co-designed one's marches pass 1e-2 of their orbits at a relative change
#: of crank speed of about 1e-3, where the orbits' multipliers (|mu| < 0.5) pull 1e-2 in, in hardly
#: more revolutions than they take to come there.
SETTLED_NEAR = 1e-2


def _from_rest(train: Train, start, method: DriveTrainShooting) -> _Solved:
    """A start from rest (after its ramp): the march settles (``method.settle_change``), then Newton.

    Stopped early (a ``settle_change`` above ``SETTLED_CHANGE``), the march must be heading to
    Newton's orbit (:func:`_heads_to`); if it is not, it goes on from where it stopped to
    ``SETTLED_CHANGE`` -- the states one march would have passed -- and Newton starts there: the
    default's start-up and orbit, bit for bit.
    """
    changes: list = []
    x, s, n_rev = settled_from_rest(train, start, method.settle_revolutions, method.settle_change, changes)
    solved = _newton_from(train, x, s, method, n_rev)
    settled = not changes or changes[-1] < SETTLED_CHANGE or len(changes) >= method.settle_revolutions
    if settled or _heads_to(solved, x, s):
        return solved
    x, s, m = settle(train, x, s, method.settle_revolutions - len(changes))
    return _newton_from(train, x, s, method, solved.revolutions + m)


def _heads_to(solved: _Solved, x, s) -> bool:
    """Whether a march at section state ``x`` (lock states ``s``) is on its way to ``solved``'s
    orbit: converged there, stable (the multipliers of its last revolution with the variational
    equations), the same lock states, and within ``SETTLED_NEAR`` of ``x``."""
    nm, tm = solved.nm, solved.tm
    if nm is None or not nm.converged or tm is None or tm.last_var_rev is None or tuple(solved.s) != tuple(s):
        return False
    if not float(np.max(np.abs(tm.multipliers(tm.last_var_rev.Phi)))) < 1.0:
        return False
    return float(np.max(np.abs((np.asarray(x, dtype=float) - solved.x) * tm.sc))) <= SETTLED_NEAR


def _from_resonance(train: Train, start: Resonant, method: DriveTrainShooting) -> _Solved:
    """The cheap seed at the wings' resonance, kept where Newton lands near it; else the constant-speed guess."""
    n_rev = 0
    f_h = wing_resonance_hz(train) if start.crank_speed_hz is None else None
    if f_h is not None:
        x, s, n_rev = resonant_seed(train, f_h)
        x1, s1, nm, tm, n_newton = solve_section(train, x, s, method.tol, method.max_iterations, restarts=1,
                                                 warm=True)
        n_rev += n_newton
        if nm is not None and nm.converged and abs(x1[0] / TWO_PI - f_h) < 0.25 * f_h:
            return _Solved(x1, s1, nm, tm, n_rev)
    x, s, n = constant_speed_start(train, start)
    return _newton_from(train, x, s, method, n_rev + n)


def _from_warm(train: Train, start: Warm, method: DriveTrainShooting) -> _Solved:
    """From a solved state: at another voltage from the orbit predicted along the initial's tangent
    where it applies (``reuse_jacobian``), else Newton from the initial's section state."""
    initial = start.initial
    x = np.array(initial.section_state, dtype=float)
    s = tuple(initial.section_lock_states)
    period0 = initial.period_s
    n_rev = 0
    x_pred = voltage_prediction(train, initial, s) if start.reuse_jacobian else None
    if x_pred is not None:
        xp, sp, nm, tm, n_newton = solve_section(train, x_pred, s, method.tol, method.max_iterations, restarts=1,
                                                 warm=True, Phi0=initial.section_map_derivative, period_s=period0,
                                                 samples=method.samples, predicted=True)
        n_rev += n_newton
        if nm.converged:
            return _Solved(xp, sp, nm, tm, n_rev, own_samples=True)
    Phi0 = None
    Phi = initial.section_map_derivative
    if start.reuse_jacobian and Phi is not None and Phi.shape == (NV, 9) and np.all(np.isfinite(Phi)):
        col = initial.section_map_voltage_derivative
        Phi0 = Phi if col is None else np.column_stack([Phi, col])
    return _newton_from(train, x, s, method, n_rev, warm=True, Phi0=Phi0, period_s=period0)


def _newton_from(train: Train, x, s, method: DriveTrainShooting, n_rev: int, *, warm: bool = False, Phi0=None,
                 period_s: float | None = None) -> _Solved:
    """Newton on the section map from (x, s); where it fails, on a section far from every lock switch."""
    tol = method.tol
    x, s, nm, tm, n_newton = solve_section(train, x, s, tol, method.max_iterations, warm=warm, Phi0=Phi0,
                                           period_s=period_s, samples=method.samples if Phi0 is not None else 0)
    n_rev += n_newton
    if nm is None or not nm.converged:
        # the lock states at theta_1 = 0 keep changing (a wing switches right at the section):
        # solve on a section far from every switch, then carry the orbit back to theta_1 = 0
        got = _via_robust_section(train, x, s, tol, method.max_iterations)
        if got is not None:
            x, s, nm, tm, n = got
            n_rev += n
    # the warm start's Jacobian stands for this orbit's only if it started within 100 tol of it
    near = Phi0 is not None and nm is not None and bool(nm.history) and nm.history[0] <= 100.0 * tol
    return _Solved(x, s, nm, tm, n_rev, Phi0 if near else None, own_samples=Phi0 is not None)


def _via_robust_section(train: Train, x, s, tol, max_iterations):
    """Solve on a robust section, then the orbit's state at theta_1 = 0 and a warm solve there."""
    try:
        x, s, n = settle(train, x, s, 20)
        period = train.revolution(x, s, rtol=1e-6).period_s
    except ConvergenceError:
        return None
    found = robust_section(train, x, s, period)
    if found is None:
        return None
    angle, xa, sa = found
    tr_a = train.with_section(angle)
    xa, sa, nm, tm, n_a = solve_section(tr_a, xa, sa, tol, max_iterations)
    if nm is None or not nm.converged:
        return None
    back = tr_a.with_section(angle, stop_rad=TWO_PI).revolution(xa, sa)  # on to theta_1 = 2 pi = 0
    x0, s0 = back.y_end[SECTION_UNKNOWNS].copy(), back.s_end
    x0, s0, nm0, tm0, n0 = solve_section(train, x0, s0, tol, max_iterations, warm=True, restarts=1)
    if nm0 is not None and nm0.converged:
        return x0, s0, nm0, tm0, n + n_a + n0 + 2
    return None


# ------------------------------------------------------------------------------- the result

@lru_cache(maxsize=16)
def _lever_table(lk_bytes: bytes):
    """Both levers' drive angles at 360 crank angles over one turn (the --json contract), per linkage vector."""
    lk = np.frombuffer(lk_bytes)
    theta = TWO_PI * np.arange(360) / 360
    lev = np.array([lever_kinematics(t, lk) for t in theta])
    return theta.tolist(), lev[:, 0].tolist(), lev[:, 2].tolist()


def _inputs(train: Train) -> dict:
    """What an independent check needs, SI, free of internal conventions (the --json contract)."""
    m = train.motor
    lk = train.lk.copy()
    lk[LK_STOP] = TWO_PI  # the table does not depend on where a revolution stops
    theta, left, right = _lever_table(lk.tobytes())
    lim = m.current_limit_A
    return dict(
        model=train.osc.model_dict(),
        drive=dict(voltage_V=m.voltage_V, resistance_ohm=m.total_resistance_ohm,
                   torque_constant_Nm_per_A=m.torque_constant_Nm_per_A,
                   back_emf_constant_V_s_per_rad=m.back_emf_constant_V_s_per_rad, gear_ratio=m.gear_ratio,
                   crank_inertia_kg_m2=train.crank_inertia_kg_m2,
                   crank_friction_Nms_per_rad=m.crank_friction_Nms_per_rad,
                   current_limit_A=None if math.isinf(lim) else lim),
        lever=dict(crank_angle_rad=list(theta), left_drive_angle_rad=list(left), right_drive_angle_rad=list(right)))


def _result(train: Train, x, s, nm, tm, n_rev, samples, run_time, start, Phi0=None,
            own_samples: bool = False) -> DriveTrainSteadyState:
    """The result at the converged section state x. ``Phi0``: a variational matrix valid for this
    orbit (a warm start's, from within 100 tol of it) where no iterate carried the equations.
    ``own_samples``: the histories may be the last iterate's own samples (a chord warm start)."""
    last = nm.evaluation.payload[1] if (nm is not None and nm.evaluation is not None) else None
    # the histories, equally spaced over the orbit's own period: the (deterministic) last
    # revolution retraced once with those sample times; or, in a chord warm start, the last
    # iterate's own samples where they were taken over its period (to 1 % of a spacing)
    got = None if (not own_samples or last is None or tm is None or nm is None or not nm.converged) else \
        tm.samples_of(last, samples)
    if got is not None:
        rev, (t, Y) = last, got
        out = np.empty((samples, 6))
        outputs_along(Y, train.P, out)
    else:
        rev, t, Y, out = train.periodic_samples(x, s, samples, None if last is None else last.period_s)
        n_rev += 1
    # the multipliers of the last iterate that carried the variational equations (within 100 tol),
    # or of the warm start's orbit whose Jacobian served (if clear of the unit circle)
    Phi = None
    if tm is not None and tm.last_var_rev is not None:
        Phi = tm.last_var_rev.Phi
    elif Phi0 is not None:
        Phi = Phi0  # the warm start was already within 100 tol of this orbit: its Jacobian is this one's
    if Phi is None:
        Phi = train.revolution(x, s, with_var=True, voltage_column=True).Phi
        n_rev += 1
    mu = tm.multipliers(Phi) if tm is not None else np.full(1, np.nan)
    mu_max = float(np.max(np.abs(mu)))
    converged = bool(nm is not None and nm.converged)
    T = rev.period_s
    y = rev.y_end
    w = Y[:, W1]
    w_max = _extreme(w, 1.0)
    w_min = -_extreme(w, -1.0)
    wings = []
    for o, i in ((ML, IL), (MR, IR)):
        amp = max(_extreme(Y[:, o], 1.0), _extreme(Y[:, o], -1.0))
        rot = max(_extreme(Y[:, o + 1], 1.0), _extreme(Y[:, o + 1], -1.0))
        wings.append(WingCycle(
            flap_amplitude_deg=math.degrees(amp), max_rotation_deg=math.degrees(rot),
            mean_lift_N=float(y[i] / T), mean_input_power_W=float(y[i + 1] / T),
            mean_aero_power_W=float(y[i + 2] / T), mean_loss_power_W=float(y[i + 3] / T)))
    mp = train.mp
    yv = [float(v) for v in y]
    mean_w = TWO_PI / T
    i_peak = max(float(np.max(out[:, 0])), motor_current(w_min, mp)[0])
    msg = (nm.message if nm is not None else "not solved") + f" (start: {start})"
    return DriveTrainSteadyState(
        mean_crank_speed_hz=1.0 / T, period_s=T, speed_ripple=(w_max - w_min) / mean_w,
        min_crank_speed_hz=w_min / TWO_PI, max_crank_speed_hz=w_max / TWO_PI,
        mean_current_A=yv[Q_ELEC] / (mp[MV] * T), max_current_A=i_peak,
        electrical_power_W=yv[Q_ELEC] / T, copper_loss_W=yv[Q_COPPER] / T, friction_loss_W=yv[Q_FRICTION] / T,
        current_limiter_loss_W=yv[Q_LIMITER] / T, motor_shaft_power_W=yv[Q_SHAFT] / T,
        total_input_power_W=wings[0].mean_input_power_W + wings[1].mean_input_power_W,
        mean_motor_torque_Nm=yv[Q_MOTOR_TORQUE] / T, mean_load_torque_Nm=yv[Q_LOAD_TORQUE] / T,
        total_lift_N=wings[0].mean_lift_N + wings[1].mean_lift_N, left=wings[0], right=wings[1],
        crank_inertia_kg_m2=train.crank_inertia_kg_m2, flywheel_inertia_kg_m2=train.flywheel_inertia_kg_m2,
        converged=converged, residual=float(nm.residual) if nm is not None else math.nan,
        iterations=int(nm.iterations) if nm is not None else 0, revolutions=int(n_rev), solve_time_s=float(run_time),
        stable=bool(converged and mu_max < 1.0), floquet_max_abs=mu_max, message=msg,
        time_s=t, crank_angle_rad=Y[:, TH1], crank_speed_rad_s=w, current_A=out[:, 0], load_torque_Nm=out[:, 1],
        phi_left_rad=out[:, 2], phi_right_rad=out[:, 3], theta_left_rad=Y[:, ML], psi_left_rad=Y[:, ML + 1],
        theta_right_rad=Y[:, MR], psi_right_rad=Y[:, MR + 1], lift_left_N=out[:, 4], lift_right_N=out[:, 5],
        section_state=np.array(x, dtype=float), section_lock_states=(int(s[0]), int(s[1])),
        design=train.design, motor=train.motor, linkage=train.linkage, floquet_multipliers=mu, start=start,
        inputs=_inputs(train), section_map_derivative=np.array(Phi[:NV, :9]),
        section_map_voltage_derivative=np.array(Phi[:NV, 9]) if Phi.shape[1] > 9 else None)


def _extreme(v, sign):
    """max of sign * v over a sampled periodic signal, refined by a parabola through the largest sample."""
    v = sign * v
    n = v.size
    i = int(np.argmax(v))
    a, b, c = v[i - 1], v[i], v[(i + 1) % n]
    den = a - 2.0 * b + c
    if den >= 0.0:
        return float(b)
    return float(b - 0.125 * (c - a) ** 2 / den)
