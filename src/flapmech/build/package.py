"""``build_vehicle``: from a design or a vehicle to the parts a builder makes, and ``write_package`` to files.

The coupled drive train's periodic steady state (``flapmech.actuator.drivetrain``) gives every
load: the largest deflection and torque of each spring and the forces in the linkage. From them
the springs are chosen from the catalogue (:mod:`flapmech.build.springs`), the links are checked
(web between the holes, bearing stress, pin shear), the fittings are sized (wing holders to the
design's J_h, crank shaft, motor mount, the vehicle's flywheel, flexure clamps:
:mod:`flapmech.build.fittings`), every part is drawn (:mod:`flapmech.build.drawings`, on the
sheets of :mod:`flapmech.build.sheets`) and weighed into the mass budget (:mod:`flapmech.build.mass`).
A vehicle is built as it is: its motor and gear ratio, its four-bar, its flywheel, at the operating
point its start-up reaches (``flapmech.drivetrain_steady_state(vehicle)``).

Files of the package (``write_package``, into a temporary folder beside ``out`` and moved into
place only when every file is written): ``bom.csv``, ``parts.dxf``, ``parts.svg``, ``parts.pdf``,
``mission-built.toml`` (the mission with the built parts' masses in its budget, for ``flapmech
optimize --mission``), ``loads.png`` and ``loads.svg`` (every load over one revolution) and
``build.html`` (the build page of the report) and ``build.json`` (what ``flapmech build --json`` prints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from flapmech.build.drawings import DrawingTolerances, Part, leaf_part, parts
from flapmech.build.fittings import clamp_parts, flywheel_parts, holder_parts, motor_mount, shaft_parts
from flapmech.build.loads import LinkageLoads, array_law, linkage_loads, rocker_torques
from flapmech.build.mass import MassBudget, MassItem, built_budget, mission_budget, mission_with_budget
from flapmech.build.sheets import compose, inputs_issue, write_dxf, write_pdf, write_svg
from flapmech.build.materials import material
from flapmech.build.springs import SpringDuty, SpringRules, design_spring
from flapmech.errors import InputError, check_range
from flapmech.results import Result, jsonable

__all__ = ["BuildPackage", "BuildRules", "LinkDesign", "build_vehicle", "prepare_out", "spring_duties", "write_package"]

FILES = ("bom.csv", "parts.dxf", "parts.svg", "parts.pdf", "mission-built.toml", "loads.png", "loads.svg",
         "build.html", "build-summary.json", "build.json")


@dataclass(frozen=True)
class BuildRules:
    """Choices of the build that the design does not make (SI).

    Attributes
    ----------
    pin_diameter_m, shaft_diameter_m : float
        Link pins (A, B, O4) and the crank shaft (O2).
    link_thickness_m : float
        Thickness of the link plates and the ground plate.
    link_width_factor : float
        Link width / largest hole it carries.
    min_web_m : float
        Least material between two holes of a link.
    plate_margin_m : float
        Ground plate material around each pivot hole.
    structure_material, pin_material : str
        Catalogue keys of the plates and the pins.
    springs : SpringRules
    tolerances : DrawingTolerances
        The fits and tolerances the drawings state.
    fittings : bool
        Make and weigh the fittings (wing holders, crank shaft, motor mount, flywheel hub, flexure
        clamps) besides the linkage, plate, pins and springs.
    holder_material, collar_material : str
        Catalogue keys of the wing holder's tube and of its collar.
    holder_wall_m, holder_length_fraction, collar_length_m : float
        The holder tube's wall, its length as a fraction of the wing's tip radius, the collar's length.
    gear_width_m, shaft_end_m : float
        The gearbox's output gear on the crank shaft, and the shaft beyond its outer parts.
    motor_diameter_m, motor_shaft_diameter_m, gear_centre_distance_m : float
        The motor's can and shaft, and the distance from the motor's axis to the crank shaft's.
    screw_clearance_m : float
        Holes for the M1 screws (ISO 273 medium: 1.2 mm).
    clamp_thickness_m : float
        The flexure clamps' plates (of ``structure_material``).
    hub_diameter_m, hub_length_m : float
        The flywheel's hub on the motor shaft.
    """

    pin_diameter_m: float = 0.5e-3
    shaft_diameter_m: float = 0.8e-3
    link_thickness_m: float = 1.0e-3
    link_width_factor: float = 3.0
    min_web_m: float = 0.3e-3
    plate_margin_m: float = 1.5e-3
    structure_material: str = "carbon_fibre_plate"
    pin_material: str = "steel_pin"
    springs: SpringRules = field(default_factory=SpringRules)
    tolerances: DrawingTolerances = field(default_factory=DrawingTolerances)
    fittings: bool = True
    holder_material: str = "carbon_fibre_tube"
    collar_material: str = "brass"
    holder_wall_m: float = 0.3e-3
    holder_length_fraction: float = 0.5
    collar_length_m: float = 3.0e-3
    gear_width_m: float = 2.0e-3
    shaft_end_m: float = 0.5e-3
    motor_diameter_m: float = 6.0e-3
    motor_shaft_diameter_m: float = 1.0e-3
    gear_centre_distance_m: float = 4.0e-3
    screw_clearance_m: float = 1.2e-3
    clamp_thickness_m: float = 0.5e-3
    hub_diameter_m: float = 3.0e-3
    hub_length_m: float = 2.0e-3

    def __post_init__(self):
        for name in ("pin_diameter_m", "shaft_diameter_m", "link_thickness_m", "plate_margin_m", "holder_wall_m",
                     "collar_length_m", "gear_width_m", "motor_diameter_m", "motor_shaft_diameter_m",
                     "gear_centre_distance_m", "screw_clearance_m", "hub_diameter_m", "hub_length_m",
                     "clamp_thickness_m"):
            check_range(getattr(self, name), name, 0.0, 0.1, lo_open=True, unit="m")
        check_range(self.min_web_m, "min_web_m", 0.0, 0.1, unit="m")
        check_range(self.link_width_factor, "link_width_factor", 1.0, 20.0, lo_open=True)
        check_range(self.shaft_end_m, "shaft_end_m", 0.0, 0.1, unit="m")
        check_range(self.holder_length_fraction, "holder_length_fraction", 0.0, 1.0, lo_open=True)
        for key in (self.structure_material, self.pin_material, self.holder_material, self.collar_material):
            material(key)


@dataclass(frozen=True)
class LinkDesign:
    """One link of the double four-bar (two of each, equal on both sides), checked (SI)."""

    name: str
    length_m: float
    pin_diameter_m: float
    hole_diameters_m: tuple  # at its two pin centres (the crank's first hole is the shaft's)
    max_force_N: float
    web_m: float
    bearing_stress_Pa: float
    allowable_bearing_Pa: float
    shear_stress_Pa: float
    allowable_shear_Pa: float
    mass_kg: float
    quantity: int
    feasible: bool
    message: str

    @property
    def bearing_margin(self) -> float:
        return self.allowable_bearing_Pa / self.bearing_stress_Pa if self.bearing_stress_Pa > 0 else math.inf

    @property
    def shear_margin(self) -> float:
        return self.allowable_shear_Pa / self.shear_stress_Pa if self.shear_stress_Pa > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        d = dict(self.__dict__)
        d.update(hole_diameters_m=list(self.hole_diameters_m), bearing_margin=self.bearing_margin,
                 shear_margin=self.shear_margin)
        return d


@dataclass(frozen=True, eq=False, repr=False)
class BuildPackage(Result):
    """Everything ``flapmech build`` makes of one design (SI).

    Attributes
    ----------
    design, mission, steady, linkage
        The inputs: the design, the mission (vehicle masses), the coupled steady state and its
        double four-bar.
    loads : LinkageLoads
    springs : tuple of SpringDesign
        Flapping spring, rotation spring, lock stop.
    links : tuple of LinkDesign
        Crank, coupler, rocker.
    parts : tuple of Part
        Every drawn part (mm, in its own frame).
    sheets : tuple of Sheet
        The drawing sheets (:func:`flapmech.build.sheets.compose`).
    budget, mission_budget : MassBudget
        The built vehicle's masses (the BOM) and the mission's budget that ``optimize`` uses.
    rules : BuildRules
    vehicle : Vehicle or None
        The vehicle built (None when built from a design).
    issue : str
        The drawings' issue: a hash of the inputs (:func:`flapmech.build.sheets.inputs_issue`).
    fitting_problems : tuple of str
        Fittings that cannot be drawn (a flywheel given by its inertia alone).
    feasible : bool
        Every spring, link and fitting can be made; ``message`` names those that cannot.
    """

    status_name = "feasible"

    design: Any
    mission: Any
    steady: Any
    linkage: Any
    loads: LinkageLoads
    springs: tuple
    links: tuple
    parts: tuple
    sheets: tuple
    budget: MassBudget
    mission_budget: MassBudget
    rules: BuildRules
    vehicle: Any = None
    issue: str = ""
    fitting_problems: tuple = ()

    @property
    def feasible(self) -> bool:
        return (all(s.feasible for s in self.springs) and all(link.feasible for link in self.links)
                and not self.fitting_problems)

    @property
    def message(self) -> str:
        return "; ".join(self.problems) if self.problems else "every part can be made"

    def _repr_title(self) -> str:
        return f"BuildPackage of {self.name}"

    @property
    def name(self) -> str:
        """The vehicle's name, or the design's."""
        return self.design.name if self.vehicle is None else self.vehicle.name

    def _repr_figures(self) -> dict:
        return dict(total_mass_kg=self.total_mass_kg, lift_margin=self.lift_margin,
                    max_crank_torque_Nm=self.loads.max_crank_torque_Nm, parts=len(self.parts))

    @property
    def problems(self) -> list[str]:
        """One line per part that cannot be made as asked."""
        return ([f"{s.name} spring: {s.message}" for s in self.springs if not s.feasible]
                + [f"{link.name}: {link.message}" for link in self.links if not link.feasible]
                + list(self.fitting_problems))

    @property
    def total_mass_kg(self) -> float:
        return self.budget.total_mass_kg

    @property
    def lift_margin(self) -> float:
        """Total mean lift of the coupled steady state / the built vehicle's weight."""
        return self.steady.total_lift_N / self.budget.weight_N(self.design.environment.gravity_m_s2)

    def to_dict(self, files=None) -> dict[str, Any]:
        """The JSON of ``flapmech build --json`` (JSON-safe), ``files`` the package's files written."""
        m = self.steady.motor
        return jsonable({
            "design": self.design.name,
            "vehicle": None if self.vehicle is None else self.vehicle.name,
            "feasible": self.feasible,
            "problems": self.problems,
            "springs": [s.to_dict() for s in self.springs],
            "links": [link.to_dict() for link in self.links],
            "loads": self.loads.to_dict(),
            "bom": [{"part": i.part, "material": i.material, "quantity": i.quantity, "mass_kg": i.mass_kg,
                     "source": i.source} for i in self.budget.items],
            "total_mass_kg": self.total_mass_kg,
            "mission_total_mass_kg": self.mission_budget.total_mass_kg,
            "total_lift_N": self.steady.total_lift_N,
            "lift_margin": self.lift_margin,
            "mission_lift_margin": self.steady.total_lift_N / self.mission_budget.weight_N(
                self.design.environment.gravity_m_s2),
            "mean_crank_speed_hz": self.steady.mean_crank_speed_hz,
            "steady_state_converged": bool(self.steady.converged),
            "operating_point": {"start": self.steady.start, "gear_ratio": m.gear_ratio, "voltage_V": m.voltage_V,
                                "flywheel_inertia_kg_m2": self.steady.flywheel_inertia_kg_m2,
                                "link_lengths_m": {"crank": self.linkage.right.crank_m,
                                                   "coupler": self.linkage.right.coupler_m,
                                                   "rocker": self.linkage.right.rocker_m}},
            "sheets": [{"title": sh.title, "paper": sh.paper, "material": sh.material,
                        "parts": [p.words for p in sh.parts]} for sh in self.sheets],
            "issue": self.issue,
            "files": [] if files is None else [str(f) for f in files],
        })

    def plot(self, ax=None):
        """The loads that sized the parts, over one steady revolution (:meth:`LinkageLoads.plot`:
        ``ax`` one Axes for the torques, four for every panel, or None). Returns the Figure."""
        return self.loads.plot(ax)


