"""``flapmech build``: loads checked by an independent static balance and by energy, drawings read
back, the mass budget, the build page in a browser, and the command's errors.

The coupled steady state of the default design is solved once (module fixture).
"""

from __future__ import annotations

import csv
import json
import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import assume, given, settings
from helpers import assert_figures_decoded, assert_one_line_error, check_numbers, parse, rendered_dom, run_cli
from hypothesis import strategies as st

from flapmech.build.package import BuildRules, build_vehicle, spring_duties, write_package
from flapmech.optimize import default_mission


@pytest.fixture(scope="module")
def steady():
    from flapmech.solvers.drivetrain import drivetrain_steady_state

    res = drivetrain_steady_state()
    assert res.converged
    return res


@pytest.fixture(scope="module")
def pkg(steady):
    return build_vehicle(steady=steady)


@pytest.fixture(scope="module")
def written(pkg, tmp_path_factory):
    out = tmp_path_factory.mktemp("build")
    return out, write_package(pkg, out)


# ---- loads ---------------------------------------------------------------------------------------------

def _static_balance(bar, t2, rocker_torque_Nm):
    """Pin forces and crank torque of one massless four-bar by the equilibrium of each link.

    Unknowns: forces on the crank at O2 and at A (from the coupler), on the coupler at B (from the
    rocker), on the rocker at O4, and the crank torque T2 (9); equations: force and moment balance
    of crank, coupler and rocker (9). Action and reaction at A and B are built in. The rocker
    carries the couple -T4 from its spring.
    """
    j = bar.joints(t2)
    O2, A, B, O4 = j.crank_pivot, j.crank_pin, j.rocker_pin, j.rocker_pivot

    def cross(r):  # moment of a force (fx, fy) at lever r: r_x f_y - r_y f_x
        return np.array([-r[1], r[0]])

    M = np.zeros((9, 9))
    rhs = np.zeros(9)
    # unknowns: [F_O2 (2), F_A (2, on the crank from the coupler), F_B (2, on the coupler from the rocker),
    #            F_O4 (2), T2]
    # crank: F_O2 + F_A = 0; moment about O2: (A - O2) x F_A + T2 = 0
    M[0, 0] = M[0, 2] = 1
    M[1, 1] = M[1, 3] = 1
    M[2, 2:4] = cross(A - O2)
    M[2, 8] = 1
    # coupler: -F_A + F_B = 0; moment about A: (B - A) x F_B = 0
    M[3, 2], M[3, 4] = -1, 1
    M[4, 3], M[4, 5] = -1, 1
    M[5, 4:6] = cross(B - A)
    # rocker: -F_B + F_O4 = 0; moment about O4: (B - O4) x (-F_B) - T4 = 0
    M[6, 4], M[6, 6] = -1, 1
    M[7, 5], M[7, 7] = -1, 1
    M[8, 4:6] = -cross(B - O4)
    rhs[8] = rocker_torque_Nm
    x = np.linalg.solve(M, rhs)
    return {"F_O2": x[0:2], "F_A": x[2:4], "F_B": x[4:6], "F_O4": x[6:8], "T2": x[8],
            "u": (B - A) / np.linalg.norm(B - A)}


def test_coupler_force_agrees_with_an_independent_static_balance(steady, pkg):
    L, lk = pkg.loads, steady.linkage
    tl, tr = lk.crank_angles(L.crank_angle_rad)
    n_checked = 0
    for k in range(0, L.time_s.size, 37):
        sides = ((lk.left, tl[k], -L.rocker_torque_left_Nm[k], L.coupler_force_left_N[k], "left"),
                 (lk.right, tr[k], L.rocker_torque_right_Nm[k], L.coupler_force_right_N[k], "right"))
        for bar, t2, T4, f, side in sides:
            sol = _static_balance(bar, t2, T4)
            # the coupler pushes the rocker (-F_B: F_B acts on the coupler) along B - A with f, compression
            # positive, and along nothing else (a two-force member)
            assert float(-sol["F_B"] @ sol["u"]) == pytest.approx(f, rel=1e-9, abs=1e-12)
            assert np.linalg.norm(sol["F_B"]) == pytest.approx(abs(f), rel=1e-9, abs=1e-12)
            assert np.linalg.norm(sol["F_O4"]) == pytest.approx(L.pin_force_N[f"rocker_pivot_{side}"][k], rel=1e-9,
                                                                abs=1e-12)
            n_checked += 1
        # the crank torques of both sides add to the shaft's load torque; the shaft bearing carries both
        # cranks' pivot forces
        left = _static_balance(lk.left, tl[k], -L.rocker_torque_left_Nm[k])
        right = _static_balance(lk.right, tr[k], L.rocker_torque_right_Nm[k])
        assert left["T2"] + right["T2"] == pytest.approx(L.crank_torque_Nm[k], rel=1e-8, abs=1e-12)
        assert np.linalg.norm(left["F_O2"] + right["F_O2"]) == pytest.approx(L.pin_force_N["shaft"][k], rel=1e-8,
                                                                              abs=1e-12)
    assert n_checked > 30


