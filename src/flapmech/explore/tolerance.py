"""Will the vehicle built from its drawings fly? A Monte Carlo over the build's tolerances.

:func:`tolerance_study` draws each made dimension within its tolerance band
(:func:`flapmech.build.tolerances.built_variables`: spring stock, kerf and modulus, J_h, link
lengths, motor constants, masses), u uniform on [-1, 1] or normal with sigma 1/3 clipped there, as
the tolerances' ``distribution`` says, from a seeded :class:`numpy.random.Generator` in this
process, so every scheduler evaluates the same samples. Each sample is the vehicle with those
dimensions switched on by its start-up procedure (its ``[startup]``:
:func:`flapmech.solvers.drivetrain.solve.vehicle_start`) at each state of charge studied (its
cell behind its driver, :func:`flapmech.vehicle.vehicle_at`), or on its bench ``[supply]`` when
it carries no cell; the march from rest hands over to Newton early (``SAMPLE_SETTLE_CHANGE``),
only where it is heading to Newton's orbit, so the verdict is the start-up's. A sample flies at
a state when the operating point converged, is stable and its total lift exceeds its weight: the
nominal built weight (:mod:`flapmech.report.codesign`'s budget with the vehicle's cell, as
``flapmech flight`` weighs it) with the built parts' and the holders' masses scaled by their
samples.

The sensitivities are the slopes of a least-squares plane of the limiting lift / weight (the
smallest over the states) on the normalized samples u: the change of lift / weight from nominal
to the tolerance limit of each dimension, the others averaged over. With fewer than 4 (n + 1)
converged samples for n dimensions (or for :func:`worst_case_study`) they are one-at-a-time central differences, (y(+1) - y(-1)) / 2.
The worst case is the corner u_i = -sign(slope_i) of every dimension.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flapmech.build.tolerances import (Tolerances, built_variables, default_tolerances,
                                       nominal_quantities, perturbed_motor, perturbed_vehicle, quantity_factors,
                                       quantity_intervals)
from flapmech.errors import InputError, check_range
from flapmech.explore.schedulers import ProcessBackend, as_scheduler, batch_size_for, noop, open_backend
from flapmech.results import Result, draw_panels, jsonable

__all__ = ["ToleranceStudy", "evaluate_samples", "tolerance_study", "wilson_interval", "worst_case_study"]

#: The normal distribution's sigma, a fraction of the half-width: the band is +-3 sigma.
NORMAL_SIGMA = 1.0 / 3.0
#: The least converged samples per fitted coefficient for the regression; with fewer the plane
#: fits the noise of a few samples (a branch jump is a large residual), so one-at-a-time instead.
REGRESSION_SAMPLES_PER_COEFFICIENT = 4
_Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile
_OUTPUTS = ("mean_crank_speed_hz", "total_lift_N", "speed_ripple")
#: A sample's march from rest hands over to Newton at this relative change of crank speed a
#: revolution (``DriveTrainShooting.settle_change``): about 30 % fewer revolutions than the default's
#: 1e-5 on the default and the co-designed vehicle, the same orbits (to 1.2e-7 in crank speed over 40
#: samples of each); a march not then heading to Newton's orbit goes on to the default's criterion.
SAMPLE_SETTLE_CHANGE = 1e-3
#: Most samples per task: ~1 s of compute, against a task's few milliseconds of scheduling.
MOST_SAMPLES_PER_TASK = 8


def wilson_interval(successes: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % at the default ``z``); (0, 1) for n = 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # at p = 0 (or 1) the end is 0 (or 1) exactly; the formula leaves a rounding error there
    return (0.0 if successes == 0 else max(0.0, centre - half)), (1.0 if successes == n else min(1.0, centre + half))


# --------------------------------------------------------------------------------- one sample

def _blank() -> dict:
    return {"mean_crank_speed_hz": math.nan, "total_lift_N": math.nan, "speed_ripple": math.nan,
            "converged": False, "stable": False, "status": "ok", "reason": ""}


def evaluate_samples(vehicle, variables, states, rows) -> list[list[dict]]:
    """Each row of ``rows`` (one u per variable) switched on at each of ``states`` ((label, state of
    charge or None for the bench supply) pairs): per row, per state, a plain record (crank speed,
    lift, ripple, converged, stable, status, reason). Runs in worker processes; never raises: a
    four-bar that cannot be assembled is ``invalid``, anything unexpected ``error``, with its reason."""
    from flapmech.solvers.drivetrain import DriveTrainShooting, drivetrain_steady_state
    from flapmech.vehicle import vehicle_at

    method = DriveTrainShooting(settle_change=SAMPLE_SETTLE_CHANGE)
    out = []
    for row in rows:
        factors = quantity_factors(variables, row)
        recs = [_blank() for _ in states]
        try:
            v = perturbed_vehicle(vehicle, factors)
        except InputError as err:
            for r in recs:
                r.update(status="invalid", reason=str(err))
            out.append(recs)
            continue
        for (_, soc), rec in zip(states, recs):
            try:
                parts = v.parts() if soc is None else vehicle_at(v, soc)
                st = drivetrain_steady_state(parts._replace(motor=perturbed_motor(parts.motor, factors)),
                                             start=_switch_on(v, soc), method=method)
                rec.update({k: float(getattr(st, k)) for k in _OUTPUTS})
                rec.update(converged=bool(st.converged), stable=bool(st.stable))
                if not st.converged:
                    rec.update(status="not_converged", reason=" ".join(st.message.split()))
            except InputError as err:
                rec.update(status="invalid", reason=str(err))
            except Exception as err:  # noqa: BLE001 -- a failing sample is recorded, never stops the study
                rec.update(status="error", reason=f"{type(err).__name__}: {' '.join(str(err).split())}")
        out.append(recs)
    return out


def _switch_on(vehicle, soc):
    """The start ``vehicle``'s ``[startup]`` names, on its bench supply (``soc`` None) or on its cell at
    full throttle: the one choice of how a sample is switched on."""
    from flapmech.solvers.drivetrain.solve import vehicle_start

    return vehicle_start(vehicle) if soc is None else vehicle_start(vehicle, 1.0)


def _evaluate_batch(vehicle, variables, states, rows) -> list[list[dict]]:
    return evaluate_samples(vehicle, variables, states, [list(map(float, r)) for r in rows])


# ------------------------------------------------------------------------------------ the result

@dataclass(frozen=True, eq=False, repr=False)
class ToleranceStudy(Result):
    """A Monte Carlo of the built vehicle over its tolerances (SI; module docstring).

    Attributes
    ----------
    vehicle_name, distribution, seed, scheduler
    variables : tuple of Variable
        The made dimensions sampled, with their tolerances.
    states : tuple of str
        The states switched on at: ``full`` (charge 1), ``cutoff``, or ``bench`` (the bench supply).
    states_of_charge : tuple of float or None
    samples_u : ndarray (N, n)
        Each sample's place in each tolerance band, in [-1, 1].
    mean_crank_speed_hz, total_lift_N, speed_ripple, lift_to_weight : ndarray (N, S)
        Per sample and state (NaN where it did not converge).
    operating_point_converged, operating_point_stable, flies : ndarray (N, S) of bool
    sample_status : ndarray (N, S) of str
        ``ok``, ``not_converged``, ``invalid`` (a four-bar that cannot be assembled) or ``error``.
    weight_N : ndarray (N,)
        Each sample's weight (N).
    nominal : dict
        The nominal vehicle at each state (crank speed, lift, lift / weight, flies) and its weight.
    fraction_flying, fraction_flying_ci95
        The fraction of samples that fly at every state, and its 95 % Wilson interval.
    fraction_flying_by_state : dict
        State -> (fraction, low, high).
    sensitivities : dict
        Dimension key -> change of the limiting lift / weight from nominal to the tolerance limit.
    sensitivity_method : str
        ``regression`` (least-squares plane) or ``one-at-a-time`` (central differences).
    worst_case : dict
        The corner of the most harmful directions: its u per key, its states' outcomes, whether it flies.
    intervals : dict
        Quantity -> (nominal, low, high) of every built quantity the model sees.
    """

    vehicle_name: str
    distribution: str
    seed: int
    scheduler: str
    variables: tuple
    states: tuple
    states_of_charge: tuple
    samples_u: np.ndarray
    mean_crank_speed_hz: np.ndarray
    total_lift_N: np.ndarray
    speed_ripple: np.ndarray
    lift_to_weight: np.ndarray
    operating_point_converged: np.ndarray
    operating_point_stable: np.ndarray
    flies: np.ndarray
    sample_status: np.ndarray
    weight_N: np.ndarray
    nominal: dict
    fraction_flying: float
    fraction_flying_ci95: tuple
    fraction_flying_by_state: dict
    sensitivities: dict
    sensitivity_method: str
    worst_case: dict
    intervals: dict
    run_time_s: float
    converged: bool
    message: str
    tolerances: Any = field(default=None, compare=False)

    @property
    def n_samples(self) -> int:
        return int(self.samples_u.shape[0])

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(v.key for v in self.variables)

    def _repr_title(self) -> str:
        return f"ToleranceStudy of {self.vehicle_name}"

    def _repr_figures(self) -> dict:
        lo, hi = self.fraction_flying_ci95
        return {"samples": self.n_samples, "fraction_flying": self.fraction_flying, "ci95": f"{lo:.3g}-{hi:.3g}",
                "worst_case_flies": bool(self.worst_case.get("flies", False))}

    def sample_records(self) -> list[dict]:
        """One record per sample: its u per key, its weight, per state its outcome, whether it flies."""
        out = []
        for i in range(self.n_samples):
            out.append({"u": dict(zip(self.keys, self.samples_u[i])), "weight_N": self.weight_N[i],
                        "flies": bool(self.flies[i].all()),
                        "states": {s: {"mean_crank_speed_hz": self.mean_crank_speed_hz[i, j],
                                       "total_lift_N": self.total_lift_N[i, j],
                                       "lift_to_weight": self.lift_to_weight[i, j],
                                       "speed_ripple": self.speed_ripple[i, j],
                                       "converged": bool(self.operating_point_converged[i, j]),
                                       "stable": bool(self.operating_point_stable[i, j]),
                                       "flies": bool(self.flies[i, j]), "status": str(self.sample_status[i, j])}
                                   for j, s in enumerate(self.states)}})
        return out

    def _record(self) -> dict:
        return {"vehicle": self.vehicle_name, "converged": self.converged, "message": self.message,
                "distribution": self.distribution, "seed": self.seed, "scheduler": self.scheduler,
                "n_samples": self.n_samples, "states": list(self.states),
                "states_of_charge": list(self.states_of_charge),
                "fraction_flying": self.fraction_flying, "fraction_flying_ci95": list(self.fraction_flying_ci95),
                "fraction_flying_by_state": {k: {"fraction": f, "ci95": [lo, hi]}
                                             for k, (f, lo, hi) in self.fraction_flying_by_state.items()},
                "sensitivities": self.sensitivities, "sensitivity_method": self.sensitivity_method,
                "worst_case": self.worst_case, "nominal": self.nominal,
                "intervals": {q: {"nominal": a, "low": b, "high": c} for q, (a, b, c) in self.intervals.items()},
                "variables": [v.to_dict() for v in self.variables], "samples": self.sample_records(),
                "run_time_s": self.run_time_s}

    def to_xarray(self):
        """Dataset along ``sample`` (and ``state``, ``key``): the outcomes and the samples u."""
        import xarray as xr

        two = ("sample", "state")
        return xr.Dataset(
            {"u": (("sample", "key"), self.samples_u), "mean_crank_speed_hz": (two, self.mean_crank_speed_hz),
             "total_lift_N": (two, self.total_lift_N), "speed_ripple": (two, self.speed_ripple),
             "lift_to_weight": (two, self.lift_to_weight), "flies": (two, self.flies),
             "converged": (two, self.operating_point_converged), "weight_N": ("sample", self.weight_N)},
            coords={"sample": np.arange(self.n_samples), "state": list(self.states), "key": list(self.keys)},
            attrs={"vehicle": self.vehicle_name, "seed": self.seed, "distribution": self.distribution,
                   "fraction_flying": self.fraction_flying})

    def plot(self, ax=None, top: int = 12):
        """Histogram of lift / weight at each state with the weight line (main panel), and a tornado
        chart of the ``top`` largest sensitivities. Returns the Figure."""
        def histogram(a):
            for j, s in enumerate(self.states):
                y = self.lift_to_weight[:, j]
                y = y[np.isfinite(y)]
                if y.size:
                    a.hist(y, bins=max(5, min(40, int(np.sqrt(y.size)) + 1)), alpha=0.6,
                           label=f"{s}: {100 * self.fraction_flying_by_state[s][0]:.3g} % fly")
            wc = self.worst_case.get("lift_to_weight")
            if wc is not None and math.isfinite(wc):
                a.axvline(wc, color="C3", ls=":", lw=1.5, label=f"worst case {wc:.3g}")
            a.axvline(1.0, color="k", ls="--", lw=1.5, label="weight")
            a.set_xlabel("lift / weight")
            a.set_ylabel("samples")
            a.set_title(f"{self.vehicle_name}: {100 * self.fraction_flying:.3g} % of {self.n_samples} fly "
                        f"(95 %: {100 * self.fraction_flying_ci95[0]:.3g}-{100 * self.fraction_flying_ci95[1]:.3g} %)",
                        fontsize=9)
            a.legend(fontsize=7)

        def tornado(a):
            items = sorted(((k, v) for k, v in self.sensitivities.items() if math.isfinite(v)),
                           key=lambda kv: -abs(kv[1]))[:top][::-1]
            if not items:
                items = [("(none)", 0.0)]
            a.barh(range(len(items)), [v for _, v in items], color=["C3" if v < 0 else "C0" for _, v in items])
            a.set_yticks(range(len(items)), [k for k, _ in items], fontsize=7)
            a.axvline(0.0, color="k", lw=0.8)
            a.set_xlabel(f"change of lift / weight at the tolerance limit ({self.sensitivity_method})")

        fig, _ = draw_panels(ax, [histogram, tornado], ncols=2, figsize=(11, 4.5))
        return fig


# ------------------------------------------------------------------------------------- the study

def _draw(rng: np.random.Generator, distribution: str, n: int, k: int) -> np.ndarray:
    if distribution == "normal":
        return np.clip(rng.normal(0.0, NORMAL_SIGMA, size=(n, k)), -1.0, 1.0)
    return rng.uniform(-1.0, 1.0, size=(n, k))


def _has_cell(vehicle) -> bool:
    keys = vehicle.keys_from_file
    return keys is None or any(k.split(".")[0] == "battery" for k in keys)


class _Setup:
    """What every sample shares: the nominal build, its variables, weight and states."""

    def __init__(self, vehicle, tolerances: Tolerances, soc):
        from flapmech.build.mass import MassBudget, MassItem
        from flapmech.build.budget import vehicle_mass_budget
        from flapmech.solvers.drivetrain import drivetrain_steady_state

        bench = drivetrain_steady_state(vehicle)  # the vehicle's own start-up on its bench supply sizes the parts
        budget, pkg = vehicle_mass_budget(vehicle, bench)
        cell = MassItem("battery", vehicle.battery.name, 1, vehicle.battery.mass_kg, "vehicle")
        budget = MassBudget(budget.name, tuple(cell if i.part == "battery" else i for i in budget.items))
        self.vehicle, self.package, self.tolerances = vehicle, pkg, tolerances
        self.gravity = vehicle.environment.gravity_m_s2
        self.weight_N = budget.weight_N(self.gravity)
        self.variables = built_variables(vehicle, pkg, tolerances)
        self.nominal_values = nominal_quantities(vehicle, pkg)
        self.intervals = quantity_intervals(self.variables, self.nominal_values)
        self.states = self._states(vehicle, soc)

    def _states(self, vehicle, soc):
        if soc is None or not _has_cell(vehicle):
            return (("bench", None),)
        if isinstance(soc, (str, int, float)):
            soc = (soc,)
        out = []
        for s in soc:
            if s == "cutoff":
                out.append(("cutoff", self._cutoff_soc(vehicle)))
            else:
                x = check_range(s, "soc", 0.0, 1.0)
                out.append(("full" if x == 1.0 else f"soc {x:g}", x))
        return tuple(out)

    @staticmethod
    def _cutoff_soc(vehicle) -> float:
        """The charge at which the nominal vehicle's cell reaches its cutoff at full throttle, at the
        current it draws there, flown down from full charge (0 where no operating point is found)."""
        from flapmech.solvers.drivetrain import drivetrain_steady_state
        from flapmech.solvers.drivetrain.flight import full_throttle_cutoff
        from flapmech.vehicle import vehicle_at

        full = drivetrain_steady_state(vehicle_at(vehicle, 1.0), start=_switch_on(vehicle, 1.0))
        return full_throttle_cutoff(vehicle, full)[0] if full.converged else 0.0

    def weights(self, u: np.ndarray) -> np.ndarray:
        """Each row's weight (N): the nominal with the built parts' and holders' masses scaled."""
        nom = self.nominal_values
        out = np.full(u.shape[0], self.weight_N)
        for i, row in enumerate(u):
            f = quantity_factors(self.variables, row)
            dm = nom["built_parts_mass_kg"] * (f.get("built_parts_mass_kg", 1.0) - 1.0)
            dm += nom["holder_mass_kg"] * (f.get("holder_mass_kg", 1.0) - 1.0)
            out[i] += self.gravity * dm
        return out


