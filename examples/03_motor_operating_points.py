"""The KP-00 motor and gearbox: Fig. 9, its two operating points, and what one wing may draw.

    python examples/03_motor_operating_points.py [OUTDIR]

Writes fig9-kp00.png and motor-voltages.png to OUTDIR (default: a new temporary folder).
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # no pyplot needed: works with any backend

import flapmech
from flapmech.actuator.motor import load_motor

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="flapmech-"))
out.mkdir(parents=True, exist_ok=True)

motor = load_motor("kp00")
curves = motor.curves()
op = curves.operating_points
print(f"{motor.name} at {motor.voltage_V} V, gear ratio {motor.gear_ratio:g}:")
print(f"  peak power       {op.peak_power_W:.3f} W at {op.peak_power_crank_hz:.2f} Hz crank speed")
print(f"  peak efficiency  {op.peak_efficiency:.3f} at {op.peak_efficiency_crank_hz:.2f} Hz "
      f"({op.power_at_peak_efficiency_W:.3f} W)")
print(f"  no friction      {curves.operating_points_frictionless.peak_power_W:.3f} W peak")

ax_p = curves.plot().axes[0]  # Fig. 9
ax_p.figure.savefig(out / "fig9-kp00.png", dpi=110)

# One wing gets half the crank power. Does the default wing fit in it at each operating point?
design = flapmech.default_design()
for label, f_hz, p_crank in (("P_o*", op.peak_power_crank_hz, op.peak_power_W),
                             ("eta*", op.peak_efficiency_crank_hz, op.power_at_peak_efficiency_W)):
    sim = flapmech.simulate(design, frequency_hz=f_hz, cycles=30)
    print(f"  at {label} ({f_hz:.1f} Hz) the default wing draws {sim.mean_input_power_W:.3f} W "
          f"of the {p_crank / 2:.3f} W per wing, lifting {sim.mean_lift_N * 1e3:.1f} mN")

# The same motor on a fresh or a tired cell
fig = Figure(figsize=(6, 4), layout="constrained")
ax = fig.add_subplot()
f = np.linspace(0, 25, 251)
for v in (3.0, 3.3, 3.7):
    m = motor.with_voltage(v)
    ss = m.steady_state_hz(f)
    ax.plot(f, np.where(ss.output_power_W > 0, ss.output_power_W, np.nan), lw=2, label=f"{v} V")
    o = m.operating_points()
    ax.plot([o.peak_power_crank_hz], [o.peak_power_W], "ko", ms=4, label="peak power" if v == 3.7 else None)
ax.set_xlabel("crank speed (Hz)")
ax.set_ylabel("output power (W)")
ax.set_title("KP-00 output power at three supply voltages")
ax.legend(frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
ax.grid(alpha=0.3)
fig.savefig(out / "motor-voltages.png", dpi=110)
print(f"figures in {out}")