@settings(max_examples=40, deadline=None)
@given(a=st.floats(1e-3, 5e-3), b=st.floats(10e-3, 40e-3), c=st.floats(5e-3, 30e-3), d=st.floats(10e-3, 40e-3),
       theta2=st.floats(0.0, 2 * math.pi), torque=st.floats(-0.1, 0.1), branch=st.sampled_from(["open", "crossed"]))
def test_virtual_work_coupler_force_on_random_four_bars(a, b, c, d, theta2, torque, branch):
    from flapmech.actuator.linkage import FourBar
    from flapmech.build.loads import coupler_force

    bar = FourBar(ground_crank_xy_m=(0.0, 0.0), ground_rocker_xy_m=(0.3 * d, d), crank_m=a, coupler_m=b,
                  rocker_m=c, branch=branch)
    assume(bool(bar.can_assemble(theta2)))
    mu = float(bar.transmission_angle(theta2))
    assume(0.2 < mu < math.pi - 0.2)  # away from the toggle, where a finite torque needs an infinite force
    sol = _static_balance(bar, theta2, torque)
    f = float(coupler_force(bar, theta2, torque))
    assert float(-sol["F_B"] @ sol["u"]) == pytest.approx(f, rel=1e-8, abs=1e-9)
    # virtual work for the whole linkage: the crank torque is the transmission ratio times the rocker torque
    assert sol["T2"] == pytest.approx(float(bar.crank_torque(theta2, torque)), rel=1e-8, abs=1e-10)


def test_crank_torque_equals_the_drive_trains_load_torque(steady, pkg):
    # the compiled drive train sums G tau over both wings itself: an independent implementation
    assert np.max(np.abs(pkg.loads.crank_torque_Nm - steady.load_torque_Nm)) < 1e-9 * pkg.loads.max_crank_torque_Nm


def test_crank_power_is_the_wings_input_power(steady, pkg):
    # energy: over one period, the shaft's work on the linkage is what the levers put into the springs
    p = np.mean(pkg.loads.crank_torque_Nm * steady.crank_speed_rad_s)  # samples equally spaced in time
    assert p == pytest.approx(steady.total_input_power_W, rel=1e-6)  # measured 5e-9


def test_transmission_angles_reach_the_closed_form_extremes(steady, pkg):
    lo, hi = steady.linkage.transmission_angle_range_rad
    t_lo, t_hi = pkg.loads.transmission_angle_range_rad
    assert lo - 1e-12 <= t_lo and t_hi <= hi + 1e-12
    assert t_lo == pytest.approx(lo, abs=math.radians(0.1)) and t_hi == pytest.approx(hi, abs=math.radians(0.1))


def test_loads_export_and_plot(pkg):
    ds = pkg.loads.to_xarray()
    assert ds.sizes["time_s"] == pkg.loads.time_s.size and "pin_force_shaft_N" in ds
    fig = pkg.loads.plot()
    assert len(fig.axes) == 4
    d = pkg.loads.to_dict()
    assert set(d["pins"]) == set(pkg.loads.pin_force_N)
    assert d["pins"]["shaft"]["bearing_stress_Pa"] == pytest.approx(
        d["pins"]["shaft"]["max_force_N"] / (0.8e-3 * 1e-3))


def test_left_and_right_loads_mirror_each_other(pkg):
    peak = pkg.loads.max_coupler_force_N
    assert peak["left"] == pytest.approx(peak["right"], rel=1e-3)


