"""The parts as drawn: one geometry (mm, each part in its own frame), its dimensions and tolerances.

:func:`parts` turns the linkage and the wing into :class:`Part` s (closed outlines as polylines with
DXF bulges, holes as circles, marking lines, and the :class:`Dim` s a workshop needs: every hole's
diameter with its fit, the pin-centre distances, the outline); :mod:`flapmech.build.fittings` adds
the holders, shaft, mount, flywheel and clamps, and :mod:`flapmech.build.sheets` puts them on
sheets and writes them (DXF, SVG, PDF). The distance between a link's hole centres is the linkage's
link length.

Tolerances (:class:`DrawingTolerances`): lengths without a stated tolerance ISO 2768-1 class m;
holes H7 (ISO 286-2) with the mating part's field (g6 running, glued joints on H7 alone); the
pin-centre distances of the links, which are the model's link lengths, +-0.02 mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

__all__ = ["Dim", "DrawingTolerances", "Part", "fit_text", "general_text", "ground_plate", "layout", "leader_end",
           "leaf_part", "link_part", "outline_points", "part_extent", "parts", "turned_part", "wing_part"]

LABEL_MM = 2.5  # text height of the part labels on the sheet
LABEL_CHAR_MM = 0.6 * LABEL_MM  # their width per character (sans-serif, about)
DIM_CHAR_MM = 0.7 * 1.8  # dimension text (1.8 mm high), per character
LEADER_MM = 4.0  # a diameter dimension's leader beyond its circle

#: ISO 2768-1 class m (medium): permissible deviation (mm) of linear sizes without a stated
#: tolerance, by nominal size range (mm); below 0.5 mm the standard asks for a stated tolerance.
ISO_2768_M = ((0.5, 0.05), (3.0, 0.1), (6.0, 0.1), (30.0, 0.2), (120.0, 0.3), (400.0, 0.5), (1000.0, 0.8))

#: ISO 286-2 fundamental deviations (micrometres, upper and lower) by nominal size up to (mm).
ISO_286 = {
    "H7": ((3.0, 10, 0), (6.0, 12, 0), (10.0, 15, 0), (18.0, 18, 0), (30.0, 21, 0), (50.0, 25, 0)),
    "g6": ((3.0, -2, -8), (6.0, -4, -12), (10.0, -5, -14), (18.0, -6, -17), (30.0, -7, -20), (50.0, -9, -25)),
    "p6": ((3.0, 12, 6), (6.0, 20, 12), (10.0, 24, 15), (18.0, 29, 18), (30.0, 35, 22), (50.0, 42, 26)),
}


def general_text(size_mm: float) -> str:
    """The ISO 2768-m deviation of a size without a stated tolerance, as "+-0.2" (``%%p`` is DXF's +-)."""
    for upto, dev in ISO_2768_M:
        if size_mm <= upto:
            return f"%%p{dev:g}"
    return f"%%p{ISO_2768_M[-1][1]:g}"


def deviation_um(field_: str, size_mm: float) -> tuple[int, int]:
    """(upper, lower) deviation (micrometres) of the ISO 286 tolerance field ``field_`` (``H7``, ``g6``, ``p6``)."""
    for upto, hi, lo in ISO_286[field_]:
        if size_mm <= upto:
            return hi, lo
    raise ValueError(f"{field_} tabulated up to {ISO_286[field_][-1][0]} mm, not {size_mm:g} mm")


def fit_text(fit: str, size_mm: float) -> str:
    """Dimension text of a diameter with its fit: ``%%c<> H7/g6 (+0.010/0)``, the deviations those of
    the first field (the part drawn); ``<>`` is the measured diameter."""
    hi, lo = deviation_um(fit.split("/")[0], size_mm)
    return f"%%c<> {fit} ({hi / 1e3:+.3f}/{lo / 1e3:+.3f})".replace("+0.000", "0").replace("-0.000", "0")


@dataclass(frozen=True)
class DrawingTolerances:
    """The tolerances the drawings state (see the module docstring).

    Attributes
    ----------
    pin_hole_fit : str
        Holes the pins and the shaft turn in (hole / pin fields).
    shaft_fit : str
        The crank shaft's and the pins' field.
    glued_fit : str
        Holes of glued joints: the wing holder's collar, the flywheel's bore on the motor shaft.
    spar_fit : str
        The wing holder's bore the spar turns in.
    motor_fit : str
        The motor mount's bore for the motor's can.
    centre_mm : float
        Pin-centre distances (the model's link lengths), +-.
    standard : str
        What lengths without a stated tolerance follow.
    """

    pin_hole_fit: str = "H7/g6"
    shaft_fit: str = "g6"
    glued_fit: str = "H7"
    spar_fit: str = "H7/g6"
    motor_fit: str = "H7"
    centre_mm: float = 0.02
    standard: str = "ISO 2768-m"

    def centre_text(self) -> str:
        return f"%%p{self.centre_mm:g}"


@dataclass(frozen=True)
class Dim:
    """One dimension of a part, in its frame (mm).

    ``kind`` ``linear``: the distance from ``p1`` to ``p2`` (aligned with them), drawn ``distance``
    mm of the part plus ``paper_mm`` mm of paper (not enlarged in a detail) to the left of p1 -> p2
    (negative: to the right). ``diameter``: the circle at ``p1`` of radius
    ``p2[0]``. ``text`` is the dimension text, ``<>`` standing for the measurement; ``what`` says
    what it measures (``pin centres``, ``hole``, ``outline``, ``diameter``).
    """

    kind: str
    p1: tuple
    p2: tuple
    distance: float
    text: str
    what: str
    paper_mm: float = 0.0

    @property
    def measurement_mm(self) -> float:
        if self.kind == "diameter":
            return 2.0 * self.p2[0]
        return math.hypot(self.p2[0] - self.p1[0], self.p2[1] - self.p1[1])

    def scaled(self, k: float) -> "Dim":
        if self.kind == "diameter":
            return replace(self, p1=(k * self.p1[0], k * self.p1[1]), p2=(k * self.p2[0], self.p2[1]))
        return replace(self, p1=(k * self.p1[0], k * self.p1[1]), p2=(k * self.p2[0], k * self.p2[1]),
                       distance=k * self.distance)


@dataclass(frozen=True)
class Part:
    """One part in its own frame (mm).

    Attributes
    ----------
    name : str
        Its identifier (the DXF group, the SVG id): ``ground_plate``.
    outline : tuple of (x, y, bulge)
        Closed polyline; a bulge b on a vertex bends the segment to the next one into an arc of
        included angle 4 atan(b), counter-clockwise for b > 0 (the DXF convention).
    holes : tuple of (x, y, diameter)
    lines : tuple of ((x1, y1), (x2, y2))
        Marking lines (engraved on a cut part: the spar's place, a flexure's clamp edges; the bore
        of a turned part's view).
    quantity : int
    material, thickness_mm : str, float
    note : str
    title : str
        Its name in words, as the sheet labels it ("ground plate").
    dims : tuple of Dim
    view : bool
        A turned part drawn as a view (outline and dimensions, not a path to cut).
    offset : (float, float)
        Where the sheet puts the part's origin (mm).
    """

    name: str
    outline: tuple
    holes: tuple = ()
    lines: tuple = ()
    quantity: int = 1
    material: str = ""
    thickness_mm: float = math.nan
    note: str = ""
    title: str = ""
    dims: tuple = ()
    view: bool = False
    offset: tuple = (0.0, 0.0)

    def bounds(self):
        """(xmin, ymin, xmax, ymax) of the outline in the part frame (arcs included)."""
        pts = outline_points(self.outline)
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())

    @property
    def words(self) -> str:
        return self.title or self.name.replace("_", " ")

    @property
    def label(self) -> str:
        return f"{self.words}, {self.quantity} off"

    def area_mm2(self) -> float:
        """Area inside the outline minus the holes (mm^2)."""
        pts = outline_points(self.outline, 256)
        x, y = pts[:, 0], pts[:, 1]
        a = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        return a - sum(math.pi * d * d / 4 for _, _, d in self.holes)

    def scaled(self, k: float) -> "Part":
        """The part enlarged ``k`` times (a detail view): every coordinate, hole and dimension."""
        return replace(self, outline=tuple((k * x, k * y, b) for x, y, b in self.outline),
                       holes=tuple((k * x, k * y, k * d) for x, y, d in self.holes),
                       lines=tuple(((k * a, k * b), (k * c, k * d)) for (a, b), (c, d) in self.lines),
                       dims=tuple(d.scaled(k) for d in self.dims))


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


