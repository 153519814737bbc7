"""Flywheel sizing: the inertia on the motor shaft that brings the crank-speed ripple to a target."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flapmech.errors import InputError, check_range
from flapmech.results import Result, draw_panels
from flapmech.roots import illinois
from flapmech.solvers.drivetrain.results import DriveTrainSteadyState
from flapmech.solvers.drivetrain.solve import (DriveTrainShooting, check_method, check_start, drivetrain_steady_state,
                                               vehicle_parts, vehicle_start)
from flapmech.solvers.drivetrain.startup import Resonant, Start, Warm
from flapmech.vehicle import Vehicle, VehicleParts


@dataclass(frozen=True, repr=False)
class FlywheelSizing(Result):
    """The flywheel that brings the crank-speed ripple down to a target (paper, after Eq. 28).

    Attributes
    ----------
    flywheel_inertia_kg_m2 : float
        Flywheel inertia on the motor shaft (kg m^2); 0 when the ripple is already below target.
    crank_inertia_kg_m2 : float
        The resulting I_1 = n^2 (I_m + I_fw) + n_i^2 I_i + I_s (kg m^2), Eq. (26).
    ripple, ripple_target : float
        Speed ripple reached and asked for ((max - min) / mean crank speed).
    converged : bool
        Whether the ripple is within ``rtol`` of the target (or below it at no flywheel) and every
        periodic solve converged.
    evaluations : tuple of (float, float)
        (flywheel inertia kg m^2, ripple) of every periodic solve, in order.
    result : DriveTrainSteadyState
        The periodic steady state with the sized flywheel.
    """

    flywheel_inertia_kg_m2: float
    crank_inertia_kg_m2: float
    ripple: float
    ripple_target: float
    converged: bool
    evaluations: tuple
    result: DriveTrainSteadyState = field(repr=False)

    @property
    def message(self) -> str:
        """Where the sizing ended, in one line."""
        n = len(self.evaluations)
        reached = f"ripple {self.ripple:.4g} for the target {self.ripple_target:.4g}"
        if not self.result.converged:
            return f"{reached}; the periodic solve did not converge ({self.result.message})"
        if not self.converged:
            return f"{reached}: not sized within the tolerance in {n} periodic solves"
        if self.flywheel_inertia_kg_m2 == 0.0:
            return f"{reached} without a flywheel"
        return f"{reached} with {self.flywheel_inertia_kg_m2:.4g} kg m^2 in {n} periodic solves"

    def _record(self) -> dict[str, Any]:
        """The flywheel, the ripple reached and asked for, and every periodic solve (SI)."""
        return dict(flywheel_inertia_kg_m2=self.flywheel_inertia_kg_m2, crank_inertia_kg_m2=self.crank_inertia_kg_m2,
                    ripple=self.ripple, ripple_target=self.ripple_target, converged=bool(self.converged),
                    evaluations=[list(e) for e in self.evaluations])

    def _repr_figures(self) -> dict:
        return dict(flywheel_inertia_kg_m2=self.flywheel_inertia_kg_m2, crank_inertia_kg_m2=self.crank_inertia_kg_m2,
                    ripple=self.ripple, ripple_target=self.ripple_target, evaluations=len(self.evaluations))

    def plot(self, ax=None):
        """The ripple of every periodic solve against its flywheel inertia, with the target (the main
        panel), and the crank speed over one revolution with the sized flywheel.

        ``ax``: one Axes (the main panel), two (every panel), or None for a new Figure (no pyplot).
        Returns the Figure.
        """
        from flapmech.style import label_hline

        def search(ax):
            inertia, ripple = (np.array(v, float) for v in zip(*self.evaluations))
            order = np.argsort(inertia)
            ax.plot(inertia[order], 100 * ripple[order], color="0.6", lw=0.8)
            ax.plot(inertia, 100 * ripple, "o", color="C0", ms=4, label="periodic solves")
            ax.plot([self.flywheel_inertia_kg_m2], [100 * self.ripple], "o", mfc="none", color="C3", ms=9,
                    label="sized")
            label_hline(ax, 100 * self.ripple_target, f"target\n{100 * self.ripple_target:.3g} %", color="C3",
                        ls="--")
            ax.set_xlabel("flywheel inertia on the motor shaft (kg m$^2$)")
            ax.set_ylabel("crank-speed ripple (%)")
            ax.legend(frameon=False, fontsize="small")
            ax.set_title("flywheel sizing" + ("" if self.converged else " (target NOT reached)"))

        def crank_speed(ax):
            r = self.result
            ax.plot(np.append(np.degrees(r.crank_angle_rad), 360.0),
                    np.append(r.crank_speed_rad_s, r.crank_speed_rad_s[0]) / (2 * np.pi), color="C0", lw=1.8)
            ax.set_xlabel("crank angle (deg)")
            ax.set_ylabel("crank speed (Hz)")
            ax.set_xlim(0.0, 360.0)

        fig, axes = draw_panels(ax, (search, crank_speed), figsize=(7, 6.5))
        for a in axes:
            a.grid(alpha=0.3)
        return fig


def size_flywheel(vehicle: Vehicle | VehicleParts | None = None, ripple_target: float = 0.05, *,
                  rtol: float = 0.01, max_evaluations: int = 12, start: Start | None = None,
                  method: DriveTrainShooting | None = None) -> FlywheelSizing:
    """The flywheel inertia on the motor shaft that brings the crank-speed ripple to ``ripple_target``.

    A bracketing root find (``flapmech.roots.illinois``) on u = log I_1 for log(ripple / target): the
    ripple falls roughly as 1 / I_1 once inertia dominates, so this is nearly linear in u. Each
    evaluation is a periodic solve warm-started from the nearest one already solved.

    Parameters
    ----------
    vehicle : Vehicle or VehicleParts, optional
        As in :func:`drivetrain_steady_state`; its own flywheel is replaced by the one sized.
    ripple_target : float
        Target (max - min) / mean crank speed, in (0, 10).
    rtol : float
        Accept when |ripple / target - 1| <= rtol.
    max_evaluations : int
        Periodic solves at most.
    start : Rest, Ramp or Resonant, optional
        The first solve's start (default: the vehicle's ``[startup]``, else ``Resonant()``); the
        others start warm from the nearest one solved.
    method : DriveTrainShooting, optional
        The periodic solves' settings.

    Returns
    -------
    FlywheelSizing
    """
    parts = vehicle_parts(vehicle)
    if start is None:  # as drivetrain_steady_state: a Vehicle's [startup], else the resonant seed
        start = vehicle_start(vehicle) if isinstance(vehicle, Vehicle) else Resonant()
    else:
        start = check_start(start)
    method = check_method(method)
    target = check_range(ripple_target, "ripple_target", 0.0, 10.0, lo_open=True, hi_open=True)
    rtol = check_range(rtol, "rtol", 0.0, 0.5, lo_open=True)
    max_evaluations = int(check_range(max_evaluations, "max_evaluations", 2, 1000))
    if isinstance(start, Warm):
        raise InputError("is chosen by size_flywheel (each solve starts warm from the nearest one solved)",
                         key="start")
    motor = parts.motor
    i1_bare = motor.crank_inertia_kg_m2
    solved: list[tuple[float, DriveTrainSteadyState]] = []  # (u, result)

    def solve(u):
        fw = motor.flywheel_for_crank_inertia_kg_m2(math.exp(u))
        warm = min(solved, key=lambda item: abs(item[0] - u))[1] if solved else None
        res = drivetrain_steady_state(parts._replace(flywheel_inertia_kg_m2=fw),
                                      start=start if warm is None else Warm(warm), method=method)
        solved.append((u, res))
        return math.log(res.speed_ripple / target), res

    def finish(res, ok):
        return FlywheelSizing(
            flywheel_inertia_kg_m2=res.flywheel_inertia_kg_m2, crank_inertia_kg_m2=res.crank_inertia_kg_m2,
            ripple=res.speed_ripple, ripple_target=target,
            converged=bool(ok and all(r.converged for _, r in solved)),
            evaluations=tuple((r.flywheel_inertia_kg_m2, r.speed_ripple) for _, r in solved), result=res)

    if i1_bare <= 0.0:
        raise InputError("the bare crank inertia (Eq. 26) is 0; give the motor an inertia", key="crank_inertia_kg_m2")
    tol_g = math.log1p(rtol)
    u_lo = math.log(i1_bare)
    g_lo, r_lo = solve(u_lo)
    if g_lo <= tol_g:
        return finish(r_lo, True)  # no flywheel needed
    # first guess: ripple ~ 1 / I_1
    u_hi = u_lo + g_lo
    g_hi, r_hi = solve(u_hi)
    while g_hi > 0.0:
        if abs(g_hi) <= tol_g:
            return finish(r_hi, True)
        if len(solved) >= max_evaluations:
            return finish(r_hi, False)
        u_lo, g_lo, r_lo = u_hi, g_hi, r_hi
        u_hi = u_hi + 1.5 * g_hi
        g_hi, r_hi = solve(u_hi)
    evals, _ = illinois(lambda u, near: solve(u), u_lo, g_lo, u_hi, g_hi, ftol=tol_g,
                        max_evaluations=max_evaluations - len(solved))
    best = min([(g_lo, r_lo), (g_hi, r_hi)] + [(g, r) for _, g, r in evals], key=lambda item: abs(item[0]))
    return finish(best[1], abs(best[0]) <= tol_g)

