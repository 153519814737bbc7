"""Measurements of a built wing or vehicle: one operating point per row, read from CSV and validated.

Three forms, told apart by the header:

- **operating points of a wing**: a ``frequency_hz`` column (the drive frequency each row was
  measured at) and one column per measured quantity (:data:`QUANTITIES`; units in the name), each
  optionally with a ``<name>_std`` column, its standard uncertainty in the same unit. An empty
  cell is a quantity not measured at that frequency. Lines starting with ``#`` are comments
  (provenance, conditions).
- **operating points of a vehicle on its bench supply**: a ``supply_voltage_V`` column (each row's
  supply voltage, the vehicle's ``[supply] voltage_V`` there) and measured quantities, among them
  what only the drive train predicts (:data:`DRIVE_TRAIN_QUANTITIES`): ``frequency_hz`` is then the
  crank speed the vehicle settles at, measured like the others, and ``electrical_power_W`` what
  the supply delivers.
- **a time series** (video tracking of one or more periods): ``t_s``, ``theta_deg``, ``psi_deg``
  and optionally ``lift_N`` (one wing). It is reduced to one operating point
  (:func:`reduce_time_series`): the waveform itself is not fitted.

Every error is one line naming the file, the row (as a spreadsheet numbers it: the header is
row 1) and the column.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flapmech.errors import InputError
from flapmech.files import read_text

#: Measurable quantities: column name -> what it is. Angles in degrees, as a video gives them.
QUANTITIES = {
    "flap_amplitude_deg": "one-sided flapping amplitude, max |theta|",
    "flap_amplitude_pp_deg": "peak-to-peak flapping amplitude, max theta - min theta",
    "rotation_max_deg": "largest passive rotation, max |psi|",
    "max_rotation_deg": "largest passive rotation, max |psi| (the steady-state result's name)",
    "mean_lift_N": "cycle-mean lift of one wing",
    "total_lift_N": "cycle-mean lift of both wings (twice one wing's)",
    "mean_input_power_W": "cycle-mean mechanical input power of one wing",
}

#: The column of a vehicle's bench supply voltage (V): with it each row is the vehicle's operating point there.
SUPPLY_COLUMN = "supply_voltage_V"

#: Quantities only the drive train predicts, measured in a file with a ``supply_voltage_V`` column.
DRIVE_TRAIN_QUANTITIES = {
    "frequency_hz": "mean crank speed the vehicle settles at (= its flapping frequency)",
    "electrical_power_W": "cycle-mean electrical power the supply delivers, V I",
}

#: Standard uncertainty taken where a quantity has no ``_std`` column, relative to its value.
DEFAULT_RELATIVE_STD = 0.03

TIME_SERIES_COLUMNS = ("t_s", "theta_deg", "psi_deg", "lift_N")


@dataclass(frozen=True)
class Measurements:
    """Measured operating points, sorted by frequency or, at a supply, by voltage (SI but angles in
    deg, as the columns name them).

    ``values[q]`` and ``std[q]`` are arrays over the points (NaN: not measured there);
    ``std_given[q]`` says whether the file gave the uncertainty (False: :data:`DEFAULT_RELATIVE_STD`
    of the value was taken). ``source`` is the file; ``form`` ``"points"`` or ``"time_series"``.
    ``supply_voltage_V`` is None for a wing's points at their drive frequencies ``frequency_hz``;
    for a vehicle's points it holds each row's supply voltage (V), and ``frequency_hz`` the
    measured crank speed (NaN where not measured; it is also ``values["frequency_hz"]``).
    """

    frequency_hz: np.ndarray
    values: dict
    std: dict
    std_given: dict
    source: str = "<measurements>"
    form: str = "points"
    rows: tuple = field(default=())  # the file's row of each point (spreadsheet numbering)
    supply_voltage_V: np.ndarray | None = None

    @property
    def quantities(self) -> tuple[str, ...]:
        return tuple(self.values)

    @property
    def at_supply(self) -> bool:
        """Whether the points are a vehicle's at its supply voltages (the drive train's operating points)."""
        return self.supply_voltage_V is not None

    @property
    def axis(self) -> tuple[str, np.ndarray]:
        """(column name, values) of the independent variable: the supply voltage or the drive frequency."""
        return (SUPPLY_COLUMN, self.supply_voltage_V) if self.at_supply else ("frequency_hz", self.frequency_hz)

    def misfit(self, i: int, pred: dict) -> float:
        """Sum of squared weighted residuals of point ``i`` for predictions ``pred`` (quantity ->
        value at that point); inf where a prediction is missing."""
        total = 0.0
        for q in self.quantities:
            y = self.values[q][i]
            if math.isfinite(y):
                r = (pred[q] - y) / self.std[q][i]
                total += r * r if math.isfinite(r) else math.inf
        return total

    @property
    def n_values(self) -> int:
        """Measured values in all (the residuals of a fit)."""
        return int(sum(np.isfinite(v).sum() for v in self.values.values()))


def measurements_from_table(frequency_hz, values: dict, std: dict | None = None, *,
                            source: str = "<measurements>") -> Measurements:
    """Measurements from arrays (e.g. synthetic data): ``values`` quantity -> array over frequencies,
    ``std`` quantity -> array (missing: :data:`DEFAULT_RELATIVE_STD` of the value)."""
    return _from_table(np.asarray(frequency_hz, float), values, std, source, False)


def measurements_at_voltages(supply_voltage_V, values: dict, std: dict | None = None, *,
                             source: str = "<measurements>") -> Measurements:
    """A vehicle's measured operating points from arrays over its supply voltages (V): ``values``
    quantity -> array, among them :data:`DRIVE_TRAIN_QUANTITIES` (``frequency_hz`` the crank speed);
    ``std`` as :func:`measurements_from_table`'s."""
    return _from_table(np.asarray(supply_voltage_V, float), values, std, source, True)


