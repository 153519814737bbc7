"""``flapmech.optimize.codesign``: the vehicle co-designed on the coupled drive train.

1. Starts: the start design's wing with the seeded gear ratio and flywheel
   (:meth:`CoupledProblem.start_values`), and ``codesign.starts - 1`` (default ``search.starts - 1``)
   random points around it (seeded).
2. Each start: COBYLA on the scaled free variables (wing, springs, holder inertia, gear ratio,
   flywheel radius), every requirement of :data:`coupled.REQUIREMENTS` an inequality, at most
   ``codesign.max_evaluations`` candidates. A candidate COBYLA asks for again (its objective and
   each constraint are separate calls) is looked up, not solved again; its parts are weighed, not
   laid out on drawing sheets (no requirement reads them). Starts run on the study
   schedulers (``scheduler=Serial() | Processes(workers) | LocalCluster(workers) | Cluster(address)``;
   by default ``search.workers`` worker processes forked from this one, which inherit the compiled
   kernels); each start is deterministic and the outcomes are taken in start order, so the result
   does not depend on where it ran.
3. The best start (feasible first, then objective) is checked from the mission's start-up: for
   ``startup = "rest"`` that is the search's own solve of the candidate, reused; for ``"ramp"`` it
   is re-solved along the ramp, rebuilt and re-weighed. On the battery
   (``codesign.power_source = "battery"``, :mod:`flapmech.optimize.cell`) it also flies the hover
   from full charge to cutoff (``hover_flight``). The summary says whether it still meets every
   requirement and, if not, which one binds. A mission no vehicle meets is reported infeasible with
   the requirement that binds and what would relax it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flapmech.design import Design
from flapmech.explore.schedulers import ProcessBackend, Scheduler, Serial, as_scheduler, open_backend
from flapmech.optimize.coupled import (CoupledAnalysis, CoupledProblem, analyse, constraint_vector, flight_time_s,
                                       violation)
from flapmech.optimize.mission import Mission, default_mission
from flapmech.results import Result

#: The search holds every requirement with this much to spare (COBYLA lands on an active one to
#: about half of it), so that the optimum meets each outright (>= 0).
SLACK = 2e-3


@dataclass
class StartOutcome:
    """One start of the search: where it ended and what it cost."""

    index: int
    values: dict
    feasible: bool
    objective: float
    violation: float
    evaluations: int
    message: str
    #: The analysis of ``values`` the search made (None where it was not kept): the final check
    #: from the mission's start-up reuses it where the search solved from that start-up.
    analysis: CoupledAnalysis | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        return dict(index=self.index, feasible=self.feasible, objective=self.objective, violation=self.violation,
                    evaluations=self.evaluations, message=self.message, gear_ratio=self.values["gear_ratio"],
                    flywheel_radius_m=self.values["flywheel_radius_m"], span_m=self.values["span_m"])


def start_points(p: CoupledProblem, n: int, seed: int) -> list[dict]:
    """The seeded start and ``n - 1`` points drawn around it (+-0.15 in every scaled variable)."""
    rng = np.random.default_rng(seed)
    v0 = p.start_values()
    u0 = p.u_of(v0)
    out = [v0]
    for _ in range(n - 1):
        out.append(p.values(np.clip(u0 + rng.uniform(-0.15, 0.15, u0.size), 0.0, 1.0)))
    return out


def run_start(mission: Mission, start: Design | None, index: int, values: dict, linkage=None,
              sheets: bool = False) -> StartOutcome:
    """COBYLA from ``values`` (a module-level function: the schedulers run it in other processes);
    ``sheets``: every candidate's parts laid out on drawing sheets too (:func:`coupled.analyse`)."""
    from scipy.optimize import minimize

    p = CoupledProblem.create(mission, start, linkage)
    cache: dict[bytes, CoupledAnalysis] = {}
    best: list[CoupledAnalysis] = []

    def get(u) -> CoupledAnalysis:
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        key = u.tobytes()
        if key not in cache:
            a = analyse(p, p.values(u), sheets=sheets)
            cache[key] = a
            if _better(a, best[0] if best else None):
                best[:] = [a]
        return cache[key]

    # each requirement held with the slack to spare, so that the optimum meets it outright
    cons = [{"type": "ineq", "fun": (lambda u, k=k: float(constraint_vector(get(u))[k]) - SLACK)}
            for k in range(len(p.requirement_names))]
    cons += [{"type": "ineq", "fun": (lambda u, i=i: float(u[i]))} for i in range(len(p.free))]
    cons += [{"type": "ineq", "fun": (lambda u, i=i: float(1.0 - u[i]))} for i in range(len(p.free))]
    u0 = p.u_of(values)
    res = minimize(lambda u: _objective(get(u)), u0, method="COBYLA", constraints=cons,
                   options=dict(maxiter=mission.codesign.max_evaluations, rhobeg=0.1, tol=1e-4, catol=SLACK / 2))
    a = best[0] if best else get(res.x)
    return StartOutcome(index=index, values=a.values, feasible=violation(a) == 0.0, objective=a.objective,
                        violation=violation(a), evaluations=len(cache), message=str(res.message), analysis=a)


