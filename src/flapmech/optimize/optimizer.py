"""``flapmech.optimize.optimize``: one operating point, searched, re-solved, re-checked, summarised.

1. The search (``simultaneous`` or ``iterative``) at the mission's ``search.n_strips``.
2. The optimum's equalities (peak at the crank speed, power; the lift too when it was active)
   re-solved by Newton on J_h and K_f1 at the start design's own number of strips (the midpoint
   strips' error in lift is 0.25-0.6 % at 10 strips).
3. The peak itself found by a bounded scalar search over frequency (:func:`flapmech.solvers.peak.refine_peak`).
4. An independent transient from rest, ``flapmech.simulate(design, f, cycles)``, whose last
   cycle's mean lift and power must agree with the steady state to ``verify_tolerance``. A
   design that fails it (a hysteretic one: the wing started from rest settles on another orbit)
   gives way to the next-best start that met every requirement in the search.
5. A :class:`DesignSummary`: feasible or not and why, lift, weight, power, kinematics, geometry,
   springs and the endurance on the battery.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from flapmech.build.mass import mission_budget
from flapmech.design import Design, save_design
from flapmech.errors import InputError
from flapmech.results import Result, figure_axes
from flapmech.optimize.iterative import Iterative, run_iterative
from flapmech.optimize.mission import Mission, default_mission
from flapmech.optimize.problem import (Analysis, Evaluator, Problem, actuator_of, electrical_power_W, objective_value,
                                       operating_warnings, violations)
from flapmech.optimize.simultaneous import (Simultaneous, StartResult, best_start, restore_equalities,
                                            run_simultaneous, slsqp)
from flapmech.solvers.peak import Peak, refine_peak

GF_N = 9.80665e-3  # one gram-force in newtons


@dataclass(frozen=True)
class DesignSummary:
    """The optimized design at one operating point (SI unless a name says otherwise; two wings = n_wings).

    ``feasible`` is True when every requirement holds at the design's own resolution and the
    transient agrees; otherwise ``binding_constraint`` names the one most violated in normalized
    terms (each as the fraction of its target missed: lift / required lift, power / share, the
    peak's frequency offset beyond its tolerance, rotation short of the lock over the lock angle,
    ...) and ``reason`` says by how much. For a feasible design ``binding_constraint`` names what
    limits the objective (an active requirement, or a variable at its bound) and ``active`` lists
    all. ``bounds_active`` lists the free variables within 1e-3 of a bound ("span at its 160 mm
    upper bound"), ``relax`` what would relax an infeasible design (empty when feasible), and
    ``warnings`` the limits the operating point passes (flapping past 90 deg, power above the share).
    """

    operating_point: str
    method: str
    objective: str
    feasible: bool
    binding_constraint: str
    reason: str
    active: tuple
    violations: dict
    total_lift_N: float
    total_lift_gf: float
    mean_lift_N: float
    vehicle_mass_kg: float
    vehicle_weight_N: float
    vehicle_weight_gf: float
    required_lift_N: float
    lift_to_weight: float
    frequency_hz: float
    peak_frequency_hz: float
    peak_offset: float
    mean_input_power_W: float
    power_share_W: float
    actuator_power_W: float
    total_input_power_W: float
    electrical_power_W: float
    motor_voltage_V: float
    flap_amplitude_deg: float
    max_rotation_deg: float
    lock_angle_deg: float
    lock_fraction: float
    stable: bool
    floquet_max_abs: float
    span_m: float
    chord_m: float
    aspect_ratio: float
    wing_area_m2: float
    wing_mass_kg: float
    holder_inertia_kg_m2: float
    K_f1_Nm_per_rad: float
    K_f2_Nm_per_rad3: float
    K_r1_Nm_per_rad: float
    K_r2_Nm_per_rad3: float
    K_r3_Nm_per_rad: float
    drive_amplitude_deg: float
    battery_energy_J: float
    endurance_s: float
    verified: bool
    transient_lift_N: float
    transient_power_W: float
    verify_lift_rel_diff: float
    verify_power_rel_diff: float
    n_strips: int
    bounds_active: tuple = ()
    relax: str = ""
    warnings: tuple = ()

    def to_dict(self) -> dict:
        d = asdict(self)
        d["active"] = list(self.active)
        d["binding"] = self.binding_constraint
        d["bounds_active"] = list(self.bounds_active)
        d["warnings"] = list(self.warnings)
        return d


@dataclass(frozen=True, repr=False)
class OptimizationResult(Result):
    """What :func:`optimize` found: the design (loadable by every command) and its summary.

    ``starts`` holds the simultaneous method's multi-start results (empty for ``iterative``);
    ``solves`` counts periodic steady states, ``elapsed_s`` the wall time. ``gear_ratio`` is the
    mission's motor's and ``mass_budget_kg`` the mission's mass budget with this design's wings
    ({part: kg}), both taken when the result is made.
    """

    design: Design
    summary: DesignSummary
    mission: Mission
    gear_ratio: float
    mass_budget_kg: dict
    starts: list = field(default_factory=list)
    peak: Peak | None = None
    steady: object = field(default=None, repr=False)
    solves: int = 0
    elapsed_s: float = 0.0

    status_name = "feasible"

    @property
    def feasible(self) -> bool:
        return self.summary.feasible

    @property
    def message(self) -> str:
        """Feasible or not, and the binding constraint with the reason."""
        s = self.summary
        return f"{'feasible' if s.feasible else 'NOT feasible'}; {s.binding_constraint}: {s.reason}"

    def _repr_title(self) -> str:
        s = self.summary
        return f"OptimizationResult {self.design.name} ({s.method}, {s.operating_point})"

    def _repr_figures(self) -> dict:
        s = self.summary
        return dict(total_lift_N=s.total_lift_N, lift_to_weight=s.lift_to_weight, frequency_hz=s.frequency_hz,
                    mean_input_power_W=s.mean_input_power_W, flap_amplitude_deg=s.flap_amplitude_deg, solves=self.solves)

    def _repr_message(self) -> str:
        return f"{self.summary.binding_constraint}: {self.summary.reason}"

    def _record(self) -> dict:
        """The summary, the starts and the run's cost: ``to_dict()`` is what ``flapmech optimize --json`` prints."""
        d = self.summary.to_dict()
        s = self.summary
        # the keys the coupled co-design prints too (the ideal drive: a constant crank speed, no flywheel)
        d.update(drive="ideal", mean_crank_speed_hz=s.frequency_hz, speed_ripple=0.0,
                 gear_ratio=self.gear_ratio, flywheel_inertia_kg_m2=0.0, flywheel_mass_kg=0.0,
                 flight_time_s=s.endurance_s, mass_budget_kg=dict(self.mass_budget_kg))
        d["design_name"] = self.design.name
        d["mission"] = self.mission.name
        d["solves"] = self.solves
        d["elapsed_s"] = self.elapsed_s
        d["starts"] = [dict(index=s.index, objective=s.objective, feasible=s.feasible, iterations=s.iterations,
                            message=s.message, mean_lift_N=s.analysis.lift_N, span_m=s.values["span_m"],
                            aspect_ratio=s.values["aspect_ratio"]) for s in self.starts]
        d["message"] = self.message
        return d

    def save(self, path) -> Path:
        """Write the design TOML (``flapmech.save_design``); every command reads it."""
        return save_design(self.design, path)

    def frequency_response(self, span: float = 0.3, points: int = 25):
        """Fig. 10 for this design (computed): the steady response of one wing against the drive
        frequency over crank speed x (1 -+ ``span``); draw it with ``.plot()``."""
        from flapmech.solvers.continuation import frequency_response

        f = self.summary.frequency_hz
        return frequency_response(self.design, [f * (1 - span) + 2 * span * f * k / (points - 1)
                                                for k in range(points)])

    def plot(self, ax=None):
        """The optimized wing's steady period at the crank speed (Fig. 6), from the result's own
        steady state (nothing is computed; Fig. 10 is ``result.frequency_response().plot()``).
        ``ax``: one Axes (the main panel), three (every panel) or None for a new Figure; returns
        the Figure."""
        if self.steady is None:
            raise InputError("this result holds no steady state to draw", key="plot")
        fig = self.steady.plot(ax)
        main = fig.axes[0] if ax is None else figure_axes(ax)[1][0]
        main.set_title(f"{self.design.name}: steady state at the crank speed "
                              f"{self.summary.frequency_hz:.3f} Hz ({self.summary.operating_point})")
        return fig


def _method(mission: Mission, method):
    """The search strategy: ``method`` (a Simultaneous or Iterative object), or the one the mission's
    ``search.method`` names."""
    if method is None:
        return method_named(mission.search.method)
    if isinstance(method, (Simultaneous, Iterative)):
        return method
    raise InputError(f"must be a strategy object, Simultaneous(...) or Iterative(...), got {method!r} "
                     "(method_named() turns a name into one)", key="method")


def method_named(name: str):
    """The strategy object a mission file's ``search.method`` (or ``--method``) names, with its defaults."""
    strategies = {"simultaneous": Simultaneous, "iterative": Iterative}
    if name not in strategies:
        raise InputError(f"{name!r} is not allowed; use 'simultaneous' or 'iterative'", key="method")
    return strategies[name]()


def optimize(mission: Mission | None = None, operating_point: str | None = None, *, method=None,
             start: Design | None = None, progress=None) -> OptimizationResult:
    """Optimize one wing for ``mission`` at one actuator operating point (Sec. IV-A, Fig. 3).

    Parameters
    ----------
    mission : Mission, optional
        Default :func:`default_mission` (the paper's 22 g, KP-00 vehicle).
    operating_point : {"peak-power", "peak-efficiency"}, optional
        Default the mission's ``actuator.operating_point``.
    method : Simultaneous or Iterative, optional
        The search strategy (a frozen settings object). Default: the one the mission's
        ``search.method`` names, with its default settings.
    start : Design, optional
        Starting design; also supplies what is not a design variable (planform, air, aero model,
        lock law, spar friction, n_strips of the result). Default the embedded default design.
    progress : callable(message: str, fraction: float | None), optional
        Called as the search proceeds.
    """
    t0 = time.perf_counter()
    mission = default_mission() if mission is None else mission
    if mission.actuator.drive != "ideal":
        raise InputError("optimize() is the ideal-drive optimizer; a mission with actuator.drive = 'coupled' is "
                         "co-designed by flapmech.optimize.codesign()", key="actuator.drive")
    strategy = _method(mission, method)
    p = Problem.create(mission, operating_point, start)
    ev = Evaluator(p)
    starts: list[StartResult] = []
    if isinstance(strategy, Simultaneous) and mission.requirements.objective == "min-power":
        values, a_search, starts = _min_power(mission, p, ev, strategy, start, progress)
        candidates = [(values, a_search)]
        name = "simultaneous"
    elif isinstance(strategy, Simultaneous):
        starts = run_simultaneous(p, ev, strategy, progress)
        best = best_start(p, starts)
        # the runners-up that met every requirement in the search, in case the best one's orbit is
        # not the one a wing started from rest settles on (a hysteretic design fails the re-check)
        rest = sorted((r for r in starts if r is not best and r.feasible), key=lambda r: r.objective)
        candidates = [(r.values, r.analysis) for r in (best, *rest)]
        name = "simultaneous"
    else:
        res = run_iterative(p, ev, strategy, progress)
        candidates = [(res.values, res.analysis)]
        name = "iterative"
    n_full = p.base.aero.n_strips
    ev_full = Evaluator(p, n_strips=n_full)
    first = None
    for k, (values, a_search) in enumerate(candidates):
        if progress:
            progress("re-solving at the design's resolution" + (f" (runner-up {k})" if k else ""), 0.9)
        out = _finish(p, ev_full, values, a_search, name, progress)
        first = first or out
        if out[1].verified:
            break
    else:
        out = first  # none re-checks: report the best
    design, summary, steady, peak = out
    solves = ev.solves + ev_full.solves
    budget = {i.part: i.mass_kg for i in mission_budget(mission.vehicle, design.wing).items}
    return OptimizationResult(design=design, summary=summary, mission=mission, gear_ratio=actuator_of(mission).gear_ratio,
                              mass_budget_kg=budget, starts=starts, peak=peak, steady=steady, solves=solves,
                              elapsed_s=time.perf_counter() - t0)


def _finish(p: Problem, ev_full: Evaluator, values: dict, a_search: Analysis, name: str, progress):
    """Re-solve at the design's resolution, find the peak, re-check by a transient, summarise."""
    values, a, _ = restore_equalities(p, ev_full, p.clip(values), None, active=a_search)
    if not a.ok:  # keep the search's design and report what went wrong
        values, a = p.clip(values), ev_full.analyse(p.clip(values))
    design = p.design(values, ev_full.n_strips)
    peak = refine_peak(design, p.op.crank_speed_hz, a.states[1], method=ev_full.method) if a.ok else None
    if peak is not None:
        ev_full.solves += peak.solves
    if progress:
        progress("transient re-check", 0.95)
    summary, steady = _summarise(p, a, values, design, peak, name)
    return design, summary, steady, peak


def _min_power(mission: Mission, p: Problem, ev: Evaluator, strategy: Simultaneous, start, progress):
    """Least power at L = margin m g in two phases: the most lift the actuator's share can give
    (multi-start, a problem whose constraints can always be met), then, if that lifts the vehicle,
    SLSQP on the power from there, with the lift as a constraint that is feasible from its start.
    A mission that cannot be lifted is reported with the phase-one design and its lift deficit.
    """
    # the most lift takes all the power there is: phase one is the default problem (P = P_share)
    lift_mission = mission.replace(requirements=dict(objective="max-lift-margin"),
                                   actuator=dict(power_match="equal"))
    p1 = Problem.create(lift_mission, p.op.name, start)
    ev1 = Evaluator(p1)
    phase1 = run_simultaneous(p1, ev1, strategy, progress)
    ev.solves += ev1.solves
    best = best_start(p1, phase1)
    if not best.analysis.ok or violations(p, best.analysis)["lift"] > 0:
        return best.values, best.analysis, phase1
    if progress:
        progress("least power at the required lift", 0.8)
    s = mission.search
    vals, a, nit, msg = slsqp(p, ev, best.values, max_iter=strategy.max_iter or s.max_iter,
                              fd_step=strategy.fd_step, ftol=strategy.ftol, warm=best.analysis)
    phase2 = StartResult(len(phase1), best.values, vals, a, objective_value(p, a) if a.ok else math.inf,
                         a.ok and sum(violations(p, a).values()) == 0.0, nit,
                         "min-power from the most-lift design: " + msg)
    return vals, a, [*phase1, phase2]


def _summarise(p: Problem, a: Analysis, values: dict, design: Design, peak: Peak | None, method: str):
    from flapmech.solvers.simulate import simulate
    from flapmech.solvers.shooting import Shooting, steady_state

    m = p.mission
    req = m.requirements
    n = m.vehicle.n_wings
    g = p.gravity
    nan = float("nan")
    steady = None
    verified, tl, tp, dl, dp = False, nan, nan, nan, nan
    if a.ok:
        # the reference steady state at the default (tighter) shooting tolerance
        steady = steady_state(design, p.op.crank_speed_hz, method=Shooting(),
                              initial=(a.states[1][0] / (2 * math.pi * p.op.crank_speed_hz), a.states[1][1]))
        sim = simulate(design, p.op.crank_speed_hz, cycles=req.verify_cycles)
        tl, tp = sim.mean_lift_N, sim.mean_input_power_W
        dl = abs(tl - steady.mean_lift_N) / abs(steady.mean_lift_N)
        dp = abs(tp - steady.mean_input_power_W) / abs(steady.mean_input_power_W)
        verified = bool(sim.converged and steady.converged and dl <= req.verify_tolerance
                        and dp <= req.verify_tolerance)
    lift1 = steady.mean_lift_N if steady is not None else nan
    power1 = steady.mean_input_power_W if steady is not None else nan
    mass = p.vehicle_mass_kg(a.wing_mass_kg)
    weight = mass * g
    total = n * lift1
    offset = peak.offset if (peak is not None and not peak.at_edge) else (
        math.copysign(math.inf, peak.offset) if peak is not None else nan)
    viol = violations(p, a, peak_offset=offset) if a.ok else {}
    for name in ("holder_inertia_kg_m2", "K_f1_Nm_per_rad"):  # states re-solved beyond their bounds
        lo, hi = p.ranges[name]
        x = values[name]
        viol[name] = max(0.0, (lo - x) / lo if lo > 0 else lo - x, (x - hi) / hi if hi > 0 else x - hi)
    viol["verification"] = 0.0 if verified else (max(dl, dp) if math.isfinite(max(dl, dp)) else math.inf)
    feasible = bool(a.ok and all(v == 0.0 for v in viol.values()))
    active = _active(p, a, values) if a.ok else ()
    pressed = bounds_pressed(p, values)
    relax = ""
    if feasible:
        binding = active[0] if active else "none"
        reason = "all requirements hold" + (f"; limited by {', '.join(active)}" if active else "")
    else:
        binding, reason = _why(p, a, viol, total, weight, power1, offset, dl, dp)
        relax = _relax(p, binding, values)
    warns = operating_warnings(steady.flap_amplitude_deg if steady is not None else nan, power1,
                               p.op.power_share_W, power_slack=max(req.power_tolerance, 1e-9))
    wings_power = n * power1
    p_el, volt = electrical_power_W(p.motor, p.op.crank_speed_hz, wings_power) if a.ok else (nan, nan)
    energy = m.battery.energy_J
    endurance = energy / p_el if p_el and p_el > 0 else nan
    w, s = design.wing, design.springs
    summary = DesignSummary(
        operating_point=p.op.name, method=method, objective=req.objective, feasible=feasible,
        binding_constraint=binding, reason=reason, active=tuple(active),
        violations={k: float(v) for k, v in viol.items()},
        total_lift_N=total, total_lift_gf=total / GF_N, mean_lift_N=lift1, vehicle_mass_kg=mass,
        vehicle_weight_N=weight, vehicle_weight_gf=weight / GF_N, required_lift_N=req.lift_margin * weight,
        lift_to_weight=total / weight, frequency_hz=p.op.crank_speed_hz,
        peak_frequency_hz=peak.frequency_hz if peak else nan, peak_offset=offset,
        mean_input_power_W=power1, power_share_W=p.op.power_share_W, actuator_power_W=p.op.actuator_power_W,
        total_input_power_W=wings_power, electrical_power_W=p_el, motor_voltage_V=volt,
        flap_amplitude_deg=steady.flap_amplitude_deg if steady is not None else nan,
        max_rotation_deg=steady.max_rotation_deg if steady is not None else nan,
        lock_angle_deg=math.degrees(s.lock_angle_rad), lock_fraction=a.lock_fraction,
        stable=bool(steady.stable) if steady is not None else False,
        floquet_max_abs=steady.floquet_max_abs if steady is not None else nan,
        span_m=w.span_m, chord_m=w.chord_m, aspect_ratio=w.span_m / w.chord_m, wing_area_m2=w.span_m * w.chord_m,
        wing_mass_kg=a.wing_mass_kg, holder_inertia_kg_m2=w.holder_inertia_kg_m2,
        K_f1_Nm_per_rad=s.K_f1_Nm_per_rad, K_f2_Nm_per_rad3=s.K_f2_Nm_per_rad3, K_r1_Nm_per_rad=s.K_r1_Nm_per_rad,
        K_r2_Nm_per_rad3=s.K_r2_Nm_per_rad3, K_r3_Nm_per_rad=s.K_r3_Nm_per_rad,
        drive_amplitude_deg=math.degrees(design.drive.amplitude_rad), battery_energy_J=energy,
        endurance_s=endurance, verified=verified, transient_lift_N=tl,
        transient_power_W=tp, verify_lift_rel_diff=dl, verify_power_rel_diff=dp, n_strips=design.aero.n_strips,
        bounds_active=tuple(pressed), relax=relax, warnings=tuple(warns))
    return summary, steady


def _active(p: Problem, a: Analysis, values: dict) -> list:
    """What limits the objective: variables at a bound (those the objective presses first), then
    active inequality requirements, then the power equality."""
    from flapmech.optimize.problem import requirement_kinds, requirement_values

    bounds, reqs = [], []
    g = requirement_values(p, a)
    kinds = requirement_kinds(p)
    for k in ("lift", "power", "amplitude", "rotation"):
        if kinds[k] == "ineq" and abs(g[k]) <= 5e-3:
            if k == "lift" and p.mission.requirements.objective == "max-lift-margin":
                continue
            reqs.append(k)
    if kinds["power"] == "eq":
        reqs.append("power")  # P = P_share holds by requirement
    for name, at_lo, _, _ in _pressed(p, values):
        bounds.append(f"{name} at its {'lower' if at_lo else 'upper'} bound")
    # a zero cubic spring at its lower bound of 0 is a choice more than a limit: list it last
    cubic = [b for b in bounds if b.startswith(("K_f2", "K_r2"))]
    bounds = [b for b in bounds if b not in cubic]
    return bounds + [r for r in reqs if r != "power"] + cubic + [r for r in reqs if r == "power"]


#: How far off a peak is taken to be (a fraction of the crank speed) where none was found within the
#: search's window (:func:`flapmech.solvers.peak.refine_peak`, crank speed +- 6 %)
_PEAK_WINDOW = 0.06


def normalized_violations(p: Problem, a: Analysis, viol: dict, offset: float) -> dict:
    """Each violation as the fraction of its target missed, comparable across requirements.

    lift, power, lock_fraction, amplitude, verification and the re-solved states beyond their bounds
    are fractions already (:func:`violations`); the peak is its frequency offset beyond the
    tolerance (a fraction of the crank speed; ``_PEAK_WINDOW`` where no peak was found near it);
    ``peak_is_maximum`` (the amplitude's curvature at the crank speed, a shape rather than a
    distance) is judged by the same offset: the refined peak says how far the maximum is; the
    rotation is its shortfall over the lock angle.
    """
    tol = p.mission.requirements.peak_tolerance
    off = abs(offset) if math.isfinite(offset) else _PEAK_WINDOW
    out = dict(viol)
    for k in ("peak", "peak_is_maximum"):
        if viol.get(k, 0.0) > 0:
            out[k] = max(0.0, min(off, _PEAK_WINDOW) - tol)
    if viol.get("rotation", 0.0) > 0 and a.ok:
        out["rotation"] = viol["rotation"] / max(math.degrees(a.values["lock_angle_rad"]), 1e-9)
    return out


def bounds_pressed(p: Problem, values: dict) -> list[str]:
    """The free variables within 1e-3 of a bound (relative to the bound, or to the range where the
    bound is 0), as "span at its 160 mm upper bound"."""
    return [f"{_variable_label(n)} at its {_quantity(b, meta)} {'lower' if low else 'upper'} bound"
            for n, low, b, meta in _pressed(p, values)]


def _pressed(p: Problem, values: dict) -> list[tuple]:
    """(name, at the lower bound, the bound, the variable's field metadata) of each variable at a bound."""
    from flapmech.optimize.mission import VARIABLES

    meta = {v.name: v.meta for v in VARIABLES}
    out = []
    for name in p.free:
        lo, hi = p.ranges[name]
        x = values[name]
        at_lo = x <= lo * (1 + 1e-3) if lo > 0 else x <= lo + 1e-3 * (hi - lo)
        at_hi = x >= hi * (1 - 1e-3)
        if at_lo or at_hi:
            out.append((name, at_lo, lo if at_lo else hi, meta.get(name, {})))
    return out


def _variable_label(name: str) -> str:
    """``span_m`` -> ``span``, ``K_f1_Nm_per_rad`` -> ``K_f1``: the name without its unit."""
    import re

    return re.sub(r"_(m|rad|kg_m|kg_m2|Nm_per_rad3?)$", "", name)


def _quantity(x: float, meta: dict) -> str:
    """A bound in its file unit (``mm``, ``deg``), else SI with the unit."""
    unit = meta.get("toml_unit")
    if unit == "mm":
        return f"{x * 1e3:g} mm"
    if unit == "deg":
        return f"{math.degrees(x):g} deg"
    si = meta.get("unit", "1")
    return f"{x:g}" + ("" if si in ("1", "") else f" {si.replace('**', '^').replace('*', ' ')}")


def _relax(p: Problem, binding: str, values: dict) -> str:
    """What would relax an infeasible design: the mission keys that move the binding requirement, then
    the bounds it is pressed against that a design file allows beyond (a spring at 0 is not one)."""
    hints = {
        "lift": "reduce the payload (vehicle.payload_mass_kg) or requirements.lift_margin, or give the actuator "
                "more power (actuator.voltage_V, another motor)",
        "power": "raise requirements.power_tolerance, or actuator.power_match = 'at-most'",
        "peak": "raise requirements.peak_tolerance, or widen the bounds of holder_inertia_kg_m2 and K_f1_Nm_per_rad",
        "peak_is_maximum": "raise requirements.peak_tolerance, or widen the bounds of holder_inertia_kg_m2, "
                           "K_f1_Nm_per_rad and K_f2_Nm_per_rad3",
        "rotation": "raise requirements.rotation_tolerance_rad, or widen the bounds of the rotation springs K_r1, K_r3",
        "lock_fraction": "lower requirements.min_lock_fraction, or widen the bounds of the rotation springs",
        "amplitude": "lower the actuator's power (actuator.voltage_V) or the drive amplitude; "
                     "requirements.max_flap_amplitude_rad is the wings' collision",
        "verification": "the wing started from rest settles on another orbit (a hysteretic design): try "
                        "search.starts, search.seed or --method",
        "steady state": "another start design (--start) or wider bounds",
    }
    text = hints.get(binding, f"widen bounds.{binding}")
    moves = [f"{_variable_label(n)} {'below' if low else 'above'} {_quantity(b, meta)}"
             for n, low, b, meta in _pressed(p, values)
             if not (low and meta.get("lo") is not None and b <= meta["lo"])
             and not (not low and meta.get("hi") is not None and b >= meta["hi"])]
    if moves:
        text += "; or move the bounds it is pressed against ([bounds]: " + ", ".join(moves) + ")"
    return text


def _why(p: Problem, a: Analysis, viol: dict, total, weight, power1, offset, dl, dp) -> tuple[str, str]:
    """(name, one-line reason) of the requirement violated most in normalized terms
    (:func:`normalized_violations`)."""
    req = p.mission.requirements
    if not a.ok:
        return "steady state", f"no periodic steady state at the crank speed ({a.message})"
    norm = normalized_violations(p, a, viol, offset)
    # the raw violation breaks a tie of normalized ones (e.g. a curvature violated with the peak in place)
    name = max(viol, key=lambda k: (norm[k], viol[k]))
    n = p.mission.vehicle.n_wings
    if name == "lift":
        text = (f"{n} wings lift {total / GF_N:.1f} gf < {req.lift_margin:g} x weight "
                f"{weight / GF_N:.1f} gf (lift/weight {total / weight:.3f})")
    elif name == "power":
        text = (f"one wing absorbs {power1:.4g} W against the actuator's share {p.op.power_share_W:.4g} W "
                f"({p.mission.actuator.power_match})")
    elif name in ("peak", "peak_is_maximum"):
        text = (f"the amplitude peak is {100 * offset:+.2f} % from the crank speed "
                f"(allowed +-{100 * req.peak_tolerance:g} %)") if math.isfinite(offset) else \
            "no amplitude peak within 6 % of the crank speed"
    elif name == "rotation":
        lock, tol = math.degrees(a.values["lock_angle_rad"]), math.degrees(req.rotation_tolerance_rad)
        text = f"the wing rotates to {a.max_rotation_deg:.2f} deg, short of the lock {lock:.2f} deg - {tol:g} deg"
    elif name == "lock_fraction":
        text = (f"the wing rests on the lock for {100 * a.lock_fraction:.1f} % of the period, less than "
                f"{100 * req.min_lock_fraction:g} %")
    elif name == "amplitude":
        text = f"flap amplitude {a.amplitudes_deg[1]:.1f} deg above {math.degrees(req.max_flap_amplitude_rad):g} deg"
    elif name == "verification":
        text = (f"the {req.verify_cycles}-cycle transient from rest differs from the steady state by "
                f"{100 * dl:.3g} % in lift and {100 * dp:.3g} % in power (allowed {100 * req.verify_tolerance:g} %)")
    else:
        lo, hi = p.ranges[name]
        text = f"{name} would have to be outside [{lo:g}, {hi:g}] to put the peak at the crank speed with the power"
    return name, text


#: The motor's operating points the paper optimizes a design at (Sec. IV-A, Fig. 10), in its order.
PAPER_OPERATING_POINTS = ("peak-power", "peak-efficiency")

_PAPER_CACHE: dict[tuple[str, str], OptimizationResult] = {}


def paper_result(operating_point: str, mission: Mission | None = None) -> OptimizationResult:
    """The design optimized at one of ``PAPER_OPERATING_POINTS`` (cached per mission and point)."""
    from flapmech.optimize.mission import mission_to_toml

    mission = default_mission() if mission is None else mission
    key = (mission_to_toml(mission), operating_point)
    if key not in _PAPER_CACHE:
        _PAPER_CACHE[key] = optimize(mission, operating_point)
    return _PAPER_CACHE[key]


def _paper_results(mission: Mission | None = None) -> dict:
    return {op: paper_result(op, mission) for op in PAPER_OPERATING_POINTS}


def paper_results(mission: Mission | None = None) -> dict:
    """``{"peak-power": OptimizationResult, "peak-efficiency": OptimizationResult}`` (cached per mission)."""
    return dict(_paper_results(mission))


def paper_designs(mission: Mission | None = None) -> dict:
    """The designs optimized at the motor's two operating points (Sec. IV-A, Fig. 10), ``{name: Design}``."""
    return {k: r.design for k, r in _paper_results(mission).items()}

