"""Forces in the double four-bar over one revolution of the coupled steady state.

The links are massless and frictionless (as in the drive-train model, ``flapmech.actuator.drivetrain``),
so each coupler is a two-force member: it pushes or pulls along its own line with a force f
(compression positive). What loads it is the torque each rocker must deliver to its wing's
flapping spring, ``tau_w = K_f1 delta + K_f2 delta^3`` with ``delta = phi - theta`` (Eq. 20 as
derived): by the wing's equation of motion it is the wing's inertia, aerodynamic and spar torques
about the flapping axis, so the spring torque of the steady state carries all of them.

Virtual work on the coupler's length b at a fixed crank: ``f db = T_4 d theta_4``, with
``T_4`` the rocker's CCW torque (``+tau_w`` right, ``-tau_w`` left: wing-up is CW on the left) and
``d b / d theta_4 = c sin(theta_3 - theta_4)`` from the loop closure, so

    f = T_4 / (c sin(theta_3 - theta_4)),

finite everywhere because the transmission angle stays away from 0 and pi; and the crank torque
is ``T_2 = sum_w (d phi_w / d theta) tau_w`` (``DoubleFourBar.crank_load_torque``). The pins at
A and B and the rocker pivot O4 carry |f|; the shaft at O2 carries the vector sum of both couplers'
forces. The wings' own lift and drag on their hinges are not in these loads.

Bearing stress at a pin: ``F / (d_pin t)`` on the projected area of the link plate; pin shear
``4 F / (pi d_pin^2)`` (single shear).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flapmech.dynamics.springs import flap_spring_torque
from flapmech.results import Result, draw_panels, jsonable

__all__ = ["LinkageLoads", "PINS", "PIN_WORDS", "array_law", "coupler_force", "distinct_curves", "linkage_loads",
           "rocker_torques"]

#: The pins of the double four-bar: name -> (what it joins).
PINS = {
    "shaft": "crank shaft in the ground plate (O2), both cranks",
    "crank_pin_left": "left crank to left coupler (A)", "crank_pin_right": "right crank to right coupler (A)",
    "rocker_pin_left": "left coupler to left rocker (B)", "rocker_pin_right": "right coupler to right rocker (B)",
    "rocker_pivot_left": "left rocker in the ground plate (O4)",
    "rocker_pivot_right": "right rocker in the ground plate (O4)",
}

#: The pins as the figure names them.
PIN_WORDS = {
    "shaft": "shaft O2", "crank_pin_left": "crank pin A left", "crank_pin_right": "crank pin A right",
    "rocker_pin_left": "rocker pin B left", "rocker_pin_right": "rocker pin B right",
    "rocker_pivot_left": "rocker pivot O4 left", "rocker_pivot_right": "rocker pivot O4 right",
}


def distinct_curves(named: dict, rtol: float = 2e-3) -> list[tuple[list[str], np.ndarray]]:
    """Group curves that coincide: ``[(names, values), ...]`` in first-seen order, a curve joining the
    first group it differs from by at most ``rtol`` x the largest |value| of all (by default 0.2 %
    of the panel's scale, less than a line's width on the figure)."""
    scale = max((float(np.max(np.abs(v))) for v in named.values()), default=0.0)
    groups: list[tuple[list[str], np.ndarray]] = []
    for name, v in named.items():
        v = np.asarray(v, dtype=float)
        for names, w in groups:
            if w.shape == v.shape and float(np.max(np.abs(w - v), initial=0.0)) <= rtol * scale:
                names.append(name)
                break
        else:
            groups.append(([name], v))
    return groups


@dataclass(frozen=True, eq=False, repr=False)
class LinkageLoads(Result):
    """Loads of the double four-bar over one steady revolution (SI; arrays along ``time_s``).

    Attributes
    ----------
    time_s, crank_angle_rad : ndarray
        Time from the section and the shaft angle (rad).
    rocker_torque_left_Nm, rocker_torque_right_Nm : ndarray
        Torque each rocker delivers to its flapping spring, wing-up positive (N m).
    coupler_force_left_N, coupler_force_right_N : ndarray
        Coupler force, compression positive (N).
    crank_torque_Nm : ndarray
        Torque the shaft must supply to the linkage, CCW positive (N m).
    transmission_angle_left_rad, transmission_angle_right_rad : ndarray
        Angle between coupler and rocker at B (rad).
    pin_force_N : dict of ndarray
        Magnitude of the force on each pin of ``PINS`` (N).
    pin_diameter_m, shaft_diameter_m, link_thickness_m : float
        Pin and shaft diameters and the thickness of the link plates (m).
    converged, message : bool, str
        Those of the steady state the loads come from.
    """

    time_s: np.ndarray = field(repr=False)
    crank_angle_rad: np.ndarray = field(repr=False)
    rocker_torque_left_Nm: np.ndarray = field(repr=False)
    rocker_torque_right_Nm: np.ndarray = field(repr=False)
    coupler_force_left_N: np.ndarray = field(repr=False)
    coupler_force_right_N: np.ndarray = field(repr=False)
    crank_torque_Nm: np.ndarray = field(repr=False)
    transmission_angle_left_rad: np.ndarray = field(repr=False)
    transmission_angle_right_rad: np.ndarray = field(repr=False)
    pin_force_N: dict = field(repr=False)
    pin_diameter_m: float
    shaft_diameter_m: float
    link_thickness_m: float
    converged: bool
    message: str

    def _repr_figures(self) -> dict:
        mu_lo, mu_hi = self.transmission_angle_range_rad
        return dict(max_crank_torque_Nm=self.max_crank_torque_Nm,
                    max_coupler_force_N=max(self.max_coupler_force_N.values()),
                    transmission_angle_min_deg=math.degrees(mu_lo), transmission_angle_max_deg=math.degrees(mu_hi))

    @property
    def max_crank_torque_Nm(self) -> float:
        return float(np.max(np.abs(self.crank_torque_Nm)))

    @property
    def max_coupler_force_N(self) -> dict:
        """{"left": N, "right": N}: the largest |coupler force| of each side."""
        return {"left": float(np.max(np.abs(self.coupler_force_left_N))),
                "right": float(np.max(np.abs(self.coupler_force_right_N)))}

    @property
    def transmission_angle_range_rad(self) -> tuple[float, float]:
        both = np.concatenate([self.transmission_angle_left_rad, self.transmission_angle_right_rad])
        return float(both.min()), float(both.max())

    def max_pin_force_N(self, pin: str) -> float:
        return float(np.max(self.pin_force_N[pin]))

    def pin_diameter(self, pin: str) -> float:
        return self.shaft_diameter_m if pin == "shaft" else self.pin_diameter_m

    def bearing_stress_Pa(self, pin: str) -> float:
        """Peak bearing stress (Pa) of ``pin`` on one link plate: F / (d t)."""
        return self.max_pin_force_N(pin) / (self.pin_diameter(pin) * self.link_thickness_m)

    def shear_stress_Pa(self, pin: str) -> float:
        """Peak single-shear stress (Pa) in ``pin``: 4 F / (pi d^2)."""
        return 4.0 * self.max_pin_force_N(pin) / (math.pi * self.pin_diameter(pin) ** 2)

    def to_dict(self, histories: bool = False) -> dict[str, Any]:
        """Peaks, transmission angles and each pin's force and stresses (SI, JSON-safe); with
        ``histories`` the time histories too."""
        mu_lo, mu_hi = self.transmission_angle_range_rad
        out: dict[str, Any] = {
            "max_crank_torque_Nm": self.max_crank_torque_Nm,
            "max_coupler_force_N": self.max_coupler_force_N,
            "peak_rocker_torque_Nm": {"left": float(np.max(np.abs(self.rocker_torque_left_Nm))),
                                      "right": float(np.max(np.abs(self.rocker_torque_right_Nm)))},
            "transmission_angle_min_rad": mu_lo, "transmission_angle_max_rad": mu_hi,
            "pin_diameter_m": self.pin_diameter_m, "shaft_diameter_m": self.shaft_diameter_m,
            "link_thickness_m": self.link_thickness_m,
            "pins": {p: {"joins": PINS[p], "max_force_N": self.max_pin_force_N(p),
                         "diameter_m": self.pin_diameter(p), "bearing_stress_Pa": self.bearing_stress_Pa(p),
                         "shear_stress_Pa": self.shear_stress_Pa(p)} for p in PINS},
        }
        if histories:
            for k in ("time_s", "crank_angle_rad", "rocker_torque_left_Nm", "rocker_torque_right_Nm",
                      "coupler_force_left_N", "coupler_force_right_N", "crank_torque_Nm",
                      "transmission_angle_left_rad", "transmission_angle_right_rad"):
                out[k] = getattr(self, k)
        return jsonable(out)

    def to_xarray(self):
        import xarray as xr

        names = ("crank_angle_rad", "rocker_torque_left_Nm", "rocker_torque_right_Nm", "coupler_force_left_N",
                 "coupler_force_right_N", "crank_torque_Nm", "transmission_angle_left_rad",
                 "transmission_angle_right_rad")
        data = {k: ("time_s", getattr(self, k)) for k in names}
        data.update({f"pin_force_{p}_N": ("time_s", v) for p, v in self.pin_force_N.items()})
        return xr.Dataset(data, coords={"time_s": self.time_s})

    def plot(self, ax=None):
        """Every load over one revolution against the shaft angle: torques (the main panel), coupler
        forces, pin forces and transmission angles.

        ``ax``: one Axes (the main panel), four (every panel), or None for a new Figure (no
        pyplot). Returns the Figure.
        """
        from flapmech.style import legend_outside

        order = np.argsort(np.mod(self.crank_angle_rad, 2 * math.pi))
        x = np.degrees(np.mod(self.crank_angle_rad, 2 * math.pi))[order]

        def curves(ax, named, styles):
            # curves that coincide on the figure are drawn once, all of them named
            for names, v in distinct_curves(named):
                colour, lw, ls = styles[names[0]]
                ax.plot(x, v[order], color=colour, lw=lw, ls=ls, label=" = ".join(names))

        def torques(ax):
            curves(ax, {"crank torque": 1e3 * self.crank_torque_Nm,
                        "right rocker torque": 1e3 * self.rocker_torque_right_Nm,
                        "left rocker torque": 1e3 * self.rocker_torque_left_Nm},
                   {"crank torque": ("k", 1.8, "-"), "right rocker torque": ("C3", 1.2, "-"),
                    "left rocker torque": ("C0", 1.0, "--")})
            ax.set_ylabel("torque (mN m)")

        def couplers(ax):
            curves(ax, {"right coupler": self.coupler_force_right_N, "left coupler": self.coupler_force_left_N},
                   {"right coupler": ("C3", 1.5, "-"), "left coupler": ("C0", 1.2, "--")})
            ax.axhline(0.0, color="0.6", lw=0.6)
            ax.set_ylabel("coupler force (N)\ncompression +")

        def pins(ax):
            named = {PIN_WORDS[p]: v for p, v in self.pin_force_N.items()}
            curves(ax, named, {w: (f"C{i}", 1.2, "-") for i, w in enumerate(named)})
            ax.set_ylabel("pin force (N)")

        def transmission(ax):
            curves(ax, {"right": np.degrees(self.transmission_angle_right_rad),
                        "left": np.degrees(self.transmission_angle_left_rad)},
                   {"right": ("C3", 1.5, "-"), "left": ("C0", 1.2, "--")})
            ax.axhline(90.0, color="0.6", lw=0.6)
            ax.set_ylabel("transmission angle (deg)")

        fig, axes = draw_panels(ax, (torques, couplers, pins, transmission), figsize=(9.5, 9), sharex=True)
        axes[-1].set_xlabel("crank shaft angle (deg)")
        axes[-1].set_xlim(0, 360)
        axes[-1].set_xticks(range(0, 361, 90))
        for a in axes:
            a.grid(alpha=0.3)
            legend_outside(a, fontsize=8)  # beside the curves, not on them
        axes[0].set_title(f"linkage loads over one steady revolution: peak crank torque "
                          f"{1e3 * self.max_crank_torque_Nm:.3g} mN m", fontsize="medium")
        return fig


def array_law(law):
    """The spring law ``law`` of ``flapmech.dynamics.springs`` for numpy arrays: the compiled laws
    allocate nothing, so they take scalars; their Python source takes arrays."""
    return getattr(law, "py_func", law)


def rocker_torques(steady) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) torque (N m, wing-up positive) each rocker delivers to its flapping spring.

    From the steady state's lever and flapping angles: ``K_f1 delta + K_f2 delta^3`` (Eq. 20 as derived).
    """
    s = steady.design.springs
    torque = array_law(flap_spring_torque)
    return (torque(steady.phi_left_rad - steady.theta_left_rad, s.K_f1_Nm_per_rad, s.K_f2_Nm_per_rad3),
            torque(steady.phi_right_rad - steady.theta_right_rad, s.K_f1_Nm_per_rad, s.K_f2_Nm_per_rad3))


