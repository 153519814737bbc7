"""The drawing sheets of the build package: one per stock (plate or strip of one thickness) and one
for the turned parts; DXF (ezdxf), and the same sheets as SVG and PDF (rendered from the DXF).

:func:`compose` groups the :class:`~flapmech.build.drawings.Part` s onto :class:`Sheet` s: each in a
frame of the smallest ISO paper size that holds it (A4 to A1, drawn 1:1), a title block (vehicle,
sheet, material, thickness, scale, units, tolerances, the issue: a hash of the inputs, so the
package is the same byte for byte when built again), a scale bar, and each part labelled in words.
A part smaller than ``DETAIL_BELOW_MM`` is also drawn enlarged in a detail view (its stated scale
and its own scale bar), where its dimensions are: a dimension there shows the true size (its
dimension style's ``DIMLFAC`` is 1 / scale).

DXF layers: ``CUT`` (what a cutter cuts: outlines and holes at 1:1), ``ENGRAVE`` (marks on a part:
the spar's place, a flexure's clamp edges), ``DIMENSION``, ``TITLE`` (frames, title blocks, labels,
scale bars) and ``VIEW`` (turned parts' views and enlarged details: drawn, not cut). Each part is a
DXF group of its name holding its geometry and its dimensions.
"""

from __future__ import annotations

import hashlib
import math
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

from flapmech.build.drawings import LABEL_MM, DrawingTolerances, Part, layout, leader_end, part_extent

__all__ = ["LAYERS", "PAPER", "Sheet", "compose", "inputs_issue", "sheet_png", "write_dxf", "write_pdf",
           "write_svg"]

# DXF colours: black, red, dark green, blue, dark grey
LAYERS = {"CUT": 7, "ENGRAVE": 1, "DIMENSION": 94, "TITLE": 5, "VIEW": 250}
PAPER = (("A4", 297.0, 210.0), ("A3", 420.0, 297.0), ("A2", 594.0, 420.0), ("A1", 841.0, 594.0))
DETAIL_BELOW_MM = 20.0  # parts whose larger extent is below this get a detail view
BORDER_MM = 10.0
TITLE_W_MM, TITLE_H_MM = 130.0, 36.0
SHEET_GAP_MM = 30.0  # between sheets in the DXF's model space


@dataclass(frozen=True)
class Sheet:
    """One drawing sheet (mm; the frame's lower left corner at ``origin`` in the DXF's model space).

    ``parts`` are placed in the sheet's frame (their ``offset``); ``details`` are (part enlarged
    ``scale`` times and placed, scale, letter).
    """

    key: str
    title: str
    material: str
    thickness_mm: float
    paper: str
    width_mm: float
    height_mm: float
    parts: tuple
    details: tuple
    number: int = 1
    count: int = 1
    origin: tuple = (0.0, 0.0)

    @property
    def scale_text(self) -> str:
        return "1:1" + "".join(f"; detail {letter} {k:g}:1" for _, k, letter in self.details)