def spring_duties(steady, n_wings: int = 2) -> list[SpringDuty]:
    """What the flapping spring, the rotation spring and the lock stop must do, from the coupled
    steady state: the extremes of their torques over both wings and the largest deflection.

    The lock of the paper's law (Eq. 22) pushes with ``K_r3 |psi|`` from the moment the wing reaches
    psi*: a spring of rate K_r3 preloaded to ``K_r3 psi*``, so its deflection from free is
    ``max(|psi|, psi*)`` and its torque never falls below the preload (one stop each way per wing).
    The hinge law's stop deflects by ``|psi| - psi*`` only.
    """
    from flapmech.dynamics.springs import rotation_spring_torque

    s = steady.design.springs
    f = steady.mean_crank_speed_hz
    delta = np.concatenate([steady.phi_left_rad - steady.theta_left_rad, steady.phi_right_rad - steady.theta_right_rad])
    psi = np.concatenate([steady.psi_left_rad, steady.psi_right_rad])
    m_flap = np.concatenate(rocker_torques(steady))  # the rocker drives the flapping spring
    m_rot = array_law(rotation_spring_torque)(psi, s.K_r1_Nm_per_rad, s.K_r2_Nm_per_rad3)
    psi_max = float(np.max(np.abs(psi)))
    if s.lock_law == "paper":
        x_lock = max(psi_max, s.lock_angle_rad)
        lock = SpringDuty("lock", s.K_r3_Nm_per_rad, 0.0, s.K_r3_Nm_per_rad * x_lock,
                          s.K_r3_Nm_per_rad * s.lock_angle_rad, x_lock, f, 2 * n_wings)
    else:
        x_lock = max(psi_max - s.lock_angle_rad, 0.0)
        lock = SpringDuty("lock", s.K_r3_Nm_per_rad, 0.0, s.K_r3_Nm_per_rad * x_lock, 0.0, x_lock, f, 2 * n_wings)
    return [
        SpringDuty("flapping", s.K_f1_Nm_per_rad, s.K_f2_Nm_per_rad3, float(m_flap.max()), float(m_flap.min()),
                   float(np.max(np.abs(delta))), f, n_wings),
        SpringDuty("rotation", s.K_r1_Nm_per_rad, s.K_r2_Nm_per_rad3, float(m_rot.max()), float(m_rot.min()),
                   psi_max, f, n_wings),
        lock,
    ]


