"""Geometry of the drawn parts, without a steady state: bulged outlines, areas, hulls, round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapmech.build.drawings import fit_text, general_text, ground_plate, leaf_part, link_part, outline_points
from flapmech.build.loads import distinct_curves
from flapmech.build.sheets import compose, write_dxf


def _distance_to_segment(p, a, b):
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * (b - a)), axis=1)


@settings(max_examples=30, deadline=None)
@given(length=st.floats(0.5, 80.0), width=st.floats(0.5, 6.0))
def test_a_link_outline_is_the_stadium_around_its_holes(length, width):
    part = link_part("link", length, 0.3 * width, width)
    pts = outline_points(part.outline, 64)
    # every point of the outline, arcs included, is half a width from the segment between the holes
    d = _distance_to_segment(pts, np.array([0.0, 0.0]), np.array([length, 0.0]))
    assert np.allclose(d, width / 2, atol=1e-9)
    hole = math.pi * (0.3 * width) ** 2 / 4
    assert part.area_mm2() == pytest.approx(length * width + math.pi * width ** 2 / 4 - 2 * hole, rel=1e-3)


def test_the_ground_plate_holds_every_hole_with_its_margin():
    holes = [(0.0, 0.0, 0.8), (-3.6, 39.8, 0.5), (3.6, 39.8, 0.5)]
    plate = ground_plate(holes, 1.5)
    pts = outline_points(plate.outline)
    for x, y, d in holes:
        assert np.min(np.hypot(pts[:, 0] - x, pts[:, 1] - y)) >= d / 2 + 1.5 - 1e-2
    # a convex outline, counter-clockwise: every turn is to the left
    v = np.diff(np.vstack([pts, pts[:1]]), axis=0)
    assert np.all(v[:, 0] * np.roll(v[:, 1], -1) - v[:, 1] * np.roll(v[:, 0], -1) >= -1e-9)


def _dims_of(doc, group):
    """(measurement shown, text) of every DIMENSION of a DXF group: the measured distance times the
    dimension style's DIMLFAC (1 / scale in an enlarged detail)."""
    out = []
    for e in doc.groups.get(group):
        if e.dxftype() == "DIMENSION":
            lfac = doc.dimstyles.get(e.dxf.dimstyle).dxf.dimlfac
            out.append((e.get_measurement() * lfac, e.dxf.text))
    return out


def test_a_sheet_read_back_gives_every_dimension_of_its_parts(tmp_path):
    import ezdxf

    link = link_part("link", 20.0, 1.0, 3.0, title="test link")
    small = link_part("small", 1.0, 0.5, 1.5, title="small link")  # gets a detail view
    leaf = leaf_part("leaf", 30.0, 5.0, 2, clamp_mm=3.0)
    sheets = compose([link, small, leaf], vehicle="v", issue="abc")
    write_dxf(sheets, tmp_path / "s.dxf", vehicle="v", issue="abc", notes=["a note"])
    doc = ezdxf.readfile(tmp_path / "s.dxf")
    assert not doc.audit().has_errors
    assert {"CUT", "ENGRAVE", "DIMENSION", "TITLE", "VIEW"} <= {layer.dxf.name for layer in doc.layers}
    dims = _dims_of(doc, "link")
    # pin centres +-0.02, both holes H7 with their deviations, the overall length and width ISO 2768-m
    assert sorted(round(m, 9) for m, _ in dims) == [1.0, 1.0, 3.0, 20.0, 23.0]
    texts = dict((t, m) for m, t in dims)
    assert texts["<> %%p0.02"] == pytest.approx(20.0, abs=1e-12)
    assert texts["<> %%p0.2"] == pytest.approx(23.0, abs=1e-12)  # 23 mm: 6-30 mm is +-0.2
    assert sum("H7/g6 (+0.010/0)" in t for _, t in dims) == 2
    # the 1 mm link: no dimension at 1:1, all of them in its 10:1 detail, showing the true sizes
    assert _dims_of(doc, "small") == []
    detail = next(name for name, _ in doc.groups if name.startswith("small_detail"))
    assert sorted(round(m, 9) for m, _ in _dims_of(doc, detail)) == [0.5, 0.5, 1.0, 1.5, 2.5]
    assert all(e.dxf.layer != "CUT" for e in doc.groups.get(detail))  # a detail is not cut
    circles = [e for e in doc.groups.get(detail) if e.dxftype() == "CIRCLE"]
    assert [c.dxf.radius for c in circles] == pytest.approx([2.5, 2.5])  # 10 x 0.25 mm
    # the leaf: free length between the engraved clamp edges, the cut length with both clamped ends
    assert sorted(round(m, 9) for m, _ in _dims_of(doc, "leaf")) == [5.0, 30.0, 36.0]
    assert [e.dxf.layer for e in doc.groups.get("leaf") if e.dxftype() == "LINE"] == ["ENGRAVE"] * 2
    # one title block and one scale bar per sheet, the labels in words
    titles = [e.dxf.text for e in doc.modelspace().query("TEXT[layer=='TITLE']")]
    assert sum(t.startswith("flapmech build: v") for t in titles) == len(sheets)
    assert sum(t == "0 - 10 mm at 1:1" for t in titles) == len(sheets)
    assert any(t.startswith("test link, 1 off") for t in titles) and "a note" in titles
    assert any(t.startswith("detail A: small link, 10:1") for t in titles)


