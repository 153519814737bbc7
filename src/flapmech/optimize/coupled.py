"""Co-design of the whole vehicle on the coupled drive train (``actuator.drive = "coupled"``).

The ideal-drive optimizer (:mod:`flapmech.optimize.problem`) designs a wing for the paper's drive:
a pure sinusoid at the constant crank speed of the motor's peak power. The coupled drive train
(:mod:`flapmech.actuator.drivetrain`) says a vehicle so designed runs with a large crank-speed
ripple and, switched on from rest, may settle on a fast operating point where the wings barely
flap. Here every candidate is a :class:`~flapmech.vehicle.Vehicle` (the wing, its springs, the
gear ratio, a flywheel disc and the double four-bar) and is judged where it really runs:

1. the periodic steady state a start from rest at full voltage reaches
   (``drivetrain_steady_state(vehicle, start=Rest())``; with ``codesign.startup = "ramp"`` the search uses
   the resonant operating point and the optimum is re-checked along the ramp). On the battery
   (``codesign.power_source = "battery"``, the default) "full voltage" is the mission's cell at
   full charge and full throttle behind the motor driver (:func:`flapmech.vehicle.vehicle_at`),
   and the vehicle is also checked down to cutoff (:func:`cell_checks`);
2. its loads and parts (:func:`flapmech.build.package.build_vehicle`): the springs chosen from the
   catalogue, the links, plate and pins (weighed, not laid out on drawing sheets); the mass budget
   is the built one plus the flywheel;
3. the requirements, each a number >= 0 when it holds (:func:`requirement_values`).

The double four-bar is synthesized once per start for the drive amplitude with no link shorter
than ``codesign.min_link_m``. The search is derivative-free (COBYLA on the scaled variables of
:class:`~flapmech.optimize.problem.Scaling`): the operating point a start from rest reaches jumps
where its basin changes, so differences across it mean nothing, and each evaluation is a few tens
of milliseconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flapmech.build.budget import build_rules, vehicle_budget
from flapmech.design import Design
from flapmech.errors import ConvergenceError, InputError
from flapmech.optimize.mission import DRIVE_VARIABLE_NAMES, VARIABLE_NAMES, Mission
from flapmech.optimize.problem import Scaling, actuator_of, build_design, lock_fraction, values_of
from flapmech.solvers.drivetrain import Warm, drivetrain_steady_state, start_from
from flapmech.optimize.cell import (cell_checks, cell_hover, cell_requirement_values, estimated_flight_time_s,
                                   yield_corner, yield_lift_to_weight)
from flapmech.vehicle import VehicleParts, vehicle_at

#: The requirements of a co-designed vehicle, in the order of the search's constraint vector.
REQUIREMENTS = ("linkage", "operating_point", "stability", "lift", "speed_ripple", "amplitude", "current",
                "rotation", "bearing_stress")
#: ... and on the battery: the full-throttle lift on the branch it flies on down to cutoff, the
#: start-up at cutoff, the climb margin (:func:`cell_requirement_values`), and springs that
#: flapmech build can make (:func:`spring_requirement`).
CELL_REQUIREMENTS = REQUIREMENTS + ("hover", "startup_cutoff", "climb", "springs")

#: requirements.min_yield: the tolerance corner is found again at a candidate this far (the largest
#: scaled variable's change, COBYLA's first step) from where it was found: the sensitivities, and
#: so the corner, change with the design.
YIELD_CORNER_REACH = 0.1

#: Seed of a start's gear ratio: the crank's no-load speed this many times the wings' resonance
#: (a motor that cannot spin the crank far above the resonance has no fast operating point).
NO_LOAD_OVER_RESONANCE = 1.6


@dataclass
class CoupledProblem:
    """What one co-design holds fixed: mission, base design, the linkage, the variables' ranges."""

    mission: Mission
    base: Design
    template: object  # the Vehicle whose motor preset, supply and start-up the candidates share
    linkage: object  # DoubleFourBar, synthesized for the drive amplitude within the buildable bounds
    ranges: dict
    fixed: dict
    free: tuple
    scaling: Scaling
    # requirements.min_yield: the tolerance corner the candidates are built at (cell.yield_corner)
    # and the scaled variables of the candidate it was found at
    yield_corner: dict | None = None
    yield_corner_u: object = None

    @classmethod
    def create(cls, mission: Mission, start: Design | None = None, linkage=None) -> "CoupledProblem":
        from flapmech.aerodynamics.sectional import optimal_angle_of_attack
        from flapmech.design import default_design

        base = default_design() if start is None else start
        if base.wing.mass_model == "inertia":
            raise InputError("the optimizer scales the wing's inertia with its size; use mass_model "
                             "'spar_membrane' or 'total'", key="wing.mass_model")
        if mission.vehicle.n_wings != 2:
            raise InputError(f"the coupled drive train is a double four-bar for 2 wings, the mission has "
                             f"{mission.vehicle.n_wings}", key="vehicle.n_wings")
        ranges = dict(mission.bounds.ranges)
        if ranges["lock_angle_rad"] is None:
            psi = math.pi / 2 - optimal_angle_of_attack(base.aero.model)
            ranges["lock_angle_rad"] = (psi, psi)
        amp = ranges["amplitude_rad"]
        if amp[1] > amp[0]:
            raise InputError("the coupled co-design synthesizes one double four-bar per run: fix the drive "
                             "amplitude (one value)", key="bounds.amplitude_rad")
        names = VARIABLE_NAMES + DRIVE_VARIABLE_NAMES
        free = tuple(n for n in names if ranges[n][1] > ranges[n][0])
        if base.wing.mass_model == "total":
            free = tuple(n for n in free if n not in ("spar_linear_density_kg_m", "membrane_areal_density_kg_m2"))
        fixed = {n: ranges[n][0] for n in names if n not in free}
        if linkage is None:
            linkage = buildable_linkage(mission)
        return cls(mission=mission, base=base, template=_template(mission), linkage=linkage, ranges=ranges,
                   fixed=fixed, free=free, scaling=Scaling.from_ranges(ranges, free))

    @property
    def on_battery(self) -> bool:
        """Whether the candidates fly on the mission's cell (``codesign.power_source = "battery"``)."""
        return self.mission.codesign.power_source == "battery"

    @property
    def requirement_names(self) -> tuple:
        """The search's constraints, in order."""
        names = CELL_REQUIREMENTS if self.on_battery else REQUIREMENTS
        return names + (("yield",) if self.mission.requirements.min_yield > 0 else ())

    def values(self, u) -> dict:
        return {**self.fixed, **dict(zip(self.free, self.scaling.to_x(u)))}

    def u_of(self, values: dict) -> np.ndarray:
        return self.scaling.to_u([values[n] for n in self.free])

    def clip(self, values: dict) -> dict:
        out = {n: min(max(values[n], lo), hi) for n, (lo, hi) in self.ranges.items()}
        out.update(self.fixed)
        return out

    def vehicle(self, values: dict, n_strips: int | None = None, name: str | None = None, frequency_hz=None):
        """The candidate :class:`~flapmech.vehicle.Vehicle` of ``values`` (SI)."""
        from flapmech.vehicle import Linkage

        n = self.base.aero.n_strips if n_strips is None else n_strips
        f = self.base.drive.frequency_hz if frequency_hz is None else frequency_hz
        crank, rocker = float(values["linkage_crank_m"]), float(values["linkage_rocker_m"])
        linkage = Linkage(**{**linkage_fields(self.linkage), "right_crank_m": crank, "left_crank_m": crank,
                             "right_rocker_m": rocker, "left_rocker_m": rocker})
        # the wing part's drive amplitude is the one these four-bars give (what the wing commands run)
        amp = float(linkage.double_fourbar().amplitude_rad)
        d = build_design(self.base, {**values, "amplitude_rad": amp}, n_strips=n, frequency_hz=f)
        cd = self.mission.codesign
        r = values["flywheel_radius_m"]
        flywheel = (dict(radius_m=None, thickness_m=None, material=None, inertia_kg_m2=None) if r <= 0 else
                    dict(radius_m=r, thickness_m=cd.flywheel_thickness_m, material=cd.flywheel_material,
                         inertia_kg_m2=None))
        return self.template.replace(
            name=name or f"{self.mission.name}-coupled", wing=d.wing, springs=d.springs, drive=d.drive, aero=d.aero,
            motor=dict(gear_ratio=float(values["gear_ratio"])), flywheel=flywheel, linkage=linkage)

    def start_values(self) -> dict:
        """The base design's wing, the gear ratio that puts the crank's no-load speed at
        ``NO_LOAD_OVER_RESONANCE`` x the wings' resonance, the flywheel at its largest radius."""
        v = values_of(self.base)
        v["gear_ratio"] = seed_gear_ratio(self.mission, self.base.replace(drive=dict(
            amplitude_rad=float(self.linkage.amplitude_rad))))
        v["flywheel_radius_m"] = self.ranges["flywheel_radius_m"][1]
        v["linkage_crank_m"], v["linkage_rocker_m"] = self.linkage.right.crank_m, self.linkage.right.rocker_m
        return self.clip(v)

    def linkage_margin(self, values: dict) -> float:
        """>= 0 when the four-bars with this crank and rocker (the synthesized coupler and ground) are
        crank-rockers (the crank the shortest link, s + l <= p + q: Grashof) with the transmission
        angle within [mu_min, 180 deg - mu_min] over a turn (closed form: cos mu = (b^2 + c^2 -
        (d -+ a)^2) / 2bc at the crank's two dead-centre positions). Each part relative: the
        length margins to the longest link, the angle margins to 10 deg."""
        a, c = values["linkage_crank_m"], values["linkage_rocker_m"]
        b, d = self.linkage.right.coupler_m, self.linkage.right.ground_m
        lengths = sorted((a, b, c, d))
        grashof = (lengths[1] + lengths[2] - lengths[0] - lengths[3]) / lengths[3]
        shortest = (min(b, c, d) - a) / lengths[3]
        mu_lo = math.acos(max(-1.0, min(1.0, (b * b + c * c - (d - a) ** 2) / (2 * b * c))))
        mu_hi = math.acos(max(-1.0, min(1.0, (b * b + c * c - (d + a) ** 2) / (2 * b * c))))
        lim = self.mission.codesign.transmission_angle_min_rad
        ten = math.radians(10.0)
        return min(grashof, shortest, (mu_lo - lim) / ten, (math.pi - lim - mu_hi) / ten)


