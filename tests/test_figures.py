"""Every figure flapmech draws is rendered (flapmech.viz.gallery) and checked for what a reader
needs: a unit on every axis, no legend or label over the data, text a person can read, and a
shape that fits a page. The checks look at the drawn artists in display coordinates, so a legend
moved onto a curve, an annotation placed across one, or an axis label without its unit fails."""

from __future__ import annotations

import re

import numpy as np
import pytest

from flapmech.viz import gallery

MIN_FONT_PT = 7.0
UNIT = re.compile(r"\([^()]*(\([^()]*\))?[^()]*\)")  # "(deg)", "(Hz, cycles/s)", "(N m/rad)"


#: Entries whose computation takes a minute: drawn here from a result of the same type with an
#: S-shaped curve (plot() never computes, so the drawing is the same code).
SYNTHETIC = ("drivetrain-sweep",)


def _synthetic_sweep():
    from flapmech.solvers.drivetrain.continuation import DriveTrainSweep

    s = np.linspace(0.0, 1.0, 200)
    v = 3.25 + 24 * (s - 0.5) ** 3 - (s - 0.5)  # folds where dv/ds = 0
    stable = 72 * (s - 0.5) ** 2 - 1 > 0
    folds = np.array([3.25 + 24 * x ** 3 - x for x in (-1 / 72 ** 0.5, 1 / 72 ** 0.5)])
    f = 7 + 19 * s
    return DriveTrainSweep("voltage_V", v, f, 0.26 * np.sin(np.pi * s), 1 + 3 * s, 0.5 * s, 60 + 20 * s,
                           0.5 + stable * 0.0 + (~stable) * 1.0, stable, np.zeros(s.size, int), folds, True, "ok")


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    import matplotlib

    matplotlib.use("Agg")
    from flapmech.design import default_design

    d = default_design()
    out = {}
    for name, fn in gallery.FIGURES.items():
        fig = _synthetic_sweep().plot() if name in SYNTHETIC else fn(d)
        if not hasattr(fig.canvas, "get_renderer"):  # a bare Figure: give it the Agg canvas savefig uses
            from matplotlib.backends.backend_agg import FigureCanvasAgg

            FigureCanvasAgg(fig)
        fig.canvas.draw()
        out[name] = fig
    return out


def _data_points(ax):
    """Display coordinates of every drawn data point of ``ax``, densified along lines."""
    pts = []
    for line in ax.get_lines():
        if not line.get_visible() or line.get_label() == "_nolegend_cursor":
            continue
        xy = np.column_stack(line.get_data(orig=False)).astype(float)
        if xy.size == 0:
            continue
        # axhline/axvline give data in axes fraction for one coordinate: use their own transform
        disp = line.get_transform().transform(xy)
        if len(disp) > 1 and line.get_linestyle() not in ("None", ""):
            a, b = disp[:-1], disp[1:]
            t = np.linspace(0, 1, 8)[None, :, None]
            disp = (a[:, None, :] * (1 - t) + b[:, None, :] * t).reshape(-1, 2)
        pts.append(disp)
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        offs = coll.get_offsets()
        if len(offs) and type(coll).__name__ in ("PathCollection",):
            pts.append(coll.get_offset_transform().transform(offs))
    pts = [p[np.all(np.isfinite(p), axis=1)] for p in pts]
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def _overlaps(fig):
    """(what, axes title) for each legend or text inside an axes that covers drawn data."""
    renderer = fig.canvas.get_renderer()
    bad = []
    axes = [a for a in fig.axes if a.get_visible() and a.name != "3d" and a.axison]
    for ax in axes:
        # twin axes share the position: their data is under each other's legends
        group = [a for a in axes if np.allclose(a.get_position().bounds, ax.get_position().bounds)]
        pts = np.concatenate([_data_points(a) for a in group])
        ab = ax.get_window_extent(renderer)  # what is clipped away is not drawn
        pts = pts[(pts[:, 0] >= ab.x0) & (pts[:, 0] <= ab.x1) & (pts[:, 1] >= ab.y0) & (pts[:, 1] <= ab.y1)]
        meshes = [c for a in group for c in a.collections if type(c).__name__ in ("QuadMesh",)]
        boxes = []
        if ax.get_legend() is not None:
            boxes.append(("legend", ax.get_legend().get_window_extent(renderer)))
        for t in ax.texts:
            if t.get_visible() and t.get_text().strip():
                boxes.append((f"text {t.get_text()!r}", t.get_window_extent(renderer)))
        for what, bb in boxes:
            bb = bb.expanded(0.98, 0.9)
            inside = ((pts[:, 0] > bb.x0) & (pts[:, 0] < bb.x1) & (pts[:, 1] > bb.y0) & (pts[:, 1] < bb.y1))
            if inside.any():
                bad.append((what, ax.get_title() or ax.get_ylabel()))
            ax_bb = ax.get_window_extent(renderer)
            if meshes and bb.overlaps(ax_bb):
                bad.append((what + " over a map", ax.get_title()))
    return bad


@pytest.mark.parametrize("name", list(gallery.FIGURES))
def test_no_legend_or_label_over_the_data(figures, name):
    assert not _overlaps(figures[name]), f"{name}: {_overlaps(figures[name])}"