def test_tolerance_tables():
    # ISO 2768-1 m and ISO 286-2, read off the standards' tables
    assert [general_text(x) for x in (2.0, 5.0, 13.0, 40.0, 160.0)] == ["%%p0.1", "%%p0.1", "%%p0.2", "%%p0.3",
                                                                        "%%p0.5"]
    assert fit_text("H7/g6", 0.5) == "%%c<> H7/g6 (+0.010/0)"
    assert fit_text("g6", 0.8) == "%%c<> g6 (-0.002/-0.008)"
    assert fit_text("H7", 6.0) == "%%c<> H7 (+0.012/0)"


def test_the_same_parts_give_the_same_file(tmp_path):
    sheets = compose([link_part("a", 10.0, 1.0, 3.0)], vehicle="v", issue="abc")
    a = write_dxf(sheets, tmp_path / "a.dxf", vehicle="v", issue="abc").read_bytes()
    b = write_dxf(sheets, tmp_path / "b.dxf", vehicle="v", issue="abc").read_bytes()
    assert a == b


def test_distinct_curves_groups_equal_loads_once():
    x = np.linspace(0.0, 1.0, 50)
    groups = distinct_curves({"a": x, "b": x.copy(), "c": 2 * x, "d": x + 1e-12})
    assert [names for names, _ in groups] == [["a", "b", "d"], ["c"]]


def _ring_inertia_by_quadrature(rho, ri, ro, length, centre, n=60):
    """J about an axis across a ring (the ring's axis along x, the axis z through the origin):
    rho * integral of (x^2 + y^2) dV by the midpoint rule in x, r and the angle."""
    x = centre - length / 2 + (np.arange(n) + 0.5) * length / n
    r = ri + (np.arange(n) + 0.5) * (ro - ri) / n
    t = (np.arange(n) + 0.5) * 2 * math.pi / n
    X, R, T = np.meshgrid(x, r, t, indexing="ij")
    dv = (length / n) * ((ro - ri) / n) * (2 * math.pi / n) * R
    return rho * float(np.sum((X ** 2 + (R * np.cos(T)) ** 2) * dv))


def test_the_holder_collar_makes_up_the_designs_holder_inertia():
    from flapmech.build.fittings import collar_outer_radius_m, holder_parts
    from flapmech.build.package import BuildRules
    from flapmech.design import default_design

    ro = collar_outer_radius_m(5e-6, 8500.0, 1.5e-3, 3e-3, 0.0785)
    assert _ring_inertia_by_quadrature(8500.0, 0.75e-3, ro, 3e-3, 0.0785) == pytest.approx(5e-6, rel=1e-4)
    design = default_design()
    parts, items = holder_parts(design, 0.9e-3, BuildRules())
    tube, collar = parts
    # the tube's thin-rod inertia plus the collar's, re-computed from the drawn sizes, is J_h
    od, bore, length = tube.bounds()[3] * 2e-3, 0.9e-3, tube.bounds()[2] * 1e-3
    lam = 1550.0 * math.pi * (od ** 2 - bore ** 2) / 4
    lc, ro_c = collar.bounds()[2] * 1e-3, collar.bounds()[3] * 1e-3
    j = lam * length ** 3 / 3 + _ring_inertia_by_quadrature(8500.0, od / 2, ro_c, lc, length - lc / 2)
    assert j == pytest.approx(design.wing.holder_inertia_kg_m2, rel=1e-4)
    assert [i.quantity for i in items] == [2, 2]
    assert items[1].unit_mass_kg == pytest.approx(8500.0 * math.pi * (ro_c ** 2 - (od / 2) ** 2) * lc, rel=1e-12)
