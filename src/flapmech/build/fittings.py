"""The parts around the linkage and the springs: wing holders, crank shaft, motor mount, flywheel, clamps.

Each function returns the drawn :class:`~flapmech.build.drawings.Part` s (mm, their dimensions with
fits and tolerances) and the :class:`~flapmech.build.mass.MassItem` s that weigh them (kg), from the
design, the vehicle and the :class:`~flapmech.build.package.BuildRules` (SI):

* **wing holder** (the paper's circular tube the spar turns in, Fig. 2B, whose inertia J_h about the
  flapping axis enters Eq. 18): a tube from the flapping axis along the spar, and a brass collar at
  its outer end that makes up the rest of J_h. Tube of length L and line density lambda:
  ``J = lambda L^3 / 3``; a ring of mass m, bore r_i, outside r_o, length l centred at radius r_c:
  ``J = m (r_c^2 + (3 (r_o^2 + r_i^2) + l^2) / 12)`` (parallel axes), solved for r_o in closed form.
* **crank shaft**: a ground steel rod through both cranks, the ground plate's bearing seat, the
  gearbox's output gear and the motor mount's bearing seat.
* **motor mount**: a plate holding the motor's can and the shaft's second bearing seat.
* **flywheel**: the vehicle's disc on the motor shaft, with a hub turned from the same bar.
* **flexure clamps**: two plates at each end of each leaf stack, screwed together across it.
"""

from __future__ import annotations

import math
from dataclasses import replace

from flapmech.build.drawings import Dim, Part, fit_text, general_text, ground_plate, turned_part
from flapmech.build.mass import MassItem
from flapmech.build.materials import material

__all__ = ["clamp_parts", "collar_outer_radius_m", "flywheel_parts", "holder_parts", "motor_mount", "shaft_parts"]


def collar_outer_radius_m(inertia_kg_m2: float, density_kg_m3: float, bore_m: float, length_m: float,
                          centre_m: float) -> float:
    """Outside radius (m) of a ring of ``length_m``, bore ``bore_m`` (diameter), centred ``centre_m``
    from an axis across it, whose inertia about that axis is ``inertia_kg_m2``.

    With u = r_o^2: ``rho pi l (u - r_i^2) (A + u / 4) = J``, ``A = r_c^2 + (3 r_i^2 + l^2) / 12``,
    a quadratic in u.
    """
    ri2 = (bore_m / 2.0) ** 2
    a = centre_m ** 2 + (3.0 * ri2 + length_m ** 2) / 12.0
    c = inertia_kg_m2 / (density_kg_m3 * math.pi * length_m)
    # u^2 / 4 + u (A - ri2 / 4) - (ri2 A + c) = 0
    p, q = a - ri2 / 4.0, ri2 * a + c
    u = 2.0 * (-p + math.sqrt(p * p + q))
    return math.sqrt(u)


def holder_parts(design, spar_diameter_m: float, rules) -> tuple[list[Part], list[MassItem]]:
    """The two wing holders sized to the design's J_h (see the module docstring).

    The tube (``rules.holder_material``, wall ``rules.holder_wall_m``) runs from the flapping axis
    ``rules.holder_length_fraction`` of the span along the spar; if that tube alone exceeds J_h it is
    shortened to give J_h exactly and no collar is needed.
    """
    tube, brass = material(rules.holder_material), material(rules.collar_material)
    j_h = design.wing.holder_inertia_kg_m2
    bore = spar_diameter_m
    od = bore + 2.0 * rules.holder_wall_m
    lam = tube.density_kg_m3 * math.pi * (od ** 2 - bore ** 2) / 4.0
    length = rules.holder_length_fraction * (design.wing.root_offset_m + design.wing.span_m)
    if lam * length ** 3 / 3.0 >= j_h:
        length = (3.0 * j_h / lam) ** (1.0 / 3.0)
    j_tube = lam * length ** 3 / 3.0
    mm = 1e3
    tol = rules.tolerances
    parts = [turned_part("wing_holder_tube", "wing holder tube", mm * length, mm * od, bore_mm=mm * bore,
                         bore_fit=tol.spar_fit, quantity=2, material=tube.name,
                         note=f"the spar turns in it; J_h {j_tube:.4g} kg m^2 from the tube")]
    items = [MassItem("wing holder tube", tube.name, 2, lam * length, note=f"{mm * od:.2f} x {mm * bore:.2f} mm x "
                      f"{mm * length:.1f} mm from the flapping axis: {j_tube:.4g} kg m^2")]
    rest = j_h - j_tube
    if rest > 0.0:
        lc = rules.collar_length_m
        centre = length - lc / 2.0
        ro = collar_outer_radius_m(rest, brass.density_kg_m3, od, lc, centre)
        m = brass.density_kg_m3 * math.pi * (ro ** 2 - (od / 2) ** 2) * lc
        parts.append(turned_part("wing_holder_collar", "wing holder collar", mm * lc, mm * 2 * ro, bore_mm=mm * od,
                                 bore_fit=tol.glued_fit, quantity=2, material=brass.name,
                                 note=f"glued flush with the tube's outer end, {mm * centre:.1f} mm from the flapping "
                                      f"axis"))
        items.append(MassItem("wing holder collar", brass.name, 2, m,
                              note=f"makes up J_h: {rest:.4g} of {j_h:.4g} kg m^2 at {mm * centre:.1f} mm"))
    return parts, items