def _template(mission: Mission):
    """The default vehicle with the mission's motor, voltage (its bench ``[supply]``), cell and the
    co-design's start-up."""
    from flapmech.vehicle import default_vehicle

    mode = "rest" if mission.codesign.startup == "rest" else "ramp"
    return default_vehicle().replace(motor=dict(preset=mission.actuator.motor, gear_ratio=None),
                                     supply=dict(voltage_V=mission.actuator.voltage_V),
                                     startup=dict(mode=mode, ramp_s=mission.codesign.ramp_s),
                                     battery=mission.battery.cell)


def linkage_fields(linkage) -> dict:
    """The [linkage] fields of a vehicle file for a :class:`~flapmech.actuator.linkage.DoubleFourBar`."""
    out = {}
    for side in ("right", "left"):
        bar = getattr(linkage, side)
        out.update({f"{side}_crank_pivot_x_m": bar.ground_crank_xy_m[0], f"{side}_crank_pivot_y_m": bar.ground_crank_xy_m[1],
                    f"{side}_rocker_pivot_x_m": bar.ground_rocker_xy_m[0],
                    f"{side}_rocker_pivot_y_m": bar.ground_rocker_xy_m[1], f"{side}_crank_m": bar.crank_m,
                    f"{side}_coupler_m": bar.coupler_m, f"{side}_rocker_m": bar.rocker_m,
                    f"{side}_branch": bar.branch,
                    f"{side}_crank_phase_rad": getattr(linkage, f"{side}_crank_phase_rad")})
    return {k: (float(v) if not isinstance(v, str) else v) for k, v in out.items()}


