"""The design problem of Sec. IV-A (Fig. 3): variables, the analysis of a candidate, its requirements.

A candidate wing is analysed by three warm-started periodic steady states (solvers/shooting.py) at
the crank speed f and at f e^(+-h): their amplitudes give the slope s = d ln A / d ln f at f, which
is zero where the amplitude peak sits at f (the requirement "the peak amplitude occurs at the
optimal operating speed of the actuator"), and the steady state at f gives the lift, the power
the wing absorbs and its rotation. The parabola through the three points estimates the peak's
offset; :func:`flapmech.solvers.peak.refine_peak` finds the peak itself by a bounded scalar search
over frequency.

The optimizer works on scaled variables u in [0, 1]: log-transformed between the bounds when the
lower bound is positive (inertias span 1e-8..1e-4 kg m^2, stiffnesses 1e-4..1e-1 N m/rad), linear
otherwise (the cubic spring terms, which may be zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flapmech.actuator.motor import MotorGearbox, load_motor
from flapmech.design import Design
from flapmech.dynamics.model import Oscillator
from flapmech.errors import InputError
from flapmech.optimize.mission import VARIABLE_NAMES, Mission, default_mission
from flapmech.solvers.shooting import Shooting, steady_state

TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------------
# The actuator's operating point (Fig. 9)
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class OperatingPoint:
    """Where the wings run the actuator (SI; speeds in Hz).

    ``actuator_power_W`` is the crank's output power P_o at ``crank_speed_hz`` (Eq. 30), shared by
    all wings; ``power_share_W`` = P_o / n_wings is what one wing must absorb.
    """

    name: str
    crank_speed_hz: float
    actuator_power_W: float
    power_share_W: float
    efficiency: float
    electrical_power_W: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def actuator_of(mission: Mission) -> MotorGearbox:
    """The mission's motor + gearbox at the mission's voltage."""
    return load_motor(mission.actuator.motor).with_voltage(mission.actuator.voltage_V)


def operating_point(mission: Mission, name: str | None = None) -> OperatingPoint:
    """The crank speed and power of the mission's operating point (``peak-power`` or ``peak-efficiency``)."""
    name = mission.actuator.operating_point if name is None else name
    if name not in ("peak-power", "peak-efficiency"):
        raise InputError(f"{name!r} is not allowed; use 'peak-power' or 'peak-efficiency'", key="operating_point")
    motor = actuator_of(mission)
    ops = motor.operating_points()
    f = ops.peak_power_crank_hz if name == "peak-power" else ops.peak_efficiency_crank_hz
    st = motor.steady_state_hz(f)
    return OperatingPoint(name=name, crank_speed_hz=float(f), actuator_power_W=float(st.output_power_W),
                          power_share_W=float(st.output_power_W) / mission.vehicle.n_wings,
                          efficiency=float(st.efficiency), electrical_power_W=float(st.input_power_W))


def electrical_power_W(motor: MotorGearbox, crank_speed_hz: float, load_power_W: float) -> tuple[float, float]:
    """(electrical input power (W), voltage (V)) that holds the crank at ``crank_speed_hz`` under ``load_power_W``.

    Eq. (28)-(29) solved for the voltage: tau_l = n K_m I - B_1 w, V = R I + n K_b w. At the full
    output power of the supply voltage this is V I of Eq. (30); a smaller load needs a lower
    (regulated, e.g. PWM) voltage. A voltage above the supply's means the motor cannot do it.
    """
    w = TWO_PI * crank_speed_hz
    tau = load_power_W / w
    i = (tau + motor.crank_friction_Nms_per_rad * w) / (motor.gear_ratio * motor.torque_constant_Nm_per_A)
    v = motor.total_resistance_ohm * i + motor.gear_ratio * motor.back_emf_constant_V_s_per_rad * w  # Eq. (28)
    return float(v * i), float(v)


# --------------------------------------------------------------------------------------------
# Variables
# --------------------------------------------------------------------------------------------

