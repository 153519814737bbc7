"""Fields that declare their unit, range and meaning once: the input files' shared machinery.

Design files (:mod:`flapmech.design`) and mission files (:mod:`flapmech.optimize.mission`) are
frozen dataclasses whose sections subclass :class:`Section`. Every field is made by
:func:`spec`, which stores its SI unit, allowed range, choices and meaning in the field's
metadata; from there one piece of code validates a value (:func:`check_value`), converts a file's
table to a section (:func:`section_from_dict`), writes a value back as TOML (:func:`toml_value`)
and documents the fields (:func:`field_table`). A bad value gets one line naming the key and
the allowed range.

>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class Drive(Section):
...     amplitude_rad: float = spec("rad", 0, 1.6, lo_open=True, default=0.5, doc="Phi_o", toml_unit="deg")
>>> section_from_dict(Drive, {"amplitude_rad": "30 deg"}, "drive").amplitude_rad    # doctest: +ELLIPSIS
0.5235...
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import field, fields
from typing import Any

from flapmech.errors import InputError
from flapmech.units import to_si

#: Unit marker of a free string field (e.g. a motor preset name or file).
TEXT = "text"


def spec(unit: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
         hi_open: bool = False, default: Any = dataclasses.MISSING, doc: str = "", choices=None,
         integer: bool = False, toml_unit: str | None = None, multiple: bool = False):
    """A dataclass field carrying its unit, range and documentation.

    Parameters
    ----------
    unit : str
        SI unit of the value inside (a pint expression; ``"1"`` or ``""`` dimensionless, ``TEXT``
        a free string).
    lo, hi : float, optional
        Allowed range (None: unbounded); ``lo_open`` / ``hi_open`` exclude the end itself.
    default : optional
        The field's default; ``None`` makes the field optional (left out of files when unset).
    doc : str
        One-line meaning, written beside the key in TOML files and in the CLI reference.
    choices : tuple of str, optional
        The allowed strings of a choice field (then ``unit`` is ignored).
    integer : bool
        The value must be a whole number (stored as int).
    toml_unit : str, optional
        The unit a TOML file shows the value in (``"mm"``, ``"deg"``); default the SI number.
    multiple : bool
        With ``choices``: the value is a list of distinct choices (stored as a tuple).
    """
    meta = dict(unit=unit, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, doc=doc,
                choices=choices, integer=integer, toml_unit=toml_unit, multiple=multiple)
    if default is dataclasses.MISSING:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def range_text(meta) -> str:
    """What a field allows, as the error messages say it: ``(0, 2] m``, ``one of 'a', 'b'``."""
    if meta.get("choices"):
        what = "a list of distinct" if meta.get("multiple") else "one of"
        return f"{what} " + ", ".join(repr(c) for c in meta["choices"])
    if meta["unit"] == TEXT:
        return "a non-empty string"
    lo, hi = meta["lo"], meta["hi"]
    lb = "(" if meta["lo_open"] else "["
    hb = ")" if meta["hi_open"] else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    unit = "" if meta["unit"] in ("1", "") else f" {meta['unit']}"
    return f"{lb}{lo_s}, {hi_s}{hb}{unit}"


def check_value(value, meta, key: str):
    """``value`` checked against a field's metadata ``meta``: the number (int if ``integer``) or string.

    Raises :class:`InputError` naming ``key`` and the allowed range or choices.
    """
    if meta["unit"] == TEXT:
        if not isinstance(value, str) or not value.strip():
            raise InputError(f"must be a non-empty string, got {value!r}", key=key)
        return value
    if meta.get("multiple"):
        items = [value] if isinstance(value, str) else value
        if (not isinstance(items, (list, tuple)) or len(set(items)) != len(items)
                or any(not isinstance(v, str) or v not in meta["choices"] for v in items)):
            raise InputError(f"{value!r} is not allowed; use {range_text(meta)}", key=key)
        return tuple(items)
    if meta.get("choices"):
        if value not in meta["choices"]:
            raise InputError(f"{value!r} is not allowed; use {range_text(meta)}", key=key)
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"must be a number ({range_text(meta)}), got {value!r}", key=key)
    x = float(value)
    bad = not math.isfinite(x)
    if meta["lo"] is not None and (x < meta["lo"] or (meta["lo_open"] and x == meta["lo"])):
        bad = True
    if meta["hi"] is not None and (x > meta["hi"] or (meta["hi_open"] and x == meta["hi"])):
        bad = True
    if meta.get("integer") and not bad and x != int(x):
        bad = True
    if bad:
        raise InputError(f"{value:g} is out of range; allowed {range_text(meta)}", key=key)
    return int(x) if meta.get("integer") else x


class Section:
    """Base of every file section: each field checked by :func:`check_value` on construction.

    A field whose default is ``None`` is optional and may stay ``None``.
    """

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.default is None:
                continue
            object.__setattr__(self, f.name, check_value(v, f.metadata, f.name))


def error_message(err: InputError) -> str:
    """The message of an InputError without its ``source: key:`` prefix."""
    return err.message


def check_keys(cls, data: dict, section: str, source: str | None = None) -> None:
    """Refuse a key of ``data`` that is not a field of ``cls`` (the message lists the allowed ones)."""
    allowed = {f.name for f in fields(cls)}
    for k in data:
        if k not in allowed:
            raise InputError(f"unknown key; allowed keys in [{section}]: {', '.join(sorted(allowed))}",
                             key=f"{section}.{k}", source=source)


def file_keys(data: dict, sections) -> frozenset:
    """The dotted keys (``section.key``) that a parsed file gives for the ``sections`` named
    (its values are validated elsewhere); a table that is not one is skipped here."""
    keys = set()
    for sec in sections:
        table = data.get(sec)
        if isinstance(table, dict):
            keys.update(f"{sec}.{k}" for k in table)
    return frozenset(keys)


def replace_sections(obj, sections, changes: dict, special=None):
    """A copy of a file object (design, mission) with ``name``, whole sections or some of a
    section's fields changed (a dict of them, checked against the section's fields).
    ``special`` maps further keys to a function (obj, value) -> the new value of that key.
    """
    special = special or {}
    out = {}
    for key, val in changes.items():
        if key in special:
            out[key] = special[key](obj, val)
        elif key == "name":
            out[key] = val
        elif key in sections:
            if isinstance(val, dict):
                cur = getattr(obj, key)
                check_keys(type(cur), val, key)
                val = dataclasses.replace(cur, **val)
            out[key] = val
        else:
            raise InputError(f"unknown section; allowed: name, {', '.join([*sections, *special])}", key=key)
    return dataclasses.replace(obj, **out)


def section_from_dict(cls, raw, section: str, source: str | None = None):
    """A validated ``cls`` from a file's table ``raw`` (numbers SI, or strings with units).

    Errors are :class:`InputError` naming ``source`` and ``section.key``.
    """
    if not isinstance(raw, dict):
        raise InputError("must be a table", key=section, source=source)
    check_keys(cls, raw, section, source)
    vals = {}
    for f in fields(cls):
        if f.name not in raw:
            continue
        m, v, key = f.metadata, raw[f.name], f"{section}.{f.name}"
        if m.get("multiple"):
            vals[f.name] = v  # a list: checked by the section's check_value
        elif m["unit"] == TEXT or m.get("choices"):
            if not isinstance(v, str):
                raise InputError(f"must be {range_text(m)}", key=key, source=source)
            vals[f.name] = v
        else:
            vals[f.name] = to_si(v, m["unit"] or "1", key=key, source=source)
    try:
        return cls(**vals)
    except InputError as err:
        raise InputError(error_message(err), key=f"{section}.{err.key}" if err.key else section,
                         source=source) from None


def to_display(value_si: float, unit_si: str, unit: str) -> float:
    """Convert an SI value to ``unit`` (e.g. rad -> deg) for printing."""
    from flapmech.units import _registry

    ureg = _registry()
    return float(ureg.Quantity(value_si, unit_si).to(unit).magnitude)


_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def toml_string(text: str) -> str:
    """``text`` as a TOML basic string: quotes, backslashes and control characters escaped."""
    out = []
    for ch in text:
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(value, meta) -> str:
    """``value`` as TOML text that :func:`section_from_dict` reads back to the same value.

    Strings quoted, integers as integers, values with a ``toml_unit`` as ``"30 deg"`` (when that
    reads back to the same float; otherwise the SI number), other numbers as their SI repr.
    """
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(toml_string(v) for v in value) + "]"
    if meta.get("integer"):
        return str(int(value))
    tu = meta.get("toml_unit")
    value = float(value)
    if not math.isfinite(value):
        return repr(value)
    shown = to_display(value, meta["unit"], tu) if tu else value
    tidy = f"{shown:.12g} {tu}" if tu else None
    if tu and to_si(tidy, meta["unit"] or "1") == value:  # the file reads back to the same float
        return f'"{tidy}"'
    if float(f"{value:.12g}") == value:
        return repr(value)  # SI, exact and short
    # a short decimal but for the rounding of the arithmetic that made it: written short
    if tu and _float_noise(to_si(tidy, meta["unit"] or "1"), value):
        return f'"{tidy}"'
    if _float_noise(float(f"{value:.12g}"), value):
        return repr(float(f"{value:.12g}"))
    if tu and to_si(f"{shown!r} {tu}", meta["unit"] or "1") == value:
        return f'"{shown!r} {tu}"'
    return repr(value)  # SI, exact


def _float_noise(tidy: float, value: float) -> bool:
    """Whether ``value`` is ``tidy`` but for the rounding of a few floating-point operations
    (0.15999999999999998 m for 160 mm): within 16 units in the last place. Such a value is written
    tidy; any other keeps every digit, so a written file reads back to the value it holds."""
    return abs(tidy - value) <= 16 * math.ulp(value)


def section_toml(obj, section: str) -> list[str]:
    """The lines ``[section]`` and ``key = value  # doc`` of a section instance (``None`` fields left out)."""
    lines = [f"[{section}]"]
    for f in fields(obj):
        v = getattr(obj, f.name)
        if v is None:
            continue
        doc = f.metadata.get("doc", "")
        lines.append(f"{f.name} = {toml_value(v, f.metadata)}" + (f"  # {doc}" if doc else ""))
    return lines


def field_table(cls) -> list[dict]:
    """Documentation of every field of a section class: name, unit, allowed range, default, meaning."""
    out = []
    for f in fields(cls):
        m = f.metadata
        default = None if f.default is dataclasses.MISSING else f.default
        out.append(dict(name=f.name, unit=m["unit"], allowed=range_text(m), default=default, doc=m["doc"]))
    return out
