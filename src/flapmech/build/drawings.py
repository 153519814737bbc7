"""Drawings of the parts, 1:1 in mm: the double four-bar's links, its ground plate, the wings.

One geometry, two writers: :func:`parts` turns the linkage and the wing into :class:`Part` s
(closed outlines as polylines with DXF bulges, pin holes as circles, the spar as lines, in mm in
each part's own frame), :func:`layout` places them on one sheet, and :func:`write_dxf` (ezdxf) and
:func:`write_svg` write the same sheet. Each part is a DXF group and an SVG ``<g>`` of its name,
so a reader (or a test) finds its holes; the distance between a link's hole centres is the
linkage's link length.

Layers: ``CUT`` (outlines and holes: what a laser cutter cuts), ``SPAR`` (the wing's spar rod,
to glue, not to cut), ``LABEL`` (part names).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

__all__ = ["Part", "layout", "leaf_part", "link_part", "outline_points", "parts", "write_dxf", "write_svg"]

LAYERS = {"CUT": 7, "SPAR": 1, "LABEL": 3}  # DXF colour numbers: white/black, red, green
LABEL_MM = 1.5  # text height of the part labels
LABEL_CHAR_MM = 0.6 * LABEL_MM  # their width per character (sans-serif, about)


@dataclass(frozen=True)
class Part:
    """One flat part in its own frame (mm).

    Attributes
    ----------
    name : str
    outline : tuple of (x, y, bulge)
        Closed polyline; a bulge b on a vertex bends the segment to the next one into an arc of
        included angle 4 atan(b), counter-clockwise for b > 0 (the DXF convention).
    holes : tuple of (x, y, diameter)
    lines : tuple of ((x1, y1), (x2, y2))
        Lines on the SPAR layer.
    quantity : int
    material, thickness_mm : str, float
    note : str
    """

    name: str
    outline: tuple
    holes: tuple = ()
    lines: tuple = ()
    quantity: int = 1
    material: str = ""
    thickness_mm: float = math.nan
    note: str = ""
    offset: tuple = (0.0, 0.0)  # where the layout puts the part's origin on the sheet (mm)

    def bounds(self):
        """(xmin, ymin, xmax, ymax) of the outline in the part frame (arcs included)."""
        pts = outline_points(self.outline)
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())

    @property
    def label(self) -> str:
        return f"{self.name} x{self.quantity}" + (f" ({self.material})" if self.material else "")

    def area_mm2(self) -> float:
        """Area inside the outline minus the holes (mm^2)."""
        pts = outline_points(self.outline, 256)
        x, y = pts[:, 0], pts[:, 1]
        a = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        return a - sum(math.pi * d * d / 4 for _, _, d in self.holes)


def _arc_points(p0, p1, bulge, n):
    """Points (excluding p0, including p1) along the bulged segment p0 -> p1."""
    (x0, y0), (x1, y1) = p0, p1
    if bulge == 0.0:
        return [(x1, y1)]
    theta = 4.0 * math.atan(bulge)  # included angle, signed
    chord = math.hypot(x1 - x0, y1 - y0)
    r = chord / (2.0 * math.sin(abs(theta) / 2.0))
    mx, my = (x0 + x1) / 2, (y0 + y1) / 2
    # centre: from the midpoint, perpendicular to the chord, to the left for a CCW arc
    h = r * math.cos(theta / 2.0) * (1 if theta > 0 else -1)
    ux, uy = (x1 - x0) / chord, (y1 - y0) / chord
    cx, cy = mx - uy * h, my + ux * h
    a0 = math.atan2(y0 - cy, x0 - cx)
    return [(cx + r * math.cos(a0 + theta * k / n), cy + r * math.sin(a0 + theta * k / n)) for k in range(1, n + 1)]


def outline_points(outline, n_arc: int = 32) -> np.ndarray:
    """Points (mm) along a closed bulged outline, each arc sampled with ``n_arc`` segments."""
    pts = []
    m = len(outline)
    for i in range(m):
        x, y, b = outline[i]
        nx, ny, _ = outline[(i + 1) % m]
        pts += _arc_points((x, y), (nx, ny), b, n_arc if b else 1)
    return np.array(pts)


def link_part(name: str, length_mm: float, hole_mm: float, width_mm: float, **kwargs) -> Part:
    """A straight link: a stadium of ``width_mm`` around two holes ``length_mm`` apart on the x axis."""
    h = width_mm / 2.0
    outline = ((0.0, -h, 0.0), (length_mm, -h, 1.0), (length_mm, h, 0.0), (0.0, h, 1.0))
    return Part(name, outline, holes=((0.0, 0.0, hole_mm), (length_mm, 0.0, hole_mm)), **kwargs)


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def ground_plate(holes, margin_mm: float, **kwargs) -> Part:
    """A plate around ``holes`` ((x, y, d) mm): the convex hull of circles ``margin_mm`` beyond each hole."""
    t = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
    ring = []
    for x, y, d in holes:
        r = d / 2 + margin_mm
        ring.append(np.stack([x + r * np.cos(t), y + r * np.sin(t)], axis=1))
    hull = _hull(np.concatenate(ring))
    return Part("ground_plate", tuple((float(x), float(y), 0.0) for x, y in hull), holes=tuple(holes), **kwargs)


def wing_part(wing, spar_diameter_mm: float, **kwargs) -> Part:
    """The planform of one wing in its frame: span along +x from the flapping axis, chord toward -y
    behind the straight spar (the leading edge, y = 0); the spar on the SPAR layer."""
    from flapmech.wing.geometry import chord_at

    r0, R = 1e3 * wing.root_offset_m, 1e3 * wing.span_m
    eta = np.linspace(0.0, 1.0, 2 if wing.planform == "rectangular" else 41)
    c = 1e3 * np.asarray(chord_at(wing, eta), dtype=float)
    le = [(r0, 0.0), (r0 + R, 0.0)]
    te = [(r0 + R * e, -ci) for e, ci in zip(eta[::-1], c[::-1])]
    pts = le + [p for p in te if not (abs(p[0] - (r0 + R)) < 1e-12 and abs(p[1]) < 1e-12)]
    outline = tuple((float(x), float(y), 0.0) for x, y in pts)
    h = spar_diameter_mm / 2
    spar = (((0.0, h), (r0 + R, h)), ((0.0, -h), (r0 + R, -h)), ((0.0, h), (0.0, -h)), ((r0 + R, h), (r0 + R, -h)))
    return Part("wing", outline, lines=spar, **kwargs)


def leaf_part(name: str, length_mm: float, width_mm: float, quantity: int, **kwargs) -> Part:
    """A flexure leaf: a rectangle ``length_mm`` x ``width_mm`` (the free length; clamping ends are the builder's)."""
    outline = ((0.0, 0.0, 0.0), (length_mm, 0.0, 0.0), (length_mm, width_mm, 0.0), (0.0, width_mm, 0.0))
    return Part(name, outline, quantity=quantity, **kwargs)


def layout(items, gap_mm: float = 6.0, width_mm: float = 200.0) -> list[Part]:
    """Place parts left to right in rows at most ``width_mm`` wide, ``gap_mm`` apart; returns copies
    with their ``offset`` set (the first row at y = 0, later rows below)."""
    placed, x, y, row_h = [], 0.0, 0.0, 0.0
    for p in items:
        x0, y0, x1, y1 = p.bounds()
        w, h = max(x1 - x0, LABEL_CHAR_MM * len(p.label)), y1 - y0  # room for the label below the part
        if x > 0 and x + w > width_mm:
            x, y, row_h = 0.0, y - row_h - gap_mm - 4.0, 0.0
        placed.append(replace(p, offset=(x - x0, y - y1)))
        x += w + gap_mm
        row_h = max(row_h, h)
    return placed


def parts(linkage, wing, *, pin_diameter_mm: float, shaft_diameter_mm: float, link_width_mm: float,
          spar_diameter_mm: float, plate_margin_mm: float, material: str = "", thickness_mm: float = math.nan,
          wing_material: str = "") -> list[Part]:
    """The parts of one vehicle: crank, coupler and rocker (two each), ground plate, wing (two).

    Links of the two sides have equal lengths (``DoubleFourBar``); the crank is drawn with its
    shaft hole (``shaft_diameter_mm``) and crank-pin hole.
    """
    common = dict(material=material, thickness_mm=thickness_mm)
    r = linkage.right
    links = [
        link_part("crank", 1e3 * r.crank_m, pin_diameter_mm, link_width_mm, quantity=2, **common),
        link_part("coupler", 1e3 * r.coupler_m, pin_diameter_mm, link_width_mm, quantity=2, **common),
        link_part("rocker", 1e3 * r.rocker_m, pin_diameter_mm, link_width_mm, quantity=2, **common),
    ]
    crank = links[0]
    links[0] = replace(crank, holes=((0.0, 0.0, shaft_diameter_mm), crank.holes[1]))
    holes = [(1e3 * linkage.right.ground_crank_xy_m[0], 1e3 * linkage.right.ground_crank_xy_m[1], shaft_diameter_mm)]
    for side in (linkage.left, linkage.right):
        holes.append((1e3 * side.ground_rocker_xy_m[0], 1e3 * side.ground_rocker_xy_m[1], pin_diameter_mm))
    plate = ground_plate(holes, plate_margin_mm, **common)
    wing_p = wing_part(wing, spar_diameter_mm, quantity=2, material=wing_material)
    return [*links, plate, wing_p]


# ---- writers --------------------------------------------------------------------------------------------

def _sheet_xy(p: Part, x, y):
    return x + p.offset[0], y + p.offset[1]


def _sheet_bottom(sheet: list[Part]) -> float:
    return min(p.bounds()[1] + p.offset[1] for p in sheet) - 8.0


def write_dxf(sheet: list[Part], path, notes=()) -> Path:
    """Write the sheet as a DXF (R2010, mm): each part a group of its name, outlines as closed
    LWPOLYLINEs with bulges, holes as CIRCLEs; ``notes`` (lines of text) below the parts."""
    import ezdxf
    from ezdxf import units

    doc = ezdxf.new("R2010", setup=False)
    doc.units = units.MM
    doc.header["$MEASUREMENT"] = 1  # metric
    for name, colour in LAYERS.items():
        doc.layers.add(name, color=colour)
    msp = doc.modelspace()
    for p in sheet:
        ents = [msp.add_lwpolyline([(*_sheet_xy(p, x, y), 0.0, 0.0, b) for x, y, b in p.outline],
                                   format="xyseb", close=True, dxfattribs={"layer": "CUT"})]
        for x, y, d in p.holes:
            ents.append(msp.add_circle(_sheet_xy(p, x, y), d / 2.0, dxfattribs={"layer": "CUT"}))
        for (x1, y1), (x2, y2) in p.lines:
            ents.append(msp.add_line(_sheet_xy(p, x1, y1), _sheet_xy(p, x2, y2), dxfattribs={"layer": "SPAR"}))
        x0, y0, _, _ = p.bounds()
        ents.append(msp.add_text(p.label, height=LABEL_MM, dxfattribs={"layer": "LABEL"}).set_placement(
            _sheet_xy(p, x0, y0 - 2.5)))
        doc.groups.new(p.name).extend(ents)
    y = _sheet_bottom(sheet)
    for k, line in enumerate(notes):
        msp.add_text(line, height=LABEL_MM, dxfattribs={"layer": "LABEL"}).set_placement((0.0, y - 2.5 * k))
    path = Path(path)
    doc.saveas(path)
    return path


def _svg_path(p: Part) -> str:
    out = []
    m = len(p.outline)
    x, y, _ = p.outline[0]
    out.append(f"M {_f(x)} {_f(y)}")
    for i in range(m):
        x0, y0, b = p.outline[i]
        x1, y1, _ = p.outline[(i + 1) % m]
        if b == 0.0:
            out.append(f"L {_f(x1)} {_f(y1)}")
        else:
            theta = 4.0 * math.atan(b)
            r = math.hypot(x1 - x0, y1 - y0) / (2.0 * math.sin(abs(theta) / 2.0))
            # drawn inside a y-up group: sweep 1 is the direction of increasing angle, i.e. CCW
            out.append(f"A {_f(r)} {_f(r)} 0 {int(abs(theta) > math.pi)} {int(theta > 0)} {_f(x1)} {_f(y1)}")
    out.append("Z")
    return " ".join(out)


def _f(v: float) -> str:
    return f"{v:.4f}".rstrip("0").rstrip(".") if v != 0 else "0"


def write_svg(sheet: list[Part], path, title: str = "flapmech build", notes=()) -> Path:
    """Write the sheet as SVG, 1:1 in mm (``width``/``height`` in mm, one user unit = 1 mm, y up
    inside the drawing group). Each part is a ``<g id="part-NAME">`` holding its outline
    ``<path>``, its holes ``<circle>`` and the spar ``<line>`` s; ``notes`` are text lines below the parts."""
    import xml.etree.ElementTree as ET

    boxes = [p.bounds() for p in sheet]
    xs = [b[0] + p.offset[0] for b, p in zip(boxes, sheet)] + [b[2] + p.offset[0] for b, p in zip(boxes, sheet)]
    ys = [b[1] + p.offset[1] for b, p in zip(boxes, sheet)] + [b[3] + p.offset[1] for b, p in zip(boxes, sheet)]
    xs += [b[0] + p.offset[0] + LABEL_CHAR_MM * len(p.label) for b, p in zip(boxes, sheet)]  # labels too
    xs += [LABEL_CHAR_MM * len(line) for line in notes]
    pad = 5.0
    x0, x1 = min(xs) - pad, max(xs) + pad
    y0, y1 = min(min(ys) - pad - 4.0, _sheet_bottom(sheet) - 2.5 * len(notes) - pad), max(ys) + pad
    W, H = x1 - x0, y1 - y0
    svg = ET.Element("svg", xmlns="http://www.w3.org/2000/svg", version="1.1", width=f"{_f(W)}mm", height=f"{_f(H)}mm",
                     viewBox=f"{_f(x0)} {_f(-y1)} {_f(W)} {_f(H)}")
    ET.SubElement(svg, "title").text = title
    ET.SubElement(svg, "rect", x=_f(x0), y=_f(-y1), width=_f(W), height=_f(H), fill="white")
    top = ET.SubElement(svg, "g", transform="scale(1,-1)", fill="none", stroke="black")
    top.set("stroke-width", "0.1")
    for p in sheet:
        g = ET.SubElement(top, "g", id=f"part-{p.name}", transform=f"translate({_f(p.offset[0])},{_f(p.offset[1])})")
        g.set("data-quantity", str(p.quantity))
        ET.SubElement(g, "path", d=_svg_path(p)).set("class", "cut")
        for x, y, d in p.holes:
            ET.SubElement(g, "circle", cx=_f(x), cy=_f(y), r=_f(d / 2)).set("class", "cut hole")
        for (ax, ay), (bx, by) in p.lines:
            ET.SubElement(g, "line", x1=_f(ax), y1=_f(ay), x2=_f(bx), y2=_f(by), stroke="red").set("class", "spar")
    labels = ET.SubElement(svg, "g", fill="green")
    labels.set("font-size", _f(LABEL_MM))
    labels.set("font-family", "sans-serif")
    for p, b in zip(sheet, boxes):
        t = ET.SubElement(labels, "text", x=_f(b[0] + p.offset[0]), y=_f(-(b[1] + p.offset[1]) + 3.0))
        t.text = p.label
    for k, line in enumerate(notes):
        t = ET.SubElement(labels, "text", x="0", y=_f(-_sheet_bottom(sheet) + 2.5 * k))
        t.set("class", "note")
        t.text = line
    path = Path(path)
    ET.ElementTree(svg).write(path, encoding="utf-8", xml_declaration=True)
    return path