def values_of(design: Design) -> dict:
    """The design variables of ``design`` (SI), keyed as in the mission's ``[bounds]``."""
    w, s, d = design.wing, design.springs, design.drive
    return dict(span_m=w.span_m, aspect_ratio=w.span_m / w.chord_m, spar_linear_density_kg_m=w.spar_linear_density_kg_m,
                membrane_areal_density_kg_m2=w.membrane_areal_density_kg_m2,
                holder_inertia_kg_m2=w.holder_inertia_kg_m2, K_f1_Nm_per_rad=s.K_f1_Nm_per_rad,
                K_f2_Nm_per_rad3=s.K_f2_Nm_per_rad3, K_r1_Nm_per_rad=s.K_r1_Nm_per_rad,
                K_r2_Nm_per_rad3=s.K_r2_Nm_per_rad3, K_r3_Nm_per_rad=s.K_r3_Nm_per_rad,
                lock_angle_rad=s.lock_angle_rad, amplitude_rad=d.amplitude_rad)


def build_design(base: Design, values: dict, *, n_strips: int, frequency_hz: float, name: str | None = None) -> Design:
    """``base`` with the design variables ``values`` (SI), driven at ``frequency_hz`` with ``n_strips`` strips."""
    v = values
    return base.replace(
        name=base.name if name is None else name,
        wing=dict(span_m=v["span_m"], chord_m=v["span_m"] / v["aspect_ratio"],
                  spar_linear_density_kg_m=v["spar_linear_density_kg_m"],
                  membrane_areal_density_kg_m2=v["membrane_areal_density_kg_m2"],
                  holder_inertia_kg_m2=v["holder_inertia_kg_m2"]),
        springs=dict(K_f1_Nm_per_rad=v["K_f1_Nm_per_rad"], K_f2_Nm_per_rad3=v["K_f2_Nm_per_rad3"],
                     K_r1_Nm_per_rad=v["K_r1_Nm_per_rad"], K_r2_Nm_per_rad3=v["K_r2_Nm_per_rad3"],
                     K_r3_Nm_per_rad=v["K_r3_Nm_per_rad"], lock_angle_rad=v["lock_angle_rad"]),
        drive=dict(amplitude_rad=v["amplitude_rad"], frequency_hz=frequency_hz),
        aero=dict(n_strips=int(n_strips)))


@dataclass(frozen=True)
class Scaling:
    """Map between the free design variables (SI) and the optimizer's u in [0, 1]^n.

    log: x = lo (hi/lo)^u when lo > 0; linear: x = lo + (hi - lo) u otherwise.
    """

    names: tuple
    lo: np.ndarray
    hi: np.ndarray
    log: np.ndarray

    @classmethod
    def from_ranges(cls, ranges: dict, names) -> "Scaling":
        lo = np.array([ranges[n][0] for n in names], float)
        hi = np.array([ranges[n][1] for n in names], float)
        return cls(tuple(names), lo, hi, lo > 0)

    def to_x(self, u) -> np.ndarray:
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        out = np.empty(len(self.names))
        for i in range(len(self.names)):
            if self.log[i]:
                out[i] = self.lo[i] * (self.hi[i] / self.lo[i]) ** u[i]
            else:  # a linear variable is snapped onto its bounds (a cubic spring of exactly 0)
                out[i] = self.lo[i] + (self.hi[i] - self.lo[i]) * (0.0 if u[i] < 1e-9 else 1.0 if u[i] > 1 - 1e-9
                                                                   else u[i])
        return out

    def to_u(self, x) -> np.ndarray:
        x = np.clip(np.asarray(x, float), self.lo, self.hi)
        out = np.zeros(len(self.names))
        for i in range(len(self.names)):
            if self.hi[i] <= self.lo[i]:
                continue
            if self.log[i]:
                out[i] = math.log(x[i] / self.lo[i]) / math.log(self.hi[i] / self.lo[i])
            else:
                out[i] = (x[i] - self.lo[i]) / (self.hi[i] - self.lo[i])
        return out

    def du_for_relative_step(self, rel: float) -> np.ndarray:
        """The step in u that changes each variable by ``rel`` of itself (log) or of its range (linear)."""
        return np.array([rel / math.log(self.hi[i] / self.lo[i]) if self.log[i] else rel
                         for i in range(len(self.names))])