def buildable_linkage(mission: Mission):
    """The double four-bar of Figs. 7-8 for the mission's drive amplitude, no link shorter than
    ``codesign.min_link_m`` (``synthesize_double_fourbar`` with those lower bounds)."""
    from flapmech.actuator.linkage import LinkageBounds, synthesize_double_fourbar

    lo = mission.codesign.min_link_m
    d = LinkageBounds()
    try:
        bounds = LinkageBounds(crank_m=(lo, max(d.crank_m[1], 2 * lo)), coupler_m=(lo, max(d.coupler_m[1], 4 * lo)),
                               rocker_m=(lo, max(d.rocker_m[1], 4 * lo)), ground_m=(lo, max(d.ground_m[1], 4 * lo)))
    except InputError as err:
        raise InputError(err.message, key="codesign.min_link_m") from None
    amp = mission.bounds["amplitude_rad"][0]
    try:
        return synthesize_double_fourbar(math.degrees(amp), bounds)
    except ConvergenceError as err:
        raise InputError(f"no double four-bar with links of at least {1e3 * lo:g} mm gives the drive amplitude "
                         f"{math.degrees(amp):g} deg ({err})", key="codesign.min_link_m") from None


def seed_gear_ratio(mission: Mission, design: Design) -> float:
    """The gear ratio whose no-load crank speed (``MotorGearbox.operating_points``, friction
    included) is ``NO_LOAD_OVER_RESONANCE`` x the wings' flapping resonance with the rotation at
    the lock (``drivetrain.startup.wing_resonance_hz``), clipped to the mission's bounds; at the
    mission's voltage, or on the battery at the cell's full-charge open-circuit voltage."""
    from dataclasses import replace

    from flapmech.actuator.drivetrain.kinematics import SinusoidalLinkage
    from flapmech.solvers.drivetrain.section import Train
    from flapmech.solvers.drivetrain.startup import wing_resonance_hz

    motor = actuator_of(mission)
    if mission.codesign.power_source == "battery":  # the fast branch is furthest out at full charge
        motor = motor.with_voltage(mission.battery.cell.open_circuit_voltage_V(1.0))
    target = NO_LOAD_OVER_RESONANCE * wing_resonance_hz(Train(design, motor, SinusoidalLinkage(
        design.drive.amplitude_rad), 0.0, 1e-7, 1e-3))
    n = motor.voltage_V / (motor.back_emf_constant_V_s_per_rad * 2 * math.pi * target)  # frictionless
    for _ in range(20):  # the no-load speed falls a little faster than 1/n (reflected friction)
        f0 = replace(motor, gear_ratio=n).operating_points().no_load_crank_hz
        n_new = n * f0 / target
        if abs(n_new / n - 1.0) < 1e-10:
            break
        n = n_new
    lo, hi = mission.bounds["gear_ratio"]
    return float(min(max(n, lo), hi))


