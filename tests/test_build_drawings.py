"""Geometry of the drawn parts, without a steady state: bulged outlines, areas, hulls, round trips."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flapmech.build.drawings import outline_points, ground_plate, layout, leaf_part, link_part, write_dxf, write_svg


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


def test_svg_arcs_and_dxf_bulges_describe_the_same_outline(tmp_path):
    import ezdxf

    sheet = layout([link_part("a", 10.0, 1.0, 3.0), leaf_part("leaf", 20.0, 5.0, 2)])
    write_dxf(sheet, tmp_path / "s.dxf", notes=["a note"])
    write_svg(sheet, tmp_path / "s.svg", notes=["a note"])
    root = ET.parse(tmp_path / "s.svg").getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    d = root.find(".//s:g[@id='part-a']/s:path", ns).get("d").split()
    arcs = [i for i, tok in enumerate(d) if tok == "A"]
    assert len(arcs) == 2 and all(float(d[i + 1]) == pytest.approx(1.5) for i in arcs)  # radius = width / 2
    doc = ezdxf.readfile(tmp_path / "s.dxf")
    poly = next(e for e in doc.groups.get("a") if e.dxftype() == "LWPOLYLINE")
    assert [round(p[4], 9) for p in poly.get_points("xyseb")] == [0.0, 1.0, 0.0, 1.0]  # two half-circles
    assert "a note" in (tmp_path / "s.svg").read_text()
    # parts laid out without overlap
    boxes = [(p.bounds()[0] + p.offset[0], p.bounds()[2] + p.offset[0]) for p in sheet]
    assert boxes[0][1] < boxes[1][0]