def test_spring_duties_come_from_the_steady_state(steady, pkg):
    flap, rot, lock = spring_duties(steady)
    delta = np.abs(steady.phi_right_rad - steady.theta_right_rad)
    assert flap.max_deflection_rad >= delta.max()
    # the flapping spring is loaded both ways, about equally (the cycle is symmetric)
    assert flap.min_torque_Nm == pytest.approx(-flap.max_torque_Nm, rel=1e-2)
    # the positive and negative peaks differ by the linkage's asymmetry (~1e-6): either may be the larger
    assert flap.max_torque_Nm == pytest.approx(max(np.max(np.abs(pkg.loads.rocker_torque_right_Nm)),
                                                   np.max(np.abs(pkg.loads.rocker_torque_left_Nm))), rel=1e-5)
    assert rot.max_deflection_rad == pytest.approx(max(steady.left.max_rotation_deg, steady.right.max_rotation_deg)
                                                   * math.pi / 180, rel=1e-4)
    assert lock.quantity == 4 and lock.min_torque_Nm > 0  # the paper's lock law: a preloaded stop


# ---- drawings ----------------------------------------------------------------------------------------

def _link_lengths_mm(linkage):
    r = linkage.right
    return {"crank": 1e3 * r.crank_m, "coupler": 1e3 * r.coupler_m, "rocker": 1e3 * r.rocker_m}


def test_dxf_read_back_gives_the_link_lengths(written, steady):
    import ezdxf

    out, _ = written
    doc = ezdxf.readfile(out / "parts.dxf")
    assert doc.units == ezdxf.units.MM
    assert not doc.audit().has_errors
    groups = {name: list(g) for name, g in doc.groups}
    for name, length in _link_lengths_mm(steady.linkage).items():
        centres = [np.array(e.dxf.center)[:2] for e in groups[name] if e.dxftype() == "CIRCLE"]
        assert len(centres) == 2
        assert np.linalg.norm(centres[1] - centres[0]) == pytest.approx(length, abs=0.01)
    # ground plate: shaft to each rocker pivot is the ground link, the pivots are mirror images
    holes = sorted((e.dxf.radius, tuple(e.dxf.center)[:2]) for e in groups["ground_plate"] if e.dxftype() == "CIRCLE")
    (r1, p1), (r2, p2), (r_shaft, shaft) = holes  # the shaft hole (0.8 mm) is the largest
    assert r_shaft == pytest.approx(0.4) and r1 == r2 == pytest.approx(0.25)
    d = 1e3 * steady.linkage.right.ground_m
    for p in (p1, p2):
        assert np.linalg.norm(np.subtract(p, shaft)) == pytest.approx(d, abs=0.01)
    assert p1[1] == pytest.approx(p2[1], abs=1e-6)
    assert np.linalg.norm(np.subtract(p1, p2)) == pytest.approx(2e3 * abs(steady.linkage.right.ground_rocker_xy_m[0]),
                                                                abs=0.01)
    # the wing's outline spans the span and the chord
    wing = steady.design.wing
    poly = next(e for e in groups["wing"] if e.dxftype() == "LWPOLYLINE")
    xy = np.array([p[:2] for p in poly.get_points()])
    assert np.ptp(xy[:, 0]) == pytest.approx(1e3 * wing.span_m, abs=0.01)
    assert np.ptp(xy[:, 1]) == pytest.approx(1e3 * wing.chord_m, abs=0.01)  # rectangular planform


def test_flexure_leaves_are_drawn_to_size(written, pkg):
    import ezdxf

    out, _ = written
    groups = {name: list(g) for name, g in ezdxf.readfile(out / "parts.dxf").groups}
    clamp = 1e3 * pkg.rules.springs.clamp_length_m
    for s in pkg.springs:
        if s.kind != "flexure":
            continue
        poly = next(e for e in groups[f"{s.name}_spring_leaf"] if e.dxftype() == "LWPOLYLINE")
        xy = np.array([p[:2] for p in poly.get_points()])
        assert np.ptp(xy[:, 0]) == pytest.approx(1e3 * s.length_m + 2 * clamp, abs=1e-9)  # both clamped ends
        assert np.ptp(xy[:, 1]) == pytest.approx(1e3 * s.width_m, abs=1e-9)
        edges = sorted(e.dxf.start[0] for e in groups[f"{s.name}_spring_leaf"] if e.dxftype() == "LINE")
        assert edges[1] - edges[0] == pytest.approx(1e3 * s.length_m, abs=1e-9)  # the free length between them