def _objective(a: CoupledAnalysis) -> float:
    return a.objective if a.ok else 0.0


def _better(a: CoupledAnalysis, b: CoupledAnalysis | None) -> bool:
    """Feasible before infeasible; then the objective; among infeasible ones the smaller violation."""
    if b is None:
        return True
    fa, fb = violation(a) == 0.0, violation(b) == 0.0
    if fa != fb:
        return fa
    return a.objective < b.objective if fa else violation(a) < violation(b)


# --------------------------------------------------------------------------------------------
# The result
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True, repr=False)
class CoDesignResult(Result):
    """The co-designed vehicle, its operating point from the mission's start-up, and how it was found.

    ``vehicle`` is what ``flapmech drivetrain VEHICLE`` solves (from the mission's start-up; on the
    battery ``--state-of-charge 1``, its cell at full charge and full throttle): its total lift is
    ``total_lift_N``. On the battery ``to_dict()`` adds the cell, the points checked from full charge
    to cutoff (``cell_checks``), both start-ups' lift / weight, the least climb margin and the
    hovering flight (``flight``, ``flight_time_s``; null unless every requirement holds). The search runs at the start design's number of strips.
    ``linkage_summary`` holds the vehicle's double four-bar's lengths, amplitude, harmonic
    distortion and transmission angles (SI), taken when the result is made.
    """

    vehicle: object
    mission: Mission
    analysis: CoupledAnalysis = field(repr=False)
    feasible: bool
    binding_constraint: str
    reason: str
    linkage_summary: dict
    starts: list = field(default_factory=list)
    evaluations: int = 0
    elapsed_s: float = 0.0

    status_name = "feasible"

    @property
    def steady(self):
        return self.analysis.steady

    @property
    def design(self) -> Design:
        return self.vehicle.design

    @property
    def message(self) -> str:
        return f"{'feasible' if self.feasible else 'NOT feasible'}; {self.binding_constraint}: {self.reason}"

    def _repr_title(self) -> str:
        return f"CoDesignResult {self.vehicle.name}"

    def _repr_figures(self) -> dict:
        st = self.steady
        return dict(total_lift_N=None if st is None else st.total_lift_N, vehicle_weight_N=self.analysis.weight_N,
                    gear_ratio=self.analysis.values["gear_ratio"], evaluations=self.evaluations)

    def _repr_message(self) -> str:  # the reason's first clause: the bounds reached follow in ``reason``
        return f"{self.binding_constraint}: {self.reason.split('; ')[0]}"

    def _record(self) -> dict:
        """``to_dict()`` is what ``flapmech optimize --drive coupled --json`` prints (SI)."""
        a, st, m = self.analysis, self.steady, self.mission
        veh = self.vehicle
        g = veh.environment.gravity_m_s2
        budget = {} if a.budget is None else {i.part: i.mass_kg for i in a.budget.items}
        hover = a.hover
        power = (hover.electrical_power_W if hover is not None else
                 (st.electrical_power_W if st is not None else math.nan))
        d = dict(
            drive="coupled", feasible=self.feasible, binding_constraint=self.binding_constraint, reason=self.reason,
            total_lift_N=None if st is None else st.total_lift_N,
            vehicle_weight_N=a.weight_N, vehicle_mass_kg=a.weight_N / g if a.budget is not None else math.nan,
            lift_to_weight=None if st is None or a.budget is None else st.total_lift_N / a.weight_N,
            mass_budget_kg=budget,
            mean_crank_speed_hz=None if st is None else st.mean_crank_speed_hz,
            speed_ripple=None if st is None else st.speed_ripple,
            gear_ratio=a.values["gear_ratio"], flywheel_inertia_kg_m2=veh.flywheel_inertia_kg_m2,
            flywheel_mass_kg=veh.flywheel_mass_kg, flywheel_radius_m=a.values["flywheel_radius_m"],
            electrical_power_W=power, full_voltage_electrical_power_W=None if st is None else st.electrical_power_W,
            hover_voltage_V=a.hover_voltage_V, flight_time_s=flight_time_s(m, power),
            flap_amplitude_deg=None if st is None else max(st.left.flap_amplitude_deg, st.right.flap_amplitude_deg),
            max_current_A=None if st is None else st.max_current_A,
            startup=m.codesign.startup, objective=m.requirements.objective,
            requirements=a.requirements, stable=None if st is None else st.stable,
            floquet_max_abs=None if st is None else st.floquet_max_abs,
            linkage=dict(self.linkage_summary),
            span_m=veh.wing.span_m, chord_m=veh.wing.chord_m,
            springs={k: getattr(veh.springs, k) for k in ("K_f1_Nm_per_rad", "K_f2_Nm_per_rad3", "K_r1_Nm_per_rad",
                                                          "K_r2_Nm_per_rad3", "K_r3_Nm_per_rad")},
            holder_inertia_kg_m2=veh.wing.holder_inertia_kg_m2,
            design_name=veh.name, mission=m.name, evaluations=self.evaluations, elapsed_s=self.elapsed_s,
            starts=[s.to_dict() for s in self.starts], message=self.message,
            power_source=m.codesign.power_source,
        )
        if a.cell is not None:  # on the battery: full charge to cutoff, and the flight
            b, f = veh.battery, a.flight
            checks = a.cell.to_dict()
            d.update(
                flight_time_s=math.nan if f is None else f.flight_time_s,
                electrical_power_W=(f.hover[0].electrical_power_W if f is not None and f.hover else power),
                battery=dict(name=b.name, capacity_mAh=b.capacity_mAh, internal_resistance_ohm=b.internal_resistance_ohm,
                             cutoff_voltage_V=b.cutoff_voltage_V, mass_kg=b.mass_kg),
                full_charge_startup_lift_to_weight=checks["full_charge_startup_lift_to_weight"],
                cutoff_startup_lift_to_weight=checks["cutoff_startup_lift_to_weight"],
                min_climb_margin=checks["min_lift_to_weight"], cutoff_state_of_charge=checks["cutoff_state_of_charge"],
                cell_checks=checks["points"], climb_margin=_climb_margin(m),
                flight=None if f is None else dict(feasible=f.feasible, message=f.message, end=f.end,
                                                   samples=len(f.hover)))
        return d

    def save(self, path) -> Path:
        """Write the vehicle TOML (``flapmech.vehicle.save_vehicle``); ``flapmech drivetrain`` reads it."""
        from flapmech.vehicle import save_vehicle

        return save_vehicle(self.vehicle, path)

    def plot(self, ax=None):
        """The operating point's revolution (``DriveTrainSteadyState.plot``: ``ax`` one Axes for the
        crank speed, three for every panel, or None); nothing is computed. Returns the Figure."""
        from flapmech.errors import InputError

        if self.steady is None:
            raise InputError("this result holds no operating point to draw", key="plot")
        return self.steady.plot(ax)