# --------------------------------------------------------------------------------------------
# The problem
# --------------------------------------------------------------------------------------------

@dataclass
class Problem:
    """Everything fixed during one optimization: mission, operating point, base design, bounds."""

    mission: Mission
    op: OperatingPoint
    base: Design
    ranges: dict  # name -> (lo, hi) SI, lock angle resolved
    fixed: dict  # name -> value SI of the fixed variables
    free: tuple
    scaling: Scaling
    motor: MotorGearbox
    name: str = "design"

    @classmethod
    def create(cls, mission: Mission, op_name: str | None = None, start: Design | None = None) -> "Problem":
        from flapmech.aerodynamics.sectional import optimal_angle_of_attack
        from flapmech.design import default_design

        base = default_design() if start is None else start
        if base.wing.mass_model == "inertia":
            raise InputError("the optimizer scales the wing's inertia with its size; use mass_model "
                             "'spar_membrane' or 'total'", key="wing.mass_model")
        op = operating_point(mission, op_name)
        ranges = {n: r for n, r in mission.bounds.ranges.items() if n in VARIABLE_NAMES}  # the ideal drive: the wing
        if ranges["lock_angle_rad"] is None:
            psi = math.pi / 2 - optimal_angle_of_attack(base.aero.model)
            ranges["lock_angle_rad"] = (psi, psi)
        free = tuple(n for n in VARIABLE_NAMES if ranges[n][1] > ranges[n][0])
        if base.wing.mass_model == "total":  # the densities do not enter the wing's mass
            free = tuple(n for n in free if n not in ("spar_linear_density_kg_m", "membrane_areal_density_kg_m2"))
        fixed = {n: ranges[n][0] for n in VARIABLE_NAMES if n not in free}
        name = f"{mission.name}-{op.name}"
        return cls(mission=mission, op=op, base=base, ranges=ranges, fixed=fixed, free=free,
                   scaling=Scaling.from_ranges(ranges, free), motor=actuator_of(mission), name=name)

    # ---- variables -------------------------------------------------------------------------
    def values(self, u) -> dict:
        x = self.scaling.to_x(u)
        return {**self.fixed, **dict(zip(self.free, x))}

    def u_of(self, values: dict) -> np.ndarray:
        return self.scaling.to_u([values[n] for n in self.free])

    def clip(self, values: dict) -> dict:
        out = dict(values)
        for n, (lo, hi) in self.ranges.items():
            out[n] = min(max(out[n], lo), hi)
        for n, v in self.fixed.items():
            out[n] = v
        return out

    def start_values(self) -> dict:
        return self.clip(values_of(self.base))

    def design(self, values: dict, n_strips: int | None = None, name: str | None = None) -> Design:
        n = self.mission.search.n_strips if n_strips is None else n_strips
        return build_design(self.base, values, n_strips=n, frequency_hz=self.op.crank_speed_hz,
                            name=name or self.name)

    # ---- mass budget -------------------------------------------------------------------------
    def vehicle_mass_kg(self, wing_mass_kg: float) -> float:
        return self.mission.vehicle.mass_kg(wing_mass_kg)

    @property
    def gravity(self) -> float:
        return self.base.environment.gravity_m_s2


@dataclass
class Analysis:
    """One candidate analysed at the crank speed f (one wing; SI, angles in deg as named).

    ``slope`` = d ln A / d ln f at f from A(f e^-h), A(f), A(f e^h); ``peak_offset`` estimates
    f_peak / f - 1 from the parabola through them (+-inf when it has no maximum).
    """

    values: dict
    design: Design
    ok: bool
    message: str
    frequencies_hz: tuple = ()
    amplitudes_deg: tuple = ()
    slope: float = float("nan")
    curvature: float = float("nan")
    peak_offset: float = float("nan")
    lift_N: float = float("nan")
    power_W: float = float("nan")
    max_rotation_deg: float = float("nan")
    lock_fraction: float = float("nan")  # of the period spent at the lock (soft edge: lock_fraction())
    stable: bool = False
    floquet_max_abs: float = float("nan")
    wing_mass_kg: float = float("nan")
    vehicle_mass_kg: float = float("nan")
    states: tuple = ()  # (phase, y0) per frequency, for warm starts
    solves: int = 0
    steady: object = field(default=None, repr=False)  # the SteadyState at f