def _shown(doc, e) -> float:
    """What a DIMENSION entity shows: its measured distance times its style's DIMLFAC."""
    return e.get_measurement() * doc.dimstyles.get(e.dxf.dimstyle).dxf.dimlfac


def test_every_drawn_dimension_is_the_parts_geometry(written, pkg, steady):
    import ezdxf

    out, _ = written
    doc = ezdxf.readfile(out / "parts.dxf")
    groups = {name: list(g) for name, g in doc.groups}
    rules, lk = pkg.rules, steady.linkage
    link_mm = _link_lengths_mm(lk)
    pin, shaft = 1e3 * rules.pin_diameter_m, 1e3 * rules.shaft_diameter_m
    width = 1e3 * rules.link_width_factor * max(rules.pin_diameter_m, rules.shaft_diameter_m)
    checked = 0
    for name, length in link_mm.items():
        # the 1 mm crank and the 2 mm rocker carry their dimensions in a detail view
        group = next((g for g in groups if g.startswith(f"{name}_detail")), name)
        dims = [e for e in groups[group] if e.dxftype() == "DIMENSION"]
        centres = [_shown(doc, e) for e in dims if e.dxf.text.endswith("%%p0.02")]
        assert centres == [pytest.approx(length, abs=1e-9)]  # the pin-centre distance is the link length
        holes = sorted(_shown(doc, e) for e in dims if "H7" in e.dxf.text)
        assert holes == pytest.approx(sorted([pin, shaft if name == "crank" else pin]), abs=1e-12)
        outline = sorted(_shown(doc, e) for e in dims if not e.dxf.text.endswith("%%p0.02") and "H7" not in e.dxf.text)
        assert outline == pytest.approx(sorted([width, length + width]), abs=1e-9)
        checked += len(dims)
    # the ground plate: shaft to each rocker pivot is the ground link; the holes are the shaft's and the pins'
    dims = [e for e in groups["ground_plate"] if e.dxftype() == "DIMENSION"]
    assert sorted(_shown(doc, e) for e in dims if e.dxf.text.endswith("%%p0.02")) == pytest.approx(
        [1e3 * lk.left.ground_m, 1e3 * lk.right.ground_m], abs=1e-9)
    assert sorted(_shown(doc, e) for e in dims if "H7" in e.dxf.text) == pytest.approx([pin, pin, shaft], abs=1e-12)
    checked += len(dims)
    # every diameter dimension is the diameter of a hole of its part
    for name, ents in groups.items():
        circles = [2 * e.dxf.radius for e in ents if e.dxftype() == "CIRCLE"]
        for e in ents:
            if e.dxftype() == "DIMENSION" and e.dimtype == 3:  # diameter
                lfac = doc.dimstyles.get(e.dxf.dimstyle).dxf.dimlfac
                assert any(abs(_shown(doc, e) - d * lfac) < 1e-9 for d in circles), (name, e.dxf.text)
                checked += 1
    assert checked >= 35


def test_every_sheet_has_a_title_block_and_a_scale_bar(written, pkg):
    import ezdxf

    out, _ = written
    doc = ezdxf.readfile(out / "parts.dxf")
    titles = [e.dxf.text for e in doc.modelspace().query("TEXT[layer=='TITLE']")]
    n = len(pkg.sheets)
    assert n >= 5 and sum(t == f"flapmech build: {pkg.name}" for t in titles) == n
    assert sum(t == "0 - 10 mm at 1:1" for t in titles) == n
    assert sum(t.startswith(f"issue {pkg.issue} (from the inputs)") for t in titles) == n
    assert sum(t.startswith("material: ") for t in titles) == n and any("scale: 1:1; detail A 10:1" in t
                                                                         for t in titles)
    # the parts labelled in words
    for words in ("ground plate, 1 off", "wing holder collar", "crank shaft", "detail C: motor mount, 2:1, 1 off"):
        assert any(t.startswith(words) for t in titles), words
    assert not any("_" in t for t in titles if " off" in t)
    # the parts to cut are on CUT, the views and details are not
    layers = {e.dxf.layer for e in doc.groups.get("coupler")}
    assert "CUT" in layers and {e.dxf.layer for e in doc.groups.get("crank_shaft")}.isdisjoint({"CUT"})