# --------------------------------------------------------------------------------------------
# One candidate
# --------------------------------------------------------------------------------------------

@dataclass
class CoupledAnalysis:
    """One candidate vehicle at its operating point (SI); ``ok`` False when it has none."""

    values: dict
    vehicle: object
    ok: bool
    message: str
    steady: object = field(default=None, repr=False)  # DriveTrainSteadyState
    package: object = field(default=None, repr=False)  # BuildPackage (loads, parts)
    budget: object = field(default=None, repr=False)  # MassBudget with the flywheel
    hover: object = field(default=None, repr=False)  # DriveTrainSteadyState at lift = margin x weight
    hover_voltage_V: float = math.nan
    hover_throttle: float = math.nan  # on the battery: the hover's throttle at cell.hover_state_of_charge
    requirements: dict = field(default_factory=dict)
    objective: float = math.inf
    names: tuple = REQUIREMENTS  # the requirements of the search, in its order
    # on the battery (CellChecks): the flown branch from full charge to cutoff, the start-up at cutoff
    cell: object = field(default=None, repr=False)
    flight: object = field(default=None, repr=False)  # HoverFlight of the final candidate

    @property
    def weight_N(self) -> float:
        return self.budget.weight_N(self.vehicle.environment.gravity_m_s2) if self.budget is not None else math.nan