def inputs_issue(*texts: str) -> str:
    """The issue of the drawings: the first 10 hex digits of the SHA-256 of the inputs' text."""
    h = hashlib.sha256()
    for t in texts:
        h.update(t.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()[:10]


def _stock(p: Part) -> tuple:
    return ("turned",) if p.view else (p.material, p.thickness_mm)


def _detail_scale(p: Part) -> float | None:
    x0, y0, x1, y1 = p.bounds()
    size = max(x1 - x0, y1 - y0)
    if size >= DETAIL_BELOW_MM:
        return None
    return next(k for k in (10.0, 5.0, 2.0) if k * size <= 60.0 or k == 2.0)


def compose(parts, *, vehicle: str, issue: str, tolerances: DrawingTolerances | None = None) -> list[Sheet]:
    """The sheets of ``parts`` (see the module docstring), numbered, stacked in the DXF's model space."""
    tol = DrawingTolerances() if tolerances is None else tolerances
    groups: dict[tuple, list[Part]] = {}
    for p in parts:
        groups.setdefault(_stock(p), []).append(p)
    sheets = []
    letters = iter("ABCDEFGHJKLMNPQRSTUVWXYZ")
    for key, members in groups.items():
        main, details = [], []
        for p in members:
            k = _detail_scale(p)
            if k is None:
                main.append(p)
                continue
            letter = next(letters)
            main.append(replace(p, dims=(), note=(p.note + "; " if p.note else "") + f"see detail {letter}",
                                title=f"{p.words} (detail {letter})"))
            details.append((replace(p.scaled(k), name=f"{p.name}_detail_{letter}",
                                    title=f"detail {letter}: {p.words}, {k:g}:1"), k, letter))
        sheets.append(_fit(key, main, details, tol))
    out, y = [], 0.0
    for i, s in enumerate(sheets):
        y -= s.height_mm + (SHEET_GAP_MM if i else 0.0)
        out.append(replace(s, number=i + 1, count=len(sheets), origin=(0.0, y)))
    return out


def _fit(key, main, details, tol) -> Sheet:
    """Lay the parts out on the smallest paper that holds them above the title block."""
    turned = key == ("turned",)
    material = "as listed per part" if turned else key[0]
    thickness = math.nan if turned else key[1]
    words = ", ".join(p.words.split(" (")[0] for p in main)
    stock = "" if turned or math.isnan(thickness) else f", {thickness:g} mm"
    title = ("turned parts: " if turned else f"cut from {material}{stock}: ") + words
    for paper, w, h in PAPER:
        inner_w = w - 2 * BORDER_MM - 10.0
        top = h - BORDER_MM - 8.0
        placed = layout(main, width_mm=inner_w, origin=(BORDER_MM + 8.0, top))
        bottom = min((part_extent(p)[1] + p.offset[1] for p in placed), default=top)
        placed_d = layout([d for d, _, _ in details], width_mm=inner_w, origin=(BORDER_MM + 8.0, bottom - 14.0))
        low = min((part_extent(p)[1] + p.offset[1] for p in placed_d), default=bottom)
        right = max((part_extent(p)[2] + p.offset[0] for p in placed + placed_d), default=0.0)
        if low - 2 * LABEL_MM >= BORDER_MM + TITLE_H_MM + 4.0 and right <= w - BORDER_MM - 2.0 or paper == "A1":
            break
    return Sheet(key="-".join(str(k) for k in key), title=title, material=material, thickness_mm=thickness,
                 paper=paper, width_mm=w, height_mm=h, parts=tuple(placed),
                 details=tuple((d, k, letter) for d, (_, k, letter) in zip(placed_d, details)))


# ---- DXF ------------------------------------------------------------------------------------------------

@contextmanager
def _reproducible():
    """ezdxf writes the clock and fresh GUIDs into the header unless told to write fixed ones."""
    import ezdxf

    old = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        yield
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = old


def _dimstyle(doc, scale: float) -> str:
    name = "FLAPMECH" if scale == 1.0 else f"FLAPMECH_{scale:g}X"
    if name not in doc.dimstyles:
        ds = doc.dimstyles.new(name, dxfattribs={
            "dimtxt": 1.8, "dimasz": 1.0, "dimexe": 0.8, "dimexo": 0.6, "dimgap": 0.5, "dimdec": 3, "dimzin": 8,
            "dimlfac": 1.0 / scale, "dimtad": 1, "dimclrd": LAYERS["DIMENSION"], "dimclre": LAYERS["DIMENSION"],
            "dimclrt": LAYERS["DIMENSION"], "dimtih": 1, "dimtoh": 1, "dimtofl": 1, "dimdsep": ord(".")})
        ds.set_arrows(blk="")
    return name


def _text(msp, text, xy, height, layer="TITLE", align="LEFT"):
    from ezdxf.enums import TextEntityAlignment

    e = msp.add_text(text, height=height, dxfattribs={"layer": layer, "style": "FLAPMECH"})
    e.set_placement(xy, align=getattr(TextEntityAlignment, align))
    return e


def _part_entities(msp, doc, p: Part, ox: float, oy: float, scale: float, layer: str) -> list:
    def at(x, y):
        return ox + p.offset[0] + x, oy + p.offset[1] + y

    ents = [msp.add_lwpolyline([(*at(x, y), 0.0, 0.0, b) for x, y, b in p.outline], format="xyseb", close=True,
                               dxfattribs={"layer": layer})]
    for x, y, d in p.holes:
        ents.append(msp.add_circle(at(x, y), d / 2.0, dxfattribs={"layer": layer}))
    mark = "VIEW" if layer == "VIEW" else "ENGRAVE"
    for a, b in p.lines:
        ents.append(msp.add_line(at(*a), at(*b), dxfattribs={"layer": mark}))
    style = _dimstyle(doc, scale)
    for d in p.dims:
        if d.kind == "linear":
            dim = msp.add_aligned_dim(p1=at(*d.p1), p2=at(*d.p2), distance=d.distance + d.paper_mm, text=d.text,
                                      dimstyle=style,
                                      dxfattribs={"layer": "DIMENSION"})
        else:
            (cx, cy), r = d.p1, d.p2[0]
            lx, ly = leader_end(d)
            # ezdxf writes the diameter sign itself
            dim = msp.add_diameter_dim(center=at(cx, cy), radius=r, location=at(lx, ly),
                                       text=d.text.replace("%%c", "", 1), dimstyle=style,
                                       dxfattribs={"layer": "DIMENSION"})
        dim.render()
        ents.append(dim.dimension)
    x0, y0, _, _ = part_extent(p)
    ents.append(_text(msp, p.label, at(p.bounds()[0], y0 - 1.5 * LABEL_MM), LABEL_MM))
    return ents


def _scale_bar(msp, x, y, length_mm: float, label: str):
    """A bar of ``length_mm`` on the sheet in five alternating segments, labelled."""
    step = length_mm / 5
    for k in range(5):
        pts = [(x + k * step, y), (x + (k + 1) * step, y), (x + (k + 1) * step, y + 1.2), (x + k * step, y + 1.2)]
        msp.add_lwpolyline(pts, close=True, dxfattribs={"layer": "TITLE"})
        if k % 2 == 0:
            h = msp.add_hatch(color=LAYERS["TITLE"], dxfattribs={"layer": "TITLE"})
            h.paths.add_polyline_path(pts, is_closed=True)
    _text(msp, label, (x, y + 2.2), 1.8)


def _title_block(msp, s: Sheet, vehicle: str, issue: str, tol: DrawingTolerances):
    ox, oy = s.origin
    x1, y0 = ox + s.width_mm - BORDER_MM, oy + BORDER_MM
    x0, y1 = x1 - TITLE_W_MM, y0 + TITLE_H_MM
    msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True, dxfattribs={"layer": "TITLE"})
    thickness = "see each part" if math.isnan(s.thickness_mm) else f"{s.thickness_mm:g} mm"
    rows = [(f"flapmech build: {vehicle}", 3.0),
            (s.title if len(s.title) <= 70 else s.title[:67] + "...", 2.0),
            (f"material: {s.material}", 2.0),
            (f"thickness: {thickness}    units: mm    scale: {s.scale_text}", 2.0),
            (f"tolerances: {tol.standard} unless stated; holes ISO 286 as marked; pin centres "
             f"{tol.centre_text()}", 1.8),
            (f"issue {issue} (from the inputs)    sheet {s.number} of {s.count}    {s.paper}", 2.0)]
    y = y1 - 5.0
    for text, h in rows:
        msp.add_line((x0, y - 1.6), (x1, y - 1.6), dxfattribs={"layer": "TITLE"})
        _text(msp, text, (x0 + 2.0, y), h)
        y -= 5.6
    _scale_bar(msp, ox + BORDER_MM + 6.0, oy + BORDER_MM + 6.0, 10.0, "0 - 10 mm at 1:1")