def _linkage_summary(vehicle) -> dict:
    lk = vehicle.linkage
    dfb = lk.double_fourbar()
    mu_lo, mu_hi = dfb.transmission_angle_range_rad
    return dict(crank_m=lk.right_crank_m, coupler_m=lk.right_coupler_m, rocker_m=lk.right_rocker_m,
                ground_m=dfb.right.ground_m, drive_amplitude_rad=dfb.amplitude_rad,
                harmonic_distortion=dfb.harmonic_distortion, transmission_angle_min_rad=mu_lo,
                transmission_angle_max_rad=mu_hi)


def codesign(mission: Mission | None = None, *, start: Design | None = None, scheduler: Scheduler | None = None,
             progress=None, reuse: bool = True) -> CoDesignResult:
    """Co-design wing, springs, gear ratio and flywheel on the coupled drive train (module docstring).

    Parameters
    ----------
    mission : Mission, optional
        Default :func:`default_mission` with ``actuator.drive = "coupled"``.
    start : Design, optional
        Starting wing; it also supplies what is not a design variable (as for :func:`optimize`).
    scheduler : Scheduler, optional
        Where the starts run: ``Serial()``, ``Processes(workers)``, ``LocalCluster(workers)``,
        ``Cluster(address)`` (``flapmech explore``'s schedulers); default (None) ``search.workers``
        processes forked from this one (this process alone for one start or one worker, or inside a
        pool's worker). The result is the same on each.
    progress : callable(message, fraction), optional
    reuse : bool
        Take the final check from the mission's start-up from the search's own analysis of the best
        candidate where the search solved it from that start-up (``startup = "rest"``), and build
        the candidates without laying their parts out on drawing sheets (which no requirement
        reads). False does both: each candidate's parts on sheets as ``flapmech build`` draws them,
        the best solved again (the same numbers, one candidate's work more and every candidate's
        sheets).
    """
    return submit_codesign(mission, start=start, scheduler=scheduler, progress=progress, reuse=reuse).result()