def link_part(name: str, length_mm: float, hole_mm: float, width_mm: float, *,
              tolerances: DrawingTolerances | None = None, hole_fits=None, **kwargs) -> Part:
    """A straight link: a stadium of ``width_mm`` around two holes ``length_mm`` apart on the x axis,
    dimensioned: the pin-centre distance, each hole's diameter with its fit, the overall length and
    width. ``hole_fits`` (one fit per hole) default the pin holes' (``tolerances.pin_hole_fit``)."""
    tol = DrawingTolerances() if tolerances is None else tolerances
    h = width_mm / 2.0
    holes = kwargs.pop("holes", ((0.0, 0.0, hole_mm), (length_mm, 0.0, hole_mm)))
    fits = hole_fits or (tol.pin_hole_fit,) * len(holes)
    outline = ((0.0, -h, 0.0), (length_mm, -h, 1.0), (length_mm, h, 0.0), (0.0, h, 1.0))
    dims = [Dim("linear", (0.0, 0.0), (length_mm, 0.0), -h, f"<> {tol.centre_text()}", "pin centres", -5.0),
            Dim("linear", (-h, h), (length_mm + h, h), 0.0, f"<> {general_text(length_mm + width_mm)}", "outline", 4.0),
            Dim("linear", (length_mm + h, -h), (length_mm + h, h), 0.0, f"<> {general_text(width_mm)}", "outline",
                -4.0)]
    for (x, y, d), fit, ang in zip(holes, fits, (135.0, 45.0)):
        dims.append(Dim("diameter", (x, y), (d / 2.0, ang), 0.0, fit_text(fit, d), "hole"))
    return Part(name, outline, holes=tuple(holes), dims=tuple(dims), **kwargs)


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


