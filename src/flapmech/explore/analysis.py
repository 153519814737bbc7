"""What a study says: the feasible designs, the Pareto front, maps over two parameters.

Feasible (the vehicle flies): the point solved (``status`` ok, stable), the total lift of
``wings`` wings carries the vehicle's weight, and each wing's input power is within what the
drive can give. Defaults: the paper's vehicle, 2 wings, 22 g, 0.75 W per wing.
"""

from __future__ import annotations

import numpy as np

from flapmech.errors import InputError

GF_PER_N = 1e3 / 9.80665  # gram-force per newton, for display

# SI unit -> (display unit, factor)
_DISPLAY = {"m": ("mm", 1e3), "kg": ("g", 1e3), "rad": ("deg", 180 / np.pi), "kg*m**2": ("g*mm**2", 1e9)}


def display(unit: str):
    """(label, factor) to show an SI ``unit`` in the unit people use for it here."""
    return _DISPLAY.get(unit, (unit if unit not in ("", "1") else "", 1.0))


def parameter_keys(ds) -> list[str]:
    keys = ds.attrs.get("parameters", "")
    return [k for k in str(keys).split(",") if k]


def feasibility(ds, *, weight_kg: float = 0.022, power_W: float = 0.75, wings: int = 2) -> dict:
    """Total lift, margins and the feasible mask of every point (arrays shaped like ``ds``'s outputs).

    ``lift_margin`` = total lift / weight - 1 and ``power_margin`` = 1 - power per wing / available
    power; both >= 0 where feasible. NaN where a point did not solve.
    """
    if not weight_kg > 0:
        raise InputError(f"{weight_kg:g} kg is out of range; allowed (0, inf) kg", key="--weight")
    if not power_W > 0:
        raise InputError(f"{power_W:g} W is out of range; allowed (0, inf) W", key="--power")
    if wings < 1:
        raise InputError(f"{wings} is out of range; allowed [1, inf)", key="--wings")
    g = float(ds.attrs.get("gravity_m_s2", 9.81))
    ok = (ds["status"].values == "ok") & ds["stable"].values.astype(bool)
    lift = wings * ds["mean_lift_N"].values
    power = ds["mean_input_power_W"].values
    weight = weight_kg * g
    lift_margin = np.where(ok, lift / weight - 1.0, np.nan)
    power_margin = np.where(ok, 1.0 - power / power_W, np.nan)
    with np.errstate(invalid="ignore"):
        feasible = ok & (lift_margin >= 0) & (power_margin >= 0)
    return dict(total_lift_N=lift, mean_input_power_W=power, weight_N=weight, lift_margin=lift_margin,
                power_margin=power_margin, margin=np.fmin(lift_margin, power_margin), feasible=feasible, ok=ok)


def pareto_mask(maximize, *minimize) -> np.ndarray:
    """Points no other point beats: larger or equal ``maximize`` and smaller or equal every
    ``minimize``, strictly better in one. NaNs are never on the front. O(n^2) but vectorised."""
    cols = [-np.asarray(maximize, float).ravel()] + [np.asarray(m, float).ravel() for m in minimize]
    P = np.column_stack(cols)  # all objectives to minimise
    good = np.all(np.isfinite(P), axis=1)
    idx = np.where(good)[0]
    Q = P[idx]
    front = np.zeros(P.shape[0], bool)
    for a, i in enumerate(idx):
        le = np.all(Q <= Q[a], axis=1)
        lt = np.any(Q < Q[a], axis=1)
        front[i] = not np.any(le & lt)
    return front


def point_table(ds) -> dict[str, np.ndarray]:
    """Every point flattened: parameter values and outputs as 1-D arrays (grid or sampled)."""
    keys = parameter_keys(ds)
    out = {}
    if "point" in ds.dims:
        for k in keys:
            out[k] = ds[k].values.ravel()
    else:
        mesh = np.meshgrid(*[ds[k].values for k in keys], indexing="ij")
        order = list(keys)
        for k, m in zip(order, mesh):
            out[k] = m.ravel()
    for name in ds.data_vars:
        if name not in out and ds[name].dims == (tuple(keys) if "point" not in ds.dims else ("point",)):
            out[name] = ds[name].values.ravel()
    return out