def solve_vehicle(vehicle, start):
    """The coupled steady state of ``vehicle`` from ``start`` (a start strategy; None when the crank stalls)."""
    try:
        return drivetrain_steady_state(vehicle, start=start)
    except ConvergenceError:
        return None


def analyse(p: CoupledProblem, values: dict, *, n_strips: int | None = None, start: str | None = None,
            warm=None, sheets: bool = False) -> CoupledAnalysis:
    """Solve, build and weigh one candidate, and evaluate its requirements and objective.

    ``sheets``: lay the candidate's parts out on drawing sheets as ``flapmech build`` does; no
    requirement reads them (the package's ``sheets`` are empty without), so the search leaves them
    out.
    """
    from flapmech.build.package import build_vehicle

    m = p.mission
    names = p.requirement_names
    margin = p.linkage_margin(values)
    try:
        veh = p.vehicle(values, n_strips)
    except InputError as err:  # the four-bars do not assemble or their cranks do not turn
        return CoupledAnalysis(values, None, False, f"the four-bar cannot be built ({err})",
                               requirements=dict(linkage=min(margin, -1e-3)), names=names)
    if start is None:
        start = "rest" if m.codesign.startup == "rest" else "resonant"
    how = start_from(start, veh.startup.ramp_s) if warm is None else Warm(warm)
    st = solve_vehicle(vehicle_at(veh, 1.0, 1.0) if p.on_battery else veh, how)
    if st is None or not st.converged:
        why = "the crank stalls" if st is None else f"no periodic operating point ({st.message})"
        return CoupledAnalysis(values, veh, False, why, steady=st, requirements=dict(linkage=margin), names=names)
    try:
        pkg = build_vehicle(steady=st, mission=m, rules=build_rules(m), sheets=sheets)
    except (InputError, ConvergenceError) as err:
        return CoupledAnalysis(values, veh, False, f"cannot be built ({err})", steady=st,
                               requirements=dict(linkage=margin), names=names)
    a = CoupledAnalysis(values, veh, True, "ok", steady=st, package=pkg, budget=vehicle_budget(pkg, veh), names=names)
    if p.on_battery:
        a.cell = cell_checks(veh, st, start_from(start, veh.startup.ramp_s), a.weight_N)
        a.requirements = {**requirement_values(p, a), **cell_requirement_values(m, a.cell),
                          "springs": spring_requirement(a.package, build_rules(m)), **yield_requirement(p, a)}
        if m.requirements.objective == "max-flight-time" and a.requirements["hover"] >= 0.0:
            a.hover, a.hover_throttle = cell_hover(veh, a.cell, m.requirements.lift_margin * a.weight_N)
            if a.hover is not None:
                a.requirements["speed_ripple"] = min(a.requirements["speed_ripple"],
                                                     1.0 - a.hover.speed_ripple / m.codesign.max_speed_ripple)
        a.objective = objective_value(p, a)
        return a
    if m.requirements.objective == "max-flight-time":
        a.hover, a.hover_voltage_V = hover_point(veh, st, m.requirements.lift_margin * a.weight_N)
    a.requirements = {**requirement_values(p, a), **yield_requirement(p, a)}
    a.objective = objective_value(p, a)
    return a