def _links(linkage, loads: LinkageLoads, rules: BuildRules, sheet_parts: list[Part]) -> tuple:
    plate, pin = material(rules.structure_material), material(rules.pin_material)
    allow_b = plate.allowable_stress(rules.link_thickness_m)
    allow_s = pin.allowable_stress(rules.pin_diameter_m)
    by_name = {p.name: p for p in sheet_parts}
    r = linkage.right
    peak = loads.max_coupler_force_N
    f = max(peak["left"], peak["right"])
    out = []
    for name, length in (("crank", r.crank_m), ("coupler", r.coupler_m), ("rocker", r.rocker_m)):
        holes = [h[2] * 1e-3 for h in by_name[name].holes]
        web = length - 0.5 * sum(holes)
        d = min(holes)  # the smaller hole carries the same force on less area
        sb = f / (d * rules.link_thickness_m)
        ss = 4.0 * f / (math.pi * rules.pin_diameter_m ** 2)
        problems = []
        if web < rules.min_web_m:
            problems.append(f"its holes ({', '.join(f'{1e3 * h:.2g}' for h in holes)} mm) {1e3 * length:.3g} mm apart "
                            f"leave {1e3 * web:.2g} mm of material (at least {1e3 * rules.min_web_m:.2g} mm): make it "
                            f"an eccentric (the pin turned on the shaft) or use thinner pins")
        if sb > allow_b:
            problems.append(f"bearing stress {sb / 1e6:.3g} MPa above the plate's {allow_b / 1e6:.3g} MPa: "
                            f"thicker plate or bigger pins")
        if ss > allow_s:
            problems.append(f"pin shear {ss / 1e6:.3g} MPa above {allow_s / 1e6:.3g} MPa: bigger pins")
        mass = by_name[name].area_mm2() * 1e-6 * rules.link_thickness_m * plate.density_kg_m3
        out.append(LinkDesign(name, float(length), rules.pin_diameter_m, tuple(holes), f, float(web), sb, allow_b, ss,
                              allow_s, mass, 2,
                              not problems, "; ".join(problems) or "ok"))
    return tuple(out)