def test_svg_and_pdf_show_the_same_sheets(written, pkg):
    out, _ = written
    root = ET.parse(out / "parts.svg").getroot()  # raises on invalid XML
    assert root.get("width").endswith("mm") and root.get("height").endswith("mm")
    # every sheet stacked: the drawing is as tall as the sheets and the gaps between them
    height = sum(s.height_mm for s in pkg.sheets) + 30.0 * (len(pkg.sheets) - 1)
    assert float(root.get("height")[:-2]) == pytest.approx(height + 4.0, abs=1.0)
    pdf = (out / "parts.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")

    boxes = [tuple(float(v) for v in m.groups()) for m in re.finditer(
        rb"/MediaBox \[ *0 0 ([0-9.]+) ([0-9.]+) *\]", pdf)]
    assert [(round(w / 72 * 25.4), round(h / 72 * 25.4)) for w, h in boxes] == [
        (round(s.width_mm), round(s.height_mm)) for s in pkg.sheets]


def test_the_package_is_the_same_byte_for_byte_when_built_again(written, capsys, monkeypatch, tmp_path):
    """``flapmech build`` solves the default vehicle's operating point and builds it again: every file
    is the module's package byte for byte, and its table fits an 80-column terminal."""
    out, files = written
    monkeypatch.setenv("COLUMNS", "80")
    rc, text, err = run_cli(capsys, ["build", "--out", str(tmp_path / "again")])
    assert rc == 0, err
    assert "…" not in text and not [line for line in text.splitlines() if len(line) > 80], text
    again = json.loads((tmp_path / "again" / "build.json").read_text())["files"]
    assert [f.split("/")[-1] for f in again] == [f.name for f in files]
    for a in files:
        b = tmp_path / "again" / a.name
        if a.name == "build.json":  # it lists the files written, in their folder
            assert a.read_text().replace(str(out), "") == b.read_text().replace(str(tmp_path / "again"), "")
        else:
            assert a.read_bytes() == b.read_bytes(), a.name