def _labelled_elsewhere(ax, which, axes):
    """A twin axes (same place) or a shared axis whose label another panel carries."""
    twins = [a for a in axes if a is not ax and np.allclose(a.get_position().bounds, ax.get_position().bounds)]
    shared = (ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()).get_siblings(ax)
    others = twins + [a for a in shared if a is not ax]
    return any((a.get_xlabel() if which == "x" else a.get_ylabel()) for a in others)


@pytest.mark.parametrize("name", list(gallery.FIGURES))
def test_every_axis_says_its_unit(figures, name):
    missing = []
    axes = [a for a in figures[name].axes if a.get_visible() and a.name != "3d" and a.axison]
    for ax in axes:
        for which in ("x", "y"):
            axis = ax.xaxis if which == "x" else ax.yaxis
            label = axis.get_label().get_text()
            if not axis.get_visible() or len(axis.get_ticklocs()) == 0:
                continue
            if not label and _labelled_elsewhere(ax, which, axes):
                continue
            if not UNIT.search(label):
                missing.append(f"{which} of '{ax.get_title() or ax.get_ylabel()}': {label!r}")
    assert not missing, f"{name}: axes without a unit: {missing}"


@pytest.mark.parametrize("name", list(gallery.FIGURES))
def test_readable_size(figures, name):
    fig = figures[name]
    w, h = fig.get_size_inches()
    assert w <= 13 and h <= 11 and w / h <= 2.6, f"{name}: {w:.1f} x {h:.1f} in"
    small = {t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text"))
             if t.get_visible() and t.get_text().strip() and t.get_fontsize() < MIN_FONT_PT}
    assert not small, f"{name}: text smaller than {MIN_FONT_PT} pt: {sorted(small)[:5]}"


def test_drivetrain_sweep_draws_each_unstable_stretch_as_one_dashed_line():
    """A dash pattern restarted on every two-point segment looks solid: each run of one stability
    on one branch is one line; the axis spans the range asked for; the weight is drawn."""
    from flapmech.solvers.drivetrain.continuation import DriveTrainSweep

    v = np.linspace(2.0, 4.0, 6)
    ones = np.ones(6)
    sweep = DriveTrainSweep(parameter="voltage_V", parameter_value=v, mean_crank_speed_hz=5 * v,
                            total_lift_N=0.1 * v, electrical_power_W=v, speed_ripple=0.01 * ones,
                            flap_amplitude_deg=30 * ones, floquet_max_abs=0.5 * ones,
                            stable=np.array([True, True, False, False, False, True]), branch=ones.astype(int),
                            fold_values=np.array([]), converged=True, message="")
    fig = sweep.plot(value_range=(1.5, 4.5), weight_N=0.3, title="test-design")
    ax = fig.axes[0]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) > 1]
    assert len(dashed) == 1 and list(dashed[0].get_xdata()) == list(v[1:])
    assert len(solid) == 1 and list(solid[0].get_xdata()) == list(v[:2])
    assert ax.get_xlim() == (1.5, 4.5)
    assert any(ln.get_linestyle() == "-." and ln.get_ydata()[0] == pytest.approx(300.0) for ln in fig.axes[1].get_lines())
    assert ax.get_title().startswith("test-design")


def test_fig10_legend_swatches_are_the_curve_colour_and_limits_are_drawn():
    from matplotlib.colors import to_rgba

    from flapmech.solvers.response import FrequencyResponse

    f = np.linspace(8.0, 10.0, 5)
    fr = FrequencyResponse(frequency_hz=f, flap_amplitude_deg=np.array([60.0, 80, 88, 80, 60]),
                           max_rotation_deg=30 * np.ones(5), mean_lift_N=np.array([0.05, 0.1, 0.14, 0.1, 0.05]),
                           mean_input_power_W=np.array([0.3, 0.6, 0.9, 0.6, 0.3]), floquet_max_abs=0.5 * np.ones(5),
                           stable=np.ones(5, bool), fold_frequencies_hz=np.array([]), peak_frequency_hz=9.0,
                           peak_amplitude_deg=88.0, converged=True, message="", design_name="d",
                           requested_frequencies_hz=f, at_requested_frequency=np.ones(5, bool),
                           branch=np.ones(5, int), symmetric_orbit=np.ones(5, bool))
    fig = fr.plot(color="C3", lift_needed_N=0.108, power_share_W=0.75, drive_hz=9.2)
    legend = next(a for a in fig.findobj() if type(a).__name__ == "Legend")
    swatch = dict(zip([t.get_text() for t in legend.get_texts()], legend.legend_handles))["stable"]
    assert to_rgba(swatch.get_color()) == to_rgba("C3")  # the curve's red, not grey
    hlines = {a: [ln.get_ydata()[0] for ln in a.get_lines() if len(set(ln.get_ydata())) == 1] for a in fig.axes[:3]}
    assert 90.0 in hlines[fig.axes[0]] and pytest.approx(108.0) in hlines[fig.axes[1]]
    assert 0.75 in hlines[fig.axes[2]]
    assert any(list(ln.get_xdata()) == [9.2, 9.2] for ln in fig.axes[2].get_lines())