def build_vehicle(design=None, *, vehicle=None, mission=None, linkage=None, motor=None, steady=None,
                  rules: BuildRules | None = None, sheets: bool = True) -> BuildPackage:
    """Springs, loads, fittings, drawings and mass budget of a vehicle with two of ``design``'s wings.

    Parameters
    ----------
    design : Design, optional
        Default ``flapmech.default_design()``; not with ``vehicle``.
    vehicle : Vehicle, optional
        Build this vehicle: its design, motor and gear ratio, four-bar and flywheel (drawn and in the
        BOM), sized at the operating point its start-up reaches (``drivetrain_steady_state(vehicle)``,
        unless ``steady`` is given); its cell is the BOM's battery.
    mission : Mission, optional
        For the vehicle's other masses (motor, gearbox, battery, control, payload) and the number of
        wings. Default ``flapmech.optimize.default_mission()``.
    linkage : DoubleFourBar, optional
        Default ``synthesize_double_fourbar()`` (30 deg), as the drive train uses; not with ``vehicle``.
    motor : MotorGearbox or str, optional
        Default the mission's motor at the mission's voltage (``optimize.problem.actuator_of``); not
        with ``vehicle``.
    steady : DriveTrainSteadyState, optional
        A solved coupled steady state of this design (skips the solve; its design and linkage are used).
    rules : BuildRules, optional
    sheets : bool
        Lay the parts out on drawing sheets and hash the inputs into their issue (default). False
        for a search that weighs candidates it does not draw: ``sheets`` is empty and ``issue``
        blank; loads, springs, links, parts and mass budget are the same.

    Returns
    -------
    BuildPackage
        ``feasible`` false (and ``problems``) when a part cannot be made; the parts are still listed.

    Raises
    ------
    InputError
        Bad arguments.
    ConvergenceError
        The coupled steady state did not converge (its loads would be wrong).
    """
    from flapmech.solvers.drivetrain import drivetrain_steady_state
    from flapmech.vehicle import VehicleParts
    from flapmech.design import default_design
    from flapmech.errors import ConvergenceError
    from flapmech.optimize.mission import default_mission
    from flapmech.optimize.problem import actuator_of

    rules = BuildRules() if rules is None else rules
    mission = default_mission() if mission is None else mission
    if vehicle is not None:
        given = [k for k, v in (("design", design), ("linkage", linkage), ("motor", motor)) if v is not None]
        if given:
            raise InputError(f"a vehicle names its own {given[0]}; give either the vehicle or the parts", key=given[0])
        if steady is None:
            steady = drivetrain_steady_state(vehicle)
    elif steady is None:
        design = default_design() if design is None else design
        steady = drivetrain_steady_state(VehicleParts(design, motor if motor is not None else actuator_of(mission),
                                                      linkage))
    if not steady.converged:
        raise ConvergenceError(f"the coupled steady state stopped at residual {steady.residual:.2e}; its loads "
                               f"cannot size the parts")
    design, linkage = steady.design, steady.linkage
    if mission.vehicle.n_wings != 2:
        raise InputError(f"a double four-bar drives 2 wings, the mission has {mission.vehicle.n_wings}",
                         key="vehicle.n_wings")
    loads = linkage_loads(steady, pin_diameter_m=rules.pin_diameter_m, shaft_diameter_m=rules.shaft_diameter_m,
                          link_thickness_m=rules.link_thickness_m)
    springs = tuple(design_spring(duty, rules.springs) for duty in spring_duties(steady))
    plate = material(rules.structure_material)
    spar_d = math.sqrt(4.0 * design.wing.spar_linear_density_kg_m / (math.pi * plate.density_kg_m3))
    width = 1e3 * rules.link_width_factor * max(rules.pin_diameter_m, rules.shaft_diameter_m)
    common = dict(material=plate.name, thickness_mm=1e3 * rules.link_thickness_m)
    drawn = parts(linkage, design.wing, pin_diameter_mm=1e3 * rules.pin_diameter_m,
                  shaft_diameter_mm=1e3 * rules.shaft_diameter_m, link_width_mm=width,
                  spar_diameter_mm=1e3 * spar_d, plate_margin_mm=1e3 * rules.plate_margin_m,
                  wing_material="wing film", tolerances=rules.tolerances, **common)
    links = _links(linkage, loads, rules, drawn)
    clamp = 1e3 * rules.springs.clamp_length_m if rules.fittings else 0.0
    for s in springs:  # flexure leaves are flat parts too; a spring that cannot be made is not drawn
        if s.kind == "flexure" and s.feasible:
            drawn.append(leaf_part(f"{s.name}_spring_leaf", 1e3 * s.length_m, 1e3 * s.width_m,
                                   s.leaves * s.duty.quantity, clamp_mm=clamp, material=s.material.name,
                                   thickness_mm=1e3 * s.thickness_m, title=f"{s.name} spring leaf"))
    pin = material(rules.pin_material)
    pin_len = 3.0 * rules.link_thickness_m  # through two plates, with a head
    items = [MassItem(link.name, plate.name, link.quantity, link.mass_kg, note=f"{1e3 * link.length_m:.3f} mm between "
                      f"pin centres, {1e3 * rules.link_thickness_m:g} mm plate") for link in links]
    ground = next(p for p in drawn if p.name == "ground_plate")
    items.append(MassItem("ground plate", plate.name, 1, ground.area_mm2() * 1e-6 * rules.link_thickness_m
                          * plate.density_kg_m3, note="the frame the pivots sit in"))
    items.append(MassItem("pin", pin.name, 6, pin.density_kg_m3 * math.pi * rules.pin_diameter_m ** 2 / 4 * pin_len,
                          note=f"{1e3 * rules.pin_diameter_m:g} mm x {1e3 * pin_len:g} mm: A, B and O4 of each side"))
    for s in springs:
        note = "" if s.feasible else "CANNOT BE MADE: " + s.message
        mat = "none" if s.material is None else s.material.name
        items.append(MassItem(f"{s.name} spring ({s.kind})", mat, s.duty.quantity, s.mass_kg, note=note))
    fitting_problems: list[str] = []
    if rules.fittings:
        for made, weighed in (holder_parts(design, spar_d, rules), shaft_parts(rules)):
            drawn += made
            items += weighed
        mount, item = motor_mount(rules, common)
        drawn.append(mount)
        items.append(item)
        for s in springs:
            if s.kind == "flexure" and s.feasible:
                part, item = clamp_parts(s, rules, common)
                drawn.append(part)
                items.append(item)
    if vehicle is not None:
        made, weighed, fitting_problems = flywheel_parts(vehicle, rules)
        if not rules.fittings:  # the disc alone, as the co-design weighs it
            made, weighed = [], [i for i in weighed if i.part == "flywheel"]
        drawn += made
        items += weighed
    budget = built_budget(mission.vehicle, design.wing, items)
    if vehicle is not None:
        budget = _vehicle_lines(budget, vehicle, steady)
    name = design.name if vehicle is None else vehicle.name
    issue = "" if not sheets else inputs_issue(name, repr(design), repr(mission), repr(rules), repr(drawn),
                                               repr(None if vehicle is None else vehicle.to_dict()))
    laid_out = tuple(compose(drawn, vehicle=name, issue=issue, tolerances=rules.tolerances)) if sheets else ()
    return BuildPackage(design=design, mission=mission, steady=steady, linkage=linkage, loads=loads, springs=springs,
                        links=links, parts=tuple(drawn), sheets=laid_out,
                        budget=budget, mission_budget=mission_budget(mission.vehicle, design.wing), rules=rules,
                        vehicle=vehicle, issue=issue, fitting_problems=tuple(fitting_problems))


