"""A 3-D animation of both wings flapping and rotating over one steady cycle.

``animate(design, frequency_hz, out="wing.gif", frames=40)`` simulates the wing from rest
(:func:`flapmech.simulate`, ``cycles`` drive periods), takes the last period and draws it with
``mpl_toolkits.mplot3d``:

* both wings, the left one the mirror image of the right one (the double four-bar drives them
  symmetrically), as plates with the spar highlighted;
* the lift of each wing as a vertical arrow whose length is the instantaneous lift;
* a top-view sketch of the driving lever (the four-bar's rocker, phi) and the wing holder
  (theta), and the time histories with a cursor.

Frame (docs/model-reference.md): fixed axes x forward, y to the right wing, z up. The right
wing's spar is y_w = (-sin theta, cos theta, 0), so theta turns it about z and a spar point moves
along m = (-cos theta, -sin theta, 0) when theta grows. The passive rotation psi turns the plate
about the spar: the chord (spar to trailing edge) is -cos(psi) z + sin(psi) m and the plate normal
cos(psi) m + sin(psi) z, so psi = 0 hangs the chord straight down (90 deg angle of attack) and,
with theta_dot > 0, the lift F_n sin(psi) is up for psi < 0 (trailing edge lagging). These are
the directions along which blade_element.py resolves V_n, V_t and F_n.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from flapmech.errors import InputError, check_range

__all__ = ["animate", "check_output_path", "wing_outline", "SUPPORTED_SUFFIXES"]

SUPPORTED_SUFFIXES = (".gif", ".mp4")


def wing_outline(design, theta_rad: float, psi_rad: float, side: int = 1, n: int = 12) -> np.ndarray:
    """Corners (k, 3) in m of the wing plate at (theta, psi): leading edge root to tip, then the
    trailing edge tip to root. ``side`` = +1 right wing, -1 left (its mirror image in y)."""
    from flapmech.wing.geometry import chord_at

    w = design.wing
    eta = np.linspace(0.0, 1.0, n)
    r = w.root_offset_m + eta * w.span_m
    c = np.asarray(chord_at(w, eta), dtype=float)
    st, ct = math.sin(theta_rad), math.cos(theta_rad)
    spar = np.array([-st, ct, 0.0])
    move = np.array([-ct, -st, 0.0])
    chord = -math.cos(psi_rad) * np.array([0.0, 0.0, 1.0]) + math.sin(psi_rad) * move
    lead = r[:, None] * spar[None, :]
    trail = lead + c[:, None] * chord[None, :]
    pts = np.vstack([lead, trail[::-1]])
    if side < 0:
        pts = pts * np.array([1.0, -1.0, 1.0])
    return pts


def check_output_path(out, key: str = "out") -> Path:
    """``out`` as a Path, or an InputError naming ``key`` if its format or directory will not do."""
    if out is None:
        raise InputError("give an output file ending in .gif or .mp4", key=key)
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        raise InputError(f"{str(path)!r}: unsupported animation format {suffix or '(none)'!r}; use .gif or .mp4",
                         key=key)
    if not path.parent.exists():
        raise InputError(f"directory {str(path.parent)!r} does not exist", key=key)
    if suffix == ".mp4":
        from matplotlib import animation

        if not animation.writers.is_available("ffmpeg"):
            raise InputError(f"{str(path)!r}: writing .mp4 needs ffmpeg, which is not installed; "
                             f"write a .gif instead", key=key)
    return path


def animate(design, frequency_hz: float | None = None, out="wing.gif", frames: int = 40, *,
            cycles: float = 30, fps: int = 20, dpi: int = 80) -> Path:
    """Animate one steady drive cycle of both wings in 3-D and write it to ``out``.

    Parameters
    ----------
    design : Design, str or Path
        The design, or a design TOML file.
    frequency_hz : float, optional
        Drive frequency (Hz); default the design's ``drive.frequency_hz``.
    out : str or Path
        Output file: ``.gif`` (matplotlib's PillowWriter, always available) or ``.mp4`` (needs
        ffmpeg; otherwise an :class:`~flapmech.errors.InputError` says to use .gif). Its directory
        must exist.
    frames : int
        Frames over the cycle, 2-1000 (each takes about 0.1 s to draw).
    cycles : float
        Drive periods simulated from rest before the one drawn (its last), > 1.
    fps, dpi : int
        Frames per second of the file; resolution of the 8 x 5 in frames.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    from flapmech.design import Design, load_design

    path = check_output_path(out)
    n_frames = int(check_range(frames, "frames", 2, 1000))
    fps = int(check_range(fps, "fps", 1, 100))
    dpi = int(check_range(dpi, "dpi", 20, 400))
    check_range(cycles, "cycles", 1, 1e4, lo_open=True)
    if not isinstance(design, Design):
        design = load_design(design)
    fig, update = _animation(design, frequency_hz, cycles, n_frames, dpi)
    if path.suffix.lower() == ".gif":
        _write_gif(fig, update, n_frames, path, fps)
    else:
        from matplotlib.animation import FFMpegWriter

        writer = FFMpegWriter(fps=fps)
        with writer.saving(fig, str(path), dpi):
            for k in range(n_frames):
                update(k)
                writer.grab_frame()
    return path


