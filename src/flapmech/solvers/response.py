"""The frequency response of one wing as a result: :class:`FrequencyResponse` (Fig. 10).

Computed by :func:`flapmech.solvers.continuation.frequency_response`; this module holds the curve's
points, its table and exports, and its plot, and computes nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flapmech.results import Result, draw_panels

#: How ``periods`` reads in JSON and CSV where the motion does not repeat (0 in :meth:`table` and the
#: netCDF; a frequency the solver failed at is NaN there and in the CSV)
APERIODIC = "aperiodic"


@dataclass(frozen=True)
class SettledMotion:
    """The motion the wing settles on at a drive frequency without a period-1 orbit (SI; one wing).

    ``periods``: the drive periods after which the orbit repeats (2, 3, ...: a subharmonic orbit
    found by shooting), or 0 where a march from the one-harmonic guess does not repeat itself
    within ``Shooting.max_periods`` (aperiodic): its means are then over the march's last
    ``APERIODIC_PERIODS`` periods and its amplitudes the largest there (``floquet_max_abs`` NaN,
    ``stable`` False). ``message`` says how it was found.
    """

    frequency_hz: float
    periods: int
    flap_amplitude_deg: float
    max_rotation_deg: float
    mean_lift_N: float
    mean_input_power_W: float
    floquet_max_abs: float
    stable: bool
    message: str = ""

    @property
    def aperiodic(self) -> bool:
        return self.periods == 0

    @property
    def periods_text(self) -> str:
        """``"period 3"`` or ``"aperiodic"``."""
        return APERIODIC if self.aperiodic else f"period {self.periods}"

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("frequency_hz", "flap_amplitude_deg", "max_rotation_deg", "mean_lift_N",
                                           "mean_input_power_W", "floquet_max_abs", "stable", "message")}
        d["periods"] = APERIODIC if self.aperiodic else int(self.periods)
        return d


@dataclass(frozen=True, repr=False)
class FrequencyResponse(Result):
    """Steady states along the frequency-response curve of one wing (points in arclength order).

    Arrays share the ``point`` dimension; ``frequency_hz`` is not monotonic where the curve folds.
    ``stable`` marks points whose Floquet multipliers lie inside the unit circle
    (``floquet_max_abs`` < 1). ``branch`` is the direction in frequency in which the curve passes
    each point in the order returned: +1 going up, -1 going back down (the middle branch between
    a fold pair; or, where the arclength corrector stalled and the fallback swept a stable branch
    downward, that branch, appended after the rest). ``at_requested_frequency`` marks the points
    at one of the requested frequencies (or the ones added between them where they are more than
    3 % apart); the others are arclength steps and fold points, kept where the curve folds.
    ``fold_frequencies_hz`` are the turning points found, in the order the curve passes them.
    ``section_time_s`` and ``section_state`` (theta, psi in rad, their rates in rad/s) give each
    orbit at one instant, e.g. for ``steady_state(..., initial=(t0, y0))``. ``symmetric_orbit``
    is False where the orbit breaks the mirror symmetry (the lock and its capture allow it): such a
    point comes from a whole-period shooting solve and is not continued; the sweep restarts after it.
    """

    frequency_hz: np.ndarray
    flap_amplitude_deg: np.ndarray
    max_rotation_deg: np.ndarray
    mean_lift_N: np.ndarray
    mean_input_power_W: np.ndarray
    floquet_max_abs: np.ndarray
    stable: np.ndarray
    fold_frequencies_hz: np.ndarray
    peak_frequency_hz: float
    peak_amplitude_deg: float
    converged: bool
    message: str
    design_name: str = ""
    model: dict = field(default_factory=dict, repr=False)
    branch: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    at_requested_frequency: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    section_time_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    section_state: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    symmetric_orbit: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    requested_frequencies_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    failed_frequencies_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    settled: tuple = ()
    # per point: the frequency whose monodromy gave floquet_max_abs (the point's own; with
    # Continuation.reuse_jacobian, where the point inherited its Jacobian, the neighbour's)
    floquet_frequency_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rhs_evaluations: int = 0  # right-hand sides the continuation evaluated (its cost)
    variational_evaluations: int = 0  # half periods integrated with the variational equations

    @classmethod
    def empty(cls, message: str, design_name: str = "", model: dict | None = None) -> FrequencyResponse:
        """A response without points (none converged); ``message`` says why."""
        e = np.zeros(0)
        nan = float("nan")
        return cls(e, e, e, e, e, e, e.astype(bool), e, nan, nan, False, message, design_name, model or {},
                   e.astype(int), e.astype(bool), e, np.zeros((0, 4)))

    @property
    def requested(self) -> np.ndarray:
        """Per point: at one of the frequencies the caller asked for (the others were inserted by the
        continuation: between requested frequencies more than 3 % apart, arclength steps, folds)."""
        req = np.asarray(self.requested_frequencies_hz, float)
        if req.size == 0 or self.frequency_hz.size == 0:
            return np.asarray(self.at_requested_frequency, bool).copy()
        near = np.min(np.abs(self.frequency_hz[:, None] - req[None, :]), axis=1) <= 1e-9 * self.frequency_hz
        return near & np.asarray(self.at_requested_frequency, bool)

    def table(self) -> dict:
        """The curve as columns, one row per point, then one row per frequency without a period-1 orbit
        (the motion it settles on, :attr:`settled`), then one per frequency that did not converge (its
        values NaN): the per-point ``converged`` (1: characterized), ``stable``, ``requested`` and
        ``periods`` (1 on the curve; n for a period-n orbit, 0 for an aperiodic motion, NaN where the
        solver failed) with them."""
        n, nf = self.frequency_hz.size, len(self.failed_frequencies_hz)
        st = tuple(self.settled)
        ns = len(st)
        nan = np.full(nf, np.nan)
        off = lambda key: np.array([getattr(m, key) for m in st], float)  # noqa: E731
        f_off = np.concatenate([off("frequency_hz"), np.asarray(self.failed_frequencies_hz, float)])
        cols = {"frequency_hz": np.concatenate([self.frequency_hz, f_off])}
        for c in ("flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W", "floquet_max_abs"):
            cols[c] = np.concatenate([np.asarray(getattr(self, c), float), off(c), nan])
        req = np.asarray(self.requested_frequencies_hz, float)
        off_req = (np.array([np.any(np.abs(req - f) <= 1e-9 * f) for f in f_off], bool)
                   if req.size else np.ones(ns + nf, bool))
        cols["converged"] = np.concatenate([np.ones(n + ns, bool), np.zeros(nf, bool)])
        cols["stable"] = np.concatenate([np.asarray(self.stable, bool), np.array([m.stable for m in st], bool),
                                         np.zeros(nf, bool)])
        cols["requested"] = np.concatenate([self.requested, off_req])
        br = self.branch if len(self.branch) == n else np.zeros(n, int)
        cols["branch"] = np.concatenate([br, np.zeros(ns + nf, int)])
        sym = self.symmetric_orbit if len(self.symmetric_orbit) == n else np.ones(n, bool)
        cols["symmetric_orbit"] = np.concatenate([sym, np.zeros(ns + nf, bool)])
        cols["periods"] = np.concatenate([np.ones(n), off("periods"), nan])
        return cols

    def to_xarray(self):
        """One ``point`` per row of :meth:`table` (flags as int8: 1 true, 0 false; ``stable`` is 0 where
        ``converged`` is 0); the peak, folds, message and counts as attributes."""
        import xarray as xr

        cols = self.table()
        f = cols.pop("frequency_hz")
        ds = xr.Dataset({k: ("point", v.astype(np.int8) if v.dtype == bool or k == "branch" else v)
                         for k, v in cols.items()},
                        coords={"point": np.arange(f.size), "frequency_hz": ("point", f)})
        ds["at_requested_frequency"] = ("point", np.concatenate(
            [self.at_requested_frequency, np.zeros(len(self.settled) + len(self.failed_frequencies_hz), bool)]
        ).astype(np.int8))
        ds["periods"].attrs["meaning"] = "drive periods after which the motion repeats; 0: aperiodic, NaN: failed"
        ds.attrs.update(peak_frequency_hz=self.peak_frequency_hz, peak_amplitude_deg=self.peak_amplitude_deg,
                        converged=int(self.converged), message=self.message, design=self.design_name,
                        fold_frequencies_hz=np.asarray(self.fold_frequencies_hz, float),
                        requested_frequencies_hz=np.asarray(self.requested_frequencies_hz, float),
                        n_requested=int(len(self.requested_frequencies_hz)),
                        n_failed=int(len(self.failed_frequencies_hz)), n_settled=int(len(self.settled)))
        return ds

    def to_csv(self, path) -> None:
        """The rows of :meth:`table` (flags 1/0, NaN where a frequency did not converge; ``periods``
        an integer, or ``aperiodic``)."""
        cols = self.table()
        periods = cols["periods"]
        data = np.column_stack([v.astype(float) for v in cols.values()])
        lines = [",".join(cols)]
        k = list(cols).index("periods")
        for row, per in zip(data, periods):
            cells = [f"{v:.10g}" for v in row]
            cells[k] = "nan" if not np.isfinite(per) else (APERIODIC if per == 0 else str(int(per)))
            lines.append(",".join(cells))
        with open(path, "w") as fh:
            fh.write("\n".join(lines) + "\n")

    def summary(self) -> dict:
        return dict(peak_frequency_hz=self.peak_frequency_hz, peak_amplitude_deg=self.peak_amplitude_deg,
                    fold_frequencies_hz=[float(x) for x in self.fold_frequencies_hz],
                    points=int(self.frequency_hz.size),
                    n_requested=int(len(self.requested_frequencies_hz)),
                    failed_frequencies_hz=[float(x) for x in self.failed_frequencies_hz],
                    settled=[m.to_dict() for m in self.settled],
                    converged=self.converged, message=self.message)

    def _record(self) -> dict:
        """The summary and, per point (arclength order), the curve: ``to_dict()`` is what
        ``flapmech sweep --json`` prints."""
        return dict(self.summary(), frequency_hz=self.frequency_hz, flap_amplitude_deg=self.flap_amplitude_deg,
                    mean_lift_N=self.mean_lift_N, mean_input_power_W=self.mean_input_power_W,
                    stable=self.stable, requested=self.requested, symmetric_orbit=self.symmetric_orbit,
                    periods=np.ones(self.frequency_hz.size, int), model=self.model)

    def _repr_title(self) -> str:
        return f"FrequencyResponse of {self.design_name or 'a design'}, {self.frequency_hz.size} points"

    def _repr_figures(self) -> dict:
        return dict(peak_frequency_hz=self.peak_frequency_hz, peak_amplitude_deg=self.peak_amplitude_deg,
                    folds=len(self.fold_frequencies_hz))

    def plot(self, ax=None, color="C3", label=None, *, lift_needed_N: float | None = None,
             power_share_W: float | None = None, drive_hz: float | None = None):
        """Fig. 10: amplitude (the main panel), mean lift and input power against frequency.

        Stable branches solid, unstable ones dashed; a dot at each requested frequency (the line
        alone where the continuation inserted points); an open diamond where the wing settles on a
        subharmonic orbit instead (no period-1 orbit there), an open triangle where its motion is
        aperiodic (the largest amplitude and the means of its march); an x on the frequency axis
        where a requested frequency did not converge; the amplitude peak labelled above the top panel. ``ax``: one
        Axes (the main panel), three (every panel; e.g. another response's figure's axes, to
        overlay, each response with its ``color`` and ``label``; the legend beside the top panel
        lists them and the line styles), or None for a new Figure (no pyplot). Returns the Figure.

        Limit lines: 90 deg on the amplitude panel (beyond it the two wings meet), and where given
        the lift one wing must give (``lift_needed_N``, N: the weight over the wings), the power one
        wing may draw (``power_share_W``, W: its share of the actuator's) and the drive frequency
        (``drive_hz``, Hz: the crank speed the design runs at).
        """
        from matplotlib.lines import Line2D

        from flapmech.style import label_vline, legend_outside

        req = self.requested
        key_of = {"flap amplitude (deg)": "flap_amplitude_deg", "mean lift, one wing (mN)": "mean_lift_N",
                  "input power, one wing (W)": "mean_input_power_W"}
        scale_of = {"flap amplitude (deg)": 1.0, "mean lift, one wing (mN)": 1e3, "input power, one wing (W)": 1.0}

        def panel(v, lab):
            def draw(a):
                for seg_stable, idx in _segments(self.stable, self.frequency_hz):
                    a.plot(self.frequency_hz[idx], v[idx], color=color, lw=2 if seg_stable else 1.4,
                           ls="-" if seg_stable else (0, (4, 2)))
                a.plot(self.frequency_hz[req], v[req], ".", color=color, ms=3.5)
                for m in self.settled:
                    a.plot([m.frequency_hz], [scale_of[lab] * getattr(m, key_of[lab])], "^" if m.aperiodic else "D",
                           color=color, mfc="white", ms=6, mew=1.4)
                for f in self.failed_frequencies_hz:
                    a.plot([f], [0.04], "x", color="k", ms=7, mew=1.6, transform=a.get_xaxis_transform(),
                           clip_on=False)
                a.set_ylabel(lab)
                a.grid(alpha=0.3)
            return draw

        fig, axes = draw_panels(ax, (panel(self.flap_amplitude_deg, "flap amplitude (deg)"),
                                     panel(self.mean_lift_N * 1e3, "mean lift, one wing (mN)"),
                                     panel(self.mean_input_power_W, "input power, one wing (W)")),
                                figsize=(7.5, 7), sharex=True)
        limit = dict(color="0.35", lw=0.9, ls=(0, (1, 2)))
        lo, hi = axes[0].get_ylim()
        if hi > 0.8 * 90.0:  # only where the amplitude comes near it
            axes[0].axhline(90.0, **limit)
            axes[0].annotate("90 deg: the wings meet", (0.01, 90.0), xycoords=("axes fraction", "data"),
                             xytext=(0, 2), textcoords="offset points", fontsize=7, color="0.35")
        limits = ((1, None if lift_needed_N is None else 1e3 * lift_needed_N, "lift needed"),
                  (2, power_share_W, "power share"))
        for k, value, text in limits:  # on the panels drawn (one Axes: the amplitude alone)
            a = axes[k] if k < len(axes) else None
            if a is not None and value is not None and math.isfinite(value):
                a.axhline(value, **limit)
                a.annotate(text, (0.01, value), xycoords=("axes fraction", "data"), xytext=(0, 2),
                           textcoords="offset points", fontsize=7, color="0.35")
        if drive_hz is not None and math.isfinite(drive_hz):
            for a in axes:
                a.axvline(drive_hz, **limit)
            axes[-1].annotate(f"drive {drive_hz:.4g} Hz", (drive_hz, 0.02), xycoords=("data", "axes fraction"),
                              xytext=(3, 0), textcoords="offset points", fontsize=7, color="0.35")
        if math.isfinite(self.peak_frequency_hz):
            label_vline(axes[0], self.peak_frequency_hz, f"peak {self.peak_frequency_hz:.3f} Hz", color=color)
        # the legend: one entry per response drawn on these axes, then the line styles once
        ax0 = axes[0]
        entries = getattr(ax0, "_flapmech_entries", {})
        if label:
            entries[label] = Line2D([], [], color=color, lw=2)
        # one response: the styles in its colour; several: in grey, the colours naming the responses
        sw = "0.3" if entries else color
        style = {"stable": Line2D([], [], color=sw, lw=2), "requested frequency": Line2D(
            [], [], color=sw, ls="none", marker=".", ms=6)}
        if (~np.asarray(self.stable, bool)).any() or "unstable (dashed)" in entries:
            entries["unstable (dashed)"] = Line2D([], [], color=sw, lw=1.4, ls=(0, (4, 2)))
        subs = sorted({m.periods for m in self.settled if not m.aperiodic})
        if subs:
            entries[f"subharmonic orbit (period {', '.join(map(str, subs))})"] = Line2D(
                [], [], color=sw, ls="none", marker="D", mfc="white", ms=6, mew=1.4)
        if any(m.aperiodic for m in self.settled) or "aperiodic (march)" in entries:
            entries["aperiodic (march)"] = Line2D([], [], color=sw, ls="none", marker="^", mfc="white", ms=6,
                                                  mew=1.4)
        if lift_needed_N is not None or power_share_W is not None or drive_hz is not None:
            style["limits (labelled)"] = Line2D([], [], **limit)
        if len(self.failed_frequencies_hz) or "did not converge" in entries:
            entries["did not converge"] = Line2D([], [], color="k", ls="none", marker="x", ms=7, mew=1.6)
        ax0._flapmech_entries = entries
        marks = [k for k in entries if k in ("unstable (dashed)", "did not converge", "aperiodic (march)")
                 or k.startswith("subharmonic orbit")]
        shown = {**{k: v for k, v in entries.items() if k not in marks},
                 **style, **{k: entries[k] for k in marks}}
        legend_outside(ax0, list(shown.values()), list(shown))
        axes[-1].set_xlabel("drive frequency (Hz)")
        axes[0].set_title(f"{self.design_name}: frequency response (Fig. 10)" if self.design_name and not label
                          else "Frequency response (Fig. 10)", pad=16)
        return fig


def _segments(stable, frequency_hz):
    """Runs of equal stability, each joined to the point before it, as (stable, indices); a run
    also ends where the points leap in frequency (a fallback sweep starting again elsewhere)."""
    out = []
    f = np.asarray(frequency_hz, float)
    leap = 0.1 * (f.max() - f.min()) if f.size else 0.0
    start = 0
    for i in range(1, len(stable) + 1):
        gap = i < len(stable) and abs(f[i] - f[i - 1]) > leap
        if i == len(stable) or stable[i] != stable[start] or gap:
            first = start - 1 if start and not (abs(f[start] - f[start - 1]) > leap) else start
            out.append((bool(stable[start]), np.arange(first, i)))
            start = i
    return out
