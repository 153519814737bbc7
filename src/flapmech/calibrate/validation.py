"""Validation against published measurements of a real flapping mechanism with passive rotation.

The case: one wing of a RoboBee-scale mechanism (a piezoelectric bimorph through a transmission,
a flexure hinge for the passive rotation), the "halfbee1, wing 1A1" test article of the public
repository avikde/robobee3d. Its file ``flapopt/data/normstroke/Param opt manuf 2 - halfbee1 a1.csv``
(commit 1854ab4b3e2a8da557796dc68ad3a00af182903a) gives, per drive voltage (120, 150, 180, 190,
200 V) and drive frequency (100-210 Hz), the measured peak-to-peak stroke angle and, at eight
points, two projected spar angles from which the wing pitch follows (see
:func:`pitch_from_spar_projection_deg`). ``src/flapmech/data/validation/`` holds the file as
published and the design built from the parameters the same repository's model gives the
mechanism (README.md there says which and where from).

:func:`validate` fits the chosen keys to one voltage's sweep and predicts the others with the
actuator's free amplitude scaled in proportion to the voltage (a bimorph's free displacement is
proportional to its field), nothing else changed. ``python -m flapmech.calibrate.validation``
prints the table docs/calibration.md shows.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np

from flapmech.calibrate.fit import LeastSquares, _Model, calibrate, with_values
from flapmech.calibrate.measurements import Measurements, measurements_from_table
from flapmech.calibrate.result import Calibration
from flapmech.design import Design, design_from_dict

#: The files of the case, in flapmech/data/validation/.
DESIGN_FILE = "robobee_halfbee1.toml"
DATA_FILE = "robobee3d_halfbee1_a1.csv"
SOURCE = ("avikde/robobee3d, flapopt/data/normstroke/Param opt manuf 2 - halfbee1 a1.csv "
          "(commit 1854ab4b3e2a8da557796dc68ad3a00af182903a)")

#: The keys fitted to the one voltage: the actuator's free amplitude, the flapping stiffness to
#: ground and the hinge stiffness.
FIT_KEYS = ("drive.actuator_amplitude_m", "springs.K_f1_Nm_per_rad", "springs.K_r1_Nm_per_rad")
FIT_VOLTAGE_V = 180.0

#: The camera's view of the spar in the source's pitch estimate (deg; its default ``ang0``).
SPAR_VIEW_DEG = 45.0


def pitch_from_spar_projection_deg(projected_deg: float, view_deg: float = SPAR_VIEW_DEG) -> float:
    """The wing pitch (deg, from the stroke plane's normal) from the spar angle seen in the video.

    The source's relation (robobee3d ``w2d_olexp.jl::wingPitchFromSparProjAng``):
    pitch = acos(1 - tan(projected) / tan(view)).
    """
    return math.degrees(math.acos(1.0 - math.tan(math.radians(projected_deg)) / math.tan(math.radians(view_deg))))


def _text(name: str) -> str:
    return resources.files("flapmech").joinpath(f"data/validation/{name}").read_text()


def case_design() -> Design:
    """The mechanism as a flapmech design (a force actuator; its amplitude is a start for the fit)."""
    import tomllib

    return design_from_dict(tomllib.loads(_text(DESIGN_FILE)), source=f"<{DESIGN_FILE}>")


def case_sweeps() -> dict[float, Measurements]:
    """Voltage (V) -> its sweep: ``flap_amplitude_pp_deg`` at every frequency and
    ``rotation_max_deg`` (the mean of the two spars' pitch) where the spars were recorded.
    No uncertainties are published: the fit takes the default (3 % of the value) and scales the
    standard errors by the residuals."""
    rows = list(csv.DictReader(io.StringIO(_text(DATA_FILE))))
    out = {}
    for v in sorted({float(r["Voltage"]) for r in rows}):
        sel = [r for r in rows if float(r["Voltage"]) == v]
        f = np.array([float(r["Frequency"]) for r in sel])
        stroke = np.array([float(r["Angle"]) for r in sel])
        pitch = np.array([np.nan if float(r["spar1"]) == 0 else
                          0.5 * (pitch_from_spar_projection_deg(float(r["spar1"]))
                                 + pitch_from_spar_projection_deg(float(r["spar2"]))) for r in sel])
        vals = {"flap_amplitude_pp_deg": stroke}
        if np.isfinite(pitch).any():
            vals["rotation_max_deg"] = pitch
        out[v] = measurements_from_table(f, vals, source=f"{DATA_FILE} at {v:g} V")
    return out


@dataclass(frozen=True)
class VoltageRow:
    """One voltage's comparison: measured against predicted (deg), fitted or predicted."""

    voltage_V: float
    fitted: bool
    frequency_hz: np.ndarray
    measured: dict
    predicted: dict
    points_lost: int

    def errors(self, quantity: str) -> dict:
        """n, rms, mean (bias) and max |error| of predicted - measured (deg), and the rms relative error."""
        y, p = self.measured.get(quantity), self.predicted.get(quantity)
        if y is None:
            return dict(n=0)
        m = np.isfinite(y) & np.isfinite(p)
        d = p[m] - y[m]
        if not d.size:
            return dict(n=0)
        return dict(n=int(d.size), rms=float(np.sqrt(np.mean(d * d))), bias=float(np.mean(d)),
                    max=float(np.max(np.abs(d))), rel_rms=float(np.sqrt(np.mean((d / y[m]) ** 2))))


def validate(fit_voltage_V: float = FIT_VOLTAGE_V, keys=FIT_KEYS, *,
             method: LeastSquares = LeastSquares()) -> tuple[Calibration, list[VoltageRow]]:
    """Fit ``keys`` to the sweep at ``fit_voltage_V``; predict every sweep with the actuator's free
    amplitude scaled by voltage / ``fit_voltage_V``.

    Returns
    -------
    (Calibration, list of VoltageRow)
        The fit, and one row per voltage (the fitted one included, marked ``fitted``).
    """
    sweeps = case_sweeps()
    cal = calibrate(case_design(), sweeps[fit_voltage_V], keys, method=method)
    rows = []
    for v, data in sweeps.items():
        amp = cal.design.drive.actuator_amplitude_m * v / fit_voltage_V
        d = with_values(cal.design, ("drive.actuator_amplitude_m",), (amp,))
        pred, ok = _Model(d, (), np.ones(0), data, method.shooting)(np.zeros(0))
        rows.append(VoltageRow(voltage_V=v, fitted=v == fit_voltage_V, frequency_hz=data.frequency_hz,
                               measured=dict(data.values), predicted=pred, points_lost=int((~ok).sum())))
    return cal, rows


def table(cal: Calibration, rows: list[VoltageRow]) -> str:
    """The comparison as a Markdown table (deg)."""
    lines = ["| drive | role | stroke points | stroke rms error | stroke bias | stroke max error | stroke rms relative "
             "| pitch points | pitch rms error |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        s, p = r.errors("flap_amplitude_pp_deg"), r.errors("rotation_max_deg")
        role = "fitted" if r.fitted else "predicted"
        pitch = f"{p['n']} | {p['rms']:.1f} deg" if p["n"] else "0 | -"
        lost = f" ({r.points_lost} lost)" if r.points_lost else ""
        lines.append(f"| {r.voltage_V:g} V | {role} | {s['n']}{lost} | {s['rms']:.1f} deg | {s['bias']:+.1f} deg | "
                     f"{s['max']:.1f} deg | {s['rel_rms']:.0%} | {pitch} |")
    return "\n".join(lines)


def main() -> None:
    cal, rows = validate()
    print(f"source: {SOURCE}")
    print(cal.message)
    for k, v in cal.parameters().items():
        print(f"  {k} = {v['value']:.4g} (95 %: {v['ci95_low']:.4g} to {v['ci95_high']:.4g}; start {v['start']:.4g})")
    print(table(cal, rows))
    print("peak-to-peak stroke, measured / predicted (deg):")
    for r in rows:
        pts = [f"{f:g} Hz {y:.1f}/{p:.1f}" for f, y, p in zip(r.frequency_hz, r.measured["flap_amplitude_pp_deg"],
                                                              r.predicted["flap_amplitude_pp_deg"])]
        for i in range(0, len(pts), 5):
            print(f"  {r.voltage_V:g} V: " if i == 0 else " " * (len(f"{r.voltage_V:g}") + 6), end="")
            print(", ".join(pts[i:i + 5]))
    print("pitch (largest rotation), measured / predicted (deg):")
    for r in rows:
        if "rotation_max_deg" in r.measured:
            y, p = r.measured["rotation_max_deg"], r.predicted["rotation_max_deg"]
            print(f"  {r.voltage_V:g} V: " + ", ".join(f"{f:g} Hz {a:.1f}/{b:.1f}" for f, a, b in
                                                      zip(r.frequency_hz, y, p) if math.isfinite(a)))


if __name__ == "__main__":
    main()