def submit_codesign(mission: Mission | None = None, *, start: Design | None = None,
                    scheduler: Scheduler | None = None, progress=None, reuse: bool = True,
                    workers: int | None = None) -> "PendingCoDesign":
    """:func:`codesign` with its starts submitted and not waited for: the caller goes on with other
    work while they run on ``scheduler`` (on ``Serial()`` they run here, before this returns);
    :meth:`PendingCoDesign.result` waits for them and finishes the co-design. Arguments as
    :func:`codesign`'s; ``workers``: the forked processes of the default scheduler (default the
    mission's ``search.workers``, at most one a start)."""
    t0 = time.perf_counter()
    mission = default_mission().replace(actuator=dict(drive="coupled")) if mission is None else mission
    p = CoupledProblem.create(mission, start)
    points = start_points(p, mission.codesign.starts or mission.search.starts, mission.search.seed)
    if progress:
        progress(f"{len(points)} starts of at most {mission.codesign.max_evaluations} coupled operating points", 0.05)
    calls = [(mission, start, i, v, p.linkage, not reuse) for i, v in enumerate(points)]
    n = mission.search.workers if workers is None else workers
    pool = (_forked_pool(min(n, len(calls))) if scheduler is None
            else open_backend(as_scheduler(scheduler)))
    if pool is None:  # one worker: here, one start after another
        pool = Serial().open()
    try:
        futures = [pool.submit(tuple(args), fn=run_start) for args in calls]
    except BaseException:
        pool.close(cancel=True)
        raise
    return PendingCoDesign(p, futures, pool, t0, reuse, progress)


def _forked_pool(workers: int):
    """The study schedulers' ``ProcessBackend`` of ``workers`` forked processes (they inherit the
    compiled kernels), or None for one worker, inside a pool's (daemonic) worker, or without fork."""
    import multiprocessing as mp

    if workers <= 1 or mp.current_process().daemon:
        return None
    try:
        return ProcessBackend(workers, start="fork")
    except (ValueError, OSError):
        return None


@dataclass
class PendingCoDesign:
    """A co-design whose starts are running (:func:`submit_codesign`)."""

    problem: CoupledProblem
    futures: list
    pool: object  # the scheduler's backend the starts were submitted to
    t0: float
    reuse: bool = True
    progress: object = None
    _result: "CoDesignResult | None" = field(default=None, repr=False)

    def result(self) -> "CoDesignResult":
        """Wait for the starts (outcomes in start order, whichever finished first) and finish: the
        best start checked from the mission's start-up, judged (module docstring, step 3)."""
        if self._result is None:
            try:
                outcomes = [f.result() for f in self.futures]
            finally:
                self.pool.close()
            self._result = _finish(self.problem, outcomes, self.t0, self.reuse, self.progress)
        return self._result

    def cancel(self) -> None:
        """Stop the starts not yet finished and release the workers (no result follows)."""
        if self._result is None:
            self.pool.close(cancel=True)