def _from_table(x, values: dict, std: dict | None, source: str, at_supply: bool) -> Measurements:
    std = std or {}
    cols = {}
    what = "supply voltages" if at_supply else "frequencies"
    for q, v in values.items():
        _check_quantity(q, source, None, at_supply)
        cols[q] = np.asarray(v, float)
        if cols[q].shape != x.shape:
            raise InputError(f"has {cols[q].size} values for {x.size} {what}", key=q, source=source)
        if q in std:
            cols[f"{q}_std"] = np.asarray(std[q], float)
    return _build(x, cols, source, "points", tuple(range(2, x.size + 2)), at_supply)


def load_measurements(path) -> Measurements:
    """Read and validate a measurement CSV (either form; see the module docstring)."""
    p = Path(path)
    src = str(p)
    text = read_text(p, "a measurement CSV file")
    lines = [(i + 1, line) for i, line in enumerate(text.splitlines())
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise InputError("is empty; expected a CSV header such as frequency_hz,flap_amplitude_deg", source=src)
    rows = list(csv.reader(io.StringIO("\n".join(line for _, line in lines))))
    numbers = [n for n, _ in lines]
    header = [h.strip() for h in rows[0]]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise InputError("appears twice in the header", key=f"row {numbers[0]}, column {dup}", source=src)
    if len(rows) < 2:
        raise InputError("has a header but no data rows", source=src)
    if "t_s" in header:
        return _time_series(header, rows[1:], numbers, src)
    at_supply = SUPPLY_COLUMN in header
    axis = SUPPLY_COLUMN if at_supply else "frequency_hz"
    for h in header:
        _check_column(h, src, numbers[0], at_supply)
    if axis not in header:
        raise InputError("no frequency_hz column; each row is one operating point at its drive frequency (or, "
                         f"of a vehicle, at its {SUPPLY_COLUMN})", key=f"row {numbers[0]}", source=src)
    data = _numbers(header, rows[1:], numbers[1:], src)
    x = data[axis]
    name, unit = ("supply voltage", "V") if at_supply else ("frequency", "Hz")
    for i, v in enumerate(x):
        where = f"row {numbers[i + 1]}, column {axis}"
        if not math.isfinite(v):
            raise InputError(f"missing {name}; every row needs its {'supply' if at_supply else 'drive'} {name}",
                             key=where, source=src)
        if not 0 < v <= 1000:
            raise InputError(f"{v:g} {unit} is out of range; allowed (0, 1000] {unit}", key=where, source=src)
        if np.any(x[:i] == v):
            first = numbers[1 + int(np.flatnonzero(x[:i] == v)[0])]
            raise InputError(f"duplicate {name} {v:g} {unit} (also row {first}); give one row per {name}",
                             key=where, source=src)
    for i, f in enumerate(data.get("frequency_hz", ()) if at_supply else ()):
        if math.isfinite(f) and not 0 < f <= 1000:
            raise InputError(f"{f:g} Hz is out of range; allowed (0, 1000] Hz",
                             key=f"row {numbers[i + 1]}, column frequency_hz", source=src)
    cols = {h: data[h] for h in header if h != axis}
    return _build(x, cols, src, "points", tuple(numbers[1:]), at_supply)


def _check_quantity(name: str, src: str, where: str | None, at_supply: bool = False) -> None:
    if name in QUANTITIES or (at_supply and name in DRIVE_TRAIN_QUANTITIES):
        return
    key = where or name
    if name == SUPPLY_COLUMN:
        raise InputError("the supply voltage is each row's set point, taken as exact; state the uncertainty it "
                         "causes in the measured quantities instead", key=key, source=src)
    if name == "frequency_hz":
        raise InputError("the drive frequency is each row's set point, taken as exact; state the uncertainty "
                         "it causes in the measured quantities instead", key=key, source=src)
    if name in DRIVE_TRAIN_QUANTITIES:
        raise InputError(f"{name} needs the drive train: give each row's {SUPPLY_COLUMN} (the rows are then a "
                         "vehicle's operating points at its supply voltages)", key=key, source=src)
    extra = (SUPPLY_COLUMN,) + tuple(DRIVE_TRAIN_QUANTITIES) if at_supply else ("frequency_hz",)
    allowed = ", ".join(extra + tuple(QUANTITIES))
    raise InputError(f"unknown column; allowed: {allowed}, each optionally with <name>_std"
                     + ("" if at_supply else f" (with {SUPPLY_COLUMN}: {', '.join(DRIVE_TRAIN_QUANTITIES)})"),
                     key=key, source=src)


def _check_column(h: str, src: str, row: int, at_supply: bool) -> None:
    if h == (SUPPLY_COLUMN if at_supply else "frequency_hz"):
        return
    base = h[:-4] if h.endswith("_std") else h
    _check_quantity(base, src, f"row {row}, column {h}", at_supply)


def _numbers(header, rows, numbers, src) -> dict:
    """Columns as float arrays, NaN where a cell is empty; one line per bad cell."""
    out = {h: np.full(len(rows), np.nan) for h in header}
    for i, (row, n) in enumerate(zip(rows, numbers)):
        if len(row) > len(header):
            raise InputError(f"has {len(row)} cells for {len(header)} columns", key=f"row {n}", source=src)
        for h, cell in zip(header, row):
            cell = cell.strip()
            if not cell:
                continue
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{cell!r} is not a number", key=f"row {n}, column {h}", source=src) from None
            if not math.isfinite(v):
                raise InputError(f"{cell!r} is not a finite number; leave the cell empty where nothing was "
                                 "measured", key=f"row {n}, column {h}", source=src)
            out[h][i] = v
    return out


def _build(x_axis, cols: dict, src: str, form: str, rows: tuple, at_supply: bool = False) -> Measurements:
    """Sort by the independent variable ``x_axis`` (the drive frequency, or the supply voltage when
    ``at_supply``), check the uncertainties, take the default where none is given."""
    order = np.argsort(x_axis, kind="stable")
    rows_sorted = tuple(rows[i] for i in order)
    values, std, given = {}, {}, {}
    for q in (c for c in cols if not c.endswith("_std")):
        v = cols[q][order]
        s = cols.get(f"{q}_std")
        given[q] = s is not None
        for i, x in enumerate(v):
            if q.endswith("_deg") and x < 0:
                raise InputError(f"{x:g} is negative; an amplitude is >= 0", key=f"row {rows_sorted[i]}, column {q}",
                                 source=src)
        if s is not None:
            s = s[order]
            for i, (x, e) in enumerate(zip(v, s)):
                where = f"row {rows_sorted[i]}, column {q}_std"
                if math.isfinite(e) and e <= 0:
                    raise InputError(f"{e:g} is not allowed; a standard uncertainty is > 0", key=where, source=src)
                if math.isfinite(x) and not math.isfinite(e):
                    raise InputError(f"missing; {q} is given in this row", key=where, source=src)
        else:
            s = DEFAULT_RELATIVE_STD * np.abs(v)
            for i, x in enumerate(v):
                if x == 0:
                    raise InputError(f"is 0 with no {q}_std column; the default uncertainty is "
                                     f"{DEFAULT_RELATIVE_STD:.0%} of the value: give {q}_std",
                                     key=f"row {rows_sorted[i]}, column {q}", source=src)
        if not np.isfinite(v).any():
            raise InputError("has no values", key=q, source=src)
        values[q], std[q] = v, s
    for c in cols:
        if c.endswith("_std") and c[:-4] not in cols:
            raise InputError(f"has no {c[:-4]} column beside it", key=c, source=src)
    if not values:
        raise InputError("no measured quantity; add a column such as flap_amplitude_deg", source=src)
    axis = np.asarray(x_axis, float)[order]
    if at_supply:
        f = values.get("frequency_hz", np.full(axis.size, np.nan)).copy()
        return Measurements(f, values, std, given, src, form, rows_sorted, supply_voltage_V=axis)
    return Measurements(axis, values, std, given, src, form, rows_sorted)


def _time_series(header, rows, numbers, src) -> Measurements:
    for h in header:
        if h not in TIME_SERIES_COLUMNS:
            raise InputError(f"unknown column of a time series; allowed: {', '.join(TIME_SERIES_COLUMNS)}",
                             key=f"row {numbers[0]}, column {h}", source=src)
    for h in ("theta_deg", "psi_deg"):
        if h not in header:
            raise InputError(f"a time series (t_s, ...) needs a {h} column", key=f"row {numbers[0]}", source=src)
    data = _numbers(header, rows, numbers[1:], src)
    for h in header:
        bad = np.flatnonzero(~np.isfinite(data[h]))
        if bad.size:
            raise InputError("missing value; a time series has every sample",
                             key=f"row {numbers[1 + bad[0]]}, column {h}", source=src)
    t = data["t_s"]
    step = np.flatnonzero(np.diff(t) <= 0)
    if step.size:
        raise InputError("t_s does not increase here", key=f"row {numbers[2 + step[0]]}, column t_s", source=src)
    point = reduce_time_series(t, data["theta_deg"], data["psi_deg"], data.get("lift_N"), source=src)
    cols = {}
    for q, (v, s) in point.items():
        if q == "frequency_hz":
            continue
        cols[q] = np.array([v])
        if s is not None:
            cols[f"{q}_std"] = np.array([s])
    return _build(np.array([point["frequency_hz"][0]]), cols, src, "time_series", (numbers[1],))


def reduce_time_series(t_s, theta_deg, psi_deg, lift_N=None, *, source: str = "<time series>") -> dict:
    """One operating point from tracked angles: quantity -> (value, standard uncertainty or None).

    The drive frequency is 1 / the mean spacing of theta's upward crossings of its mean (linear
    interpolation between samples); the whole periods between the first and last crossing are
    kept. Per period: ``flap_amplitude_pp_deg`` = max - min of theta, ``rotation_max_deg`` = max
    |psi|, ``mean_lift_N`` = the trapezoidal mean of lift. The value is the mean over periods and
    its uncertainty the standard error of that mean (three or more periods; else None: the default
    uncertainty). Sample peaks fall short of the true peak by up to 1 - cos(pi f dt): sample
    densely (30 or more per period keeps that under 0.6 %).
    """
    t = np.asarray(t_s, float)
    th = np.asarray(theta_deg, float)
    x = th - th.mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if up.size < 2:
        raise InputError("needs at least one whole period of theta (two upward crossings of its mean)",
                         key="theta_deg", source=source)
    tc = t[up] - x[up] * (t[up + 1] - t[up]) / (x[up + 1] - x[up])
    periods = np.diff(tc)
    f = 1.0 / float(np.mean(periods))
    per = {"flap_amplitude_pp_deg": [], "rotation_max_deg": []}
    if lift_N is not None:
        per["mean_lift_N"] = []
    lift = None if lift_N is None else np.asarray(lift_N, float)
    for k, (a, b) in enumerate(zip(up[:-1], up[1:])):
        s = slice(a + 1, b + 1)
        per["flap_amplitude_pp_deg"].append(float(np.ptp(th[s])))
        per["rotation_max_deg"].append(float(np.max(np.abs(np.asarray(psi_deg, float)[s]))))
        if lift is not None:  # over exactly one period, from crossing to crossing
            t0, t1 = tc[k], tc[k + 1]
            ts = np.concatenate([[t0], t[a + 1:b + 1], [t1]])
            ls = np.interp(ts, t, lift)
            per["mean_lift_N"].append(float(np.trapezoid(ls, ts) / (t1 - t0)))
    n = periods.size
    out = {"frequency_hz": (f, float(np.std(1.0 / periods, ddof=1) / math.sqrt(n)) if n >= 3 else None)}
    for q, v in per.items():
        v = np.asarray(v)
        out[q] = (float(v.mean()), float(v.std(ddof=1) / math.sqrt(n)) if n >= 3 and v.std() > 0 else None)
    return out