class Evaluator:
    """Warm-started steady-state analyses of candidates; counts the solves it makes."""

    def __init__(self, problem: Problem, n_strips: int | None = None, method: Shooting | None = None):
        self.p = problem
        self.n_strips = problem.mission.search.n_strips if n_strips is None else int(n_strips)
        self.h = problem.mission.search.frequency_step
        f = problem.op.crank_speed_hz
        self.freqs = (f * math.exp(-self.h), f, f * math.exp(self.h))
        self.method = method or Shooting(rtol=1e-7, max_periods=1)  # operating points are period-1 orbits
        self.solves = 0
        self.analyses = 0

    def _solve(self, design, osc, f, warm):
        if warm is not None:
            phase, y0 = warm
            ss = steady_state(design, f, method=self.method, oscillator=osc,
                              initial=(phase / (TWO_PI * f), np.asarray(y0, float)))
            self.solves += 1
            if ss.converged and math.isfinite(ss.flap_amplitude_deg):
                return ss
        ss = steady_state(design, f, method=self.method, oscillator=osc)
        self.solves += 1
        return ss if ss.converged else None

    @staticmethod
    def _state(ss):
        return ((TWO_PI * ss.frequency_hz * ss.section_time_s) % TWO_PI, np.asarray(ss.section_state, float).copy())

    def analyse(self, values: dict, warm: Analysis | None = None, *, centre_only: bool = False) -> Analysis:
        """Steady states of the candidate ``values`` at f e^-h, f, f e^h (only f if ``centre_only``)."""
        self.analyses += 1
        p = self.p
        design = p.design(values, self.n_strips)
        n0 = self.solves
        osc = Oscillator.from_design(design)
        wm = osc.mass.mass_kg
        mv = p.vehicle_mass_kg(wm)
        warm_states = warm.states if (warm is not None and warm.ok and len(warm.states) == 3) else None
        c = self._solve(design, osc, self.freqs[1], warm_states[1] if warm_states else None)
        if c is None:
            return Analysis(values, design, False, "no steady state at the crank speed", wing_mass_kg=wm,
                            vehicle_mass_kg=mv, solves=self.solves - n0)
        sc = self._state(c)
        common = dict(lift_N=c.mean_lift_N, power_W=c.mean_input_power_W, max_rotation_deg=c.max_rotation_deg,
                      lock_fraction=lock_fraction(c.t, c.psi_rad, values["lock_angle_rad"]),
                      stable=c.stable, floquet_max_abs=c.floquet_max_abs, wing_mass_kg=wm, vehicle_mass_kg=mv,
                      steady=c)
        if centre_only:
            return Analysis(values, design, True, "ok", (self.freqs[1],), (c.flap_amplitude_deg,),
                            states=(sc,), solves=self.solves - n0, **common)
        sides = []
        for k in (0, 2):
            # a neighbour at the same frequency is closer than this design at another frequency
            guess = warm_states[k] if warm_states else sc
            s = self._solve(design, osc, self.freqs[k], guess)
            if s is None and warm_states:
                s = self._solve(design, osc, self.freqs[k], sc)
            if s is None:
                return Analysis(values, design, False, f"no steady state at {self.freqs[k]:.4g} Hz",
                                solves=self.solves - n0, **common)
            sides.append(s)
        amps = (sides[0].flap_amplitude_deg, c.flap_amplitude_deg, sides[1].flap_amplitude_deg)
        la = np.log(amps)
        slope = (la[2] - la[0]) / (2 * self.h)
        curv = (la[2] - 2 * la[1] + la[0]) / self.h ** 2
        if curv < 0 and abs(slope / curv) < 1.0:
            offset = math.expm1(-slope / curv)
        else:
            offset = math.copysign(math.inf, slope)
        return Analysis(values, design, True, "ok", self.freqs, amps, slope, curv, offset,
                        states=(self._state(sides[0]), sc, self._state(sides[1])), solves=self.solves - n0,
                        **common)