def coupler_force(bar, crank_angle_rad, rocker_torque_Nm):
    """Force (N, compression positive) in the coupler of the massless four-bar ``bar`` (a
    ``FourBar``) at crank angle theta2 (rad) when its rocker delivers the CCW torque
    ``rocker_torque_Nm`` (N m) to its load.

    Virtual work on the coupler's length b at a fixed crank: ``f db = T4 d theta4`` with
    ``db / d theta4 = c sin(theta3 - theta4)`` from the loop closure.
    """
    t3, t4 = bar.angles(crank_angle_rad)
    return np.asarray(rocker_torque_Nm, dtype=float) / (bar.rocker_m * np.sin(t3 - t4))


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def linkage_loads(steady, *, pin_diameter_m: float = 0.6e-3, shaft_diameter_m: float = 1.0e-3,
                  link_thickness_m: float = 1.0e-3) -> LinkageLoads:
    """Loads of the double four-bar over one revolution of a coupled steady state.

    Parameters
    ----------
    steady : flapmech.solvers.drivetrain.DriveTrainSteadyState
        Solved with a ``DoubleFourBar`` (its ``linkage``); its design gives the flapping spring.
    pin_diameter_m, shaft_diameter_m, link_thickness_m : float
        For the bearing and shear stresses (m).

    Returns
    -------
    LinkageLoads
    """
    from flapmech.actuator.linkage import DoubleFourBar
    from flapmech.errors import InputError

    lk = steady.linkage
    if not isinstance(lk, DoubleFourBar):
        raise InputError(f"loads need a double four-bar, got {type(lk).__name__}", key="linkage")
    theta = np.asarray(steady.crank_angle_rad, dtype=float)
    tau_l, tau_r = rocker_torques(steady)
    crank_l, crank_r = lk.crank_angles(theta)
    forces, angles, vectors = {}, {}, {}
    for side, bar, t2, T4 in (("left", lk.left, crank_l, -tau_l), ("right", lk.right, crank_r, tau_r)):
        f = coupler_force(bar, t2, T4)
        forces[side] = f
        angles[side] = bar.transmission_angle(t2)
        j = bar.joints(t2)
        vectors[side] = f[:, None] * _unit(j.rocker_pin - j.crank_pin)  # force of the coupler on the rocker at B
    pins = {"shaft": np.linalg.norm(vectors["left"] + vectors["right"], axis=-1)}
    for side in ("left", "right"):
        for p in ("crank_pin", "rocker_pin", "rocker_pivot"):
            pins[f"{p}_{side}"] = np.abs(forces[side])
    pins = {p: pins[p] for p in PINS}
    return LinkageLoads(
        time_s=np.asarray(steady.time_s, dtype=float), crank_angle_rad=theta, rocker_torque_left_Nm=tau_l,
        rocker_torque_right_Nm=tau_r, coupler_force_left_N=forces["left"], coupler_force_right_N=forces["right"],
        crank_torque_Nm=lk.crank_load_torque(theta, tau_l, tau_r),
        transmission_angle_left_rad=angles["left"], transmission_angle_right_rad=angles["right"],
        pin_force_N=pins, pin_diameter_m=float(pin_diameter_m), shaft_diameter_m=float(shaft_diameter_m),
        link_thickness_m=float(link_thickness_m), converged=bool(steady.converged), message=steady.message)