def write_dxf(sheets: list[Sheet], path, *, vehicle: str, issue: str, notes=(),
              tolerances: DrawingTolerances | None = None) -> Path:
    """Write every sheet into one DXF (R2010, mm), the sheets one below the other; ``notes`` (lines
    of text) under the first sheet's title block."""
    import ezdxf

    tol = DrawingTolerances() if tolerances is None else tolerances
    with _reproducible():
        doc = ezdxf.new("R2010", setup=True)
        _fill(doc, sheets, vehicle, issue, notes, tol)
        # ezdxf writes a CLASS for each entity type in use in the order of a set of their names,
        # which is the string hash's and differs between processes: in name order instead
        in_use = doc.entitydb.dxf_types_in_use
        doc.entitydb.dxf_types_in_use = lambda: sorted(in_use())
        path = Path(path)
        doc.saveas(path)
    return path


def _fill(doc, sheets, vehicle, issue, notes, tol) -> None:
    from ezdxf import units

    doc.units = units.MM
    doc.header["$MEASUREMENT"] = 1  # metric
    doc.header["$INSUNITS"] = units.MM
    doc.styles.new("FLAPMECH", dxfattribs={"font": "DejaVuSans.ttf"})
    for name, colour in LAYERS.items():
        doc.layers.add(name, color=colour)
    msp = doc.modelspace()
    for s in sheets:
        ox, oy = s.origin
        msp.add_lwpolyline([(ox, oy), (ox + s.width_mm, oy), (ox + s.width_mm, oy + s.height_mm),
                            (ox, oy + s.height_mm)], close=True, dxfattribs={"layer": "TITLE"})
        msp.add_lwpolyline([(ox + BORDER_MM, oy + BORDER_MM), (ox + s.width_mm - BORDER_MM, oy + BORDER_MM),
                            (ox + s.width_mm - BORDER_MM, oy + s.height_mm - BORDER_MM),
                            (ox + BORDER_MM, oy + s.height_mm - BORDER_MM)], close=True, dxfattribs={"layer": "TITLE"})
        _title_block(msp, s, vehicle, issue, tol)
        for p in s.parts:
            doc.groups.new(p.name).extend(_part_entities(msp, doc, p, ox, oy, 1.0, "VIEW" if p.view else "CUT"))
        for d, k, letter in s.details:
            ents = _part_entities(msp, doc, d, ox, oy, k, "VIEW")
            doc.groups.new(d.name).extend(ents)
            x0, y0, _, _ = part_extent(d)
            _scale_bar(msp, ox + d.offset[0] + d.bounds()[0], oy + d.offset[1] + y0 - 4 * LABEL_MM, k,
                       f"1 mm at {k:g}:1")
        if s.number == 1:
            for j, line in enumerate(notes):
                _text(msp, line, (ox + BORDER_MM + 30.0, oy + BORDER_MM + 10.0 - 3.0 * j), 2.0, layer="TITLE")


