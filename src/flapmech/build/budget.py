"""The built mass budget of a vehicle: the parts ``flapmech build`` sizes for an operating point,
the mission's fixed masses, and the vehicle's flywheel disc.

One weighing for the co-design's candidates (:func:`vehicle_budget` with :func:`build_rules`), the
report's and the CLI's verdicts and the tolerance study (:func:`vehicle_mass_budget`).
"""

from __future__ import annotations

import math


def flywheel_item(vehicle):
    """The flywheel disc as a mass-budget line (None without one)."""
    from flapmech.build.mass import MassItem

    fw = vehicle.flywheel
    if fw.radius_m is None:
        return None
    return MassItem("flywheel", f"{fw.material} disc", 1, fw.mass_kg, "build",
                    note=f"{1e3 * fw.radius_m:.2f} mm radius x {1e3 * fw.thickness_m:g} mm, "
                         f"{fw.inertia:.3g} kg m^2 on the motor shaft")


def vehicle_budget(package, vehicle):
    """The built mass budget (:func:`flapmech.build.package.build_vehicle`) with the flywheel added."""
    from flapmech.build.mass import MassBudget

    item = flywheel_item(vehicle)
    items = package.budget.items + ((item,) if item is not None else ())
    return MassBudget("co-designed vehicle", tuple(items))


def build_rules(mission):
    """The build rules the co-design weighs a candidate with: the mission's ``[codesign]`` pins, shaft
    and plates, the fittings left out."""
    from flapmech.build.package import BuildRules

    cd = mission.codesign
    # the co-design weighs the linkage, plate, pins and springs; the fittings are flapmech build's
    return BuildRules(pin_diameter_m=cd.pin_diameter_m, shaft_diameter_m=cd.shaft_diameter_m,
                      link_thickness_m=cd.link_thickness_m, fittings=False)


def vehicle_mass_budget(vehicle, steady, mission=None):
    """The vehicle's built mass budget and build package: ``flapmech build``'s parts (links, plate,
    pins, springs from the catalogue) sized for the loads of the operating point ``steady``, with
    ``mission``'s motor, gearbox, battery, control and build rules, its wings, and its flywheel
    (:func:`vehicle_budget`, as the co-design weighs its candidates). A flywheel given
    by its inertia alone has no known mass: its line is NaN, and so is the total.
    Returns (:class:`~flapmech.build.mass.MassBudget`, :class:`~flapmech.build.package.BuildPackage`).
    """
    from flapmech.build.mass import MassBudget, MassItem
    from flapmech.build.package import build_vehicle
    from flapmech.optimize.mission import default_mission

    mission = default_mission() if mission is None else mission
    pkg = build_vehicle(steady=steady, mission=mission, rules=build_rules(mission))
    budget = vehicle_budget(pkg, vehicle)
    if vehicle.flywheel_inertia_kg_m2 > 0.0 and vehicle.flywheel.radius_m is None:
        budget = MassBudget(budget.name, budget.items + (
            MassItem("flywheel", "inertia only: mass not given", 1, math.nan, "vehicle"),))
    return budget, pkg
