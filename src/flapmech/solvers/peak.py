"""The resonance peak: the largest steady flapping amplitude over drive frequency.

:func:`bounded_peak` is the one search: scipy's bounded Brent (``minimize_scalar(method="bounded")``,
golden sections and parabolic steps) on minus the amplitude, the caller's ``amplitude(x)``
solving the periodic orbit at each abscissa, warm-started as it sees fit. :func:`refine_peak`
runs it on steady states (``solvers/shooting.py``) started from the nearest frequency already
solved, round an operating point (the design optimizer's peak); the frequency response
(``solvers/continuation.py``) runs it on its own natural-continuation solves between the
neighbours of its largest sampled amplitude, each started from a quadratic in frequency through
the three points solved nearest it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from flapmech.design import Design
from flapmech.dynamics.model import Oscillator
from flapmech.solvers.shooting import Shooting, steady_state

TWO_PI = 2.0 * math.pi


def bounded_peak(amplitude: Callable[[float], float], lo: float, hi: float, *, xatol: float,
                 maxiter: int) -> tuple[float, float]:
    """The abscissa in [lo, hi] of the largest ``amplitude`` found, and that amplitude.

    ``amplitude(x)`` is the value to maximise (0 where the solve there failed); ``xatol``: the
    absolute tolerance on x; ``maxiter``: evaluations at most. The search evaluates
    ``amplitude`` only inside the bounds and returns the best point it evaluated.
    """
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(lambda x: -amplitude(x), bounds=(lo, hi), method="bounded",
                          options={"xatol": xatol, "maxiter": maxiter})
    return float(res.x), float(-res.fun)


def response_peak(points, fold_frequencies_hz, f_ref: float, solve, rtol: float) -> tuple[float, float]:
    """The largest amplitude on a stable branch of a sampled frequency response, and its frequency.

    ``points``: the curve in arclength order (``solvers/response_curve.ResponsePoint``: lambda =
    f / ``f_ref``, ``info`` with ``frequency_hz``, ``amplitude_deg`` and the Floquet modulus
    ``mu``); ``fold_frequencies_hz``: its folds (Hz). :func:`bounded_peak` searches lambda between
    the neighbours (along the curve) of the largest stable sampled amplitude -- only on the peak's
    side of a fold beside it, up to the turning point -- to ``rtol`` in frequency. Each solve
    ``solve(lam, near)`` is given the (up to) three stable points solved nearest lam, the nearest
    last, to start from the polynomial through them: the sampled neighbours first, then the
    search's own points. Returns (Hz, deg); NaN without a stable point.
    """
    stable = [q.info["mu"] < 1.0 and q.symmetric for q in points]
    amp = np.array([q.info["amplitude_deg"] if s else -np.inf for q, s in zip(points, stable)])
    if amp.size == 0 or not np.isfinite(amp.max()):
        return float("nan"), float("nan")
    k = int(np.argmax(amp))
    pk = points[k]
    best = (float(pk.info["frequency_hz"]), float(pk.info["amplitude_deg"]))
    if k == 0 or k == len(points) - 1:
        return best
    f_k = pk.lam
    lo, hi = points[k - 1].lam, points[k + 1].lam
    if hi <= f_k:
        hi = max([f_k] + [lf / f_ref for lf in fold_frequencies_hz if f_k < lf / f_ref < f_k * 1.05])
    if lo >= f_k:
        lo = min([f_k] + [lf / f_ref for lf in fold_frequencies_hz if f_k * 0.95 < lf / f_ref < f_k])
    if not lo < hi:
        return best
    # a neighbour past a fold lies on the unstable branch, and one of another section phase in
    # other coordinates: neither may enter the polynomial
    solved = [points[j] for j in (k - 1, k, k + 1) if stable[j] and points[j].phase == pk.phase]

    def amplitude(lam):
        near = sorted(solved, key=lambda q: abs(q.lam - lam))[:3][::-1]
        q = solve(lam, near)
        if q is None or q.info["mu"] >= 1.0:
            return 0.0
        solved.append(q)
        return q.info["amplitude_deg"]

    lam_pk, a = bounded_peak(amplitude, lo, hi, xatol=rtol * f_k * 0.5, maxiter=40)
    return (float(lam_pk * f_ref), float(a)) if a > best[1] else best


@dataclass(frozen=True)
class Peak:
    """The amplitude peak near the crank speed, by a bounded scalar search over frequency."""

    frequency_hz: float
    amplitude_deg: float
    offset: float  # f_peak / f_crank - 1
    solves: int
    at_edge: bool  # the largest amplitude lay at an end of the searched range


def refine_peak(design: Design, crank_speed_hz: float, warm_state, *, width: float = 0.06,
                xtol: float = 2e-4, method: Shooting | None = None) -> Peak:
    """Maximise the steady amplitude over f in crank_speed (1 +- width) (:func:`bounded_peak`).

    ``warm_state`` is a (phase, y0) of an orbit near the crank speed (phase in rad of the drive,
    y0 the section state in rad and rad/s); each solve starts from the nearest frequency already
    solved, and afresh where that fails. ``xtol``: the tolerance on f relative to the crank speed.
    """
    method = method or Shooting(max_periods=1)
    osc = Oscillator.from_design(design)
    known = {}  # f -> (phase, y0)
    known[crank_speed_hz] = warm_state
    n = [0]

    def amp(f):
        near = min(known, key=lambda g: abs(g - f))
        phase, y0 = known[near]
        ss = steady_state(design, f, method=method, oscillator=osc, initial=(phase / (TWO_PI * f), y0))
        n[0] += 1
        if not ss.converged:
            ss = steady_state(design, f, method=method, oscillator=osc)
            n[0] += 1
        if not ss.converged:
            return 0.0
        known[f] = ((TWO_PI * f * ss.section_time_s) % TWO_PI, np.asarray(ss.section_state, float))
        return ss.flap_amplitude_deg

    lo, hi = crank_speed_hz * (1 - width), crank_speed_hz * (1 + width)
    f_pk, a_pk = bounded_peak(amp, lo, hi, xatol=xtol * crank_speed_hz, maxiter=30)
    edge = min(f_pk - lo, hi - f_pk) < 3 * xtol * crank_speed_hz
    return Peak(f_pk, a_pk, f_pk / crank_speed_hz - 1.0, n[0], bool(edge))