def test_a_failed_write_leaves_the_package_as_it_was(written, pkg, tmp_path, monkeypatch):
    import shutil

    import flapmech.build.package as package

    good = tmp_path / "good"
    shutil.copytree(written[0], good)  # a package written before
    before = {f.name: f.read_bytes() for f in good.iterdir()}
    assert set(before) == {f.name for f in written[1]}

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(package, "write_pdf", broken)
    with pytest.raises(OSError, match="disk full"):
        write_package(pkg, good)
    assert {f.name: f.read_bytes() for f in good.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good"]  # no temporary folder left


# ---- bill of materials and mass budget --------------------------------------------------------------------

def test_bom_csv_adds_up_and_matches_the_budget(written, pkg):
    out, _ = written
    rows = list(csv.DictReader((out / "bom.csv").open()))
    total = rows.pop()
    assert total["part"] == "total"
    assert math.fsum(float(r["mass_kg"]) for r in rows) == pytest.approx(float(total["mass_kg"]), rel=1e-5)
    assert float(total["mass_kg"]) == pytest.approx(pkg.total_mass_kg, rel=1e-6)
    parts = {r["part"] for r in rows}
    assert {"crank", "coupler", "rocker", "ground plate", "pin", "wing spar", "wing membrane", "motor"} <= parts
    assert any(p.startswith("flapping spring") for p in parts) and any(p.startswith("lock spring") for p in parts)


def test_mission_budget_is_the_optimizers_weight(pkg):
    from flapmech.wing.geometry import mass_properties

    v = default_mission().vehicle
    wm = mass_properties(pkg.design.wing).mass_kg
    assert pkg.mission_budget.total_mass_kg == pytest.approx(v.mass_kg(wm), rel=1e-12)
    # the built budget keeps the mission's motor, gearbox, battery and control and replaces the rest
    assert pkg.budget.mass_of("mission") == pytest.approx(v.motor_mass_kg + v.gearbox_mass_kg + v.battery_mass_kg
                                                          + v.control_mass_kg)
    assert pkg.budget.mass_of("design") == pytest.approx(2 * wm, rel=1e-12)


def test_the_built_masses_feed_the_missions_budget(written, pkg):
    from flapmech.optimize import load_mission
    from flapmech.wing.geometry import mass_properties

    out, files = written
    assert out / "mission-built.toml" in files
    built = load_mission(out / "mission-built.toml")
    wm = mass_properties(pkg.design.wing).mass_kg
    # the optimizer's own mass function on the written mission gives the BOM's total
    assert built.vehicle.mass_kg(wm) == pytest.approx(pkg.total_mass_kg, rel=1e-6)
    assert built.bounds == pkg.mission.bounds and built.requirements == pkg.mission.requirements


def test_link_masses_are_plate_area_times_thickness(pkg):
    coupler = next(link for link in pkg.links if link.name == "coupler")
    w = 3.0 * 0.8e-3  # link width: 3 x the shaft hole (the largest hole)
    area = coupler.length_m * w + math.pi * (w / 2) ** 2 - 2 * math.pi * (0.5e-3 / 2) ** 2
    assert coupler.mass_kg == pytest.approx(area * 1e-3 * 1550.0, rel=1e-3)


def test_default_vehicle_can_be_built(pkg):
    assert pkg.feasible, pkg.problems
    d = pkg.to_dict()
    assert [s["name"] for s in d["springs"]] == ["flapping", "rotation", "lock"]
    for s in d["springs"]:
        assert s["kind"] in ("torsion", "flexure") and s["max_stress_Pa"] < s["allowable_stress_Pa"]


def test_a_link_that_cannot_be_made_is_reported(steady):
    pkg = build_vehicle(steady=steady, rules=BuildRules(pin_diameter_m=1.0e-3, shaft_diameter_m=1.0e-3))
    assert not pkg.feasible
    assert any(p.startswith("crank:") and "eccentric" in p for p in pkg.problems)


def test_the_mass_budget_weighs_each_part_once(pkg, steady):
    names = [i.part for i in pkg.budget.items]
    assert len(names) == len(set(names))
    bare = build_vehicle(steady=steady, rules=BuildRules(fittings=False))
    fittings = {"wing holder tube", "wing holder collar", "crank shaft", "motor mount", "flapping spring clamps",
                "rotation spring clamps", "lock spring clamps"}
    assert set(names) - {i.part for i in bare.budget.items} == fittings
    # the fittings add their own masses and nothing else
    added = math.fsum(i.mass_kg for i in pkg.budget.items if i.part in fittings)
    assert pkg.total_mass_kg - bare.total_mass_kg == pytest.approx(added, rel=1e-12)
    # the drawn flat parts weigh their area x thickness x density, each once
    by_name = {p.name: p for p in pkg.parts}
    mount = next(i for i in pkg.budget.items if i.part == "motor mount")
    assert mount.mass_kg == pytest.approx(by_name["motor_mount"].area_mm2() * 1e-9 * 1550.0, rel=1e-12)


def test_a_package_not_laid_out_on_sheets_weighs_and_sizes_the_same(pkg, steady):
    """What a search weighs (``sheets=False``): the same springs, links, parts, loads and mass budget
    as the drawn package, to the last digit, without its sheets."""
    lean = build_vehicle(steady=steady, sheets=False)
    assert pkg.sheets and lean.sheets == () and lean.issue == ""
    assert lean.springs == pkg.springs and lean.links == pkg.links and lean.parts == pkg.parts
    assert [(i.part, i.quantity, i.mass_kg) for i in lean.budget.items] == \
        [(i.part, i.quantity, i.mass_kg) for i in pkg.budget.items]
    assert lean.total_mass_kg == pkg.total_mass_kg and lean.feasible == pkg.feasible
    assert lean.loads.max_crank_torque_Nm == pkg.loads.max_crank_torque_Nm


def test_a_design_builds_without_a_flywheel(pkg):
    assert not any(p.name == "flywheel" for p in pkg.parts)
    assert not any(i.part.startswith("flywheel") for i in pkg.budget.items)


@pytest.fixture(scope="module")
def other_vehicle():
    """The default vehicle with another gear ratio, a steel flywheel and a longer crank."""
    from flapmech.vehicle import default_vehicle

    v = default_vehicle().replace(name="other-vehicle", motor=dict(gear_ratio=28.0),
                                  flywheel=dict(radius_m=6e-3, thickness_m=2e-3, material="steel"),
                                  linkage=dict(right_crank_m=1.1e-3, left_crank_m=1.1e-3))
    return v, build_vehicle(vehicle=v)


def test_a_vehicle_is_built_as_it_is(other_vehicle, tmp_path):
    import ezdxf

    from flapmech.build.sheets import write_dxf
    from flapmech.solvers.drivetrain import drivetrain_steady_state

    v, pkg = other_vehicle
    # its operating point: the one its start-up reaches, as `flapmech drivetrain VEHICLE` solves it
    own = drivetrain_steady_state(v)
    assert pkg.steady.mean_crank_speed_hz == pytest.approx(own.mean_crank_speed_hz, rel=1e-9)
    assert pkg.steady.motor.gear_ratio == 28.0 and pkg.linkage.right.crank_m == pytest.approx(1.1e-3)
    d = pkg.to_dict()
    assert d["vehicle"] == "other-vehicle" and d["operating_point"]["gear_ratio"] == 28.0
    assert d["operating_point"]["flywheel_inertia_kg_m2"] == pytest.approx(v.flywheel_inertia_kg_m2)
    bom = {i.part: i for i in pkg.budget.items}
    assert bom["flywheel"].mass_kg == pytest.approx(7850.0 * math.pi * 6e-3 ** 2 * 2e-3, rel=1e-12)
    assert "flywheel hub" in bom and "28" in bom["gearbox"].note
    assert bom["battery"].mass_kg == v.battery.mass_kg and bom["battery"].source == "vehicle"
    write_dxf(list(pkg.sheets), tmp_path / "v.dxf", vehicle=pkg.name, issue=pkg.issue)
    doc = ezdxf.readfile(tmp_path / "v.dxf")
    groups = {name: list(g) for name, g in doc.groups}
    fw = [e for e in groups[next((g for g in groups if g.startswith("flywheel_detail")), "flywheel")]
          if e.dxftype() == "DIMENSION"]
    assert any(_shown(doc, e) == pytest.approx(12.0, abs=1e-9) for e in fw)  # the disc's diameter
    crank = next(g for g in groups if g.startswith("crank_detail"))
    assert [_shown(doc, e) for e in groups[crank] if e.dxftype() == "DIMENSION" and e.dxf.text.endswith(
        "%%p0.02")] == [pytest.approx(1.1, abs=1e-9)]
    assert any(t.dxf.text == "flapmech build: other-vehicle" for t in doc.modelspace().query("TEXT"))


def test_the_loads_figure_draws_coinciding_curves_once(pkg):
    fig = pkg.loads.plot()
    pins = fig.axes[2]
    labels = [line.get_label() for line in pins.get_lines()]
    # the six pins A, B and O4 of both sides carry |f| of their coupler: one curve, named for all six
    assert len(labels) < 7 and sum(label.count(" = ") + 1 for label in labels) == 7
    assert any(label.count(" = ") >= 2 for label in labels)


# ---- the build page in a browser ----------------------------------------------------------------------------

def test_build_page_in_headless_chromium(written, tmp_path):
    out, files = written
    page = out / "build.html"
    assert page in files
    html = page.read_text(encoding="utf-8")
    summary = json.loads((out / "build-summary.json").read_text())
    p = parse(rendered_dom(html, tmp_path, "build-probe.html"))
    assert p.sections == ["springs", "loads", "drawings", "bom"]
    assert len(p.imgs) == 2
    assert_figures_decoded(p.imgs)
    assert check_numbers(p.nums, summary) > 40


# ---- the command -----------------------------------------------------------------------------------------------

def test_build_command_bad_inputs(capsys, tmp_path):
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)))
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    out = str(tmp_path / "pkg")

    def refused(argv, *needles):
        rc, _, err = run_cli(capsys, argv)
        assert_one_line_error(rc, err, *needles)

    refused(["build", str(empty), "--out", out], "empty.toml", "empty")
    refused(["build", str(binary), "--out", out], "binary.toml", "not a text file")
    refused(["build", str(tmp_path), "--out", out], "not a file")
    refused(["build", str(tmp_path / "missing.toml"), "--out", out], "missing.toml")
    refused(["build"], "--out")
    refused(["build", "--out", str(a_file)], "file.txt", "not a folder")
    refused(["build", "--out", str(a_file / "sub")], "cannot write")
    refused(["build", "--out", out, "--spring-kind", "coil"], "--spring-kind", "flexure")
    refused(["build", "--out", out, "--safety-factor", "0.5"], "--safety-factor")


