"""Aerodynamic loads of a prescribed wing motion, term by term, and the CSV the CLI reads.

    python examples/04_prescribed_kinematics.py [OUTDIR]

A planned stroke: theta = 60 deg sin(2 pi f t) with a smooth rotation psi = -60 deg tanh(3 cos(2 pi f t))
(leading edge ahead on each half stroke), on the default wing under Whitney & Wood (2010) with every
quasi-steady term. Writes kinematics.csv (``flapmech aero loads kinematics.csv --model whitney2010
--terms ...`` reads it) and prescribed-loads.png to OUTDIR (default: a new temporary folder).
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import flapmech

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="flapmech-"))
out.mkdir(parents=True, exist_ok=True)

f = 9.2
w = 2 * np.pi * f
t = np.linspace(0.0, 1.0 / f, 401)
theta = np.radians(60) * np.sin(w * t)
psi = -np.radians(60) * np.tanh(3 * np.cos(w * t))
# rates and accelerations by hand (the CLI differentiates a CSV without them)
theta_d = np.radians(60) * w * np.cos(w * t)
sech2 = 1 / np.cosh(3 * np.cos(w * t)) ** 2
psi_d = np.radians(60) * 3 * w * np.sin(w * t) * sech2
theta_dd = -np.radians(60) * w * w * np.sin(w * t)
psi_dd = np.gradient(psi_d, t, edge_order=2)

terms = ("translation", "rotational_circulation", "rotational_damping", "added_mass")
design = flapmech.default_design().replace(aero=dict(model="whitney2010", terms=terms))
loads = flapmech.aerodynamic_loads(design, t, theta, psi, theta_d, psi_d, theta_dd, psi_dd)

print(f"{'term':24s} {'mean lift mN':>12s} {'mean drag mN':>12s} {'mean power mW':>13s}")
for term, m in loads.means().items():
    print(f"{term:24s} {m['mean_lift_N'] * 1e3:12.2f} {m['mean_drag_N'] * 1e3:12.2f} {m['mean_power_W'] * 1e3:13.2f}")

np.savetxt(out / "kinematics.csv", np.c_[t, theta, psi, theta_d, psi_d], delimiter=",",
           header="t_s,theta_rad,psi_rad,theta_dot_rad_s,psi_dot_rad_s", comments="")
loads.plot().savefig(out / "prescribed-loads.png", dpi=110)
print(f"figure in {out / 'prescribed-loads.png'}; kinematics in {out / 'kinematics.csv'}")