def frame_figure(design, frequency_hz: float | None = None, frame: int = 0, frames: int = 40, *,
                 cycles: float = 30, dpi: int = 80):
    """One frame of :func:`animate` as a matplotlib Figure (frame ``frame`` of ``frames``)."""
    fig, update = _animation(design, frequency_hz, cycles, int(check_range(frames, "frames", 2, 1000)), dpi)
    update(int(check_range(frame, "frame", 0, frames - 1)))
    return fig


def _animation(design, frequency_hz, cycles, n_frames, dpi):
    """Simulate ``design`` and build the animation's figure and per-frame update function."""
    from flapmech.solvers.simulate import simulate

    sim = simulate(design, frequency_hz, cycles=cycles)
    if not sim.converged:
        raise InputError(f"the simulation stopped early ({sim.message}); try another frequency",
                         key="frequency_hz")
    f = sim.frequency_hz
    period = 1.0 / f
    t_end = sim.t[-1]
    t_k = t_end - period + period * np.arange(n_frames) / n_frames
    series = {name: np.interp(t_k, sim.t, getattr(sim, name)) for name in ("theta_rad", "psi_rad", "phi_rad",
                                                                           "lift_N")}
    m = sim.last_cycles(1)
    trace = dict(tc=(sim.t[m] - (t_end - period)) / period, theta=np.degrees(sim.theta_rad[m]),
                 phi=np.degrees(sim.phi_rad[m]), psi=np.degrees(sim.psi_rad[m]))
    return _build_figure(design, sim, series, trace, n_frames, dpi)


def _write_gif(fig, update, n_frames: int, path: Path, fps: int) -> None:
    """Draw each frame once on the Agg canvas and let Pillow write the GIF (what matplotlib's
    PillowWriter does, without its second draw per frame through savefig)."""
    from PIL import Image

    images = []
    for k in range(n_frames):
        update(k)
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3].copy()).quantize(colors=128))
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0,
                   optimize=False)