def best_designs(ds, *, weight_kg=0.022, power_W=0.75, wings=2, top=10) -> tuple[list[dict], bool]:
    """The ``top`` feasible points, least input power first; if none is feasible, the ``top``
    closest to it (largest worst margin). Returns (rows, any_feasible)."""
    fz = feasibility(ds, weight_kg=weight_kg, power_W=power_W, wings=wings)
    tab = point_table(ds)
    feas = fz["feasible"].ravel()
    power = fz["mean_input_power_W"].ravel()
    margin = fz["margin"].ravel()
    if feas.any():
        idx = np.where(feas)[0]
        idx = idx[np.argsort(power[idx], kind="stable")]
    else:
        idx = np.where(np.isfinite(margin))[0]
        idx = idx[np.argsort(-margin[idx], kind="stable")]
    rows = []
    for i in idx[:top]:
        row = {k: float(tab[k][i]) for k in parameter_keys(ds)}
        row.update(point_id=int(tab["point_id"][i]), total_lift_N=float(fz["total_lift_N"].ravel()[i]),
                   mean_input_power_W=float(power[i]), flap_amplitude_deg=float(tab["flap_amplitude_deg"][i]),
                   wing_mass_kg=float(tab["wing_mass_kg"][i]), frequency_hz=float(tab["frequency_hz"][i]),
                   lift_margin=float(fz["lift_margin"].ravel()[i]), power_margin=float(fz["power_margin"].ravel()[i]))
        rows.append(row)
    return rows, bool(feas.any())


def _axis_label(ds, key):
    """("what it is (unit)", factor to the display unit) of a study parameter."""
    unit = ds[key].attrs.get("units", "")
    lab, fac = display(unit)
    try:
        from flapmech.design import field_metadata

        name = field_metadata(key).get("doc") or key
    except (KeyError, InputError, ValueError):
        name = key
    lab = lab.replace("**", "^").replace("*", " ")
    return f"{name} ({lab or '-'})", fac


_NAMES = {"mean_input_power_W": "input power per wing", "flap_amplitude_deg": "flap amplitude",
          "max_rotation_deg": "largest rotation", "mean_lift_N": "mean lift per wing", "wing_mass_kg": "wing mass",
          "peak_frequency_hz": "amplitude peak frequency", "frequency_hz": "drive frequency"}


MAP_VARS = ("total_lift_gf", "mean_input_power_W", "flap_amplitude_deg")


def _map_values(ds, name, fz):
    if name == "total_lift_gf":
        return fz["total_lift_N"] * GF_PER_N, "total lift of the wings (gf)"
    if name not in ds:
        raise InputError(f"{name!r} is not an output; use total_lift_gf or one of {', '.join(ds.data_vars)}",
                         key="--var")
    v = ds[name].values.astype(float)
    unit = ds[name].attrs.get("units", "")
    lab, fac = display(unit)
    if not lab:
        lab = {"_W": "W", "_deg": "deg", "_hz": "Hz", "_N": "N"}.get("_" + name.rsplit("_", 1)[-1], "-")
    return v * fac, f"{_NAMES.get(name, name)} ({lab})"


#: Points along each axis from which a map's feasible region is a contour of the interpolated
#: worst margin; on a coarser grid it is the cells of the feasible points.
FINE_GRID = 8


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around grid points: midway between neighbours, the end cells as wide as their neighbour."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _shade_cells(ax, xs, ys, feasible, region: dict) -> None:
    """Hatch the grid cell of every feasible point (``feasible`` shaped (len(ys), len(xs)))."""
    from matplotlib.patches import Rectangle

    ex, ey = _edges(xs), _edges(ys)
    for j, i in zip(*np.nonzero(feasible)):
        ax.add_patch(Rectangle((ex[i], ey[j]), ex[i + 1] - ex[i], ey[j + 1] - ey[j], fill=False,
                               hatch=region["hatches"][0], edgecolor="0.2", lw=0))