def _finish(p: CoupledProblem, outcomes: list, t0: float, reuse: bool, progress) -> "CoDesignResult":
    mission = p.mission
    order = sorted(outcomes, key=lambda o: (not o.feasible, o.objective if o.feasible else o.violation))
    if progress:
        progress("checking the best start from the mission's start-up", 0.9)
    result = None
    for o in order:  # the best start that still meets every requirement at full resolution
        a = final_analysis(p, o.values, searched=o.analysis if reuse else None, sheets=not reuse)
        result = result or a
        if a.ok and violation(a) == 0.0 and (a.flight is None or a.flight.feasible):
            result = a
            break
        if not o.feasible:
            break
    feasible, binding, reason = judge(p, result)
    name = f"{mission.name}-coupled"
    vehicle = (result.vehicle if result.vehicle is not None else p.vehicle(p.start_values())).replace(name=name)
    return CoDesignResult(vehicle=vehicle, mission=mission, analysis=result, feasible=feasible,
                          binding_constraint=binding, reason=reason, linkage_summary=_linkage_summary(vehicle),
                          starts=outcomes,
                          evaluations=sum(o.evaluations for o in outcomes), elapsed_s=time.perf_counter() - t0)


def final_analysis(p: CoupledProblem, values: dict, searched: CoupledAnalysis | None = None,
                   sheets: bool = False) -> CoupledAnalysis:
    """``values`` from the mission's own start-up (the ramp itself for ``startup = "ramp"``), its
    wing part driven at the operating point's crank speed (what the wing commands read). On the
    battery the hovering flight from full charge to cutoff is flown too
    (:func:`flapmech.solvers.drivetrain.hover_flight`, holding lift_margin x the built weight).

    ``searched``: the search's analysis of ``values``; for ``startup = "rest"`` the search solved
    from that start-up already, and the check is a copy of it (the same solve, not repeated).
    ``sheets``: as :func:`coupled.analyse`'s, for a check solved again."""
    from dataclasses import replace

    from flapmech.solvers.drivetrain import hover_flight

    rest = p.mission.codesign.startup == "rest"
    # with requirements.min_yield the search built its candidates at the tolerance corner; the check
    # is the nominal vehicle
    nominal = p.mission.requirements.min_yield == 0
    if searched is not None and rest and nominal and searched.values == values:
        a = replace(searched)
    else:
        a = analyse(replace(p, yield_corner=None, yield_corner_u=None), values, start="rest" if rest else "ramp",
                    sheets=sheets)
    if a.ok:
        a.vehicle = p.vehicle(values, frequency_hz=a.steady.mean_crank_speed_hz)
        if p.on_battery and violation(a) == 0.0:
            a.flight = hover_flight(a.vehicle, p.mission.requirements.lift_margin * a.weight_N, initial=a.steady)
    return a


#: Why each requirement matters, for the one-line reason.
_WHAT = dict(linkage="crank-rocker four-bars with the transmission angle within the limits",
             operating_point="a periodic operating point from the start-up",
             stability="a stable operating point (Floquet multipliers inside the unit circle)",
             lift="total lift >= margin x weight", speed_ripple="crank-speed ripple <= the limit",
             amplitude="flap amplitude <= the limit", current="peak motor current <= the motor's limit",
             rotation="the wing reaches and rests on the lock", bearing_stress="pin bearing stress <= the limit",
             hover="full-throttle lift >= margin x weight on the branch it flies on, full charge to cutoff",
             startup_cutoff="switched on at cutoff, the start-up reaches a branch lifting >= margin x weight",
             climb="full-throttle lift / weight >= codesign.climb_margin at every state of charge checked",
             flight="hovers from full charge to cutoff (hover_flight)",
             springs="flapmech build makes every spring from its catalogue (a cubic term within a linear part's "
                     "tolerance)",
             **{"yield": "built at the tolerance corner of requirements.min_yield, lift >= margin x weight"})