def spring_requirement(package, rules) -> float:
    """>= 0 when ``flapmech build`` makes every spring of ``package`` from its catalogue: 1 - the
    largest cubic share (cubic / linear torque at the largest deflection) / the share a linear part
    may ignore (``rules.springs.cubic_tolerance``: a larger one takes a shaped flexure made to
    order); -1 for a spring the catalogue cannot give at all (stress, fatigue, size)."""
    tol = rules.springs.cubic_tolerance
    out = 1.0
    for s in package.springs:
        share = s.duty.cubic_share
        out = min(out, 1.0 - share / tol if tol > 0 else (1.0 if share == 0 else -1.0))
        if not s.feasible and share <= tol:
            out = -1.0
    return out


def yield_requirement(p: CoupledProblem, a: CoupledAnalysis) -> dict:
    """``yield`` (``requirements.min_yield`` > 0): lift / (margin x weight) - 1 of the candidate built
    at the problem's tolerance corner (:func:`cell.yield_corner`, found at the first candidate and
    again beyond :data:`YIELD_CORNER_REACH` of where it was found), at full charge and cutoff on the
    battery, else on the bench supply; {} when off."""
    y = p.mission.requirements.min_yield
    if y <= 0:
        return {}
    soc = (1.0, "cutoff") if p.on_battery else None
    u = p.u_of(a.values)
    if p.yield_corner is None or float(np.max(np.abs(u - p.yield_corner_u))) > YIELD_CORNER_REACH:
        p.yield_corner, p.yield_corner_u = yield_corner(a.vehicle, y, soc=soc), u
    states = ((("full", 1.0), ("cutoff", a.cell.cutoff_state_of_charge)) if p.on_battery else (("bench", None),))
    lw = min(yield_lift_to_weight(a.vehicle, a.package, p.yield_corner, a.weight_N, states).values())
    margin = p.mission.requirements.lift_margin
    return {"yield": lw / margin - 1.0 if margin > 0 else 1.0}


def hover_point(vehicle, full, required_lift_N: float, tol: float = 1e-3, max_iter: int = 8):
    """The operating point at lift = ``required_lift_N`` on a throttled supply voltage.

    Continued down from the full-voltage operating point ``full`` (warm starts), the voltage found
    by the secant method on lift(V). Returns (steady state, voltage); (None, nan) when the full
    voltage does not lift it or the branch is lost.
    """

    v1, l1 = vehicle.motor_gearbox().voltage_V, full.total_lift_N
    if l1 < required_lift_N:
        return None, math.nan
    design, motor, linkage, fw = vehicle.parts()
    v0, l0, prev = v1, l1, full
    v = v1 * math.sqrt(required_lift_N / l1)  # lift ~ V^2 near a resonance held by the motor
    for _ in range(max_iter):
        try:
            st = drivetrain_steady_state(VehicleParts(design, motor.with_voltage(v), linkage, fw), start=Warm(prev))
        except ConvergenceError:
            return None, math.nan
        if not st.converged:
            return None, math.nan
        lv = st.total_lift_N
        if abs(lv / required_lift_N - 1.0) < tol:
            return st, v
        slope = (lv - l0) / (v - v0) if v != v0 else 2 * lv / v
        v0, l0, prev = v, lv, st
        v = min(v1, max(0.2 * v1, v - (lv - required_lift_N) / slope)) if slope > 0 else 0.5 * (v + v1)
    return None, math.nan