# ---- SVG and PDF, rendered from the DXF -----------------------------------------------------------------

def _render(doc, backend, filter_func=None):
    from ezdxf.addons.drawing import Frontend, RenderContext
    from ezdxf.addons.drawing.config import BackgroundPolicy, ColorPolicy, Configuration, LineweightPolicy

    cfg = Configuration(background_policy=BackgroundPolicy.WHITE, color_policy=ColorPolicy.COLOR,
                        lineweight_policy=LineweightPolicy.RELATIVE, lineweight_scaling=0.5)
    Frontend(RenderContext(doc), backend, config=cfg).draw_layout(doc.modelspace(), finalize=True,
                                                                   filter_func=filter_func)


def write_svg(dxf_path, path) -> Path:
    """The DXF's sheets as one SVG, 1 mm on paper per mm of the drawing (ezdxf's SVG backend)."""
    import ezdxf
    from ezdxf.addons.drawing import layout as dlayout
    from ezdxf.addons.drawing import svg

    doc = ezdxf.readfile(dxf_path)
    backend = svg.SVGBackend()
    _render(doc, backend)
    page = dlayout.Page(0, 0, dlayout.Units.mm, margins=dlayout.Margins.all(2))
    text = backend.get_string(page, settings=dlayout.Settings(scale=1.0, fit_page=False, fixed_stroke_width=0.15))
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path


def write_pdf(dxf_path, sheets: list[Sheet], path) -> Path:
    """The DXF's sheets as a PDF, one page per sheet at its paper size, 1:1 (ezdxf's drawing add-on on
    matplotlib's PDF backend: the model space drawn once, each page a window on it)."""
    import ezdxf
    import matplotlib
    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.figure import Figure

    doc = ezdxf.readfile(dxf_path)
    path = Path(path)
    fig = Figure()
    ax = fig.add_axes((0, 0, 1, 1))
    _render(doc, _page_backend(ax))
    with matplotlib.rc_context({"pdf.fonttype": 42}), PdfPages(path, metadata={"CreationDate": None,
                                                                                "Producer": "flapmech"}) as pdf:
        for s in sheets:
            ox, oy = s.origin
            fig.set_size_inches(s.width_mm / 25.4, s.height_mm / 25.4)  # after drawing: the backend resizes
            ax.set_aspect("auto")
            ax.set_xlim(ox, ox + s.width_mm)
            ax.set_ylim(oy, oy + s.height_mm)
            ax.axis("off")
            pdf.savefig(fig)
    return path


def _page_backend(ax):
    """ezdxf's matplotlib backend drawing on ``ax``, a page framed by explicit limits: the patches it
    adds (the text's glyphs are most of them) join the axes as plain artists, without the update of
    the data limits ``add_patch`` makes (a path-extent computation per patch), which no page reads."""
    from ezdxf.addons.drawing.matplotlib import MatplotlibBackend

    ax.add_patch = ax.add_artist
    return MatplotlibBackend(ax)


def sheet_png(dxf_path, sheet: Sheet, path, dpi: float = 100.0) -> Path:
    """One sheet as a PNG (to look at it), drawn as :func:`write_pdf` draws it."""
    import ezdxf
    from matplotlib.figure import Figure

    doc = ezdxf.readfile(dxf_path)
    fig = Figure()
    ax = fig.add_axes((0, 0, 1, 1))
    _render(doc, _page_backend(ax))
    fig.set_size_inches(sheet.width_mm / 25.4, sheet.height_mm / 25.4)
    ax.set_aspect("auto")
    ax.set_xlim(sheet.origin[0], sheet.origin[0] + sheet.width_mm)
    ax.set_ylim(sheet.origin[1], sheet.origin[1] + sheet.height_mm)
    ax.axis("off")
    fig.savefig(path, dpi=dpi)
    return Path(path)