#: What would relax each requirement, for the reason of an infeasible mission.
_RELAX = dict(
    linkage="relax: wider bounds.linkage_crank_m / linkage_rocker_m or a smaller codesign.transmission_angle_min_rad",
    operating_point="relax: codesign.startup = 'ramp' or wider bounds.gear_ratio / flywheel_radius_m",
    stability="relax: wider bounds.flywheel_radius_m or bounds.gear_ratio",
    lift="relax: a lower requirements.lift_margin or payload, wider bounds.span_m, or codesign.startup = 'ramp' "
         "(a soft start that stays on the resonant branch at full charge)",
    speed_ripple="relax: a larger codesign.max_speed_ripple or bounds.flywheel_radius_m",
    amplitude="relax: a larger requirements.max_flap_amplitude_rad",
    current="relax: a motor with a higher current limit",
    rotation="relax: a smaller requirements.min_lock_fraction or a larger rotation_tolerance_rad",
    bearing_stress="relax: a larger codesign.pin_diameter_m or link_thickness_m",
    hover="relax: a cell that holds its voltage to cutoff (battery.ocv_table, less internal_resistance_ohm), "
          "a lower requirements.lift_margin, or wider bounds.span_m / gear_ratio",
    startup_cutoff="relax: a cell that holds its voltage to cutoff (battery.ocv_table, less "
                   "internal_resistance_ohm) or a lower requirements.lift_margin",
    climb="relax: a lower codesign.climb_margin, a cell that holds its voltage to cutoff (battery.ocv_table, less "
          "internal_resistance_ohm), or wider bounds.span_m / gear_ratio",
    flight="relax: as for hover; the flight's own line says at which state of charge it fails",
    springs="relax: bounds.K_f2_Nm_per_rad3 / K_r2_Nm_per_rad3 nearer 0 (linear springs)",
    **{"yield": "relax: a smaller requirements.min_yield, tighter build tolerances, or wider bounds.span_m / "
                "gear_ratio (more lift to spare)"})


def _climb_margin(mission: Mission) -> float:
    cm = mission.codesign.climb_margin
    return mission.requirements.lift_margin if cm is None else cm


def _cell_details(p: CoupledProblem, a: CoupledAnalysis) -> dict:
    """The battery requirements' numbers, for the one-line reason."""
    if a.cell is None:
        return {}
    w, checks = a.weight_N, a.cell
    worst = min(checks.points, key=lambda q: q.lift_N)
    flown = min(checks.flown, key=lambda q: q.lift_N)
    return dict(
        hover=f"full-throttle lift {flown.lift_N / w:.3f} x weight at state of charge {flown.state_of_charge:.3g}",
        startup_cutoff=f"switched on at cutoff (state of charge {checks.cutoff_state_of_charge:.3g}) it lifts "
                       f"{checks.cutoff_start.lift_N / w:.3f} x weight",
        climb=f"least full-throttle lift / weight {worst.lift_N / w:.3f} ({worst.how} at state of charge "
              f"{worst.state_of_charge:.3g}) vs climb margin {_climb_margin(p.mission):g}")


def judge(p: CoupledProblem, a: CoupledAnalysis) -> tuple[bool, str, str]:
    """(feasible, binding requirement, one-line reason)."""
    if not a.ok:
        key = "linkage" if a.requirements.get("linkage", 0.0) < 0 else "operating_point"
        return False, key, f"the best candidate fails: {_WHAT[key]}: {a.message}; {_RELAX[key]}"
    c = constraint_vector(a)
    k = int(np.argmin(c))
    name = a.names[k]
    st, m = a.steady, p.mission
    detail = dict(lift=f"lift {1e3 * st.total_lift_N:.1f} mN vs {m.requirements.lift_margin:g} x weight "
                       f"{1e3 * a.weight_N:.1f} mN",
                  speed_ripple=f"ripple {100 * st.speed_ripple:.1f} % (limit {100 * m.codesign.max_speed_ripple:g} %)",
                  amplitude=f"flap amplitude {max(st.left.flap_amplitude_deg, st.right.flap_amplitude_deg):.1f} deg",
                  current=f"peak current {st.max_current_A:.3f} A",
                  stability=f"largest |Floquet multiplier| {st.floquet_max_abs:.3g}",
                  **_cell_details(p, a)).get(name, f"margin {c[k]:+.3g}")
    if c[k] < 0.0:
        others = [n for n, v in zip(a.names, c) if v < 0.0 and n != name]
        also = f"; also short: {', '.join(others)}" if others else ""
        return False, name, f"{_WHAT[name]} fails: {detail}; {_RELAX[name]}{also}"
    if not a.package.feasible:
        return False, "build", "; ".join(a.package.problems)
    if a.flight is not None and not a.flight.feasible:
        return False, "flight", f"{_WHAT['flight']} fails: {a.flight.message}; {_RELAX['flight']}"
    u = p.u_of(a.values)
    at = [f"{n} at its {'upper' if u[i] > 0.5 else 'lower'} bound" for i, n in enumerate(p.free)
          if min(u[i], 1.0 - u[i]) < 1e-3]
    return True, name, (f"closest requirement: {_WHAT[name]} ({detail}, margin {c[k]:+.3g})"
                        + (f"; {', '.join(at)}" if at else ""))