def requirement_values(p: CoupledProblem, a: CoupledAnalysis) -> dict:
    """Each requirement as a number >= 0 when it holds.

    lift: L / (margin W) - 1 with W the built mass budget's weight (flywheel included);
    speed_ripple: 1 - ripple / limit (also at the hover point for max-flight-time); amplitude:
    1 - max |theta| / limit; current: 1 - peak current / the motor's limit; linkage:
    :meth:`CoupledProblem.linkage_margin`; rotation: as the ideal
    drive's (``problem.requirement_values``), on the wing that rests less on the lock;
    bearing_stress: 1 - the largest pin bearing stress / the limit; stability: 1 - the largest
    Floquet multiplier's modulus; operating_point: 1 (the candidate has a periodic operating point,
    -1 when not).
    """
    m = p.mission
    req, cd, st = m.requirements, m.codesign, a.steady
    motor = st.motor  # the vehicle's motor as solved (on the battery at the cell's voltage): its current limit
    psi_star = a.values["lock_angle_rad"]
    tol = max(math.degrees(req.rotation_tolerance_rad), 1e-3)
    rot = math.inf
    for side, psi in (("left", st.psi_left_rad), ("right", st.psi_right_rad)):
        h = lock_fraction(st.time_s, psi, psi_star)
        h = h if math.isfinite(h) else 0.0
        rmax = getattr(st, side).max_rotation_deg
        rot = min(rot, (h - req.min_lock_fraction) / 0.1 + (min(rmax, math.degrees(psi_star)) - math.degrees(psi_star))
                  / tol + (1.0 if req.min_lock_fraction == 0 else 0.0))
    ripple = st.speed_ripple if a.hover is None else max(st.speed_ripple, a.hover.speed_ripple)
    loads = a.package.loads
    bearing = max(loads.bearing_stress_Pa(pin) for pin in loads.pin_force_N)
    amp = max(st.left.flap_amplitude_deg, st.right.flap_amplitude_deg)
    return dict(
        linkage=p.linkage_margin(a.values),
        operating_point=1.0,
        stability=1.0 - st.floquet_max_abs,
        lift=st.total_lift_N / (req.lift_margin * a.weight_N) - 1.0 if req.lift_margin > 0 else 1.0,
        speed_ripple=1.0 - ripple / cd.max_speed_ripple,
        amplitude=1.0 - amp / math.degrees(req.max_flap_amplitude_rad),
        current=1.0 - st.max_current_A / motor.current_limit_A if math.isfinite(motor.current_limit_A) else 1.0,
        rotation=rot,
        bearing_stress=1.0 - bearing / cd.bearing_stress_limit_Pa,
    )


def flight_time_s(mission: Mission, electrical_power_W: float) -> float:
    """Battery energy / electrical power (s): an ideal converter and the whole capacity used."""
    return mission.battery.energy_J / electrical_power_W if electrical_power_W > 0 else math.nan


def objective_value(p: CoupledProblem, a: CoupledAnalysis) -> float:
    """What the search minimises: -(lift / weight), or -(flight time at hover) / 1 min.

    On the battery: -(the least full-throttle lift / weight of :func:`cell_checks`, the worst climb
    margin), or -(the estimated flight, :func:`estimated_flight_time_s`) / 1 min.
    """
    if p.mission.requirements.objective == "max-flight-time":
        if a.hover is None:
            return 0.0
        if p.on_battery:
            return -estimated_flight_time_s(a.vehicle, a.hover, a.hover_throttle, a.cell.hover_state_of_charge) / 60.0
        return -flight_time_s(p.mission, a.hover.electrical_power_W) / 60.0
    if p.on_battery:
        return -a.cell.min_lift_N / a.weight_N
    return -a.steady.total_lift_N / a.weight_N


def constraint_vector(a: CoupledAnalysis) -> np.ndarray:
    """The requirements in the search's order (``a.names``; >= 0 holds); without an operating point
    -1 for each one that could not be evaluated (the linkage's is evaluated first, from the lengths)."""
    return np.array([a.requirements.get(k, -1.0) if a.ok or k in a.requirements else -1.0
                     for k in a.names], float)


def violation(a: CoupledAnalysis) -> float:
    """Sum of the requirements' shortfalls (0: every one holds)."""
    return float(np.sum(np.maximum(0.0, -constraint_vector(a))))