def ground_plate(holes, margin_mm: float, *, tolerances: DrawingTolerances | None = None, hole_fits=None,
                 **kwargs) -> Part:
    """A plate around ``holes`` ((x, y, d) mm): the convex hull of circles ``margin_mm`` beyond each
    hole, dimensioned from the first hole (the datum) to each other one, each hole with its fit."""
    tol = DrawingTolerances() if tolerances is None else tolerances
    t = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
    ring = []
    for x, y, d in holes:
        r = d / 2 + margin_mm
        ring.append(np.stack([x + r * np.cos(t), y + r * np.sin(t)], axis=1))
    hull = _hull(np.concatenate(ring))
    x0, y0, _ = holes[0]
    fits = hole_fits or (tol.pin_hole_fit,) * len(holes)
    dims = []
    for k, (x, y, d) in enumerate(holes[1:], start=1):
        side = 1.0 if x <= x0 else -1.0
        dims.append(Dim("linear", (x0, y0), (x, y), side * (4.0 + 3.0 * k), f"<> {tol.centre_text()}", "pin centres"))
    for k, ((x, y, d), fit) in enumerate(zip(holes, fits)):
        ang = 225.0 if k == 0 else 135.0 if x < x0 else 45.0  # the datum's text below, the others' outward
        dims.append(Dim("diameter", (x, y), (d / 2.0, ang), 0.0, fit_text(fit, d), "hole"))
    kwargs.setdefault("title", "ground plate")
    return Part(kwargs.pop("name", "ground_plate"), tuple((float(x), float(y), 0.0) for x, y in hull),
                holes=tuple(holes), dims=tuple(dims), **kwargs)


def wing_part(wing, spar_diameter_mm: float, **kwargs) -> Part:
    """The membrane of one wing in its frame: span along +x from the flapping axis, chord toward -y
    behind the straight spar (the leading edge, y = 0); the spar's place marked (engraved)."""
    from flapmech.wing.geometry import chord_at

    r0, R = 1e3 * wing.root_offset_m, 1e3 * wing.span_m
    eta = np.linspace(0.0, 1.0, 2 if wing.planform == "rectangular" else 41)
    c = 1e3 * np.asarray(chord_at(wing, eta), dtype=float)
    le = [(r0, 0.0), (r0 + R, 0.0)]
    te = [(r0 + R * e, -ci) for e, ci in zip(eta[::-1], c[::-1])]
    pts = le + [p for p in te if not (abs(p[0] - (r0 + R)) < 1e-12 and abs(p[1]) < 1e-12)]
    outline = tuple((float(x), float(y), 0.0) for x, y in pts)
    h = spar_diameter_mm / 2
    spar = (((r0, -h), (r0 + R, -h)), ((r0, -2 * h), (r0 + R, -2 * h)))
    c_root = float(c[0])
    dims = (Dim("linear", (r0, 0.0), (r0 + R, 0.0), 6.0, f"<> {general_text(R)}", "outline"),
            Dim("linear", (r0, 0.0), (r0, -c_root), 6.0, f"<> {general_text(c_root)}", "outline"))
    kwargs.setdefault("title", "wing membrane")
    return Part("wing", outline, lines=spar, dims=dims, **kwargs)