def _build_figure(design, sim, series, trace, n_frames, dpi):
    """The figure and its per-frame update function."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # also registers the "3d" projection

    w = design.wing
    r_tip = w.root_offset_m + w.span_m
    c_max = float(np.max(wing_outline(design, 0.0, 0.0)[:, 2] * -1.0))
    lift_max = max(float(np.max(np.abs(series["lift_N"]))), 1e-12)
    arrow_scale = 0.6 * r_tip / lift_max  # m per N: the largest lift is 0.6 tip radii long
    # the plate's area centroid, in the plate frame (span position, chord position)
    from flapmech.wing.geometry import chord_at

    eta = np.linspace(0, 1, 201)
    c = np.asarray(chord_at(w, eta), dtype=float)
    r = w.root_offset_m + eta * w.span_m
    trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz
    r_c = float(trapezoid(r * c, eta) / trapezoid(c, eta))
    c_c = float(np.interp(r_c, r, c)) / 2

    fig = Figure(figsize=(8.0, 5.0), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 0.62, 0.92), projection="3d")
    ax_top = fig.add_axes((0.67, 0.55, 0.30, 0.36))
    ax_t = fig.add_axes((0.70, 0.10, 0.27, 0.34))

    # --- 3-D view --------------------------------------------------------------------------
    lim = 1.05 * r_tip
    z_lo, z_hi = -1.2 * c_max, 0.7 * r_tip
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(z_lo, z_hi)
    ax.set_box_aspect((2 * lim, 2 * lim, z_hi - z_lo), zoom=1.25)
    # from straight ahead and above: the two wings are mirror images on the screen too, so the
    # left one is never seen edge-on while the right one is not
    ax.view_init(elev=50, azim=0)
    # draw in the order added, the lift arrows last: depth sorting put them behind the
    # translucent plates, which tinted them in the wings' colours
    ax.computed_zorder = False
    # No 3-D axes: their ticks cost most of the drawing time. The stroke plane and the body's
    # axes give the scale instead.
    ax.set_axis_off()
    ring = np.linspace(0, 2 * np.pi, 121)
    ax.plot(r_tip * np.cos(ring), r_tip * np.sin(ring), 0 * ring, color="0.7", lw=0.7, ls=":")
    ax.plot([-lim, lim], [0, 0], [0, 0], color="0.8", lw=0.6)
    ax.plot([0, 0], [-lim, lim], [0, 0], color="0.8", lw=0.6)
    ax.plot([0, 0], [0, 0], [z_lo, 0.15 * r_tip], color="0.3", lw=3)  # the body
    ax.text(lim, 0, 0, "x forward", fontsize=10, color="0.4")
    ax.text(0, 0, 0.18 * r_tip, "z up", fontsize=10, color="0.4")
    ax.text(0, lim, 0, "right", fontsize=10, color="0.4")

    plates, spars, levers = [], [], []
    for side, color in ((1, "tab:red"), (-1, "tab:blue")):
        poly = Poly3DCollection([wing_outline(design, 0.0, 0.0, side)], facecolor=color, alpha=0.45,
                                edgecolor="k", linewidths=0.5)
        ax.add_collection3d(poly)
        plates.append(poly)
        (spar,) = ax.plot([0, 0], [0, 0], [0, 0], color="k", lw=2.5, solid_capstyle="round")
        spars.append(spar)
        (lever,) = ax.plot([0, 0], [0, 0], [0, 0], color="0.45", lw=4)
        levers.append(lever)
    arrows = []
    title = fig.text(0.02, 0.95, "", fontsize=11)
    fig.text(0.02, 0.83, f"red: right wing, blue: left (its mirror image)\n"
             f"green arrows: lift, {lift_max * 1e3:.0f} mN drawn {0.6 * r_tip * 1e3:.0f} mm long\n"
             f"dotted: tip circle, R = {r_tip * 1e3:.0f} mm", fontsize=10, color="0.3")

    # --- top view of the drive: lever (rocker, phi) and holder (theta) -----------------------
    ax_top.set_aspect("equal")
    ax_top.set_xlim(-1.15, 1.15)
    ax_top.set_ylim(-0.25, 1.15)
    ax_top.set_xticks([])
    ax_top.set_yticks([])
    ax_top.set_title("drive, right wing, top view", fontsize=10)
    amp = math.radians(np.max(np.abs(trace["theta"])))
    arc = np.linspace(-amp, amp, 60)
    ax_top.plot(-np.sin(arc), np.cos(arc), color="0.8", lw=0.8)
    phi0 = design.drive.amplitude_rad
    arc0 = np.linspace(-phi0, phi0, 30)
    ax_top.plot(-0.55 * np.sin(arc0), 0.55 * np.cos(arc0), color="0.8", lw=0.8)
    (lever2d,) = ax_top.plot([], [], color="0.45", lw=4, solid_capstyle="round", label="lever φ")
    (holder2d,) = ax_top.plot([], [], color="tab:red", lw=2, label="wing θ")
    (spring2d,) = ax_top.plot([], [], color="tab:orange", lw=1.2, label="spring δ = φ − θ")
    ax_top.plot([0], [0], "ko", ms=4)
    ax_top.legend(loc="lower center", fontsize=9, frameon=False, ncol=3, handlelength=1.0, columnspacing=0.8,
                  handletextpad=0.4, bbox_to_anchor=(0.5, -0.36))
    angle_text = ax_top.text(0.0, -0.2, "", ha="center", fontsize=10)

    # --- time histories --------------------------------------------------------------------
    ax_t.plot(trace["tc"], trace["theta"], color="tab:red", lw=1.5, label="θ")
    ax_t.plot(trace["tc"], trace["phi"], color="0.45", lw=1, ls="--", label="φ")
    ax_t.plot(trace["tc"], trace["psi"], color="tab:purple", lw=1.2, label="ψ")
    ax_t.set_xlim(0, 1)
    ax_t.set_xlabel("time in the last cycle (periods)", fontsize=10)
    ax_t.set_ylabel("angle (deg)", fontsize=10)
    ax_t.tick_params(labelsize=9)
    ax_t.set_xticks([0, 0.5, 1])
    ax_t.set_yticks([-90, 0, 90])
    ax_t.grid(alpha=0.3)
    ax_t.legend(fontsize=9.5, frameon=False, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3,
                borderaxespad=0.2)
    cursor = ax_t.axvline(0, color="k", lw=0.8)

    def update(k):
        th, ps, ph, lift = (float(series[n][k]) for n in ("theta_rad", "psi_rad", "phi_rad", "lift_N"))
        for side, poly, spar, lever in zip((1, -1), plates, spars, levers):
            pts = wing_outline(design, th, ps, side)
            poly.set_verts([pts])
            sgn = np.array([1.0, float(side), 1.0])
            tip = np.array([-math.sin(th), math.cos(th), 0.0]) * r_tip * sgn
            spar.set_data_3d([0, tip[0]], [0, tip[1]], [0, tip[2]])
            lv = np.array([-math.sin(ph), math.cos(ph), 0.0]) * 0.3 * r_tip * sgn
            lever.set_data_3d([0, lv[0]], [0, lv[1]], [0, lv[2]])
        while arrows:
            arrows.pop().remove()
        for side in (1, -1):
            st, ct = math.sin(th), math.cos(th)
            move = np.array([-ct, -st, 0.0])
            chord = -math.cos(ps) * np.array([0.0, 0.0, 1.0]) + math.sin(ps) * move
            p = np.array([-st, ct, 0.0]) * r_c + chord * c_c
            p[1] *= side
            arrows.append(ax.quiver(p[0], p[1], p[2], 0.0, 0.0, lift * arrow_scale, color="tab:green",
                                    lw=2.5, arrow_length_ratio=0.25, zorder=10))
        lever2d.set_data([0, -0.55 * math.sin(ph)], [0, 0.55 * math.cos(ph)])
        holder2d.set_data([0, -math.sin(th)], [0, math.cos(th)])
        spring2d.set_data(-0.4 * np.sin(np.linspace(ph, th, 20)), 0.4 * np.cos(np.linspace(ph, th, 20)))
        angle_text.set_text(f"φ {math.degrees(ph):+5.1f}°   θ {math.degrees(th):+6.1f}°   "
                            f"ψ {math.degrees(ps):+5.1f}°")
        cursor.set_xdata([k / n_frames, k / n_frames])
        title.set_text(f"{design.name}: {sim.frequency_hz:.3g} Hz, t/T = {k / n_frames:.2f}, "
                       f"lift {lift * 1e3:6.1f} mN per wing (mean {sim.mean_lift_N * 1e3:.1f} mN)")
        return []

    update(0)
    return fig, update
