"""Units at the edges: parse ``"150 mm"`` / ``"30 deg"`` into SI floats.

Inside flapmech every number is an SI float (angles in rad). Pint is imported lazily
so that the numeric core does not pay for it.
"""

from __future__ import annotations

import math
from functools import lru_cache

from flapmech.errors import InputError


@lru_cache(maxsize=1)
def _registry():
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    ureg.define("gf = gram_force")
    return ureg


def to_si(value, unit: str, *, key: str | None = None, source: str | None = None) -> float:
    """Convert ``value`` (a number, already SI, or a string with units) to SI ``unit``.

    Parameters
    ----------
    value : float, int or str
        A bare number is taken as already in ``unit``'s SI base; a string such as
        ``"150 mm"`` is parsed with pint and converted.
    unit : str
        Target unit in pint syntax (``"m"``, ``"rad"``, ``"kg*m**2"``, ``"N*m/rad**3"``).
        ``"1"`` means dimensionless.
    """
    if isinstance(value, bool):
        raise InputError(f"must be a number or a quantity in {unit}, got {value!r}", key=key, source=source)
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise InputError(f"must be a number or a quantity in {unit}, got {value!r}", key=key, source=source)
    text = value.strip()
    try:
        return float(text)
    except ValueError:
        pass
    ureg = _registry()
    import pint

    try:
        q = ureg.Quantity(text)
    except Exception:  # noqa: BLE001 -- pint's parser raises many kinds (TokenError, AssertionError, ...)
        raise InputError(f"cannot read {value!r} as a quantity in {unit}", key=key, source=source) from None
    target = ureg.Unit(unit) if unit != "1" else ureg.dimensionless
    try:
        # radians are dimensionless in pint; "deg" -> rad works through to()
        x = float(q.to(target).magnitude)
    except pint.errors.DimensionalityError:
        expected = "a dimensionless number" if unit == "1" else f"a quantity in {unit}"
        raise InputError(f"{value!r} has the wrong unit; expected {expected}", key=key, source=source) from None
    except Exception:  # noqa: BLE001 -- a magnitude that is not a real number ("1j m"), an overflow
        raise InputError(f"cannot read {value!r} as a quantity in {unit}", key=key, source=source) from None
    if not math.isfinite(x):
        raise InputError(f"{value!r} is not a finite number", key=key, source=source)
    return x
