"""The throttle envelope: total lift against throttle at several states of charge of the cell.

At each state of charge s the drive train's periodic operating points are followed in the
driver's throttle d, from full throttle down to ``min_throttle``, by the one continuation
(:func:`~flapmech.solvers.drivetrain.drivetrain_continuation` with ``parameter="throttle"``: the
motor sees d V_oc(s) behind J(d) R_i + R_on, :func:`flapmech.vehicle.cell_supply`). The curves
start from the vehicle's ``[startup]`` at full throttle and from the resonant seed and a start
from rest, so every branch those reach is traced, through its folds, each point labelled stable
or not (its Floquet multipliers).

From the curves, at each state of charge:

- the **folds**: where a curve turns back in throttle. Past a fold the vehicle leaves the branch
  for another stable one at the same throttle: the lift *collapses* (the resonant branch's fold
  as the throttle rises: the crank runs off to the fast operating point, the wings barely flap)
  or *jumps* (the fast branch's fold as the throttle falls), or the traced curves hold no stable
  point there (*ends*);
- ``hover_throttle``: on the branch the start-up reaches (the curve from its full-throttle
  point to the curve's first fold), the throttle nearest full where the total lift equals the
  weight, refined by :func:`flapmech.solvers.drivetrain.flight.hover_throttle` (the root the
  hovering flight holds) and kept where that operating point is stable; None otherwise;
- ``max_lift_to_weight``: the start-up's lift at full throttle over the weight (the climb margin);
- ``start_reaches_hover_branch``: whether the start-up lands on a stable point of a branch that
  holds the weight (``hover_throttle`` is not None).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flapmech.errors import ConvergenceError, InputError, check_range
from flapmech.results import Result, draw_panels, jsonable
from flapmech.solvers.drivetrain.continuation import DriveTrainContinuation, DriveTrainSweep, drivetrain_continuation
from flapmech.solvers.drivetrain.flight import _NoHover, hover_throttle
from flapmech.solvers.drivetrain.solve import drivetrain_steady_state, vehicle_start
from flapmech.solvers.drivetrain.startup import Resonant, Rest
from flapmech.vehicle import Vehicle, vehicle_at

#: Standard gravity (m/s^2): a gram-force is the weight of one gram, 9.80665 mN.
GF_N = 9.80665e-3
#: Throttle past a fold (-) where the operating point the vehicle lands on is looked up.
LANDING_STEP = 0.005
#: Relative crank-speed difference within which two operating points are the same one.
SAME_POINT = 1e-3
#: Relative crank-speed difference between the refined hover and its curve beyond which the
#: refinement has left the curve's branch.
HOVER_BRANCH = 0.02


@dataclass(frozen=True, eq=False)
class ThrottleBranch:
    """One traced curve of operating points against throttle, in arclength order (SI).

    throttle (-), total_lift_N (both wings' mean lift, N), mean_crank_speed_hz (Hz), stable (bool)
    per point; ``start``: the start it was traced from ("rest", "ramp", "resonant").
    """

    throttle: np.ndarray
    total_lift_N: np.ndarray
    mean_crank_speed_hz: np.ndarray
    stable: np.ndarray
    start: str

    def to_dict(self) -> dict:
        return jsonable(dict(start=self.start, throttle=self.throttle, total_lift_N=self.total_lift_N,
                             mean_crank_speed_hz=self.mean_crank_speed_hz, stable=self.stable))


@dataclass(frozen=True)
class ThrottleFold:
    """Where a curve turns back in throttle (SI).

    throttle (-) and the operating point there (total_lift_N, mean_crank_speed_hz); ``turns``:
    "up" (the branch ends as the throttle rises past it) or "down"; ``kind``: "collapse" or
    "jump" (the lift on the stable branch the vehicle lands on past the fold, ``landing_lift_N``,
    is below or above the fold's) or "ends" (no stable point traced there, ``landing_lift_N`` NaN).
    """

    throttle: float
    total_lift_N: float
    mean_crank_speed_hz: float
    turns: str
    kind: str
    landing_lift_N: float

    def to_dict(self) -> dict:
        return jsonable(self.__dict__)


@dataclass(frozen=True, eq=False)
class ChargeEnvelope:
    """The envelope at one state of charge (the module docstring; SI).

    state_of_charge (-), open_circuit_voltage_V (V); ``branches``: the traced curves, the
    start-up's first (``start_branch`` its index, None where the start-up found no operating
    point); ``folds``; ``start_total_lift_N`` and ``start_stable``: the start-up's operating point
    at full throttle; ``hover_throttle`` (-, or None); ``max_lift_to_weight`` (-);
    ``start_reaches_hover_branch``; ``converged`` (every curve reached the end of the range) and
    ``message`` (one line).
    """

    state_of_charge: float
    open_circuit_voltage_V: float
    branches: tuple
    folds: tuple
    start_branch: int | None
    start_total_lift_N: float
    start_stable: bool
    hover_throttle: float | None
    max_lift_to_weight: float
    start_reaches_hover_branch: bool
    converged: bool
    message: str

    def to_dict(self) -> dict:
        return jsonable(dict(state_of_charge=self.state_of_charge, open_circuit_voltage_V=self.open_circuit_voltage_V,
                             branches=[b.to_dict() for b in self.branches], folds=[f.to_dict() for f in self.folds],
                             start_branch=self.start_branch, start_total_lift_N=self.start_total_lift_N,
                             start_stable=self.start_stable, hover_throttle=self.hover_throttle,
                             max_lift_to_weight=self.max_lift_to_weight,
                             start_reaches_hover_branch=self.start_reaches_hover_branch, converged=self.converged,
                             message=self.message))


@dataclass(frozen=True, repr=False, eq=False)
class ThrottleEnvelope(Result):
    """Total lift against throttle at several states of charge (the module docstring; SI).

    Attributes
    ----------
    vehicle : str
        The vehicle's name.
    weight_N : float
        The weight the lift is compared with (N).
    min_throttle : float
        The lowest throttle traced (-).
    states_of_charge : tuple of ChargeEnvelope
        One per state of charge, in the order asked.
    converged : bool
        Every start-up found its operating point and every curve reached the end of the range.
    message : str
        One line: whether the start-up reaches a branch that hovers at every state of charge.
    """

    vehicle: str
    weight_N: float
    min_throttle: float
    states_of_charge: tuple
    converged: bool
    message: str

    @property
    def hovers_everywhere(self) -> bool:
        """Whether the start-up reaches a branch that hovers at every state of charge."""
        return all(c.start_reaches_hover_branch for c in self.states_of_charge)

    def _record(self) -> dict:
        return dict(vehicle=self.vehicle, weight_N=self.weight_N, min_throttle=self.min_throttle,
                    hovers_everywhere=self.hovers_everywhere, converged=self.converged, message=self.message,
                    states_of_charge=[c.to_dict() for c in self.states_of_charge])

    def _repr_title(self) -> str:
        return f"ThrottleEnvelope of {self.vehicle}"

    def _repr_figures(self) -> dict:
        return dict(weight_N=self.weight_N, states_of_charge=len(self.states_of_charge),
                    folds=sum(len(c.folds) for c in self.states_of_charge))

    def to_xarray(self):
        """Every traced point along one axis ``point``, with its state of charge and branch."""
        import xarray as xr

        cols = {k: [] for k in ("state_of_charge", "branch", "throttle", "total_lift_N", "mean_crank_speed_hz",
                                "stable")}
        for c in self.states_of_charge:
            for k, b in enumerate(c.branches):
                n = b.throttle.size
                cols["state_of_charge"].append(np.full(n, c.state_of_charge))
                cols["branch"].append(np.full(n, k))
                for name in ("throttle", "total_lift_N", "mean_crank_speed_hz", "stable"):
                    cols[name].append(getattr(b, name))
        data = {k: ("point", np.concatenate(v) if v else np.array([])) for k, v in cols.items()}
        return xr.Dataset(data, attrs=dict(vehicle=self.vehicle, weight_N=self.weight_N,
                                           converged=int(self.converged), message=self.message))

    def plot(self, ax=None):
        """Total lift (gf) against throttle, one colour per state of charge (solid stable, dashed
        unstable), the weight line labelled on the right, folds marked (x), hovers marked (o), the
        legend above. One panel."""
        from matplotlib.lines import Line2D

        from flapmech.style import label_hline, legend_above

        handles, labels = [], []

        def draw(a):
            for k, c in enumerate(self.states_of_charge):
                colour = f"C{k % 10}"
                for b in c.branches:
                    lift = b.total_lift_N / GF_N
                    for i in range(b.throttle.size - 1):
                        st = bool(b.stable[i] and b.stable[i + 1])
                        a.plot(b.throttle[i:i + 2], lift[i:i + 2], color=colour, ls="-" if st else "--",
                               lw=1.8 if st else 1.2)
                for f in c.folds:
                    a.plot(f.throttle, f.total_lift_N / GF_N, "x", color=colour, ms=8, mew=2)
                if c.hover_throttle is not None:
                    a.plot(c.hover_throttle, self.weight_N / GF_N, "o", color=colour, ms=6, mfc="white", mew=1.5)
                handles.append(Line2D([], [], color=colour, lw=1.8))
                labels.append(f"state of charge {c.state_of_charge:.3g} ({c.open_circuit_voltage_V:.3g} V)")
            label_hline(a, self.weight_N / GF_N, f"weight {self.weight_N / GF_N:.3g} gf", color="0.3", ls="-.")
            a.set_xlabel("throttle (PWM duty cycle)")
            a.set_ylabel("total lift (gf)")
            a.set_xlim(self.min_throttle, 1.0)
            a.grid(alpha=0.3)

        fig, axes = draw_panels(ax, (draw,), figsize=(8, 5))
        handles += [Line2D([], [], color="0.3", lw=1.8), Line2D([], [], color="0.3", ls="--", lw=1.2),
                    Line2D([], [], color="0.3", marker="x", ls="", ms=8, mew=2),
                    Line2D([], [], color="0.3", marker="o", ls="", mfc="white", mew=1.5)]
        labels += ["stable", "unstable", "fold", "hover (lift = weight)"]
        legend_above(axes[0], handles, labels, ncol=2 if len(handles) > 6 else 3)
        fig.suptitle(f"{self.vehicle}: total lift against throttle", fontsize=10)
        return fig


def _clipped(sweep: DriveTrainSweep, mask, lo: float, hi: float):
    """The curve's columns up to where it first leaves [lo, hi], that point moved onto the bound
    (linearly from its neighbour): a trace ends past the range (a kink crossed there may add one
    point more)."""
    d = sweep.parameter_value[mask]
    outside = np.flatnonzero((d < lo) | (d > hi))
    n = d.size if outside.size == 0 else int(outside[0]) + 1
    cols = [sweep.parameter_value[mask][:n].copy(), sweep.total_lift_N[mask][:n].copy(),
            sweep.mean_crank_speed_hz[mask][:n].copy()]
    d = cols[0]
    if outside.size and n >= 2:
        bound = hi if d[-1] > hi else lo
        w = (bound - d[-2]) / (d[-1] - d[-2])
        for c in cols[1:]:
            c[-1] = c[-2] + w * (c[-1] - c[-2])
        d[-1] = bound
    return cols[0], cols[1], cols[2], sweep.stable[mask][:n].copy()


def _turning_points(branch: ThrottleBranch, fold_values) -> list[int]:
    """The points of ``branch`` where the throttle turns back at one of the continuation's folds
    (a reversal far from every fold is a kink of the section map, not a fold)."""
    d = branch.throttle
    out = []
    for i in range(1, d.size - 1):
        if (d[i] - d[i - 1]) * (d[i + 1] - d[i]) < 0.0 and any(abs(d[i] - f) < 5e-3 for f in fold_values):
            out.append(i)
    return out


def _stable_at(branches, throttle: float):
    """(total_lift_N, mean_crank_speed_hz) of every stable operating point the curves hold at ``throttle``."""
    out = []
    for b in branches:
        d = b.throttle
        for i in range(d.size - 1):
            a, c = d[i] - throttle, d[i + 1] - throttle
            if (a == 0.0 or a * c < 0.0) and b.stable[i] and b.stable[i + 1]:
                w = 0.0 if a == 0.0 else a / (a - c)
                out.append((b.total_lift_N[i] + w * (b.total_lift_N[i + 1] - b.total_lift_N[i]),
                            b.mean_crank_speed_hz[i] + w * (b.mean_crank_speed_hz[i + 1] - b.mean_crank_speed_hz[i])))
    return out


def _folds(branches, fold_values, lo: float, hi: float):
    """Each branch's folds, classified by where the vehicle lands past them; and, per branch, the
    index of its first fold (None without one)."""
    folds, first = [], []
    for b in branches:
        turning = _turning_points(b, fold_values)
        first.append(turning[0] if turning else None)
        for i in turning:
            d, lift, f_hz = float(b.throttle[i]), float(b.total_lift_N[i]), float(b.mean_crank_speed_hz[i])
            up = d >= b.throttle[i - 1]
            past = min(d + LANDING_STEP, hi) if up else max(d - LANDING_STEP, lo)
            landing = _stable_at(branches, past) if past != d else []
            if landing:
                land_lift = min(landing, key=lambda p: abs(p[1] - f_hz))[0]
                kind = "collapse" if land_lift < lift else "jump"
            else:
                land_lift, kind = math.nan, "ends"
            folds.append(ThrottleFold(d, lift, f_hz, "up" if up else "down", kind, float(land_lift)))
    folds.sort(key=lambda f: f.throttle)
    return tuple(folds), first


def _hover_on_branch(branch: ThrottleBranch, end: int | None, weight_N: float):
    """(throttle, slope sign of lift in throttle, mean crank speed) where the lift first equals
    ``weight_N`` on ``branch`` from its start up to the point ``end`` (its first fold), linear
    between points; None."""
    n = branch.throttle.size if end is None else end + 1
    d, g = branch.throttle[:n], branch.total_lift_N[:n] - weight_N
    for i in range(n - 1):
        if g[i] == 0.0 or g[i] * g[i + 1] < 0.0:
            w = 0.0 if g[i] == 0.0 else g[i] / (g[i] - g[i + 1])
            slope = (g[i + 1] - g[i]) / (d[i + 1] - d[i]) if d[i + 1] != d[i] else 1.0
            f_hz = branch.mean_crank_speed_hz
            return (float(d[i] + w * (d[i + 1] - d[i])), (1.0 if slope >= 0.0 else -1.0),
                    float(f_hz[i] + w * (f_hz[i + 1] - f_hz[i])))
    return None


def _at_charge(vehicle: Vehicle, weight_N: float, soc: float, lo: float, method: DriveTrainContinuation,
               progress) -> ChargeEnvelope:
    """The envelope at state of charge ``soc`` (the module docstring)."""
    v_oc = float(vehicle.battery.open_circuit_voltage_V(soc))
    startup = vehicle_start(vehicle, 1.0)
    try:
        first = drivetrain_steady_state(vehicle_at(vehicle, soc, 1.0), start=startup)
    except ConvergenceError as err:
        first = None
        why = f"the crank does not turn at full throttle ({err})"
    if first is not None and not first.converged:
        why = f"no periodic operating point at full throttle ({first.message})"
        first = None
    starts = (startup,) + tuple(s for s in (Resonant(), Rest()) if type(s) is not type(startup))
    sweep = drivetrain_continuation(vehicle, parameter="throttle", value_range=(lo, 1.0), start=starts,
                                    state_of_charge=soc, method=method,
                                    progress=None if progress is None else (lambda n, d: progress(soc, n, d)))
    labels = iter(_traced_starts(sweep.message, starts))
    branches = []
    for k in sorted(set(sweep.branch.tolist())):
        d, lift, f_hz, stable = _clipped(sweep, sweep.branch == k, lo, 1.0)
        branches.append(ThrottleBranch(d, lift, f_hz, stable, next(labels, "")))
    folds, first_fold = _folds(branches, sweep.fold_values, lo, 1.0)
    start_branch = None
    if first is not None:
        f0 = first.mean_crank_speed_hz
        near = [k for k, b in enumerate(branches) if abs(b.mean_crank_speed_hz[0] - f0) <= SAME_POINT * f0]
        start_branch = near[0] if near else None
    head = f"state of charge {soc:.3g} ({v_oc:.3g} V)"
    if first is None:
        return ChargeEnvelope(soc, v_oc, tuple(branches), folds, None, math.nan, False, None, math.nan, False,
                              False, f"{head}: {why}")
    ratio = first.total_lift_N / weight_N
    hover, note = None, ""
    if start_branch is None:
        note = "the start-up's operating point is on none of the traced curves"
    elif not first.stable:
        note = f"the start-up's operating point at full throttle ({f0:.3g} Hz) is unstable"
    else:
        b = branches[start_branch]
        found = _hover_on_branch(b, first_fold[start_branch], weight_N)
        if found is None:
            note = (f"the start-up lands at {f0:.3g} Hz, on a branch that does not hold the weight "
                    f"(lift {ratio:.3g} x weight at full throttle)")
        else:
            hover, note = _refined_hover(vehicle, weight_N, soc, first, *found)
    verdict = (f"hovers at throttle {hover:.4g}, climb margin {ratio:.3g} x weight at full throttle"
               if hover is not None else f"does not hover from its start-up: {note}")
    return ChargeEnvelope(soc, v_oc, tuple(branches), folds, start_branch, float(first.total_lift_N),
                          bool(first.stable), hover, float(ratio), hover is not None, bool(sweep.converged),
                          f"{head}: {verdict}")


def _refined_hover(vehicle, weight_N, soc, first, throttle: float, slope: float, curve_hz: float):
    """(hover throttle or None, why not): the curve's crossing (``throttle``, where the curve runs
    at ``curve_hz``) refined by the hovering flight's root-finder from the start-up's operating
    point, kept where it stays on the curve and is stable."""
    try:
        d, st, _ = hover_throttle(vehicle, weight_N, soc, first, throttle, slope)
    except (_NoHover, ConvergenceError) as err:
        return None, f"the hover near throttle {throttle:.3g} is not found ({err})"
    if abs(st.mean_crank_speed_hz - curve_hz) > HOVER_BRANCH * curve_hz:
        return None, f"the hover near throttle {throttle:.3g} lies on another branch ({st.mean_crank_speed_hz:.3g} Hz)"
    if not st.stable:
        return None, f"the hover at throttle {d:.3g} ({st.mean_crank_speed_hz:.3g} Hz) is unstable"
    return float(d), ""


def _traced_starts(message: str, starts) -> list[str]:
    """The start of each traced curve, in the order traced: the continuation traces one curve down
    from each start that reaches a new operating point and says so in its message."""
    out = []
    for s in starts:
        if f"from the {s.label} start down" in message:
            out.append(s.label)
    return out


def envelope(vehicle: Vehicle, weight_N: float, *, states_of_charge=(1.0, 0.5, 0.0), min_throttle: float = 0.3,
             method: DriveTrainContinuation = DriveTrainContinuation(), progress=None) -> ThrottleEnvelope:
    """Total lift against throttle at each state of charge (the module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        Its ``[battery]`` behind its ``[driver]`` powers the motor (:func:`flapmech.vehicle.vehicle_at`);
        its ``[startup]`` says how it is switched on at full throttle.
    weight_N : float
        The weight (N, > 0): the built weight of ``flapmech drivetrain --state-of-charge``.
    states_of_charge : sequence of float
        The cell's states of charge (-, each in [0, 1], at least one).
    min_throttle : float
        The lowest throttle traced (-, in (0, 1)); the curves run from full throttle down to it.
    method : DriveTrainContinuation
        The continuation's settings.
    progress : callable, optional
        Called with (state of charge, points so far, throttle).

    Returns
    -------
    ThrottleEnvelope
    """
    if not isinstance(vehicle, Vehicle):
        raise InputError(f"must be a Vehicle (its cell and driver set the throttle's supply), got "
                         f"{type(vehicle).__name__}", key="vehicle")
    weight_N = check_range(weight_N, "weight_N", 0.0, lo_open=True, unit="N")
    lo = check_range(min_throttle, "min_throttle", 0.0, 1.0, lo_open=True, hi_open=True)
    socs = (states_of_charge,) if isinstance(states_of_charge, (int, float)) else tuple(states_of_charge)
    if not socs:
        raise InputError("must hold at least one state of charge", key="states_of_charge")
    socs = tuple(check_range(s, "states_of_charge", 0.0, 1.0) for s in socs)
    charges = tuple(_at_charge(vehicle, weight_N, s, lo, method, progress) for s in socs)
    converged = all(c.converged for c in charges)
    failing = [c for c in charges if not c.start_reaches_hover_branch]
    if not failing:
        message = ("hovers from its start-up at every state of charge: throttle "
                   + ", ".join(f"{c.hover_throttle:.3g}" for c in charges)
                   + f"; climb margin {min(c.max_lift_to_weight for c in charges):.3g} x weight at least")
    else:
        message = failing[0].message
    if not converged:
        message += "; a curve stopped before the end of the range"
    return ThrottleEnvelope(vehicle.name, weight_N, lo, charges, converged, message)