def _run(pool, setup: _Setup, u: np.ndarray, batch: int) -> list[list[dict]]:
    """Every row of ``u`` evaluated on ``pool``, in order: tasks of ``batch`` rows, smaller towards
    the end (:func:`~flapmech.explore.schedulers.batch_size_for`) so that the workers end together."""
    workers = max(1, getattr(pool, "workers", 1))
    futures, i = [], 0
    while i < u.shape[0]:
        k = batch_size_for(u.shape[0] - i, workers, 1, batch, batch)
        futures.append(pool.submit((setup.vehicle, setup.variables, setup.states, u[i:i + k]), fn=_evaluate_batch))
        i += k
    return [rec for f in futures for rec in f.result()]


def _start_workers(pool) -> list:
    """Empty tasks, one a worker, not waited for: a process pool spawns its workers on its first
    tasks, and they start (spawn, import) while this process builds the nominal vehicle."""
    if not isinstance(pool, ProcessBackend):
        return []
    return [pool.submit((), fn=noop) for _ in range(pool.workers)]


def _arrays(setup: _Setup, u: np.ndarray, recs: list[list[dict]]) -> dict:
    shape = (u.shape[0], len(setup.states))
    out = {k: np.full(shape, math.nan) for k in _OUTPUTS}
    conv, stab = np.zeros(shape, bool), np.zeros(shape, bool)
    status = np.empty(shape, dtype=object)
    for i, row in enumerate(recs):
        for j, r in enumerate(row):
            for k in _OUTPUTS:
                out[k][i, j] = r[k]
            conv[i, j], stab[i, j], status[i, j] = r["converged"], r["stable"], r["status"]
    w = setup.weights(u)
    lw = np.where(conv, out["total_lift_N"] / w[:, None], math.nan)
    flies = conv & stab & (np.nan_to_num(lw, nan=0.0) > 1.0)
    return dict(out, lift_to_weight=lw, operating_point_converged=conv, operating_point_stable=stab,
                flies=flies, sample_status=status.astype(str), weight_N=w)