#: Width of the soft edge of "at the lock" in :func:`lock_fraction` (rad).
LOCK_EDGE_RAD = math.radians(2.0)


def lock_fraction(t, psi, lock_angle_rad: float, edge_rad: float = LOCK_EDGE_RAD) -> float:
    """The fraction of the sampled period the wing spends at the lock, with a soft edge.

    The time mean of clip((|psi| - (psi* - edge)) / edge, 0, 1): 1 while the wing rests on the
    lock, falling linearly to 0 over the last ``edge`` before it. A count of samples at the lock
    jumps as the design changes (and the paper-law stop's small bounces cross any sharp
    threshold many times); this mean of a continuous function of the orbit does not, so the
    optimizer can take differences of it.
    """
    t = np.asarray(t, float)
    x = np.clip((np.abs(np.asarray(psi, float)) - (lock_angle_rad - edge_rad)) / edge_rad, 0.0, 1.0)
    if t.size < 2 or not np.all(np.isfinite(x)):
        return float("nan")
    return float(np.sum(0.5 * (x[1:] + x[:-1]) * np.diff(t)) / (t[-1] - t[0]))


# --------------------------------------------------------------------------------------------
# Requirements
# --------------------------------------------------------------------------------------------

#: Requirement names, in the order of the optimizer's constraint vector.
REQUIREMENTS = ("peak", "peak_is_maximum", "power", "lift", "rotation", "amplitude")


def effective_power_match(mission: Mission) -> str:
    """'min-power' minimises the power, so it can only ask for P <= the actuator's share."""
    return "at-most" if mission.requirements.objective == "min-power" else mission.actuator.power_match


