"""The one bracketing root finder (flapmech/roots.py): Illinois regula falsi.

Wallis's cubic x^3 - 2x - 5 (the equation Newton's method was first shown on; root
2.0945514815423265, e.g. Dahlquist & Bjorck, Numerical Methods, 1974) is convex on [2, 3], the
case where plain false position keeps one end for ever and converges linearly: the Illinois
halving must shrink the bracket from both sides.
"""

import math

import pytest

from flapmech.roots import illinois

ROOT = 2.0945514815423265


def wallis(x, near):
    return x ** 3 - 2 * x - 5, x


def test_wallis_cubic_converges_superlinearly_where_plain_false_position_crawls():
    evals, ok = illinois(wallis, 2.0, wallis(2.0, None)[0], 3.0, wallis(3.0, None)[0], ftol=1e-12)
    assert ok and abs(evals[-1][0] - ROOT) < 1e-12
    assert len(evals) <= 10
    # plain regula falsi on the same bracket: the end at 3 is never replaced
    a, b, fa, fb, n = 2.0, 3.0, -1.0, 16.0, 0
    while n < 200:
        x = (a * fb - b * fa) / (fb - fa)
        n += 1
        f = x ** 3 - 2 * x - 5
        if abs(f) <= 1e-12:
            break
        a, fa = x, f
    assert n > 3 * len(evals)


def test_near_is_the_payload_of_the_nearer_end_and_a_failed_evaluation_stops():
    seen = []

    def f(x, near):
        seen.append(near)
        return (math.tan(x) - 1.0, ("at", x)) if len(seen) < 3 else None

    evals, ok = illinois(f, 0.0, -1.0, 1.2, math.tan(1.2) - 1.0, payload_a="a", payload_b=None)
    assert not ok and len(evals) == 2
    assert seen[0] == "a"  # the only end with a payload
    assert seen[1] == ("at", evals[0][0])  # the point just evaluated replaced end a (b has no payload)


def test_bracket_tolerance_and_bad_brackets():
    evals, ok = illinois(wallis, 2.0, -1.0, 3.0, 16.0, xrtol=0.5)
    assert ok and len(evals) == 1  # the bracket [2, 3] is already within 0.5 * 3
    assert illinois(wallis, 2.0, 0.0, 3.0, 16.0) == ([], True)
    with pytest.raises(ValueError, match="not a bracket"):
        illinois(wallis, 3.0, 16.0, 4.0, 51.0)
