"""The study spec: which base design, which parameters over which ranges, what to compute.

A spec is TOML, validated like a design file (unknown keys and bad ranges raise
:class:`~flapmech.errors.InputError` naming the file and the key)::

    base = "default"                 # or a design TOML, relative to this file
    sampling = "grid"                # grid | lhs | sobol
    # points = 64                    # lhs, sobol: number of samples
    # seed = 0                       # lhs, sobol
    # batch_size = 16                # points per task (does not change the results)

    [fixed]                          # optional: design keys set on the base design
    "aero.n_strips" = 8

    [parameters]                     # dotted design keys; values SI or strings with units
    wing.span_m = {min = "100 mm", max = "160 mm", n = 7}          # grid
    springs.K_f1_Nm_per_rad = {min = 0.015, max = 0.03, n = 4, scale = "log"}
    # drive.amplitude_rad = {values = ["25 deg", "30 deg"]}      # grid, explicit values
    # lhs / sobol: {min = ..., max = ..., scale = "linear" | "log"}

    [compute]
    kind = "steady"                  # steady | peak
    frequency_hz = "9.2 Hz"          # steady: default the design's own drive.frequency_hz
    # peak: freq_min_hz, freq_max_hz, n_freq (the frequency response searched for its peak)

Parameter values are not range-checked against the design here: a point outside a field's
allowed range is an ``invalid_design`` point of the study, recorded with its reason. Samples are
seeded (the same spec gives the same points); Sobol points are balanced when ``points`` is a
power of two (other counts are allowed).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import warnings
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from flapmech.design import Design, default_design, design_from_dict, field_metadata, load_design
from flapmech.errors import InputError
from flapmech.files import read_toml
from flapmech.spec import TEXT, error_message
from flapmech.units import to_si

SAMPLINGS = ("grid", "lhs", "sobol")
COMPUTE_KINDS = ("steady", "peak")
TOP_KEYS = ("name", "base", "sampling", "points", "seed", "batch_size", "fixed", "parameters", "compute")
DEFAULT_BATCH_SIZE = 16


@dataclass(frozen=True)
class Parameter:
    """One varied design key (``section.field``), SI.

    ``values`` are the grid values (grid sampling); ``lo``/``hi`` the sampled interval
    (lhs/sobol), sampled uniformly in the value or, with ``scale="log"``, in its logarithm.
    """

    key: str
    unit: str
    integer: bool
    values: tuple[float, ...] = ()
    lo: float = math.nan
    hi: float = math.nan
    scale: str = "linear"

    def normalized(self) -> dict:
        if self.values:
            return dict(key=self.key, values=list(self.values))
        return dict(key=self.key, lo=self.lo, hi=self.hi, scale=self.scale)


@dataclass(frozen=True)
class Compute:
    """What each point computes: ``steady`` at ``frequency_hz`` (None: the point's design frequency)
    or ``peak``, the resonance peak of the frequency response on ``n_freq`` frequencies in
    [``freq_min_hz``, ``freq_max_hz``], followed by the steady state at the peak frequency."""

    kind: str = "steady"
    frequency_hz: float | None = None
    freq_min_hz: float | None = None
    freq_max_hz: float | None = None
    n_freq: int = 21

    def normalized(self) -> dict:
        if self.kind == "steady":
            return dict(kind=self.kind, frequency_hz=self.frequency_hz)
        return dict(kind=self.kind, freq_min_hz=self.freq_min_hz, freq_max_hz=self.freq_max_hz, n_freq=self.n_freq)


@dataclass(frozen=True)
class Study:
    """A validated study spec. Build it with :func:`load_study` or :func:`study_from_dict`."""

    base: Design
    parameters: tuple[Parameter, ...]
    sampling: str = "grid"
    compute: Compute = Compute()
    n_samples: int = 0
    seed: int = 0
    batch_size: int = DEFAULT_BATCH_SIZE
    name: str = "study"
    base_label: str = "default"
    text: str = ""
    source: str = "<study>"
    #: The top-level keys the spec left to their defaults (base, sampling, compute, batch_size).
    defaults_taken: tuple[str, ...] = ()

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(p.key for p in self.parameters)

    @property
    def is_grid(self) -> bool:
        return self.sampling == "grid"

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape (one axis per parameter) or ``(n_samples,)``."""
        if self.is_grid:
            return tuple(len(p.values) for p in self.parameters)
        return (self.n_samples,)

    @property
    def n_points(self) -> int:
        return int(np.prod(self.shape))

    def normalized(self) -> dict:
        """Everything that decides the results, in SI: what :attr:`spec_hash` is taken of.

        The base design enters by its full contents (a changed base file is a changed study);
        names, comments, formatting and ``batch_size`` do not.
        """
        base = self.base.to_dict()
        base.pop("name", None)
        d = dict(base=base, sampling=self.sampling, parameters=[p.normalized() for p in self.parameters],
                 compute=self.compute.normalized())
        if not self.is_grid:
            d.update(points=self.n_samples, seed=self.seed)
        return d

    @property
    def spec_hash(self) -> str:
        text = json.dumps(self.normalized(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def points(self) -> np.ndarray:
        """The parameter values of every point, shape (n_points, n_parameters), SI.

        Grid points are in C order over the parameters (the last varies fastest); a point's id
        is its row.
        """
        if self.is_grid:
            axes = [np.asarray(p.values, float) for p in self.parameters]
            mesh = np.meshgrid(*axes, indexing="ij")
            return np.column_stack([m.ravel() for m in mesh])
        from scipy.stats import qmc

        d = len(self.parameters)
        if self.sampling == "lhs":
            u = _engine(qmc.LatinHypercube, d, self.seed).random(self.n_samples)
        else:
            eng = _engine(qmc.Sobol, d, self.seed)
            with warnings.catch_warnings():
                # Sobol's balance needs a power of two; other counts are allowed (documented)
                warnings.simplefilter("ignore", UserWarning)
                u = eng.random(self.n_samples)
        cols = []
        for j, p in enumerate(self.parameters):
            if p.scale == "log":
                v = np.exp(math.log(p.lo) + u[:, j] * (math.log(p.hi) - math.log(p.lo)))
            else:
                v = p.lo + u[:, j] * (p.hi - p.lo)
            cols.append(np.round(v) if p.integer else v)
        return np.column_stack(cols)


def _engine(cls, d: int, seed: int):
    try:
        return cls(d=d, scramble=True, rng=seed)
    except TypeError:  # scipy < 1.15 names the seed ``seed``
        return cls(d=d, scramble=True, seed=seed)


def _field(key: str, source: str, where: str):
    """Field metadata of a dotted design key, or InputError keyed ``where.key`` in ``source``."""
    try:
        return field_metadata(key)
    except InputError as err:
        raise InputError(error_message(err), key=f"{where}.{key}", source=source) from None


def _flatten(table: dict, source: str, where: str, leaf) -> dict:
    """Dotted keys, written either quoted ("wing.span_m") or bare (wing.span_m, a nested table)."""
    out = {}
    for k, v in table.items():
        if isinstance(v, dict) and v and not leaf(v):
            for k2, v2 in v.items():
                out[f"{k}.{k2}"] = v2
        else:
            out[k] = v
    return out


def _number(value, unit: str, key: str, source: str) -> float:
    return to_si(value, unit or "1", key=key, source=source)


def _parameter(key: str, raw, sampling: str, source: str) -> Parameter:
    m = _field(key, source, "parameters")
    where = f"parameters.{key}"
    if m.get("choices"):
        raise InputError(f"only numeric keys can be varied; this one is {', '.join(map(repr, m['choices']))}",
                         key=where, source=source)
    if not isinstance(raw, dict):
        raise InputError("must be a table such as {min = ..., max = ..., n = ...}", key=where, source=source)
    allowed = ("min", "max", "n", "values", "scale") if sampling == "grid" else ("min", "max", "scale")
    for k in raw:
        if k not in allowed:
            hint = "; n and values are for grid sampling (sampled studies set points = N)" \
                if k in ("n", "values") else ""
            raise InputError(f"unknown key; allowed: {', '.join(allowed)}{hint}", key=f"{where}.{k}", source=source)
    unit, integer = m["unit"], bool(m["integer"])
    scale = raw.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise InputError(f"{scale!r} is not allowed; use 'linear' or 'log'", key=f"{where}.scale", source=source)
    if "values" in raw:
        if any(k in raw for k in ("min", "max", "n")):
            raise InputError("give either values or min, max and n", key=where, source=source)
        vals = raw["values"]
        if not isinstance(vals, list) or not vals:
            raise InputError("must be a non-empty list", key=f"{where}.values", source=source)
        v = [_number(x, unit, f"{where}.values", source) for x in vals]
        if len(set(v)) != len(v):
            raise InputError("values repeat", key=f"{where}.values", source=source)
        return Parameter(key, unit, integer, values=tuple(float(round(x)) if integer else x for x in v))
    for k in ("min", "max") + (("n",) if sampling == "grid" else ()):
        if k not in raw:
            raise InputError(f"missing {k}", key=where, source=source)
    lo = _number(raw["min"], unit, f"{where}.min", source)
    hi = _number(raw["max"], unit, f"{where}.max", source)
    if not lo < hi:
        raise InputError(f"needs min < max, got {lo:g} and {hi:g} {unit}".rstrip(), key=where, source=source)
    if scale == "log" and lo <= 0:
        raise InputError("a log scale needs min > 0", key=f"{where}.min", source=source)
    if sampling != "grid":
        return Parameter(key, unit, integer, lo=lo, hi=hi, scale=scale)
    n = raw["n"]
    if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= 100_000:
        raise InputError(f"{n!r} is out of range; allowed an integer in [2, 100000]", key=f"{where}.n",
                         source=source)
    if scale == "log":
        v = np.geomspace(lo, hi, n)
    else:
        v = np.linspace(lo, hi, n)
    if integer:
        v = np.round(v)
        if np.unique(v).size != v.size:
            raise InputError(f"{n} integer values do not fit in [{lo:g}, {hi:g}]", key=f"{where}.n", source=source)
    return Parameter(key, unit, integer, values=tuple(float(x) for x in v))


def apply_changes(base: Design, changes: dict) -> Design:
    """The base design with SI ``changes`` ({"section.field": value}) applied and validated.

    Raises :class:`InputError` keyed ``section.field`` when the result is not a valid design.
    Numbers for numeric fields (a study's points) replace the fields in the sections they change,
    which validates those sections and the checks across them, the same checks as the design's
    whole table; other changes, and a point those checks refuse, go through the whole table
    (:func:`~flapmech.design.design_from_dict`), whose error messages name the key.
    """
    if all(_numeric_field(key) and _is_number(v) for key, v in changes.items()):
        by_section: dict[str, dict] = {}
        for key, v in changes.items():
            sec, name = key.split(".")
            by_section.setdefault(sec, {})[name] = v
        try:
            design = dataclasses.replace(base, keys_from_file=None, **{
                sec: dataclasses.replace(getattr(base, sec), **fields_) for sec, fields_ in by_section.items()})
            design.validate(None)
            return design
        except InputError:
            pass  # the whole table's validation raises it with the section in its key
    d = base.to_dict()
    for key, v in changes.items():
        sec, name = key.split(".")
        d[sec][name] = v
    return design_from_dict(d)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@lru_cache(maxsize=None)
def _numeric_field(key: str) -> bool:
    """Whether ``key`` names a design field that takes a number (not a choice, a text or a list)."""
    try:
        m = field_metadata(key)
    except InputError:
        return False
    return not (m.get("choices") or m.get("multiple") or m["unit"] == TEXT)


def study_from_dict(data: dict, *, source: str = "<study>", text: str = "", base_dir: Path | None = None) -> Study:
    """Validate a parsed study spec. ``base_dir`` resolves a relative ``base`` path."""
    if not isinstance(data, dict):
        raise InputError("a study spec must be a table", source=source)
    for k in data:
        if k not in TOP_KEYS:
            raise InputError(f"unknown key; allowed: {', '.join(TOP_KEYS)}", key=k, source=source)
    name = data.get("name", Path(source).stem if source and not source.startswith("<") else "study")
    if not isinstance(name, str):
        raise InputError("must be a string", key="name", source=source)
    base_label = data.get("base", "default")
    if not isinstance(base_label, str):
        raise InputError('must be "default" or the path of a design TOML', key="base", source=source)
    if base_label == "default":
        base = default_design()
    else:
        p = Path(base_label)
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.exists():
            raise InputError(f"design file {str(p)!r} not found", key="base", source=source)
        base = load_design(p)

    fixed = data.get("fixed", {})
    if not isinstance(fixed, dict):
        raise InputError("must be a table of design keys", key="fixed", source=source)
    fixed = _flatten(fixed, source, "fixed", leaf=lambda v: False)
    changes = {}
    for key, v in fixed.items():
        m = _field(key, source, "fixed")
        changes[key] = v if m.get("choices") else _number(v, m["unit"], f"fixed.{key}", source)
    if changes:
        try:
            base = apply_changes(base, changes)
        except InputError as err:
            raise InputError(error_message(err), key=f"fixed.{err.key}" if err.key else "fixed",
                             source=source) from None

    sampling = data.get("sampling", "grid")
    if sampling not in SAMPLINGS:
        raise InputError(f"{sampling!r} is not allowed; use one of {', '.join(SAMPLINGS)}", key="sampling",
                         source=source)
    n_samples, seed = 0, 0
    if sampling == "grid":
        for k in ("points", "seed"):
            if k in data:
                raise InputError(f"{k} is for lhs/sobol sampling; a grid sets n per parameter", key=k, source=source)
    else:
        if "points" not in data:
            raise InputError(f"{sampling} sampling needs points = N", key="points", source=source)
        n_samples = data["points"]
        if isinstance(n_samples, bool) or not isinstance(n_samples, int) or not 1 <= n_samples <= 10_000_000:
            raise InputError(f"{n_samples!r} is out of range; allowed an integer in [1, 10000000]", key="points",
                             source=source)
        seed = data.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InputError(f"{seed!r} is not allowed; use an integer >= 0", key="seed", source=source)
    batch = data.get("batch_size", DEFAULT_BATCH_SIZE)
    if isinstance(batch, bool) or not isinstance(batch, int) or not 1 <= batch <= 100_000:
        raise InputError(f"{batch!r} is out of range; allowed an integer in [1, 100000]", key="batch_size",
                         source=source)

    raw_params = data.get("parameters")
    if not isinstance(raw_params, dict) or not raw_params:
        raise InputError("needs a [parameters] table with at least one design key", key="parameters", source=source)
    leaf = lambda v: any(k in v for k in ("min", "max", "n", "values", "scale"))  # noqa: E731
    flat = _flatten(raw_params, source, "parameters", leaf)
    if not flat:
        raise InputError("needs a [parameters] table with at least one design key", key="parameters", source=source)
    params = tuple(_parameter(k, v, sampling, source) for k, v in flat.items())
    for p in params:
        if p.key in changes:
            raise InputError("is both fixed and varied", key=f"parameters.{p.key}", source=source)

    compute = _compute(data.get("compute", {}), source)
    if compute.frequency_hz is not None and "drive.frequency_hz" in {p.key for p in params}:
        raise InputError("a varied drive.frequency_hz is the steady frequency; leave compute.frequency_hz out",
                         key="compute.frequency_hz", source=source)
    study = Study(base=base, parameters=params, sampling=sampling, compute=compute, n_samples=n_samples, seed=seed,
                  batch_size=batch, name=name, base_label=base_label, text=text, source=source,
                  defaults_taken=tuple(k for k in ("base", "sampling", "compute", "batch_size") if k not in data))
    if study.n_points > 10_000_000:
        raise InputError(f"{study.n_points} points; at most 10000000 in one study", key="parameters", source=source)
    return study


def _compute(raw, source: str) -> Compute:
    if not isinstance(raw, dict):
        raise InputError("must be a table", key="compute", source=source)
    kind = raw.get("kind", "steady")
    if kind not in COMPUTE_KINDS:
        raise InputError(f"{kind!r} is not allowed; use one of {', '.join(COMPUTE_KINDS)}", key="compute.kind",
                         source=source)
    allowed = ("kind", "frequency_hz") if kind == "steady" else ("kind", "freq_min_hz", "freq_max_hz", "n_freq")
    for k in raw:
        if k not in allowed:
            raise InputError(f"unknown key for kind {kind!r}; allowed: {', '.join(allowed)}", key=f"compute.{k}",
                             source=source)

    def freq(k):
        f = _number(raw[k], "Hz", f"compute.{k}", source)
        if not 0 < f <= 1000:
            raise InputError(f"{f:g} Hz is out of range; allowed (0, 1000] Hz", key=f"compute.{k}", source=source)
        return f

    if kind == "steady":
        return Compute(kind, frequency_hz=freq("frequency_hz") if "frequency_hz" in raw else None)
    for k in ("freq_min_hz", "freq_max_hz"):
        if k not in raw:
            raise InputError(f"peak needs {k}", key="compute", source=source)
    lo, hi = freq("freq_min_hz"), freq("freq_max_hz")
    if not lo < hi:
        raise InputError(f"needs freq_min_hz < freq_max_hz, got {lo:g} and {hi:g} Hz", key="compute.freq_min_hz",
                         source=source)
    n = raw.get("n_freq", 21)
    if isinstance(n, bool) or not isinstance(n, int) or not 3 <= n <= 10_000:
        raise InputError(f"{n!r} is out of range; allowed an integer in [3, 10000]", key="compute.n_freq",
                         source=source)
    return Compute(kind, freq_min_hz=lo, freq_max_hz=hi, n_freq=n)


def load_study(path) -> Study:
    """Read and validate a study spec TOML file (see the module docstring)."""
    p = Path(path)
    data, text = read_toml(p, "a study spec TOML file")
    return study_from_dict(data, source=str(p), text=text, base_dir=p.resolve().parent)
