"""Report section: the ideal-drive design against the co-designed vehicle.

The paper's optimizer (``flapmech optimize --drive ideal``) designs the wing for an ideal drive: a
sinusoid at a constant crank speed. Its design is put on a vehicle (:func:`vehicle_for_design`:
the template's motor, linkage and supply, no flywheel) and, like the co-designed vehicle
(``flapmech.optimize.codesign``), solved on the coupled drive train
(``flapmech.drivetrain_steady_state``) switched on from rest; the ideal design also at its
resonant operating point, the one it was designed for. The lift each really gives is held
against the weight of its built mass budget (:func:`vehicle_mass_budget`, the co-design's own
weighing: the parts ``flapmech build`` sizes for the vehicle's design operating point, plus
the flywheel).

Entry points: :func:`compare_ideal_and_codesigned` (the numbers, a :class:`CodesignComparison`),
:func:`codesign_section` (a section of any report page from two vehicles) and
:func:`step_codesign` (the step of ``flapmech reproduce``, on :func:`default_codesign`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from flapmech.build.budget import vehicle_mass_budget
from flapmech.report.html import esc
from flapmech.results import Result, draw_panels, jsonable
from flapmech.solvers.drivetrain import DriveTrainShooting, drivetrain_steady_state, start_from

#: The cases of the comparison: (key, start, which vehicle, label).
CASES = (("ideal_from_rest", "rest", "ideal", "ideal-drive design, from rest"),
         ("ideal_resonant", "resonant", "ideal", "ideal-drive design, at its resonance"),
         ("codesigned_from_rest", "rest", "codesigned", "co-designed vehicle, from rest"))


def vehicle_for_design(design, template_vehicle=None):
    """The vehicle that flies ``design`` (a :class:`~flapmech.design.Design`, e.g. an ideal-drive
    optimizer's): its wing sections (environment, wing, springs, drive, aero) on
    ``template_vehicle``'s motor, gear ratio, supply, linkage and start-up, without a flywheel
    (the ideal drive needs none). Default template :func:`~flapmech.vehicle.default_vehicle`.
    The linkage's rocker amplitude replaces ``drive.amplitude_rad`` on the drive train."""
    from flapmech.design import SECTIONS
    from flapmech.vehicle import Flywheel, default_vehicle

    template = default_vehicle() if template_vehicle is None else template_vehicle
    return template.replace(name=design.name, flywheel=Flywheel(), **{s: getattr(design, s) for s in SECTIONS})


def vehicle_weight_N(vehicle, mission=None, steady=None) -> float:
    """Weight (N) of :func:`vehicle_mass_budget`, the parts sized at ``steady`` (default the
    vehicle's own start-up, ``drivetrain_steady_state(vehicle)``); NaN if a mass is unknown."""
    steady = drivetrain_steady_state(vehicle) if steady is None else steady
    return vehicle_mass_budget(vehicle, steady, mission)[0].weight_N(vehicle.environment.gravity_m_s2)


@dataclass(frozen=True)
class VehicleOperatingPoint:
    """One vehicle at one operating point of the coupled drive train (SI).

    ``steady`` is the :class:`~flapmech.solvers.drivetrain.DriveTrainSteadyState`; ``budget`` the
    :class:`~flapmech.build.mass.MassBudget` the weight comes from and ``package`` the build
    package its parts come from, sized for the vehicle's design operating point (``sized_at``:
    "resonant" for the ideal-drive design, "rest" for the co-designed vehicle).
    """

    key: str
    label: str
    vehicle: object
    steady: object
    budget: object
    package: object
    sized_at: str

    @property
    def weight_N(self) -> float:
        return self.budget.weight_N(self.vehicle.environment.gravity_m_s2)

    @property
    def lift_to_weight(self) -> float:
        return self.steady.total_lift_N / self.weight_N

    @property
    def flap_amplitude_deg(self) -> float:
        return max(self.steady.left.flap_amplitude_deg, self.steady.right.flap_amplitude_deg)

    def to_dict(self) -> dict:
        s = self.steady
        return dict(vehicle=self.vehicle.name, start=s.start, converged=bool(s.converged), stable=bool(s.stable),
                    mean_crank_speed_hz=s.mean_crank_speed_hz, total_lift_N=s.total_lift_N,
                    vehicle_weight_N=self.weight_N, lift_to_weight=self.lift_to_weight, speed_ripple=s.speed_ripple,
                    flap_amplitude_deg=self.flap_amplitude_deg, electrical_power_W=s.electrical_power_W,
                    max_current_A=s.max_current_A, gear_ratio=s.motor.gear_ratio,
                    flywheel_inertia_kg_m2=self.vehicle.flywheel_inertia_kg_m2,
                    flywheel_mass_kg=self.vehicle.flywheel_mass_kg, buildable=bool(self.package.feasible),
                    parts_sized_at=self.sized_at, mass_budget_kg={i.part: i.mass_kg for i in self.budget.items})


@dataclass(frozen=True, repr=False)
class CodesignComparison(Result):
    """The ideal-drive design and the co-designed vehicle on the coupled drive train: one
    :class:`VehicleOperatingPoint` per case of :data:`CASES`, in that order. ``converged``: every
    case's periodic solve converged."""

    points: tuple

    def __getitem__(self, key: str) -> VehicleOperatingPoint:
        return next(p for p in self.points if p.key == key)

    @property
    def converged(self) -> bool:
        return all(bool(p.steady.converged) for p in self.points)

    @property
    def message(self) -> str:
        return "; ".join(f"{p.key}: {p.steady.message}" for p in self.points)

    def _repr_figures(self) -> dict:
        return {f"{p.key}_lift_to_weight": p.lift_to_weight for p in self.points}

    def _repr_message(self) -> str:
        return ", ".join(f"{p.key} {'converged' if p.steady.converged else 'NOT converged'}" for p in self.points)

    def to_dict(self) -> dict:
        """Each case's operating point, weight and build (SI), keyed by case."""
        return jsonable({p.key: p.to_dict() for p in self.points})

    def plot(self, ax=None):
        """Crank speed (the main panel) and total lift of both wings over one revolution, each case
        against the crank angle, with each vehicle's weight; ``ax`` one Axes (the main panel), two
        (every panel), or None for a new Figure. Never computes. Returns the Figure."""
        from flapmech.style import legend_outside

        styles = {"ideal_from_rest": dict(color="C3", ls="-"), "ideal_resonant": dict(color="C3", ls=":"),
                  "codesigned_from_rest": dict(color="C0", ls="-")}

        def angle(s):
            return np.append(np.degrees(s.crank_angle_rad), 360.0)

        def crank_speed(ax_w):
            for p in self.points:
                s = p.steady
                ax_w.plot(angle(s), np.append(s.crank_speed_rad_s, s.crank_speed_rad_s[0]) / (2 * np.pi), lw=1.6,
                          **styles.get(p.key, {}),
                          label=f"{p.label}: {s.mean_crank_speed_hz:.3g} Hz, ripple {100 * s.speed_ripple:.3g} %"
                                + ("" if s.converged else " (NOT converged)"))
            ax_w.set_ylabel("crank speed (Hz)")
            legend_outside(ax_w)

        def lift(ax_l):
            for p in self.points:
                s = p.steady
                total = s.lift_left_N + s.lift_right_N
                ax_l.plot(angle(s), 1e3 * np.append(total, total[0]), lw=1.6, **styles.get(p.key, {}),
                          label=f"{p.label}: mean {1e3 * s.total_lift_N:.3g} mN, L/W {p.lift_to_weight:.2f}")
            drawn = set()
            for p in self.points:  # one weight line per vehicle, named in the legend (the two lie close)
                st = styles.get(p.key, {})
                if p.vehicle.name not in drawn and math.isfinite(p.weight_N):
                    drawn.add(p.vehicle.name)
                    who = "co-designed vehicle" if p.key.startswith("codesigned") else "ideal-drive design's vehicle"
                    ax_l.axhline(1e3 * p.weight_N, color=st.get("color", "k"), lw=0.9, ls="--",
                                 label=f"weight of the {who}: {1e3 * p.weight_N:.3g} mN")
            ax_l.set_ylabel("lift, both wings (mN)")
            legend_outside(ax_l)

        fig, axes = draw_panels(ax, (crank_speed, lift), figsize=(8.5, 6), sharex=True)
        axes[-1].set_xlabel("crank angle (deg)")
        axes[-1].set_xlim(0.0, 360.0)
        axes[-1].set_xticks(np.arange(0, 361, 60))
        fig.suptitle("Ideal-drive design vs co-designed vehicle on the coupled drive train", fontsize=11)
        return fig


def compare_ideal_and_codesigned(ideal_vehicle, codesigned_vehicle, *, mission=None,
                                 samples: int = 720) -> CodesignComparison:
    """Solve both vehicles on the coupled drive train from rest, and the ideal one at its resonance.

    Parameters
    ----------
    ideal_vehicle, codesigned_vehicle : flapmech.vehicle.Vehicle
        The ideal-drive optimizer's design on a vehicle (:func:`vehicle_for_design`) and the
        co-design's vehicle (``CoDesignResult.vehicle``). Each vehicle's own ``[startup]`` is
        overridden by the case's start.
    mission : Mission, optional
        Whose components and build rules weigh both (:func:`vehicle_mass_budget`; default the
        paper's mission). The ideal-drive design's parts are sized for its resonant operating
        point (what it was designed for), the co-designed vehicle's for the one it reaches from rest.
    samples : int
        Time-history samples over each revolution.
    """
    from flapmech.errors import InputError
    from flapmech.vehicle import Vehicle

    for name, v in (("ideal_vehicle", ideal_vehicle), ("codesigned_vehicle", codesigned_vehicle)):
        if not isinstance(v, Vehicle):
            raise InputError(f"must be a Vehicle, got {type(v).__name__}", key=name)
    vehicles = {"ideal": ideal_vehicle, "codesigned": codesigned_vehicle}
    steady = {key: drivetrain_steady_state(vehicles[which],
                                           start=start_from(start, vehicles[which].startup.ramp_s),
                                           method=DriveTrainShooting(samples=samples))
              for key, start, which, _ in CASES}
    sized_at = {"ideal": "ideal_resonant", "codesigned": "codesigned_from_rest"}
    built = {which: vehicle_mass_budget(v, steady[sized_at[which]], mission) for which, v in vehicles.items()}
    points = tuple(VehicleOperatingPoint(key, label, vehicles[which], steady[key], *built[which],
                                         sized_at=steady[sized_at[which]].start)
                   for key, start, which, label in CASES)
    return CodesignComparison(points)


def codesign_section(page, save, ideal_vehicle, codesigned_vehicle, *, mission=None, note_html: str | None = None,
                     key: str = "codesign"):
    """The section "ideal-drive design vs co-designed vehicle" on ``page`` (a report ``Page``):
    a table of the three cases of :func:`compare_ideal_and_codesigned` side by side and a figure
    (:meth:`CodesignComparison.plot`, written by ``save(fig, name) -> png path``). ``note_html``: a
    note shown under the introduction (e.g. how the co-design ended). Every number goes into the
    page's summary under ``key``. Returns (the section, the comparison)."""
    cmp = compare_ideal_and_codesigned(ideal_vehicle, codesigned_vehicle, mission=mission)
    sec = page.section("Ideal-drive design vs co-designed vehicle (beyond the paper)", "codesign")
    ideal, resonant, co = cmp["ideal_from_rest"], cmp["ideal_resonant"], cmp["codesigned_from_rest"]
    sec.p(f"The paper designs the wing for an ideal drive: a sinusoid at a constant crank speed. Its optimized "
          f"design <code>{esc(ideal_vehicle.name)}</code> is put here on the coupled drive train (motor, gearbox, "
          "double four-bar and both wings, the crank speed a state) with the embedded vehicle's motor, gear ratio "
          "and linkage and no flywheel, and switched on from rest at full voltage; also shown at the resonant "
          "operating point it was designed for, which a start from rest need not reach. The co-designed vehicle "
          f"<code>{esc(codesigned_vehicle.name)}</code> (wing, springs, gear ratio, flywheel and buildable linkage "
          "designed together on the coupled drive train, <code>flapmech optimize --drive coupled</code>) is "
          "switched on the same way. Each vehicle is weighed as built: the mission's motor, gearbox, battery and "
          "control, the links, plate, pins and springs <code>flapmech build</code> sizes for its design operating "
          "point (the ideal-drive design's resonance; the co-designed vehicle's point from rest), its wings and "
          "its flywheel.")
    if note_html:
        sec.note(note_html)
    data = {p.key: p.to_dict() for p in cmp.points}
    rows = []

    def num(p, name, unit="", scale=1.0, sig=3):
        return page.num(f"{key}.{p.key}.{name}", data[p.key][name], unit, scale=scale, sig=sig)

    def row(label, name, unit="", scale=1.0, sig=3):
        rows.append([label] + [num(p, name, unit, scale, sig) for p in cmp.points])

    rows.append(["start-up"] + [num(p, "start") for p in cmp.points])
    rows.append(["periodic orbit found / stable"] + [f"{num(p, 'converged')} / {num(p, 'stable')}"
                                                     for p in cmp.points])
    row("mean crank speed", "mean_crank_speed_hz", "Hz")
    row("total lift, both wings", "total_lift_N", "mN", 1e3)
    row("vehicle weight (built mass budget)", "vehicle_weight_N", "mN", 1e3)
    row("lift / weight", "lift_to_weight")
    row("crank-speed ripple", "speed_ripple", "%", 100)
    row("flap amplitude max |&theta;|", "flap_amplitude_deg", "deg")
    row("electrical power", "electrical_power_W", "W")
    row("peak motor current", "max_current_A", "A")
    row("gear ratio", "gear_ratio", "", sig=4)
    row("flywheel inertia (motor shaft)", "flywheel_inertia_kg_m2", "kg*m**2")
    rows.append(["flywheel mass"] + ["not given" if math.isnan(data[p.key]["flywheel_mass_kg"])
                                     else num(p, "flywheel_mass_kg", "g", 1e3) for p in cmp.points])
    rows.append(["parts sized at / buildable"] + [f"{num(p, 'parts_sized_at')} / {num(p, 'buildable')}"
                                                  for p in cmp.points])
    for p in cmp.points:
        page.store(f"{key}.{p.key}.mass_budget_kg", data[p.key]["mass_budget_kg"])
    sec.table(["", *[p.label for p in cmp.points]], rows,
              caption="Each vehicle on the coupled drive train (<code>flapmech drivetrain VEHICLE</code>), "
                      "the periodic operating point reached from the start-up named")
    lifts = "lifts" if ideal.lift_to_weight >= 1.0 else "<b>does not lift</b>"
    f_rest, f_res = ideal.steady.mean_crank_speed_hz, resonant.steady.mean_crank_speed_hz
    where = (f"settles at {num(ideal, 'mean_crank_speed_hz', 'Hz')}, not at its resonant operating point "
             f"({num(resonant, 'mean_crank_speed_hz', 'Hz')})" if abs(f_rest / f_res - 1.0) > 0.05 else
             f"reaches its resonant operating point ({num(ideal, 'mean_crank_speed_hz', 'Hz')})")
    sec.p(f"Switched on from rest, the ideal-drive design {where} and {lifts} its vehicle: "
          f"{num(ideal, 'total_lift_N', 'mN', 1e3)}, lift / weight {num(ideal, 'lift_to_weight')}. At its "
          f"resonance the same wings give {num(resonant, 'total_lift_N', 'mN', 1e3)} with "
          f"{num(resonant, 'speed_ripple', '%', 100)} crank-speed ripple. The co-designed vehicle from rest "
          f"gives {num(co, 'total_lift_N', 'mN', 1e3)}, lift / weight {num(co, 'lift_to_weight')}, "
          f"ripple {num(co, 'speed_ripple', '%', 100)}. Why a vehicle has two stable operating points at one voltage "
          "and which one a start from rest reaches: docs/paper-discrepancies.md, item 15.")
    png = save(cmp.plot(), "codesign-drivetrain")
    sec.figure(png, "Crank speed and lift of both wings over one crank revolution of each operating point; "
               "dashed: each vehicle's weight.", "crank speed and lift against crank angle for each vehicle")
    return sec, cmp


#: The flywheel radius range (m) of the reproduction's 3.3 V co-design: at 3.3 V its optimum needs
#: 11.9 mm, and docs/codesign.md ("At the paper's 3.3 V") gives the vehicle found within it.
PAPER_FLYWHEEL_RADIUS_M = (0.0, 12e-3)


def paper_codesign_mission():
    """The default mission co-designed at the paper's fixed 3.3 V (``codesign.power_source =
    "supply"``), 4 starts of at most 160 operating points, the flywheel within
    :data:`PAPER_FLYWHEEL_RADIUS_M`."""
    from flapmech.optimize import default_mission

    m = default_mission()
    return m.replace(actuator=dict(drive="coupled"),
                     codesign=dict(power_source="supply", starts=4, max_evaluations=160),
                     bounds={**m.bounds.ranges, "flywheel_radius_m": PAPER_FLYWHEEL_RADIUS_M})


def submit_default_codesign():
    """:func:`default_codesign`'s search submitted to its worker processes and not waited for
    (``optimize.codesign.submit_codesign``), one forked process a start: ``flapmech reproduce``
    starts it first and writes the other sections while it runs. Returns the ``PendingCoDesign``."""
    from flapmech.optimize.codesign import submit_codesign

    m = paper_codesign_mission()
    # the starts take 80-160 candidates each: on two workers the two longest can fall on one and
    # end the report alone; one process a start shares the cores with the report's other work
    return submit_codesign(m, workers=m.codesign.starts)


@lru_cache(maxsize=1)
def default_codesign():
    """The co-design of :func:`paper_codesign_mission` (4 starts of at most 160 candidates, one
    forked process a start), computed once per process: the co-designed vehicle of
    ``flapmech reproduce``, which runs every vehicle at the paper's voltage (the battery's co-design
    is ``flapmech optimize --drive coupled``, docs/codesign.md)."""
    return submit_default_codesign().result()


def step_codesign(run) -> None:
    """``flapmech reproduce``'s step: the peak-power ideal-drive design on the default vehicle vs the
    co-design of the default mission (:func:`default_codesign`)."""
    from flapmech.vehicle import default_vehicle

    ideal = run.optimized().get("peak-power")
    pending = run.cache.pop("codesign", None)  # submitted when the run began (reproduce)
    if ideal is None:  # a report on a user's design has no optimized design to compare
        if pending is not None:
            pending.cancel()
        return
    run.say("co-designing the vehicle on the coupled drive train (the default mission at 3.3 V)")
    result = default_codesign() if pending is None else pending.result()
    page = run.page
    note = (f"The co-design (<code>flapmech optimize --drive coupled</code>, {result.evaluations} operating points "
            f"in {len(result.starts)} starts): "
            f"{page.num('codesign.result.feasible', bool(result.feasible))}, binding requirement "
            f"<code>{page.num('codesign.result.binding_constraint', result.binding_constraint)}</code> "
            f"({esc(result.reason)}).")
    page.store("codesign.result.reason", result.reason)
    codesign_section(page, run.save, vehicle_for_design(ideal, default_vehicle()), result.vehicle,
                     mission=result.mission, note_html=note)
