"""The answer of a calibration: :class:`Calibration` (estimates, their uncertainty, the fit's
residuals and the predictions before and after), its export and its figure; it computes nothing."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flapmech.results import Result, draw_panels

#: Axis labels and display factors of the measured quantities.
_LABELS = {
    "flap_amplitude_deg": ("flap amplitude (deg)", 1.0),
    "flap_amplitude_pp_deg": ("flap amplitude, peak to peak (deg)", 1.0),
    "rotation_max_deg": ("max rotation (deg)", 1.0),
    "max_rotation_deg": ("max rotation (deg)", 1.0),
    "mean_lift_N": ("mean lift, one wing (mN)", 1e3),
    "total_lift_N": ("mean lift, both wings (mN)", 1e3),
    "mean_input_power_W": ("input power, one wing (W)", 1.0),
    "frequency_hz": ("crank speed (Hz)", 1.0),
    "electrical_power_W": ("electrical power (W)", 1.0),
}


@dataclass(frozen=True, repr=False)
class Calibration(Result):
    """A design fitted to measurements (SI; angles in the measured quantities in deg).

    Per fitted key (in ``keys`` order): ``start`` and ``value``, the standard error ``std``,
    the 95 % interval ``ci95_low`` .. ``ci95_high`` and ``identifiable``; where a key is not
    identifiable its std and interval are NaN and ``notes`` says why in a sentence.
    ``correlation`` is the keys' correlation matrix at the optimum; ``singular_value_ratio`` the
    smallest singular value of the weighted Jacobian over the largest. ``std_scaled_by_residuals``:
    the covariance was scaled by the residual variance (some quantity had no stated uncertainty,
    or the residuals exceeded the stated ones) and the intervals use Student's t.
    ``residual_rms`` (and ``residual_rms_start``) are per quantity, in its unit.
    ``points_used`` counts the operating points whose steady state converged at the optimum,
    ``values_used`` the measured values (the residuals). Per point, sorted by frequency (or by
    supply voltage): ``measured``, ``measured_std``, ``predicted_start`` and ``predicted``
    (quantity -> array). ``frequency_hz`` is each point's drive frequency (Hz): a wing's
    measured rows', or for a vehicle's rows at supply voltages ``supply_voltage_V`` (V; None
    otherwise) the crank speed predicted at the optimum. ``design`` is the calibrated design (or
    vehicle); ``design_file`` where it was written.
    """

    converged: bool
    message: str
    keys: tuple
    start: np.ndarray
    value: np.ndarray
    std: np.ndarray
    ci95_low: np.ndarray
    ci95_high: np.ndarray
    identifiable: np.ndarray
    notes: tuple
    correlation: np.ndarray
    singular_value_ratio: float
    residual_rms: dict
    residual_rms_start: dict
    reduced_chi_square: float
    std_scaled_by_residuals: bool
    points_used: int
    values_used: int
    evaluations: int
    steady_solves: int
    frequency_hz: np.ndarray
    measured: dict
    measured_std: dict
    predicted_start: dict
    predicted: dict
    supply_voltage_V: np.ndarray | None = None
    design: object = field(default=None, repr=False)
    design_file: str = ""
    data_file: str = ""

    def parameters(self) -> dict:
        """key -> {value, std, ci95_low, ci95_high, identifiable, start} (SI)."""
        return {k: dict(value=float(self.value[i]), std=float(self.std[i]), ci95_low=float(self.ci95_low[i]),
                        ci95_high=float(self.ci95_high[i]), identifiable=bool(self.identifiable[i]),
                        start=float(self.start[i]))
                for i, k in enumerate(self.keys)}

    def _record(self) -> dict:
        """What ``flapmech calibrate --json`` prints: the contract's keys first."""
        return dict(
            converged=self.converged, message=self.message, parameters=self.parameters(),
            correlation=self.correlation, residual_rms=self.residual_rms, points_used=self.points_used,
            design_file=self.design_file, data_file=self.data_file, notes=list(self.notes),
            residual_rms_start=self.residual_rms_start, reduced_chi_square=self.reduced_chi_square,
            std_scaled_by_residuals=self.std_scaled_by_residuals, singular_value_ratio=self.singular_value_ratio,
            values_used=self.values_used, evaluations=self.evaluations, steady_solves=self.steady_solves,
            points=dict(**({} if self.supply_voltage_V is None else {"supply_voltage_V": self.supply_voltage_V}),
                        frequency_hz=self.frequency_hz, measured=self.measured, measured_std=self.measured_std,
                        predicted_start=self.predicted_start, predicted=self.predicted))

    @property
    def axis(self) -> tuple[str, np.ndarray]:
        """(name, values) of the points' independent variable: ``supply_voltage_V`` or ``frequency_hz``."""
        if self.supply_voltage_V is not None:
            return "supply_voltage_V", self.supply_voltage_V
        return "frequency_hz", self.frequency_hz

    def _repr_title(self) -> str:
        return f"Calibration of {len(self.keys)} keys to {self.values_used} values at {self.points_text()}"

    def points_text(self) -> str:
        """'8 frequencies' or '6 supply voltages'."""
        name, x = self.axis
        return f"{x.size} {'supply voltages' if name == 'supply_voltage_V' else 'frequencies'}"

    def _repr_figures(self) -> dict:
        out = {k.split(".")[-1]: float(self.value[i]) for i, k in enumerate(self.keys[:3])}
        out["identifiable"] = f"{int(np.sum(self.identifiable))} of {len(self.keys)}"
        out["reduced_chi_square"] = self.reduced_chi_square
        return out

    def _repr_message(self) -> str:
        return self.message if len(self.message) < 140 else self.message[:137] + "..."

    def to_xarray(self):
        """One point per measured frequency (or supply voltage, then with the predicted crank speed
        ``frequency_hz`` along it): each quantity measured, its std, predicted before and after;
        the estimates as attributes."""
        import xarray as xr

        dim, x = self.axis
        data = {}
        if dim != "frequency_hz" and "frequency_hz" not in self.measured:
            data["frequency_hz"] = (dim, self.frequency_hz)
        for q in self.measured:
            data[q] = (dim, self.measured[q])
            data[f"{q}_std"] = (dim, self.measured_std[q])
            data[f"{q}_predicted_start"] = (dim, self.predicted_start[q])
            data[f"{q}_predicted"] = (dim, self.predicted[q])
        attrs = {f"{k}": float(self.value[i]) for i, k in enumerate(self.keys)}
        attrs.update({f"{k}_std": float(self.std[i]) for i, k in enumerate(self.keys)})
        attrs.update(converged=int(self.converged), message=self.message)
        return xr.Dataset(data, coords={dim: x}, attrs=attrs)

    def plot(self, ax=None):
        """Measured (with 1-sigma error bars) against predicted before (dashed) and after (solid)
        the fit, one panel per quantity against drive frequency (or supply voltage). ``ax``: one
        Axes (the first quantity), one per quantity, or None for a new Figure (no pyplot). Returns
        the Figure."""
        from flapmech.style import legend_outside

        dim, f = self.axis

        def panel(q):
            label, k = _LABELS.get(q, (q, 1.0))

            def draw(a):
                y, s = self.measured[q] * k, self.measured_std[q] * k
                m = np.isfinite(y)
                a.errorbar(f[m], y[m], yerr=s[m], fmt="o", color="k", ms=4, capsize=2, label="measured")
                a.plot(f, self.predicted_start[q] * k, "--", color="0.55", lw=1.4, label="before the fit")
                a.plot(f, self.predicted[q] * k, "-", color="C3", lw=2, label="after the fit")
                a.set_ylabel(label)
                a.grid(alpha=0.3)
            return draw

        panels = [panel(q) for q in self.measured]
        fig, axes = draw_panels(ax, panels, figsize=(7.5, 2.4 * len(panels) + 0.8), sharex=True)
        legend_outside(axes[0])
        axes[-1].set_xlabel("supply voltage (V)" if dim == "supply_voltage_V" else "drive frequency (Hz)")
        fitted = ", ".join(k.split(".")[-1] for k in self.keys)
        axes[0].set_title(f"measured and predicted, fitting {fitted}"
                          + ("" if self.converged else " (NOT converged)"), fontsize=10)
        return fig


def format_value(value: float) -> str:
    """A number for the calibration table: 6 significant digits, '-' where not defined."""
    return "-" if not math.isfinite(value) else f"{value:.6g}"
