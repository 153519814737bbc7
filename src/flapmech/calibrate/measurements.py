"""Measurements of a built wing: one operating point per row, read from CSV and validated.

Two forms, told apart by the header:

- **operating points**: a ``frequency_hz`` column and one column per measured quantity
  (:data:`QUANTITIES`; units in the name), each optionally with a ``<name>_std`` column, its
  standard uncertainty in the same unit. An empty cell is a quantity not measured at that
  frequency. Lines starting with ``#`` are comments (provenance, conditions).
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

#: Quantities that need the drive train (a vehicle file); read, then refused by the fit.
DRIVE_TRAIN_QUANTITIES = ("electrical_power_W", "supply_voltage_V")

#: Standard uncertainty taken where a quantity has no ``_std`` column, relative to its value.
DEFAULT_RELATIVE_STD = 0.03

TIME_SERIES_COLUMNS = ("t_s", "theta_deg", "psi_deg", "lift_N")


@dataclass(frozen=True)
class Measurements:
    """Measured operating points, sorted by frequency (SI but angles in deg, as the columns name them).

    ``values[q]`` and ``std[q]`` are arrays over the points (NaN: not measured there);
    ``std_given[q]`` says whether the file gave the uncertainty (False: :data:`DEFAULT_RELATIVE_STD`
    of the value was taken). ``source`` is the file; ``form`` ``"points"`` or ``"time_series"``.
    """

    frequency_hz: np.ndarray
    values: dict
    std: dict
    std_given: dict
    source: str = "<measurements>"
    form: str = "points"
    rows: tuple = field(default=())  # the file's row of each point (spreadsheet numbering)

    @property
    def quantities(self) -> tuple[str, ...]:
        return tuple(self.values)

    @property
    def n_values(self) -> int:
        """Measured values in all (the residuals of a fit)."""
        return int(sum(np.isfinite(v).sum() for v in self.values.values()))


def measurements_from_table(frequency_hz, values: dict, std: dict | None = None, *,
                            source: str = "<measurements>") -> Measurements:
    """Measurements from arrays (e.g. synthetic data): ``values`` quantity -> array over frequencies,
    ``std`` quantity -> array (missing: :data:`DEFAULT_RELATIVE_STD` of the value)."""
    f = np.asarray(frequency_hz, float)
    std = std or {}
    cols = {}
    for q, v in values.items():
        _check_quantity(q, source, None)
        cols[q] = np.asarray(v, float)
        if cols[q].shape != f.shape:
            raise InputError(f"has {cols[q].size} values for {f.size} frequencies", key=q, source=source)
        if q in std:
            cols[f"{q}_std"] = np.asarray(std[q], float)
    return _build(f, cols, source, "points", tuple(range(2, f.size + 2)))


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
    for h in header:
        _check_column(h, src, numbers[0])
    if "frequency_hz" not in header:
        raise InputError("no frequency_hz column; each row is one operating point at its drive frequency",
                         key=f"row {numbers[0]}", source=src)
    data = _numbers(header, rows[1:], numbers[1:], src)
    f = data["frequency_hz"]
    for i, v in enumerate(f):
        where = f"row {numbers[i + 1]}, column frequency_hz"
        if not math.isfinite(v):
            raise InputError("missing frequency; every row needs its drive frequency", key=where, source=src)
        if not 0 < v <= 1000:
            raise InputError(f"{v:g} Hz is out of range; allowed (0, 1000] Hz", key=where, source=src)
        if np.any(f[:i] == v):
            first = numbers[1 + int(np.flatnonzero(f[:i] == v)[0])]
            raise InputError(f"duplicate frequency {v:g} Hz (also row {first}); give one row per frequency",
                             key=where, source=src)
    cols = {h: data[h] for h in header if h != "frequency_hz"}
    return _build(f, cols, src, "points", tuple(numbers[1:]))


def _check_quantity(name: str, src: str, where: str | None) -> None:
    if name in QUANTITIES or name in DRIVE_TRAIN_QUANTITIES:
        return
    allowed = ", ".join(("frequency_hz",) + tuple(QUANTITIES) + DRIVE_TRAIN_QUANTITIES)
    raise InputError(f"unknown column; allowed: {allowed}, each optionally with <name>_std",
                     key=where or name, source=src)


def _check_column(h: str, src: str, row: int) -> None:
    if h == "frequency_hz":
        return
    base = h[:-4] if h.endswith("_std") else h
    _check_quantity(base, src, f"row {row}, column {h}")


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


def _build(f, cols: dict, src: str, form: str, rows: tuple) -> Measurements:
    """Sort by frequency, check the uncertainties, take the default where none is given."""
    order = np.argsort(f, kind="stable")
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
    return Measurements(np.asarray(f, float)[order], values, std, given, src, form, rows_sorted)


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
