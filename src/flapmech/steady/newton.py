"""The one periodic-orbit Newton of flapmech, over a period-map interface.

A periodic orbit is a zero of a shooting residual F(z) (z: scaled unknowns at a section; F the
scaled difference between where the map takes z and where it should come back). A *period map*
is a callable ``evaluate(z, with_jacobian, fine)`` returning a :class:`MapEvaluation` (F, dF/dz
from the variational equations when asked, and whatever the caller wants back), or ``None`` where
the integration failed. ``fine`` asks for the final integration accuracy (False: the coarse one of
the first iterations). The wing's half- and whole-period shooting (``steady/shooting.py``) and the
drive train (``actuator/drivetrain/solve.py``) are period maps; the voltage continuation corrects
with the same Newton on the map bordered by the arclength condition.

The iteration (:func:`newton`): Newton steps capped to ``max_step`` in the max norm (near the
orbit the lock sequence holds; far from it, it need not), optionally halved while the residual
does not decrease (``backtrack``), a stall test, a coarse-to-fine accuracy schedule, and -- once
the iteration is quadratic -- a last iterate integrated without variational equations when it is
predicted (r_next ~ C r^2, C from the last two residuals) to meet the tolerance; its Jacobian is
then the previous iterate's, within 100 tol of the orbit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True)
class Newton:
    """Settings of the periodic-orbit Newton (an immutable strategy object).

    tol : tolerance on max |F| (the map's own scaling).  max_iter : iterations at most.
    max_step : longest step, max norm in z.  backtrack : halve a step (up to 4 times) whose
    residual does not decrease or whose integration fails.  coarse_until : residual below which
    the map is integrated at its fine accuracy (0: always fine).  skip_last_variational : the
    prediction trick of the module docstring.  reuse_below : below this residual the next
    iterate is integrated without variational equations and keeps the Jacobian (a chord step; 0:
    never).  radius : stop when an iterate is farther than this from z0 (2-norm: a corrector that
    leaves its predictor's neighbourhood).
    """

    tol: float = 1e-6
    max_iter: int = 25
    max_step: float = 0.5
    backtrack: bool = False
    coarse_until: float = 0.1
    skip_last_variational: bool = True
    reuse_below: float = 0.0
    radius: float = float("inf")


@dataclass
class MapEvaluation:
    """F(z), dF/dz (None when not asked for) and the caller's payload (e.g. the trajectory)."""

    F: np.ndarray
    J: np.ndarray | None
    payload: Any = None


@dataclass
class NewtonResult:
    """Where the iteration ended: z, the evaluation there, the last Jacobian, status."""

    z: np.ndarray
    evaluation: MapEvaluation | None
    jacobian: np.ndarray | None
    converged: bool
    residual: float
    iterations: int
    message: str
    evaluations: int


def _solve(J, F):
    try:
        dz = -np.linalg.solve(J, F)
    except np.linalg.LinAlgError:
        dz = -np.linalg.lstsq(J, F, rcond=None)[0]
    return dz


def newton(evaluate: Callable[[np.ndarray, bool, bool], MapEvaluation | None], z0, method: Newton = Newton(),
           fine_from_start: bool = False) -> NewtonResult:
    """Newton's method on the period map ``evaluate`` from ``z0``; see the module docstring."""
    z0 = np.array(z0, dtype=float)
    z = z0.copy()
    fine = fine_from_start or method.coarse_until <= 0.0
    with_var = True
    hist: list[float] = []
    J_last = None
    ev = None
    n_eval = 0
    msg = "converged"
    converged = False
    it = 0
    z_prev = dz_prev = None
    lam = 1.0
    fine_prev = fine
    for it in range(1, method.max_iter + 1):
        ev = evaluate(z, with_var, fine)
        n_eval += 1
        res = float(np.max(np.abs(ev.F))) if ev is not None else float("inf")
        # a residual is compared only with one of the same integration accuracy
        worse = ev is None or (bool(hist) and res > hist[-1] and fine == fine_prev)
        if method.backtrack and z_prev is not None and worse and lam > 1.0 / 16.0:
            lam *= 0.5  # the full step overshot: halve it from the last iterate
            z = z_prev + lam * dz_prev
            with_var = True
            continue
        if ev is None:
            msg = "the integration of the period map failed"
            break
        hist.append(res)
        fine_prev = fine
        if ev.J is not None:
            J_last = ev.J
        if res <= method.tol and fine:
            converged = True
            break
        if len(hist) > 8 and res > 0.5 * min(hist[:-5]):
            msg = f"Newton stalled at residual {res:.2e} (no fixed point of the period map nearby)"
            break
        if ev.J is None:  # predicted to converge but did not: this iterate needs its own Jacobian
            ev = evaluate(z, True, fine)
            n_eval += 1
            if ev is None:
                msg = "the integration of the period map failed"
                break
            J_last = ev.J
        dz = _solve(J_last, ev.F)
        if not np.all(np.isfinite(dz)):
            msg = "the Newton step is not finite (singular Jacobian)"
            break
        step = float(np.max(np.abs(dz)))
        if step > method.max_step:  # keep Newton in the neighbourhood where the lock sequence holds
            dz *= method.max_step / step
        z_prev, dz_prev, lam = z, dz, 1.0
        z = z + dz
        if np.linalg.norm(z - z0) > method.radius:
            msg = "the iterate left the neighbourhood of the start"
            break
        coarse = not fine
        if res < method.coarse_until:
            fine = True
        with_var = True
        if (method.skip_last_variational and not coarse and len(hist) >= 2 and step < method.max_step
                and res < 100.0 * method.tol):
            C = res / max(hist[-2], 1e-300) ** 2
            with_var = C * res * res > 0.1 * method.tol
        if res <= method.reuse_below:
            with_var = False
    else:
        msg = f"no convergence in {method.max_iter} Newton iterations (residual {hist[-1]:.2e})" if hist else \
            "no convergence"
    if not converged and msg == "converged":
        msg = f"residual {hist[-1]:.2e} above tolerance {method.tol:.1e}"
    return NewtonResult(z, ev, J_last, converged, hist[-1] if hist else float("nan"), it, msg, n_eval)
