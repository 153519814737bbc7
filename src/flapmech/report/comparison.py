"""Every number the paper states, beside flapmech's value, with a status.

Each :class:`PaperValue` names the paper's statement, its SI value (or range), the dotted key of
flapmech's value in the report summary, and how close counts as agreement. A value whose key is
not in the summary (e.g. results of the design optimizer before it exists) is *pending*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flapmech.report.html import get_nested

DEG = math.pi / 180.0
GF = 9.80665e-3  # N per gram-force

AGREES, DIFFERS, PENDING = "agrees", "differs", "pending"


@dataclass(frozen=True)
class PaperValue:
    """One number the paper states.

    ``paper_si`` (or ``paper_range_si``) is the paper's value in SI; flapmech's value is read from
    the summary at ``key`` and shown as ``value * scale`` in ``unit``. They agree when within
    ``rel_tol`` (relative) or ``abs_tol`` (absolute, SI) of each other, or inside the range.
    ``discrepancy`` is a phrase of the title of the item of docs/paper-discrepancies.md that
    explains a difference (looked up at build time, so renumbering the list does not break it).
    """

    id: str
    quantity: str  # HTML, like ``where``, ``stated`` and ``note``
    where: str
    stated: str
    key: str
    unit: str = ""
    scale: float = 1.0
    paper_si: float | None = None
    paper_range_si: tuple[float, float] | None = None
    rel_tol: float = 0.01
    abs_tol: float = 0.0
    discrepancy: str | None = None
    note: str = ""
    sig: int = 3

    def status(self, value) -> str:
        if value is None or (isinstance(value, float) and not math.isfinite(value)):
            return PENDING
        if self.paper_range_si is not None:
            lo, hi = self.paper_range_si
            return AGREES if lo <= value <= hi else DIFFERS
        tol = max(self.abs_tol, self.rel_tol * abs(self.paper_si))
        return AGREES if abs(value - self.paper_si) <= tol else DIFFERS

    def flapmech_value(self, summary: dict):
        try:
            return get_nested(summary, self.key)
        except (KeyError, TypeError):
            return None


PENDING_OPTIMIZER = "needs the design optimizer (flapmech.optimize, not written yet)"
PENDING_RESPONSE = "needs flapmech.frequency_response and the optimized designs"

PAPER_VALUES: tuple[PaperValue, ...] = (
    PaperValue("total_mass", "vehicle mass", "Sec. IV-A", "roughly 22 g", "mission.total_mass_kg", "g", 1e3,
               paper_si=0.022, rel_tol=0.05, note="sum of the paper's component masses"),
    PaperValue("motor_mass", "KP-00 motor mass", "Sec. IV", "5 g", "motor.motor_mass_kg", "g", 1e3,
               paper_si=0.005, note="kp00 preset"),
    PaperValue("gearbox_mass", "gearbox mass", "Sec. IV-A", "3 g", "motor.gearbox_mass_kg", "g", 1e3,
               paper_si=0.003, note="kp00 preset"),
    PaperValue("alpha_star", "design angle of attack α*", "Sec. II-B", "roughly 30°",
               "aerodynamics.alpha_star_rad", "deg", 1 / DEG, paper_si=30 * DEG, rel_tol=0.02,
               discrepancy="L/D has no maximum",
               note="the largest sectional lift with L/D ≥ cot 30°, not an L/D optimum"),
    PaperValue("psi_star", "lock angle ψ* = 90° − α*", "Sec. II-B", "±60°", "aerodynamics.psi_star_rad",
               "deg", 1 / DEG, paper_si=60 * DEG, rel_tol=0.02),
    PaperValue("ld_max", "angle of attack of the largest L/D", "Sec. II-B, Fig. 5", "20° ≤ α ≤ 30°",
               "aerodynamics.lift_to_drag_max_alpha_rad", "deg", 1 / DEG, paper_range_si=(20 * DEG, 30 * DEG),
               discrepancy="L/D has no maximum",
               note="L/D = cot α for a force normal to the plate: largest at the smallest α of the grid"),
    PaperValue("drive_amplitude", "driving amplitude Φ<sub>o</sub> of the four-bar", "Sec. IV, Fig. 8", "30°",
               "linkage.amplitude_rad", "deg", 1 / DEG, paper_si=30 * DEG, rel_tol=0.005),
    PaperValue("rocker_sinusoidal", "harmonic distortion of the rocker motion", "Sec. III, Fig. 8",
               "sinusoidal, φ = Φ<sub>o</sub> sin ωt", "linkage.harmonic_distortion", "%", 100.0, paper_si=0.0,
               abs_tol=0.02, discrepancy="double four-bar is not specified",
               note="a four-bar at 30° swing is not exactly sinusoidal; within 2 % counts as agreement"),
    PaperValue("rocker_symmetry", "left/right rocker mismatch", "Sec. IV, Fig. 8", "sufficient symmetry",
               "linkage.symmetry_error_rad", "deg", 1 / DEG, paper_si=0.0, abs_tol=0.5 * DEG,
               discrepancy="double four-bar is not specified", note="within 0.5° counts as agreement"),
    PaperValue("flap_amplitude", "flapping amplitude |θ|<sub>max</sub>", "Sec. III-B, Fig. 6",
               "θ varies between ±90°",
               "simulation.flap_amplitude_rad", "deg", 1 / DEG, paper_si=90 * DEG, rel_tol=0.10,
               note="the embedded default is flapmech's own peak-power optimum (docs/default-design.md); "
                    "the paper does not give its wing"),
    PaperValue("rotation_held", "rotation held during the flapping phase", "Sec. III-B, Fig. 6",
               "ψ* = ±60° is maintained", "simulation.rotation_max_rad", "deg", 1 / DEG, paper_si=60 * DEG,
               rel_tol=0.02),
    PaperValue("voltage", "supply voltage", "Fig. 9", "3.3 V", "motor.voltage_V", "V", paper_si=3.3),
    PaperValue("peak_power", "peak output power P<sub>o</sub>*", "Sec. IV, Fig. 9", "1.5 W", "motor.peak_power_W", "W",
               paper_si=1.5, note="the kp00 preset is fitted to it"),
    PaperValue("peak_power_speed", "crank speed at P<sub>o</sub>*", "Sec. IV, Fig. 9", "9.2 cycles/s",
               "motor.peak_power_crank_hz", "Hz", paper_si=9.2),
    PaperValue("peak_efficiency_speed", "crank speed at peak efficiency η*", "Sec. IV, Fig. 9", "14.0 cycles/s",
               "motor.peak_efficiency_crank_hz", "Hz", paper_si=14.0),
    PaperValue("power_at_peak_efficiency", "output power at η*", "Sec. IV, Fig. 9", "0.45 W",
               "motor.power_at_peak_efficiency_W", "W", paper_si=0.45, rel_tol=0.05, discrepancy="0.45 W",
               note="on a straight torque-speed line (Eq. 29) 1.5 W at 9.2 Hz forces 1.09 W at 14.0 Hz"),
    PaperValue("frictionless_power", "peak power with B<sub>i</sub> = B<sub>s</sub> = 0", "Sec. IV, Fig. 9",
               "up to 1.6 W",
               "motor.frictionless_peak_power_W", "W", paper_si=1.6),
    PaperValue("lift_peak_power", "total lift of the design optimized at P<sub>o</sub>*", "Sec. IV-A, Fig. 10",
               "L ≈ 24 gf &gt; mg", "optimized.peak_power.total_lift_N", "gf", 1 / GF, paper_si=24 * GF,
               rel_tol=0.10, note=PENDING_OPTIMIZER),
    PaperValue("lift_peak_efficiency", "lift / weight of the design optimized at η*", "Sec. IV-A",
               "does not satisfy L = mg", "optimized.peak_efficiency.lift_to_weight", "",
               paper_range_si=(0.0, 1.0), note=PENDING_OPTIMIZER),
    PaperValue("power_matched", "wing power = P<sub>o</sub>*/2 at the operating speed", "Sec. IV-A",
               "P = P<sub>o</sub> (one wing: half)", "optimized.peak_power.input_power_W", "W", paper_si=0.75,
               rel_tol=0.05, note=PENDING_OPTIMIZER),
    PaperValue("wing_size_ratio", "wing area, P<sub>o</sub>* design / η* design", "Sec. IV-A", "roughly 50 % larger",
               "optimized.wing_area_ratio", "", paper_si=1.5, rel_tol=0.2, note=PENDING_OPTIMIZER),
    PaperValue("amplitude_ratio", "peak amplitude, P<sub>o</sub>* design / η* design", "Sec. IV-A, Fig. 10",
               "roughly the same", "optimized.amplitude_ratio", "", paper_si=1.0, rel_tol=0.15,
               note=PENDING_OPTIMIZER),
    PaperValue("resonance_peak_power", "peak of the frequency response, P<sub>o</sub>* design", "Fig. 10",
               "at the operating speed, 9.2 Hz", "frequency_response.designs.peak_power.peak_frequency_hz", "Hz",
               paper_si=9.2, rel_tol=0.05, note=PENDING_RESPONSE),
    PaperValue("resonance_peak_efficiency", "peak of the frequency response, η* design", "Fig. 10",
               "at the operating speed, 14.0 Hz",
               "frequency_response.designs.peak_efficiency.peak_frequency_hz", "Hz", paper_si=14.0, rel_tol=0.05,
               note=PENDING_RESPONSE),
)