def leaf_part(name: str, length_mm: float, width_mm: float, quantity: int, *, clamp_mm: float = 0.0,
              **kwargs) -> Part:
    """A flexure leaf: its free length ``length_mm`` between two clamped ends of ``clamp_mm``, ``width_mm``
    wide; the clamps' edges engraved, the free length dimensioned between them."""
    total = length_mm + 2.0 * clamp_mm
    outline = ((0.0, 0.0, 0.0), (total, 0.0, 0.0), (total, width_mm, 0.0), (0.0, width_mm, 0.0))
    lines = () if clamp_mm <= 0 else (((clamp_mm, 0.0), (clamp_mm, width_mm)),
                                      ((clamp_mm + length_mm, 0.0), (clamp_mm + length_mm, width_mm)))
    dims = (Dim("linear", (clamp_mm, width_mm), (clamp_mm + length_mm, width_mm), 0.0,
                f"<> {general_text(length_mm)} free", "outline", 4.0),
            Dim("linear", (0.0, 0.0), (total, 0.0), 0.0, f"<> {general_text(total)}", "outline", -4.0),
            Dim("linear", (total, 0.0), (total, width_mm), 0.0, f"<> {general_text(width_mm)}", "outline", -4.0))
    return Part(name, outline, lines=lines, quantity=quantity, dims=dims if clamp_mm > 0 else dims[1:], **kwargs)


def turned_part(name: str, title: str, length_mm: float, diameter_mm: float, *, bore_mm: float | None = None,
                bore_fit: str | None = None, shaft_fit: str | None = None, hub=None,
                tolerances: DrawingTolerances | None = None, **kwargs) -> Part:
    """A turned part as its side view: the axis along x from 0 to ``length_mm``, ``diameter_mm`` across;
    a bore (its edges as lines) and a ``hub`` (length, diameter) at x < 0 when given. Dimensioned:
    length, diameter (with ``shaft_fit`` or the general tolerance), bore with ``bore_fit``, the hub."""
    r = diameter_mm / 2
    dims = [Dim("linear", (0.0, -r), (length_mm, -r), 0.0, f"<> {general_text(length_mm)}", "outline", -4.0),
            Dim("linear", (length_mm, -r), (length_mm, r), 0.0,
                fit_text(shaft_fit, diameter_mm) if shaft_fit else f"%%c<> {general_text(diameter_mm)}", "diameter",
                -4.0)]
    x0 = 0.0
    if hub is None:
        outline = ((0.0, -r, 0.0), (length_mm, -r, 0.0), (length_mm, r, 0.0), (0.0, r, 0.0))
    else:
        lh, dh = hub
        rh = dh / 2
        x0 = -lh
        outline = ((0.0, -r, 0.0), (length_mm, -r, 0.0), (length_mm, r, 0.0), (0.0, r, 0.0), (0.0, rh, 0.0),
                   (-lh, rh, 0.0), (-lh, -rh, 0.0), (0.0, -rh, 0.0))
        dims += [Dim("linear", (-lh, rh), (0.0, rh), 0.0, f"<> {general_text(lh)}", "outline", 3.0),
                 Dim("linear", (-lh, -rh), (-lh, rh), 0.0, f"%%c<> {general_text(dh)}", "diameter", 4.0)]
    lines = ()
    if bore_mm is not None:
        rb = bore_mm / 2
        lines = (((x0, rb), (length_mm, rb)), ((x0, -rb), (length_mm, -rb)))
        dims.append(Dim("linear", (x0, -rb), (x0, rb), 0.0, fit_text(bore_fit or "H7", bore_mm), "bore",
                        4.0 if hub is None else 9.0))
    return Part(name, outline, lines=lines, title=title, dims=tuple(dims), view=True, **kwargs)