def plot_study(ds, x: str, y: str, *, variables=MAP_VARS, at: dict | None = None, weight_kg=0.022, power_W=0.75,
               wings=2, ax=None):
    """Maps of ``variables`` over parameters ``x`` and ``y`` with the feasible region outlined, and
    the Pareto front of total lift against input power (coloured by wing mass) as the last panel.

    Grids are drawn with pcolormesh; a grid with more than two parameters is cut at ``at``
    ({key: value}, nearest grid value; default the middle of each other axis). Sampled studies
    are drawn as scatter plots, the feasible boundary as a contour through the scattered points.
    ``ax``: one Axes (the first map), ``len(variables) + 1`` (every panel), or None for a new
    Figure (no pyplot). Returns the Figure.
    """
    from functools import partial

    from matplotlib import tri as mtri

    from flapmech.results import draw_panels

    keys = parameter_keys(ds)
    for k, opt in ((x, "--x"), (y, "--y")):
        if k not in keys:
            raise InputError(f"{k!r} is not a parameter of this study; use one of {', '.join(keys)}", key=opt)
    if x == y:
        raise InputError("--x and --y must be different parameters", key="--y")
    fz_all = feasibility(ds, weight_kg=weight_kg, power_W=power_W, wings=wings)
    nv = len(variables)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from flapmech.style import label_hline, label_vline

    ncol = 2 if nv + 1 > 1 else 1
    nrow = -(-(nv + 1) // ncol)
    region = dict(colors="none", hatches=["///"])
    xl, xf = _axis_label(ds, x)
    yl, yf = _axis_label(ds, y)
    grid = "point" not in ds.dims
    title_cut = ""
    if grid:
        sel = {}
        for k in keys:
            if k in (x, y):
                continue
            vals = ds[k].values
            if at and k in at:
                sel[k] = int(np.argmin(np.abs(vals - at[k])))
            else:
                sel[k] = len(vals) // 2
        for k in (at or {}):
            if k not in keys:
                raise InputError(f"{k!r} is not a parameter of this study; use one of {', '.join(keys)}",
                                 key="--at")
        cut = ds.isel(sel) if sel else ds
        if sel:
            title_cut = ", ".join(f"{k} = {ds[k].values[i] * display(ds[k].attrs.get('units', ''))[1]:.4g}"
                                  for k, i in sel.items())
        cut = cut.transpose(y, x)
        fz = feasibility(cut, weight_kg=weight_kg, power_W=power_W, wings=wings)
        X, Y = np.meshgrid(cut[x].values * xf, cut[y].values * yf)
    else:
        cut = ds
        fz = fz_all
        X, Y = ds[x].values * xf, ds[y].values * yf

    def draw_map(name, ax):
        V, label = _map_values(cut, name, fz)
        if grid:
            m = ax.pcolormesh(X, Y, np.ma.masked_invalid(V), shading="nearest", cmap="viridis")
            M = fz["margin"]
            if min(M.shape) < FINE_GRID:
                # a coarse grid: interpolating the margin between a few points draws spiky regions
                # that miss feasible points; shade the cells of the feasible points instead
                _shade_cells(ax, X[0, :], Y[:, 0], fz["feasible"], region)
            elif np.isfinite(M).sum() >= 4 and np.nanmax(M) >= 0:
                # the feasible region: where the interpolated worst margin is >= 0 (contains every
                # feasible grid point by construction)
                Mm = np.ma.masked_invalid(M)
                ax.contourf(X, Y, Mm, levels=[0.0, max(float(np.nanmax(M)), 1e-12) * 1.001], **region)
                if np.nanmin(M) < 0:
                    ax.contour(X, Y, Mm, levels=[0.0], colors="r", linewidths=1.5)
            if fz["feasible"].any():
                ax.plot(X[fz["feasible"]], Y[fz["feasible"]], "r+", ms=9, mew=2)
            bad = ~fz["ok"]
            if bad.any():
                ax.plot(X[bad], Y[bad], "kx", ms=7)
        else:
            ok = np.isfinite(V)
            m = ax.scatter(X[ok], Y[ok], c=V[ok], s=28, cmap="viridis")
            if (~fz["ok"]).any():
                ax.plot(X[~fz["ok"]], Y[~fz["ok"]], "kx", ms=7)
            fe = fz["feasible"]
            if fe.any():
                ax.plot(X[fe], Y[fe], "r+", ms=9, mew=2)
            M = fz["margin"]
            good = np.isfinite(M)
            if good.sum() >= FINE_GRID ** 2 and np.nanmax(M) >= 0:  # scattered: a contour only through many points
                try:
                    tr = mtri.Triangulation(X[good], Y[good])
                    ax.tricontourf(tr, M[good], levels=[0.0, max(float(np.nanmax(M)), 1e-12) * 1.001], **region)
                    if np.nanmin(M) < 0:
                        ax.tricontour(tr, M[good], levels=[0.0], colors="r", linewidths=1.5)
                except (ValueError, RuntimeError):
                    pass  # collinear samples: no region to draw
        ax.figure.colorbar(m, ax=ax, shrink=0.9).set_label(label)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(label.rsplit(" (", 1)[0], fontsize=10)

    def pareto(ax):  # over the whole study, not only the cut
        ok = fz_all["ok"].ravel()
        L = fz_all["total_lift_N"].ravel() * GF_PER_N
        P = fz_all["mean_input_power_W"].ravel()
        mass = ds["wing_mass_kg"].values.ravel() * 1e3
        if ok.any():
            sc = ax.scatter(P[ok], L[ok], c=mass[ok], s=22, cmap="plasma")
            ax.figure.colorbar(sc, ax=ax, shrink=0.85).set_label("wing mass (g)")
            f2 = pareto_mask(np.where(ok, L, np.nan), np.where(ok, P, np.nan))
            o = np.argsort(P[f2])
            ax.step(P[f2][o], L[f2][o], where="post", color="k", lw=1.5)
            f3 = pareto_mask(np.where(ok, L, np.nan), np.where(ok, P, np.nan), np.where(ok, mass, np.nan))
            ax.scatter(P[f3], L[f3], s=70, facecolors="none", edgecolors="k", lw=0.8)
        w_gf = weight_kg * 1e3 * float(ds.attrs.get("gravity_m_s2", 9.81)) / 9.80665
        label_hline(ax, w_gf, f"weight\n{w_gf:.3g} gf", color="r", ls="--", lw=1)
        label_vline(ax, power_W, f"{power_W:g} W", color="r", ls="--", lw=1)
        xlo, xhi = ax.get_xlim()
        ylo, yhi = ax.get_ylim()
        if power_W > xlo and w_gf < yhi:  # shade the feasible quadrant where it is in view
            ax.fill_between([xlo, min(power_W, xhi)], max(w_gf, ylo), yhi, color="r", alpha=0.06, lw=0)
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(ylo, yhi)
        ax.set_xlabel("input power per wing (W)")
        ax.set_ylabel(f"total lift of {wings} wings (gf)")
        ax.set_title(f"lift against power: feasible is lift >= {weight_kg * 1e3:g} gf, power <= {power_W:g} W",
                     fontsize=10, pad=14)
        ax.grid(alpha=0.3)

    fig, _ = draw_panels(ax, [partial(draw_map, name) for name in variables] + [pareto], ncols=ncol,
                         figsize=(11, 3.9 * nrow + 0.6))
    keys = [(Patch(facecolor="none", edgecolor="0.2", hatch="///"), f"feasible region (the feasible points' cells; "
             f"on a grid of {FINE_GRID} x {FINE_GRID} or finer, worst margin >= 0 interpolated)"), (Line2D([], [], color="r", lw=1.5), "its boundary"),
            (Line2D([], [], color="r", marker="+", ms=9, mew=2, ls="none"), "feasible design"),
            (Line2D([], [], color="k", marker="x", ms=7, ls="none"), "not solved or unstable"),
            (Line2D([], [], color="k", lw=1.5), "Pareto front (lift, power)"),
            (Line2D([], [], color="k", marker="o", mfc="none", ls="none", ms=8), "Pareto front with wing mass")]
    fig.legend(*zip(*keys), loc="outside lower center", ncol=3, frameon=False, fontsize=9)
    sup = f"{ds.attrs.get('title', 'study')}"
    if title_cut:
        sup += f"  (cut at {title_cut})"
    fig.suptitle(sup, fontsize=11)
    return fig
