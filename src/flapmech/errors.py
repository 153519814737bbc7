"""Exceptions that the command line turns into one-line messages.

``InputError`` (exit status 2): the user asked for something invalid (a bad design file,
an out-of-range value, a negative frequency). Its message is one line that names the
source (file), the key and the allowed range.

``ConvergenceError`` (exit status 1): a solver did not converge; the message says what to try.
"""

from __future__ import annotations


class FlapmechError(Exception):
    """Base class of every error flapmech raises on purpose."""


def one_line(text) -> str:
    """``text`` on one line: characters that are not printable (a newline in a key, an escape
    character in a file name) shown as Python escapes."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


class InputError(FlapmechError, ValueError):
    """Invalid user input. ``str(err)`` is one line naming the file, the key and what is allowed.

    ``source`` and ``key`` keep what was given (for re-keying); the message shows them, and the
    text, with unprintable characters escaped.
    """

    def __init__(self, message: str, *, source: str | None = None, key: str | None = None):
        self.source = source
        self.key = key
        parts = []
        if source:
            parts.append(one_line(source))
        if key:
            parts.append(one_line(key))
        prefix = ": ".join(parts)
        message = one_line(message)
        self.message = message  # without the prefix (flapmech.spec.error_message)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class ConvergenceError(FlapmechError, RuntimeError):
    """A solver failed to converge."""


def check_range(value: float, name: str, lo: float | None = None, hi: float | None = None,
                *, lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """Return ``float(value)`` or raise ``InputError`` naming ``name`` and the allowed range.

    NaN and infinities are always refused.
    """
    import math

    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"must be a number, got {value!r}", key=name) from None
    lo_b = "(" if lo_open else "["
    hi_b = ")" if hi_open else "]"
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    rng = f"{lo_b}{lo_s}, {hi_s}{hi_b}"
    u = f" {unit}" if unit else ""
    bad = not math.isfinite(x)
    if lo is not None and (x < lo or (lo_open and x == lo)):
        bad = True
    if hi is not None and (x > hi or (hi_open and x == hi)):
        bad = True
    if bad:
        raise InputError(f"{x:g}{u} is out of range; allowed {rng}{u}", key=name)
    return x