def test_build_command_json(capsys, tmp_path):
    out = tmp_path / "pkg"
    rc, text, err = run_cli(capsys, ["build", "--out", str(out), "--json", "--spring-kind", "torsion"])
    assert rc == 0, err
    d = json.loads(text)
    assert [s["kind"] for s in d["springs"]] == ["torsion"] * 3
    assert {"springs", "links", "bom", "total_mass_kg", "files"} <= set(d)
    for s in d["springs"]:
        assert {"name", "stiffness_Nm_per_rad", "kind", "material", "youngs_modulus_Pa", "max_stress_Pa",
                "allowable_stress_Pa", "mass_kg"} <= set(s)
        assert {"torsion": {"wire_diameter_m", "mean_coil_diameter_m", "active_turns"},
                "flexure": {"length_m", "width_m", "thickness_m"}}[s["kind"]] <= set(s)
    assert [link["name"] for link in d["links"]] == ["crank", "coupler", "rocker"]
    for link in d["links"]:
        assert {"name", "length_m", "pin_diameter_m", "max_force_N"} <= set(link)
    assert all({"part", "material", "quantity", "mass_kg"} <= set(b) for b in d["bom"])
    assert d["total_mass_kg"] == pytest.approx(math.fsum(b["mass_kg"] for b in d["bom"]))
    for f in d["files"]:
        assert (tmp_path / "pkg" / f.split("/")[-1]).is_file()
    assert json.loads((out / "build.json").read_text())["total_mass_kg"] == d["total_mass_kg"]