def layout(items, gap_mm: float = 8.0, width_mm: float = 200.0, origin=(0.0, 0.0)) -> list[Part]:
    """Place parts left to right in rows at most ``width_mm`` wide, ``gap_mm`` apart (room left for their
    labels and dimensions); returns copies with their ``offset`` set, the first row's top at ``origin``'s
    y, later rows below."""
    placed, x, y, row_h = [], 0.0, 0.0, 0.0
    for p in items:
        x0, y0, x1, y1 = part_extent(p)
        w, h = max(x1 - x0, LABEL_CHAR_MM * len(p.label)), y1 - y0 + 2 * LABEL_MM
        if x > 0 and x + w > width_mm:
            x, y, row_h = 0.0, y - row_h - gap_mm, 0.0
        placed.append(replace(p, offset=(origin[0] + x - x0, origin[1] + y - y1)))
        x += w + gap_mm
        row_h = max(row_h, h)
    return placed


def part_extent(p: Part):
    """Bounds of the part with its dimension lines (mm, part frame)."""
    x0, y0, x1, y1 = p.bounds()
    for d in p.dims:
        if d.kind == "linear":
            (ax, ay), (bx, by) = d.p1, d.p2
            L = math.hypot(bx - ax, by - ay) or 1.0
            off = d.distance + d.paper_mm
            nx, ny = -(by - ay) / L * off, (bx - ax) / L * off
            xs, ys = (ax + nx, bx + nx), (ay + ny, by + ny)
            half = 0.5 * DIM_CHAR_MM * len(d.text) * abs(by - ay) / L  # horizontal text across a vertical line
            x0, x1 = min(x0, *xs) - 1.0 - half, max(x1, *xs) + 1.0 + half
            y0, y1 = min(y0, *ys) - 2.5, max(y1, *ys) + 2.5
        else:
            lx, ly = leader_end(d)
            ex = lx + math.copysign(DIM_CHAR_MM * len(d.text) + 2.0, lx - d.p1[0])  # the text, horizontal
            x0, x1, y0, y1 = min(x0, lx, ex), max(x1, lx, ex), min(y0, ly - 1.0), max(y1, ly + 2.5)
    return x0, y0, x1, y1


def leader_end(d: Dim) -> tuple[float, float]:
    """Where a diameter dimension's leader ends and its text begins (part frame, mm): ``LEADER_MM``
    of paper beyond the circle, along the dimension's angle."""
    (cx, cy), (r, ang) = d.p1, d.p2
    return cx + (r + LEADER_MM) * math.cos(math.radians(ang)), cy + (r + LEADER_MM) * math.sin(math.radians(ang))


def parts(linkage, wing, *, pin_diameter_mm: float, shaft_diameter_mm: float, link_width_mm: float,
          spar_diameter_mm: float, plate_margin_mm: float, material: str = "", thickness_mm: float = math.nan,
          wing_material: str = "", tolerances: DrawingTolerances | None = None) -> list[Part]:
    """The parts of one vehicle: crank, coupler and rocker (two each), ground plate, wing membrane (two).

    Links of the two sides have equal lengths (``DoubleFourBar``); the crank is drawn with its
    shaft hole (``shaft_diameter_mm``, glued on the shaft) and crank-pin hole. The ground plate holds
    the shaft's first bearing seat and both rocker pivots.
    """
    tol = DrawingTolerances() if tolerances is None else tolerances
    common = dict(material=material, thickness_mm=thickness_mm, tolerances=tol)
    r = linkage.right
    links = [
        link_part("crank", 1e3 * r.crank_m, pin_diameter_mm, link_width_mm, quantity=2, title="crank",
                  holes=((0.0, 0.0, shaft_diameter_mm), (1e3 * r.crank_m, 0.0, pin_diameter_mm)),
                  hole_fits=(tol.glued_fit, tol.pin_hole_fit), **common),
        link_part("coupler", 1e3 * r.coupler_m, pin_diameter_mm, link_width_mm, quantity=2, title="coupler",
                  **common),
        link_part("rocker", 1e3 * r.rocker_m, pin_diameter_mm, link_width_mm, quantity=2, title="rocker", **common),
    ]
    holes = [(1e3 * linkage.right.ground_crank_xy_m[0], 1e3 * linkage.right.ground_crank_xy_m[1], shaft_diameter_mm)]
    for side in (linkage.left, linkage.right):
        holes.append((1e3 * side.ground_rocker_xy_m[0], 1e3 * side.ground_rocker_xy_m[1], pin_diameter_mm))
    plate = ground_plate(holes, plate_margin_mm, **common)
    wing_p = wing_part(wing, spar_diameter_mm, quantity=2, material=wing_material)
    return [*links, plate, wing_p]