def shaft_parts(rules) -> tuple[list[Part], list[MassItem]]:
    """The crank shaft: through two cranks, the ground plate, the gear and the motor mount."""
    steel = material(rules.pin_material)
    t, d = rules.link_thickness_m, rules.shaft_diameter_m
    length = 2 * t + t + rules.gear_width_m + t + 2 * rules.shaft_end_m
    part = turned_part("crank_shaft", "crank shaft", 1e3 * length, 1e3 * d, quantity=1, material=steel.name,
                       shaft_fit=rules.tolerances.shaft_fit,
                       note="runs in the ground plate's and the motor mount's bearing seats; cranks glued, gear "
                            "pressed on")
    item = MassItem("crank shaft", steel.name, 1, steel.density_kg_m3 * math.pi * d * d / 4 * length,
                    note=f"{1e3 * d:g} mm x {1e3 * length:g} mm")
    return [part], [item]


def motor_mount(rules, common: dict) -> tuple[Part, MassItem]:
    """The motor mount plate: the motor's can, the shaft's bearing seat ``gear_centre_distance_m`` from
    it, and two screw holes to the ground plate."""
    plate = material(rules.structure_material)
    mm, tol = 1e3, rules.tolerances
    dm, ds, dsc = mm * rules.motor_diameter_m, mm * rules.shaft_diameter_m, mm * rules.screw_clearance_m
    c = mm * rules.gear_centre_distance_m
    s = dm / 2 + mm * rules.plate_margin_m + dsc / 2
    holes = [(0.0, 0.0, dm), (c, 0.0, ds), (-s * 0.5, -s * 0.87, dsc), (-s * 0.5, s * 0.87, dsc)]
    p = ground_plate(holes, mm * rules.plate_margin_m, name="motor_mount", title="motor mount", tolerances=tol,
                     **common)
    dims = (Dim("linear", (0.0, 0.0), (c, 0.0), 0.0, f"<> {tol.centre_text()}", "pin centres", -(dm / 2 + 4.0)),
            Dim("diameter", (0.0, 0.0), (dm / 2, 135.0), 0.0, fit_text(tol.motor_fit, dm), "hole"),
            Dim("diameter", (c, 0.0), (ds / 2, 45.0), 0.0, fit_text(tol.pin_hole_fit, ds), "hole"),
            Dim("diameter", holes[2][:2], (dsc / 2, 225.0), 0.0, f"2x %%c<> {general_text(dsc)}", "hole"))
    p = replace(p, dims=dims)
    item = MassItem("motor mount", plate.name, 1, p.area_mm2() * 1e-6 * rules.link_thickness_m * plate.density_kg_m3,
                    note=f"holds the motor ({mm * rules.motor_diameter_m:g} mm can) and the shaft's second bearing "
                         f"seat")
    return p, item