def test_a_spring_that_cannot_be_made_fails_the_command(capsys, tmp_path):
    import flapmech

    stiff = tmp_path / "stiff-lock.toml"
    # the default design with a lock stop storing ~11 J
    flapmech.save_design(flapmech.default_design().replace(springs=dict(K_r3_Nm_per_rad=20.0)), stiff)
    out = tmp_path / "pkg"
    rc, text, err = run_cli(capsys, ["build", str(stiff), "--out", str(out), "--json"])
    assert rc == 1
    d = json.loads(text)
    assert d["feasible"] is False
    lock = next(s for s in d["springs"] if s["name"] == "lock")
    assert lock["feasible"] is False and "cannot be made" in lock["message"]
    assert "cannot be made" in err and "lock" in err
    bom = (out / "bom.csv").read_text()
    assert "CANNOT BE MADE" in bom
    dxf = (out / "parts.dxf").read_text()
    assert "NOT DRAWN: lock spring" in dxf and "lock_spring_leaf" not in dxf and "lock_spring_clamp" not in dxf
    assert "Cannot be made" in (out / "build.html").read_text()


def test_build_command_builds_a_vehicle_file(capsys, tmp_path, other_vehicle):
    from flapmech.vehicle import save_vehicle

    v, pkg = other_vehicle
    path = save_vehicle(v, tmp_path / "other.toml")
    out = tmp_path / "pkg"
    rc, text, err = run_cli(capsys, ["build", str(path), "--out", str(out), "--json"])
    assert rc == 0, err
    d = json.loads(text)
    assert d["vehicle"] == "other-vehicle" and d["operating_point"]["gear_ratio"] == 28.0
    assert d["operating_point"]["link_lengths_m"]["crank"] == pytest.approx(1.1e-3)
    assert d["mean_crank_speed_hz"] == pytest.approx(pkg.steady.mean_crank_speed_hz, rel=1e-9)
    bom = {row["part"]: row for row in csv.DictReader((out / "bom.csv").open())}
    assert "flywheel" in bom and "flywheel hub" in bom and "total reduction 28" in bom["gearbox"]["note"]
    assert d["total_mass_kg"] == pytest.approx(pkg.total_mass_kg, rel=1e-12)
