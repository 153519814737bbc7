"""Drawing the double four-bar: Fig. 8 (the flapping angles over a revolution, and the linkage) and
its animation over one crank revolution. Every function draws on the axes or file it is given,
never through pyplot's global state.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from flapmech.actuator.linkage.cycle import shaft_angles
from flapmech.errors import check_range


def draw_linkage(pair, ax, crank_angle_rad: float):
    """Draw both linkages at one shaft angle on ``ax``; return the updatable artists."""
    artists = []
    for (jl, color, label) in zip(pair.joints(crank_angle_rad), ("tab:blue", "tab:red"),
                                  ("left", "right")):
        pts = np.array([jl.crank_pivot, jl.crank_pin, jl.rocker_pin, jl.rocker_pivot]) * 1e3
        (line,) = ax.plot(pts[:, 0], pts[:, 1], "-o", color=color, lw=2, ms=4, label=label)
        artists.append(line)
    for i, side in enumerate((pair.left, pair.right)):
        ax.plot(*(np.array(side.ground_rocker_xy_m) * 1e3), "k^", ms=8,
                label="rocker pivots (wing hinges)" if i == 0 else None)
    ax.plot(*(np.array(pair.right.ground_crank_xy_m) * 1e3), "ks", ms=8, label="crank shaft")
    # Fix the view to the whole cycle so an animation does not rescale.
    cycle = [np.concatenate(list(j), axis=0) for j in pair.joints(shaft_angles(72))]
    all_pts = np.concatenate(cycle, axis=0)
    lo, hi = all_pts.min(axis=0) * 1e3, all_pts.max(axis=0) * 1e3
    pad = 0.08 * float(np.max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize="small", frameon=False)
    return artists


def draw_angles(pair, ax):
    """Fig. 8's panel on ``ax``: both flapping angles over a revolution (deg), the ideal sinusoid,
    and the left - right mismatch on a twin axis."""
    theta = shaft_angles()
    left, right = pair.flap_angles(theta)
    deg = np.degrees(theta)
    # the paper's names: phi the rocker (the drive of the wing's flapping), theta_1 the crank;
    # theta alone is the wing's flapping angle everywhere else
    ax.plot(deg, np.degrees(right), color="tab:red", lw=2, label=r"right rocker $\phi_R$")
    ax.plot(deg, np.degrees(left), color="tab:blue", lw=1.5, ls="--", label=r"left rocker $\phi_L$")
    ax.plot(deg, np.degrees(pair.amplitude_rad * np.sin(theta)), color="k", lw=0.8, ls=":",
            label=r"ideal $\Phi_o \sin\theta_1$")
    ax.set_xlim(0, 360)
    ax.set_xticks(range(0, 361, 90))
    ax.set_xlabel(r"crank shaft angle $\theta_1$ (deg)")
    ax.set_ylabel(r"rocker angle $\phi$ about mean, wing up (deg)")
    ax.figure.suptitle(f"Double four-bar (Fig. 8): harmonic distortion {100 * pair.harmonic_distortion:.2f} %, "
                       f"left - right up to {pair.symmetry_error_deg:.3f} deg", fontsize="medium")
    ax.grid(True, alpha=0.3)
    # The mismatch is invisible at this scale; show it on its own axis.
    twin = ax.twinx()
    twin.plot(deg, np.degrees(left - right), color="0.5", lw=0.8, label="left - right (right axis)")
    twin.set_ylabel("left - right (deg), grey", color="0.4")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = twin.get_legend_handles_labels()
    from flapmech.style import legend_above

    legend_above(ax, h1 + h2, l1 + l2, ncol=4, fontsize="small")
    twin.tick_params(axis="y", colors="0.4")
    lim = max(3.0 * pair.symmetry_error_deg, 1e-3)
    twin.set_ylim(-lim, lim)


def plot_pair(pair, ax=None, crank_angle_rad: float = math.pi / 4):
    """Fig. 8 of ``pair``: ``DoubleFourBar.plot`` (its parameters and return value)."""
    if ax is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11.5, 4.6), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(1, 3, width_ratios=[2.2, 1.0, 1.0])
    else:
        axes = list(ax) if np.iterable(ax) else [ax]
        fig = axes[0].figure
    draw_angles(pair, axes[0])
    if len(axes) > 1:
        draw_linkage(pair, axes[1], crank_angle_rad)
        axes[1].set_title(f"shaft angle {math.degrees(crank_angle_rad):.0f} deg",
                          fontsize="medium")
        draw_crank_detail(pair, axes[2] if len(axes) > 2 else axes[1].inset_axes((0.52, 0.3, 0.46, 0.34)),
                          crank_angle_rad)
    return fig


def draw_crank_detail(pair, inset, crank_angle_rad: float):
    """The crank magnified on the axes ``inset``: at the scale of the 40 mm couplers a crank of a
    millimetre or two is a dot. Shows the crank circles, both crank pins and the start of the
    couplers at ``crank_angle_rad``; returns the axes."""
    crank_m = max(pair.left.crank_m, pair.right.crank_m)
    half = 2.2 * crank_m * 1e3
    centre = np.array(pair.right.ground_crank_xy_m) * 1e3
    turn = np.linspace(0.0, 2.0 * np.pi, 121)
    for side, jl, color in zip((pair.left, pair.right), pair.joints(crank_angle_rad), ("tab:blue", "tab:red")):
        r = side.crank_m * 1e3
        inset.plot(centre[0] + r * np.cos(turn), centre[1] + r * np.sin(turn), color=color, lw=0.6, ls=":")
        pts = np.array([jl.crank_pivot, jl.crank_pin, jl.rocker_pin]) * 1e3
        inset.plot(pts[:, 0], pts[:, 1], "-o", color=color, lw=1.5, ms=3)
    inset.plot(*centre, "ks", ms=5)
    inset.set_xlim(centre[0] - half, centre[0] + half)
    inset.set_ylim(centre[1] - half, centre[1] + half)
    inset.set_aspect("equal")
    inset.set_xlabel("x (mm)")
    inset.set_ylabel("y (mm)")
    inset.set_title(f"the crank, magnified ({crank_m * 1e3:.3g} mm)", fontsize="medium")
    return inset


def animate_pair(pair, path, n_frames: int = 36, fps: int = 12, dpi: int = 60):
    """A GIF of ``pair`` over one crank revolution: ``DoubleFourBar.animate`` (its parameters and
    return value)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = int(check_range(n_frames, "n_frames", 2, 3600))
    rate = int(check_range(fps, "fps", 1, 100))
    res = int(check_range(dpi, "dpi", 10, 600))
    path = Path(path)
    if not path.parent.exists():
        raise FileNotFoundError(2, "directory does not exist", str(path.parent))
    # One small panel: PillowWriter redraws the whole figure for every frame, and text
    # layout dominates that cost.
    fig = Figure(figsize=(4.5, 4.5), dpi=res)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.16, 0.12, 0.8, 0.8))
    lines = draw_linkage(pair, ax, 0.0)
    title = ax.set_title("", fontsize="medium")
    frames = shaft_angles(n)
    all_joints = pair.joints(frames)

    def update(k):
        for line, j in zip(lines, all_joints):
            pts = np.array([j.crank_pivot[k], j.crank_pin[k], j.rocker_pin[k],
                            j.rocker_pivot[k]]) * 1e3
            line.set_data(pts[:, 0], pts[:, 1])
        title.set_text(f"shaft angle {math.degrees(frames[k]):3.0f} deg")
        return [*lines, title]

    anim = FuncAnimation(fig, update, frames=n, blit=False, repeat=False)
    anim.save(str(path), writer=PillowWriter(fps=rate), dpi=res)
    return path