def requirement_values(p: Problem, a: Analysis) -> dict:
    """Each requirement as a number that is >= 0 when it holds (== 0 for the equalities).

    peak: the slope d ln A / d ln f at the crank speed (== 0); peak_is_maximum: -d^2 ln A / d ln f^2
    - 1 (>= 0: a maximum, not a minimum or an inflection, of the amplitude); power: P / P_share - 1 (== 0 for
    'equal') or 1 - P / P_share (>= 0); lift: n L / (margin m g) - 1; amplitude: 1 - A / A_max;
    rotation: with h the fraction of the period spent at the lock and h_min the mission's
    ``min_lock_fraction``, (h - h_min) / 0.1 + (min(psi_max, psi*) - psi*) / tol (+ 1 when h_min
    = 0). It is continuous and monotone across the edge where the wing stops reaching the lock
    (psi_max alone is flat once it gets there, while the lift rises fastest with a stiffer rotation
    spring just before the wing suddenly no longer does); with h_min = 0 it is >= 0 exactly when
    psi_max >= psi* - tol, the brief's requirement, and with h_min > 0 when the wing also rests on
    the lock for h_min of the period.
    """
    m = p.mission
    req = m.requirements
    share = p.op.power_share_W
    pm = effective_power_match(m)
    weight = p.vehicle_mass_kg(a.wing_mass_kg) * p.gravity
    psi_star = math.degrees(a.values["lock_angle_rad"])
    tol = max(math.degrees(req.rotation_tolerance_rad), 1e-3)
    return dict(
        peak=a.slope,
        peak_is_maximum=-a.curvature - 1.0,
        power=(a.power_W / share - 1.0) if pm == "equal" else (1.0 - a.power_W / share),
        lift=m.vehicle.n_wings * a.lift_N / (req.lift_margin * weight) - 1.0 if req.lift_margin > 0 else 1.0,
        rotation=((a.lock_fraction if math.isfinite(a.lock_fraction) else 0.0) - req.min_lock_fraction) / 0.1
        + (min(a.max_rotation_deg, psi_star) - psi_star) / tol + (1.0 if req.min_lock_fraction == 0 else 0.0),
        amplitude=1.0 - a.amplitudes_deg[len(a.amplitudes_deg) // 2] / math.degrees(req.max_flap_amplitude_rad),
    )


def requirement_kinds(p: Problem) -> dict:
    power = "eq" if effective_power_match(p.mission) == "equal" else "ineq"
    return dict(peak="eq", peak_is_maximum="ineq", power=power,
                lift="ineq", rotation="ineq", amplitude="ineq")


def objective_value(p: Problem, a: Analysis) -> float:
    """The number the optimizer minimises: -(lift / weight) or P_wing / P_share."""
    if p.mission.requirements.objective == "min-power":
        return a.power_W / p.op.power_share_W
    weight = p.vehicle_mass_kg(a.wing_mass_kg) * p.gravity
    return -p.mission.vehicle.n_wings * a.lift_N / weight


#: Inequalities count as met within this (relative) slack: SLSQP lands on active ones to about 1e-6.
INEQUALITY_SLACK = 1e-4


def violations(p: Problem, a: Analysis, *, peak_offset: float | None = None) -> dict:
    """How far each requirement is from holding, in its own tolerance-relative terms (0: holds).

    The peak is judged by its frequency offset (``peak_offset`` if given, e.g. from
    :func:`flapmech.solvers.peak.refine_peak`, else the three-point estimate) against ``peak_tolerance``.
    """
    req = p.mission.requirements
    if not a.ok:
        return {k: math.inf for k in REQUIREMENTS}
    g = requirement_values(p, a)
    off = a.peak_offset if peak_offset is None else peak_offset
    out = dict(peak=max(0.0, abs(off) - req.peak_tolerance), peak_is_maximum=max(0.0, -g["peak_is_maximum"]))
    if requirement_kinds(p)["power"] == "eq":
        out["power"] = max(0.0, abs(g["power"]) - req.power_tolerance)
    else:
        out["power"] = max(0.0, -g["power"] - INEQUALITY_SLACK)
    out["lift"] = max(0.0, -g["lift"] - INEQUALITY_SLACK)
    psi_star = math.degrees(a.values["lock_angle_rad"])
    out["rotation"] = max(0.0, psi_star - math.degrees(req.rotation_tolerance_rad) - a.max_rotation_deg
                          - INEQUALITY_SLACK)
    out["lock_fraction"] = max(0.0, req.min_lock_fraction - a.lock_fraction - INEQUALITY_SLACK)
    out["amplitude"] = max(0.0, -g["amplitude"] - INEQUALITY_SLACK)
    return out


#: Flapping beyond this amplitude (rad) brings the two wings together (Fig. 6: theta within +-90 deg).
COLLISION_AMPLITUDE_RAD = math.pi / 2
#: Input power above the actuator's share by more than this fraction is warned of.
POWER_SHARE_SLACK = 0.005


def operating_warnings(flap_amplitude_deg: float, mean_input_power_W: float, power_share_W: float, *,
                       power_slack: float = POWER_SHARE_SLACK) -> list[str]:
    """One line per limit a wing's operating point passes: flapping past 90 deg (the wings collide)
    and an input power (W, one wing) above the actuator's share ``power_share_W`` (W, one wing) by
    more than ``power_slack``. Empty where neither; NaN inputs warn of nothing."""
    out = []
    if math.isfinite(flap_amplitude_deg) and flap_amplitude_deg > math.degrees(COLLISION_AMPLITUDE_RAD):
        out.append(f"the wing flaps {flap_amplitude_deg:.1f} deg, past 90 deg: the two wings collide")
    if (math.isfinite(mean_input_power_W) and math.isfinite(power_share_W) and power_share_W > 0
            and mean_input_power_W > power_share_W * (1 + power_slack)):
        out.append(f"one wing draws {mean_input_power_W:.4g} W, {100 * (mean_input_power_W / power_share_W - 1):.1f} % "
                   f"above the actuator's share {power_share_W:.4g} W")
    return out


def default_power_share_W() -> float:
    """What one wing may draw where no mission is given: the default mission's actuator at its operating
    point, shared by its wings (W)."""
    return operating_point(default_mission()).power_share_W
