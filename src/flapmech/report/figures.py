"""Figures of the report that no physics module draws itself, and deterministic saving.

The paper's figures come from the result objects (``SectionalPolar.plot`` for Fig. 5,
``MotorCurves.plot`` for Fig. 9, ``DoubleFourBar.plot`` for Fig. 8, ``Simulation.plot`` for
Fig. 6); this module adds the momentum-theory chart and writes every figure as PNG and SVG with
no dates or random ids in the files, so two runs give the same bytes.
"""

from __future__ import annotations

import contextlib
import math
from pathlib import Path

import numpy as np

PNG_DPI = 130


def figure_of(obj):
    """The matplotlib Figure behind whatever a ``.plot()`` returned (Figure, Axes, tuple)."""
    from matplotlib.figure import Figure

    if isinstance(obj, Figure):
        return obj
    if isinstance(obj, (tuple, list)) and obj:
        return figure_of(obj[0])
    fig = getattr(obj, "figure", None)
    if fig is None:
        raise TypeError(f"cannot find a matplotlib figure in {type(obj).__name__}")
    return fig


def save(fig, figdir: Path, name: str) -> Path:
    """Write ``figdir/name.png`` and ``.svg`` deterministically, close the figure, return the PNG."""
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.backends.backend_svg import FigureCanvasSVG

    fig = figure_of(fig)
    png = Path(figdir) / f"{name}.png"
    with matplotlib.rc_context({"svg.hashsalt": "flapmech", "svg.fonttype": "path"}):
        with _laid_out(fig, FigureCanvasAgg, PNG_DPI):
            fig.savefig(png, dpi=PNG_DPI, metadata={"Software": None})
        with _laid_out(fig, FigureCanvasSVG, 72):  # the SVG backend draws at 72 dpi
            fig.savefig(png.with_suffix(".svg"), metadata={"Date": None, "Creator": None})
    if plt.fignum_exists(getattr(fig, "number", -1)):
        plt.close(fig)
    return png


@contextlib.contextmanager
def _laid_out(fig, canvas_class, dpi: float):
    """The figure's layout engine run once with the renderer ``canvas_class`` saves with at ``dpi``,
    then switched off while the body saves: ``savefig`` would otherwise draw the whole figure once
    more (without output) only to run the layout. The positions, and so the files, are the same."""
    import matplotlib

    engine = fig.get_layout_engine()
    if engine is None:
        yield
        return
    canvas, dpi0 = fig.canvas, fig.dpi
    if not isinstance(canvas, canvas_class):
        canvas_class(fig)  # a canvas attaches itself to the figure
    try:
        fig.dpi = dpi
        if fig.axes:
            with contextlib.suppress(ValueError):  # as Figure.draw: a layout that cannot be made is skipped
                engine.execute(fig)
    finally:
        fig.dpi = dpi0
        fig.set_canvas(canvas)
    with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)
    try:
        yield
    finally:
        fig.set_layout_engine(engine)


def momentum_figure(lift_N: float, air_density_kg_m3: float, design_point=None, n_wings: int = 2):
    """Ideal hover power (Eq. 6) against stroke amplitude Phi for several wing lengths R, and
    against R for several Phi; ``design_point = (Phi_rad, R_m, P_ideal_W)`` is marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from flapmech.aerodynamics.momentum import ideal_hover_power_W

    fig = Figure(figsize=(10, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax_phi, ax_r = fig.subplots(1, 2, sharey=True)
    phi = np.radians(np.linspace(15, 120, 200))
    for R in (0.08, 0.10, 0.13, 0.16):
        ax_phi.plot(np.degrees(phi), ideal_hover_power_W(lift_N, phi, R, air_density_kg_m3, n_wings), lw=2,
                    label=f"R = {R * 1e3:.0f} mm")
    R = np.linspace(0.04, 0.20, 200)
    for amp_deg in (30, 60, 90, 120):
        ax_r.plot(R * 1e3, ideal_hover_power_W(lift_N, math.radians(amp_deg), R, air_density_kg_m3, n_wings),
                  lw=2, label=f"$\\Phi$ = {amp_deg}°")
    if design_point is not None:
        p_rad, r_m, p_w = design_point
        ax_phi.plot([math.degrees(p_rad)], [p_w], "k*", ms=12, label="default design")
        ax_r.plot([r_m * 1e3], [p_w], "k*", ms=12, label="default design")
    ax_phi.set_xlabel(r"stroke amplitude $\Phi$ (deg, half of the sweep)")
    ax_r.set_xlabel("wing length R, flap axis to tip (mm)")
    ax_phi.set_ylabel("ideal hover power, both wings (W)")
    for ax in (ax_phi, ax_r):
        ax.grid(alpha=0.3)
        ax.legend(frameon=False, fontsize=8)
        ax.set_ylim(bottom=0)
    fig.suptitle(f"Momentum theory (Eqs. 5-6): hovering {lift_N * 1e3:.0f} mN with {n_wings} wings, "
                 f"$A_s = {n_wings}\\,\\Phi R^2$", fontsize=11)
    return fig


def mass_budget_figure(masses_g: dict[str, float]):
    """A horizontal stacked bar of the vehicle's mass budget (g)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 3.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    left = 0.0
    for i, (name, g) in enumerate(masses_g.items()):
        ax.barh([0], [g], left=left, color=f"C{i}", edgecolor="white")
        wrapped = name.replace(", ", ",\n").replace(" and ", "\nand ")
        ax.text(left + g / 2, 0, f"{wrapped}\n{g:.1f} g", ha="center",
                va="center", fontsize=8.5, color="white")
        left += g
    ax.set_xlim(0, left)
    ax.set_yticks([])
    ax.set_xlabel("mass (g)")
    ax.set_title(f"Mass budget of the vehicle (Sec. IV-A): {left:.1f} g", fontsize=10)
    return fig