def _limiting(a: dict) -> np.ndarray:
    """Each row's smallest lift / weight over the states, NaN where a state did not converge."""
    lw = a["lift_to_weight"]
    return np.where(np.all(np.isfinite(lw), axis=1), np.min(np.where(np.isfinite(lw), lw, np.inf), axis=1), math.nan)


def _regression(u: np.ndarray, y: np.ndarray, keys) -> dict | None:
    ok = np.isfinite(y)
    if ok.sum() < REGRESSION_SAMPLES_PER_COEFFICIENT * (u.shape[1] + 1):
        return None
    A = np.hstack([np.ones((int(ok.sum()), 1)), u[ok]])
    coef, *_ = np.linalg.lstsq(A, y[ok], rcond=None)
    return {k: float(c) for k, c in zip(keys, coef[1:])}


def _one_at_a_time(pool, setup: _Setup, batch: int) -> dict:
    n = len(setup.variables)
    u = np.vstack([np.eye(n), -np.eye(n)])
    y = _limiting(_arrays(setup, u, _run(pool, setup, u, batch)))
    return {v.key: float(0.5 * (y[i] - y[n + i])) for i, v in enumerate(setup.variables)}


def _worst_case(pool, setup: _Setup, sens: dict, batch: int) -> dict:
    corner = np.array([[-math.copysign(1.0, sens[v.key]) if math.isfinite(sens[v.key]) and sens[v.key] != 0.0
                        else 0.0 for v in setup.variables]])
    a = _arrays(setup, corner, _run(pool, setup, corner, batch))
    y = float(_limiting(a)[0])
    return {"u": {v.key: float(x) for v, x in zip(setup.variables, corner[0])}, "weight_N": float(a["weight_N"][0]),
            "lift_to_weight": y, "flies": bool(a["flies"][0].all()),
            "states": {s: {"mean_crank_speed_hz": float(a["mean_crank_speed_hz"][0, j]),
                           "total_lift_N": float(a["total_lift_N"][0, j]),
                           "lift_to_weight": float(a["lift_to_weight"][0, j]),
                           "speed_ripple": float(a["speed_ripple"][0, j]),
                           "converged": bool(a["operating_point_converged"][0, j]),
                           "status": str(a["sample_status"][0, j])}
                       for j, (s, _) in enumerate(setup.states)}}