def _vehicle_lines(budget: MassBudget, vehicle, steady) -> MassBudget:
    """The vehicle's own motor, gearbox (its ratio) and cell in place of the mission's lines."""
    m = steady.motor
    lines = {"motor": replace_item(budget, "motor", material=m.name),
             "gearbox": replace_item(budget, "gearbox", note=f"total reduction {m.gear_ratio:g}"),
             "battery": MassItem("battery", vehicle.battery.name, 1, vehicle.battery.mass_kg, "vehicle")}
    return MassBudget(budget.name, tuple(lines.get(i.part, i) for i in budget.items))


def replace_item(budget: MassBudget, part: str, **changes) -> MassItem:
    """The line ``part`` of ``budget`` with ``changes``."""
    return replace(next(i for i in budget.items if i.part == part), **changes)


def prepare_out(out) -> Path:
    """The folder ``out``, created if missing; ``InputError`` (one line) when it is a file or cannot be written."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("not a folder (the build package is a folder of files)", source=str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".flapmech-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as err:
        raise InputError(f"cannot write there ({err.strerror or err})", source=str(out)) from None
    return out


def write_package(pkg: BuildPackage, out) -> list[Path]:
    """Write the build package's files (``FILES``) into the folder ``out`` (created); return their paths.

    Every file is written into a temporary folder beside ``out`` first and moved into ``out`` only
    when all are written, so a failed build leaves ``out`` as it was. Raises ``InputError`` when
    ``out`` is a file or cannot be written.
    """
    import json
    import os
    import shutil
    import tempfile

    out = prepare_out(out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        _write_files(pkg, tmp)
        names = [n for n in FILES if (tmp / n).is_file() or n == "build.json"]
        files = [out / n for n in names]
        (tmp / "build.json").write_text(json.dumps(jsonable(pkg.to_dict(files)), indent=2) + "\n")
        for n in names:
            os.replace(tmp / n, out / n)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return files


def _write_files(pkg: BuildPackage, folder: Path) -> None:
    from flapmech.build.page import write_build_page
    from flapmech.optimize.mission import save_mission
    from flapmech.report.figures import save

    notes = [f"NOT DRAWN: {p}" for p in pkg.problems if " spring: " in p or p.startswith("flywheel:")]
    pkg.budget.write_csv(folder / "bom.csv")
    dxf = write_dxf(list(pkg.sheets), folder / "parts.dxf", vehicle=pkg.name, issue=pkg.issue, notes=notes,
                    tolerances=pkg.rules.tolerances)
    write_svg(dxf, folder / "parts.svg")
    write_pdf(dxf, list(pkg.sheets), folder / "parts.pdf")
    save_mission(mission_with_budget(pkg.mission, pkg.budget), folder / "mission-built.toml")
    png = save(pkg.loads.plot(), folder, "loads")
    write_build_page(pkg, folder, figure=png)
