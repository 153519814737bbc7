"""The build page of the report: springs, loads, drawings and the mass budget of the design.

:func:`write_build_page` writes ``build.html`` (one self-contained page, like ``report.html``)
and ``build-summary.json`` (every number it prints, SI) from a
:class:`flapmech.build.package.BuildPackage`; ``flapmech build`` writes it into the build package
and ``flapmech reproduce`` next to ``report.html`` (:func:`flapmech.report.reproduce.step_build`).
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

from flapmech.report.html import Page, esc


def _spring_rows(page: Page, pkg) -> list[list[str]]:
    rows = []
    for i, s in enumerate(pkg.springs):
        k = f"springs.{s.name}"
        if s.kind == "torsion":
            geom = (f"wire d {page.num(k + '.wire_diameter_m', s.wire_diameter_m, 'mm', scale=1e3)}, mean coil D "
                    f"{page.num(k + '.mean_coil_diameter_m', s.mean_coil_diameter_m, 'mm', scale=1e3)}, "
                    f"{page.num(k + '.active_turns', s.active_turns, '')} active turns, legs "
                    f"{page.num(k + '.leg_length_m', s.leg_length_m, 'mm', scale=1e3)}")
        elif s.kind == "flexure":
            geom = (f"{s.leaves} leaves, each {page.num(k + '.length_m', s.length_m, 'mm', scale=1e3)} long, "
                    f"{page.num(k + '.width_m', s.width_m, 'mm', scale=1e3)} wide, "
                    f"{page.num(k + '.thickness_m', s.thickness_m, 'mm', scale=1e3)} thick")
        else:
            geom = "none"
        status = ("<span class='status agrees'>can be made</span>" if s.feasible
                  else "<span class='status differs'>cannot be made</span>")
        rows.append([
            f"{esc(s.name)} &times;{s.duty.quantity}",
            page.num(k + ".stiffness_Nm_per_rad", s.stiffness_Nm_per_rad, "N*m/rad"),
            f"{esc(s.kind)}: {esc('' if s.material is None else s.material.name)}<br>{geom}",
            page.num(k + ".max_deflection_rad", s.duty.max_deflection_rad, "deg", scale=180 / math.pi),
            f"{page.num(k + '.max_stress_Pa', s.max_stress_Pa, 'MPa', scale=1e-6)} / "
            f"{page.num(k + '.allowable_stress_Pa', s.allowable_stress_Pa, 'MPa', scale=1e-6)}",
            f"{page.num(k + '.stress_margin', s.stress_margin, '')} / "
            f"{page.num(k + '.fatigue_margin', s.fatigue_margin, '')}",
            page.num(k + ".mass_kg", s.mass_kg, "mg", scale=1e6),
            f"{status}<br><small>{esc(s.message)}</small>",
        ])
    return rows


def build_page(pkg, figure: Path, drawing_svg: Path | None = None) -> Page:
    """The build page of ``pkg`` (a ``BuildPackage``), its loads figure ``figure`` (PNG) and,
    if given, the parts sheet ``drawing_svg`` shown inline."""
    d, L = pkg.design, pkg.loads
    page = Page(f"flapmech build: {pkg.name}",
                f"From the {'vehicle' if pkg.vehicle is not None else 'design'} <code>{esc(pkg.name)}</code> to parts "
                f"a builder can make: springs, linkage loads, fittings, drawing sheets and the bill of materials, all "
                f"from the coupled drive train's periodic steady state "
                f"(mean crank speed {page_num_free(pkg.steady.mean_crank_speed_hz)} Hz). Written by "
                f"<code>flapmech build</code>; SI in <code>build-summary.json</code>.")
    page.store("design_name", d.name)
    page.store("feasible", pkg.feasible)

    sec = page.section("Springs", "springs")
    sec.p("Each stiffness of the design realized from the material catalogue (music wire, stainless 302 wire, "
          "spring-steel and carbon-fibre strip): the lightest helical torsion spring (Shigley Sec. 10-12, with the "
          "stress-correction factor K<sub>i</sub>) or flexure whose static margin (allowable / largest stress) and "
          "fatigue margin (modified Goodman with the fully reversed endurance limit at 10<sup>7</sup> cycles) reach "
          f"{esc(pkg.rules.springs.safety_factor)}. 10<sup>7</sup> cycles at the flapping frequency are "
          f"{page.num('springs.hours_to_1e7_cycles', pkg.springs[0].hours_to_1e7_cycles, 'h')} of flight.")
    sec.table(["spring", "rate", "part", "largest deflection", "stress / allowable", "margins static / fatigue",
               "mass each", "status"], _spring_rows(page, pkg))
    for s in pkg.springs:
        if s.duty.cubic_Nm_per_rad3:
            sec.p(f"The {esc(s.name)} spring's cubic term {esc(f'{s.duty.cubic_Nm_per_rad3:.3g}')} N m/rad<sup>3</sup> "
                  f"is {page.num(f'springs.{s.name}.cubic_share', s.duty.cubic_share, '%', scale=100)} "
                  f"of its torque at "
                  f"the largest deflection; a standard part gives none (tolerated up to "
                  f"{esc(f'{100 * pkg.rules.springs.cubic_tolerance:g}')} %).")
    if d.springs.lock_law == "paper":
        sec.note("The paper's lock (Eq. 22) pushes with K<sub>r3</sub>&nbsp;|&psi;| from the moment the wing reaches "
                 "&psi;*: as a part it is a stop spring of rate K<sub>r3</sub> preloaded to "
                 "K<sub>r3</sub>&nbsp;&psi;*, "
                 "so it stores K<sub>r3</sub>&nbsp;&psi;*<sup>2</sup>/2 and weighs what that takes. A stiff stop that "
                 "only deflects beyond &psi;* (the <code>hinge</code> lock law) is far lighter.", kind="warning")
    for p in pkg.problems:
        sec.note(f"<b>Cannot be made:</b> {esc(p)}", kind="warning")

    sec = page.section("Linkage loads", "loads")
    mu_lo, mu_hi = L.transmission_angle_range_rad
    sec.p("The torque each rocker delivers to its wing's flapping spring (the wing's inertia, aerodynamic and spar "
          "torques about the flapping axis) turned into link forces by virtual work on the massless links: the "
          "coupler force is the rocker torque over d<i>b</i>/d&theta;<sub>4</sub> = <i>c</i> sin(&theta;<sub>3</sub> "
          "&minus; &theta;<sub>4</sub>). Peak crank torque "
          f"{page.num('loads.max_crank_torque_Nm', L.max_crank_torque_Nm, 'mN*m', scale=1e3)}; peak coupler force "
          f"{page.num('loads.max_coupler_force_N.left', L.max_coupler_force_N['left'], 'N')} (left), "
          f"{page.num('loads.max_coupler_force_N.right', L.max_coupler_force_N['right'], 'N')} (right); "
          f"transmission angle between "
          f"{page.num('loads.transmission_angle_min_rad', mu_lo, 'deg', scale=180 / math.pi)}"
          f" and {page.num('loads.transmission_angle_max_rad', mu_hi, 'deg', scale=180 / math.pi)}.")
    rows = []
    for p in L.pin_force_N:
        rows.append([esc(p.replace("_", " ")),
                     page.num(f"loads.pins.{p}.diameter_m", L.pin_diameter(p), "mm", scale=1e3),
                     page.num(f"loads.pins.{p}.max_force_N", L.max_pin_force_N(p), "N"),
                     page.num(f"loads.pins.{p}.bearing_stress_Pa", L.bearing_stress_Pa(p), "MPa", scale=1e-6),
                     page.num(f"loads.pins.{p}.shear_stress_Pa", L.shear_stress_Pa(p), "MPa", scale=1e-6)])
    sec.table(["pin", "diameter", "peak force", "bearing stress", "shear stress"], rows,
              caption=f"Bearing stress on a {esc(f'{1e3 * L.link_thickness_m:g}')} mm plate. The wings' own lift "
                      "and drag on their hinges are not in these loads.")
    sec.figure(figure, "Every linkage load over one steady revolution against the crank shaft angle.",
               "crank and rocker torques, coupler forces, pin forces and transmission angles over one revolution")
    rows = []
    for link in pkg.links:
        k = f"links.{link.name}"
        rows.append([esc(link.name), page.num(k + ".length_m", link.length_m, "mm", scale=1e3, sig=5),
                     page.num(k + ".web_m", link.web_m, "mm", scale=1e3),
                     page.num(k + ".bearing_margin", link.bearing_margin, ""),
                     page.num(k + ".shear_margin", link.shear_margin, ""),
                     page.num(k + ".mass_kg", link.mass_kg, "mg", scale=1e6),
                     esc(link.message)])
    sec.table(["link (two each)", "pin-centre distance", "web between holes", "bearing margin", "pin shear margin",
               "mass each", "check"], rows)

    sec = page.section("Drawings", "drawings")
    tol = pkg.rules.tolerances
    sec.p("One sheet per stock (plate or strip of one thickness) and one for the turned parts, each at 1:1 in a frame "
          "of the smallest ISO paper that holds it, with a title block, a scale bar and every part labelled; parts "
          "smaller than 20 mm are also drawn enlarged in a detail view, where their dimensions are. "
          "<code>parts.dxf</code> for CAD and cutters (layers CUT, ENGRAVE, DIMENSION, TITLE and VIEW for views "
          "that are not cut), <code>parts.svg</code> and <code>parts.pdf</code> the same sheets. Every hole carries "
          f"its diameter and fit (ISO 286: {esc(tol.pin_hole_fit)} where a pin or the shaft turns, "
          f"{esc(tol.glued_fit)} where a part is glued), the links' pin-centre distances "
          f"&plusmn;{esc(f'{tol.centre_mm:g}')} mm (they are the model's link lengths), other lengths {esc(tol.standard)}. Issue <code>{esc(pkg.issue)}</code>: a hash "
          "of the inputs, so the package is the same byte for byte when built again.")
    sec.table(["sheet", "paper", "parts"],
              [[f"{sh.number}: {esc(sh.title.split(':')[0])}", esc(sh.paper),
                esc(", ".join(p.label for p in sh.parts))] for sh in pkg.sheets])
    if drawing_svg is not None and Path(drawing_svg).is_file():
        data = base64.b64encode(Path(drawing_svg).read_bytes()).decode("ascii")
        sec.raw(f"<figure><img alt='the drawing sheets' style='width:100%' src='data:image/svg+xml;base64,{data}'>"
                f"<figcaption>The drawing sheets (<code>parts.svg</code>; one page each in <code>parts.pdf</code>)."
                f"</figcaption></figure>")

    sec = page.section("Bill of materials and mass budget", "bom")
    rows = [[esc(i.part), esc(i.material), str(i.quantity),
             page.num(f"bom.{_key(i.part)}.mass_kg", i.mass_kg, "mg", scale=1e6), esc(i.source)]
            for i in pkg.budget.items]
    rows.append(["<b>total</b>", "", "", "<b>" + page.num("total_mass_kg", pkg.total_mass_kg, "g", scale=1e3) + "</b>",
                 ""])
    sec.table(["part", "material", "quantity", "mass", "from"], rows, caption="bom.csv")
    sec.p(f"The mission's budget, with which <code>flapmech optimize</code> weighs the vehicle, totals "
          f"{page.num('mission_total_mass_kg', pkg.mission_budget.total_mass_kg, 'g', scale=1e3)} (its 5.0 g for "
          f"wings, frame and four-bar as the paper gives it); the built vehicle "
          f"{page.num('total_mass_kg', pkg.total_mass_kg, 'g', scale=1e3)}. The coupled steady state lifts "
          f"{page.num('total_lift_N', pkg.steady.total_lift_N, 'mN', scale=1e3)}: lift / weight "
          f"{page.num('lift_margin', pkg.lift_margin, '')} for the built vehicle. <code>mission-built.toml</code> is "
          f"the mission with the built parts in its budget: "
          f"<code>flapmech optimize --mission mission-built.toml</code> "
          f"weighs the vehicle with them.")
    return page


def page_num_free(x: float) -> str:
    return esc(f"{x:.4g}")


def _key(part: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in part).strip("_")


def write_build_page(pkg, out, figure: Path, drawing_svg: Path | None = None) -> Path:
    """Write ``build.html`` and ``build-summary.json`` into ``out``; return the page's path."""
    out = Path(out)
    page = build_page(pkg, figure, drawing_svg if drawing_svg is not None else out / "parts.svg")
    (out / "build-summary.json").write_text(json.dumps(page.summary, indent=2) + "\n")
    path = out / "build.html"
    path.write_text(page.render(), encoding="utf-8")
    return path