def tolerance_study(vehicle=None, tolerances: Tolerances | None = None, *, samples: int = 200, seed: int = 0,
                    scheduler="serial", soc=(1.0, "cutoff"), worst_case_only: bool = False,
                    batch_size: int | None = None) -> ToleranceStudy:
    """Monte Carlo of ``vehicle`` built within ``tolerances`` (module docstring).

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default :func:`flapmech.vehicle.default_vehicle`.
    tolerances : Tolerances, optional
        Default :func:`flapmech.build.tolerances.default_tolerances`.
    samples : int
        Samples N, in [0, 1e6] (0 with ``worst_case_only``).
    seed : int
        Seed of the :class:`numpy.random.Generator` that draws every sample (in this process).
    scheduler : Serial, Processes, LocalCluster, Cluster or its command-line word
    soc : sequence of float or "cutoff", or None
        The states of charge switched on at (``"cutoff"``: where the cell's terminal voltage reaches
        its cutoff at the current the nominal vehicle draws there at full throttle, as the co-design
        finds it, :func:`~flapmech.solvers.drivetrain.flight.full_throttle_cutoff`); None, or a vehicle without a
        cell: the bench supply.
    worst_case_only : bool
        Only the fixed-corner worst case, its directions from one-at-a-time differences (2 n + 1
        operating points per state).
    batch_size : int, optional
        Most samples per task (smaller towards the end); default about four tasks per worker, at
        most ``MOST_SAMPLES_PER_TASK``.

    Returns
    -------
    ToleranceStudy
        ``converged`` false when the nominal vehicle itself finds no operating point at some state.
    """
    from flapmech.vehicle import Vehicle, default_vehicle

    t0 = time.perf_counter()
    vehicle = default_vehicle() if vehicle is None else vehicle
    if not isinstance(vehicle, Vehicle):
        raise InputError(f"must be a Vehicle, got {type(vehicle).__name__}", key="vehicle")
    tol = default_tolerances() if tolerances is None else tolerances
    if not isinstance(tol, Tolerances):
        raise InputError(f"must be Tolerances, got {type(tol).__name__}", key="tolerances")
    n = 0 if worst_case_only else int(check_range(samples, "samples", 1, 1e6))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"must be an integer >= 0, got {seed!r}", key="seed")
    where = as_scheduler(scheduler)
    pool = open_backend(where)
    try:
        _start_workers(pool)
        setup = _Setup(vehicle, tol, soc)
        keys = [v.key for v in setup.variables]
        u = _draw(np.random.default_rng(int(seed)), tol.distribution, n, len(keys))
        workers = max(1, getattr(pool, "workers", 1))
        batch = batch_size or max(1, min(MOST_SAMPLES_PER_TASK, math.ceil(max(n, 2 * len(keys)) / (4 * workers))))
        # the nominal build on every worker: their kernels loaded before the samples, its record kept
        warm = pool.warm_up(_evaluate_batch, (setup.vehicle, setup.variables, setup.states, np.zeros((1, len(keys)))))
        nominal_recs = warm.results[0]
        a = _arrays(setup, u, _run(pool, setup, u, batch)) if n else _arrays(setup, u, [])
        sens = None if worst_case_only else _regression(u, _limiting(a), keys)
        method = "regression"
        if sens is None:
            sens, method = _one_at_a_time(pool, setup, batch), "one-at-a-time"
        worst = _worst_case(pool, setup, sens, batch)
    finally:
        pool.close()
    nom = _arrays(setup, np.zeros((1, len(keys))), nominal_recs)
    nominal = {"weight_N": setup.weight_N, "flies": bool(nom["flies"][0].all()),
               "states": {s: {"state_of_charge": soc_s, "mean_crank_speed_hz": float(nom["mean_crank_speed_hz"][0, j]),
                              "total_lift_N": float(nom["total_lift_N"][0, j]),
                              "lift_to_weight": float(nom["lift_to_weight"][0, j]),
                              "speed_ripple": float(nom["speed_ripple"][0, j]),
                              "converged": bool(nom["operating_point_converged"][0, j]),
                              "flies": bool(nom["flies"][0, j])}
                          for j, (s, soc_s) in enumerate(setup.states)}}
    labels = tuple(s for s, _ in setup.states)
    every = a["flies"].all(axis=1) if n else np.zeros(0, bool)
    k = int(every.sum())
    by_state = {s: (float(a["flies"][:, j].mean()) if n else math.nan, *wilson_interval(int(a["flies"][:, j].sum()), n))
                for j, s in enumerate(labels)}
    ok = bool(nom["operating_point_converged"].all())
    unconverged = int((~a["operating_point_converged"]).any(axis=1).sum()) if n else 0
    msg = (f"{k} of {n} samples fly at {' and '.join(labels)}; {unconverged} found no operating point somewhere"
           if n else f"worst case only: it {'flies' if worst['flies'] else 'does not fly'}")
    if not ok:
        msg = "the nominal vehicle finds no operating point at " + ", ".join(
            s for j, s in enumerate(labels) if not nom["operating_point_converged"][0, j]) + "; " + msg
    return ToleranceStudy(
        vehicle_name=vehicle.name, distribution=tol.distribution, seed=int(seed), scheduler=where.name,
        variables=setup.variables, states=labels, states_of_charge=tuple(s for _, s in setup.states),
        samples_u=u, mean_crank_speed_hz=a["mean_crank_speed_hz"], total_lift_N=a["total_lift_N"],
        speed_ripple=a["speed_ripple"], lift_to_weight=a["lift_to_weight"],
        operating_point_converged=a["operating_point_converged"], operating_point_stable=a["operating_point_stable"],
        flies=a["flies"], sample_status=a["sample_status"], weight_N=a["weight_N"], nominal=jsonable(nominal),
        fraction_flying=(k / n) if n else math.nan, fraction_flying_ci95=wilson_interval(k, n),
        fraction_flying_by_state=by_state, sensitivities=sens, sensitivity_method=method,
        worst_case=jsonable(worst), intervals=setup.intervals, run_time_s=time.perf_counter() - t0,
        converged=ok, message=msg, tolerances=tol)


def worst_case_study(vehicle=None, tolerances: Tolerances | None = None, *, scheduler="serial",
                     soc=(1.0, "cutoff")) -> ToleranceStudy:
    """Only the fixed-corner worst case of :func:`tolerance_study` (its directions one-at-a-time)."""
    return tolerance_study(vehicle, tolerances, samples=0, scheduler=scheduler, soc=soc, worst_case_only=True)