def flywheel_parts(vehicle, rules) -> tuple[list[Part], list[MassItem], list[str]]:
    """The vehicle's flywheel disc and its hub (none without a flywheel); problems when it cannot be made."""
    fw = vehicle.flywheel
    if fw.radius_m is None:
        if fw.inertia_kg_m2:
            return [], [MassItem("flywheel", "inertia only: mass not given", 1, math.nan, "vehicle")], [
                f"flywheel: the vehicle gives only its inertia ({fw.inertia_kg_m2:.3g} kg m^2); give "
                f"flywheel.radius_m, thickness_m and material to have it drawn and weighed"]
        return [], [], []
    from flapmech.vehicle import FLYWHEEL_MATERIALS

    rho = FLYWHEEL_MATERIALS[fw.material]
    mm, tol = 1e3, rules.tolerances
    rb, rh, lh = rules.motor_shaft_diameter_m / 2, rules.hub_diameter_m / 2, rules.hub_length_m
    hub_mass = rho * math.pi * (rh ** 2 * lh - rb ** 2 * (fw.thickness_m + lh))
    hub_j = 0.5 * rho * math.pi * (rh ** 4 * lh - rb ** 4 * (fw.thickness_m + lh))
    part = turned_part("flywheel", "flywheel with hub", mm * fw.thickness_m, mm * 2 * fw.radius_m,
                       bore_mm=mm * 2 * rb, bore_fit=tol.glued_fit, hub=(mm * lh, mm * 2 * rh), quantity=1,
                       material=f"{fw.material}", note="on the motor shaft, hub towards the motor")
    items = [MassItem("flywheel", f"{fw.material} disc", 1, fw.mass_kg, "build",
                      note=f"{mm * fw.radius_m:.2f} mm radius x {mm * fw.thickness_m:g} mm, {fw.inertia:.3g} kg m^2 "
                           f"on the motor shaft"),
             MassItem("flywheel hub", f"{fw.material}, turned with the disc", 1, hub_mass,
                      note=f"{mm * 2 * rh:g} mm x {mm * lh:g} mm boss less the {mm * 2 * rb:g} mm bore; it changes "
                           f"the inertia by {hub_j:.2g} kg m^2 ({100 * hub_j / fw.inertia:.2g} %)")]
    return [part], items, []


def clamp_parts(spring, rules, common: dict) -> tuple[Part, MassItem]:
    """The clamp plates of one flexure (two at each end of each stack) and their mass with the leaves'
    clamped ends (the spring's own mass is its free length)."""
    plate = material(rules.structure_material)
    mm, tol = 1e3, rules.tolerances
    w, lc, dsc = mm * spring.width_m, mm * rules.springs.clamp_length_m, mm * rules.screw_clearance_m
    xs = w / 2 + dsc / 2 + mm * rules.min_web_m + 0.5
    width = 2 * (xs + dsc / 2 + mm * rules.min_web_m + 0.5)
    outline = ((-width / 2, 0.0, 0.0), (width / 2, 0.0, 0.0), (width / 2, lc, 0.0), (-width / 2, lc, 0.0))
    holes = ((-xs, lc / 2, dsc), (xs, lc / 2, dsc))
    dims = (Dim("linear", (-width / 2, 0.0), (width / 2, 0.0), 0.0, f"<> {general_text(width)}", "outline", -3.0),
            Dim("linear", (width / 2, 0.0), (width / 2, lc), 0.0, f"<> {general_text(lc)}", "outline", -3.0),
            Dim("linear", (-xs, lc / 2), (xs, lc / 2), 0.0, f"<> {tol.centre_text()}", "pin centres", lc / 2 + 3.0),
            Dim("diameter", holes[1][:2], (dsc / 2, 45.0), 0.0, f"2x %%c<> {general_text(dsc)}", "hole"))
    n = 4 * spring.duty.quantity
    part = Part(f"{spring.name}_spring_clamp", outline, holes=holes, quantity=n,
                title=f"{spring.name} spring clamp", dims=dims, material=common["material"],
                thickness_mm=mm * rules.clamp_thickness_m)
    ends = (spring.leaves * 2 * rules.springs.clamp_length_m * spring.width_m * spring.thickness_m
            * spring.material.density_kg_m3)
    plates = part.area_mm2() * 1e-6 * rules.clamp_thickness_m * plate.density_kg_m3
    item = MassItem(f"{spring.name} spring clamps", plate.name, spring.duty.quantity, 4 * plates + ends,
                    note=f"4 plates per spring, M1 screws (not weighed), with the leaves' clamped ends "
                         f"({1e6 * ends:.3g} mg)")
    return part, item
