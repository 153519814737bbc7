"""The one periodic-orbit Newton of flapmech, over a period-map interface.

A periodic orbit is a zero of a shooting residual F(z) (z: scaled unknowns at a section; F the
scaled difference between where the map takes z and where it should come back). A *period map*
is a callable ``evaluate(z, with_jacobian, fine)`` returning a :class:`MapEvaluation` (F, dF/dz
from the variational equations when asked, and whatever the caller wants back), or ``None`` where
the integration failed. ``fine`` asks for the final integration accuracy (False: the coarse one of
the first iterations). The wing's half- and whole-period shooting (``solvers/shooting.py``) and the
drive train (``solvers/drivetrain/solve.py``) are period maps; the voltage continuation corrects
with the same Newton on the map bordered by the arclength condition.

The iteration (:func:`newton`): Newton steps capped to ``max_step`` in the max norm (near the
orbit the lock sequence holds; far from it, it need not), optionally halved while the residual
does not decrease (``backtrack``), a stall test, a coarse-to-fine accuracy schedule, and -- once
the iteration is quadratic -- a last iterate integrated without variational equations when it is
predicted (r_next ~ C r^2, C from the last two residuals) to meet the tolerance; its Jacobian is
then the previous iterate's, within 100 tol of the orbit.

Chord steps (Jacobian reuse; the variational equations cost ~0.9 of an evaluation without them):
below ``reuse_below`` an iterate is integrated without variational equations and steps with the
last Jacobian. ``jacobian0`` starts the iteration that way, with a Jacobian from a neighbouring
solution (the previous point of a continuation, a warm start). A chord evaluation that does not
converge is re-evaluated with the variational equations at the same iterate, unless
``chord_contraction`` > 0 and its residual fell from the iterate before's: by at least that
factor (the previous Jacobian still serves: another chord step), or by less (one more chord step, and
the next iterate is integrated with the variational equations). The settings below say more
(Broyden updates, when a Jacobian near the zero is wanted, when ``jacobian0`` is refused). The
returned ``jacobian`` is the last one computed (or ``jacobian0`` if none was): ``jacobian_fresh``
says whether it was computed in this iteration; ``z_next`` is the converged z plus one more step
(no integration), the best estimate of the zero, e.g. for a continuation's predictor (the result
itself is at ``z``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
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
    leaves its predictor's neighbourhood).  chord_contraction : see the module docstring (0: a
    chord evaluation that did not converge always gets its own Jacobian).  fresh_jacobian_within :
    with chord steps, a Jacobian computed within this residual of the zero is wanted (Floquet
    multipliers): until one is, the first iterate predicted (last contraction) to fall within it
    is integrated with the variational equations, once (0: not wanted).  trust_jacobian0 : count
    ``jacobian0`` as near enough (only a Jacobian computed here, far from the zero, is replaced).
    chord_start_below : ``jacobian0`` is used only if the first residual is at most this; else the
    iteration goes on as without it (a Jacobian at z0, Newton steps).
    chord_accept : an iterate reached by a step on an older Jacobian (not its predecessor's own)
    converges only at chord_accept * tol.  broyden : chord steps update the stepping Jacobian by
    Broyden's rank-one formula (the returned ``jacobian`` stays the last one computed).
    stall_window, stall_after : after more than ``stall_after`` iterates, the iteration has stalled
    when the residual is not below half the smallest one before the last ``stall_window`` (a
    corrector cycling across a kink of the map, e.g. the wing grazing its lock, stops early with
    a window of 2 after 3).  fine_predicted : with > 0, the coarse stage ends (the next iterate
    integrated at the fine accuracy) only where, below ``coarse_until``, the next residual is
    predicted (r_next ~ C r^2, C from the last two residuals) within it, or the residual itself
    is: a fine evaluation costs more than a coarse one, and one that lands above ``tol`` needs
    another (0: the coarse stage ends at ``coarse_until``).
    """

    tol: float = 1e-6
    max_iter: int = 25
    max_step: float = 0.5
    backtrack: bool = False
    coarse_until: float = 0.1
    skip_last_variational: bool = True
    reuse_below: float = 0.0
    radius: float = float("inf")
    chord_contraction: float = 0.0
    fresh_jacobian_within: float = 0.0
    chord_accept: float = 1.0
    broyden: bool = False
    trust_jacobian0: bool = False
    chord_start_below: float = float("inf")
    stall_window: int = 5
    stall_after: int = 8
    fine_predicted: float = 0.0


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
    jacobian_fresh: bool = True  # ``jacobian`` was computed in this iteration (not ``jacobian0``)
    variational_evaluations: int = 0  # evaluations that integrated the variational equations
    history: tuple = ()  # max |F| of each iterate, in order
    # the Jacobian the last step used (J_last, or its Broyden update), for z_next
    step_jacobian: np.ndarray | None = field(default=None, repr=False)

    @cached_property
    def z_next(self) -> np.ndarray | None:
        """z plus one more (chord) step on ``step_jacobian``, without an integration: the best estimate
        of the zero (None unless converged); solved when first asked for (most callers never are)."""
        if not self.converged or self.step_jacobian is None:
            return None
        dz = _solve(self.step_jacobian, self.evaluation.F)
        return self.z + dz if np.isfinite(dz).all() else None


def _solve(J, F):
    try:
        dz = -np.linalg.solve(J, F)
    except np.linalg.LinAlgError:
        dz = -np.linalg.lstsq(J, F, rcond=None)[0]
    return dz


def newton(evaluate: Callable[[np.ndarray, bool, bool], MapEvaluation | None], z0, method: Newton = Newton(),
           fine_from_start: bool = False, jacobian0=None) -> NewtonResult:
    """Newton's method on the period map ``evaluate`` from ``z0``; see the module docstring.

    ``jacobian0``: dF/dz near z0 (e.g. a neighbouring solution's): the first iterate is then
    integrated without the variational equations and steps with it (a chord step).
    """
    z0 = np.array(z0, dtype=float)
    z = z0.copy()
    fine = fine_from_start or method.coarse_until <= 0.0
    J_last = None if jacobian0 is None else np.array(jacobian0, dtype=float)
    with_var = J_last is None
    fresh = False
    # the residual of the iterate where J_last was computed (a trusted jacobian0 counts as near)
    res_J = 0.0 if (jacobian0 is not None and method.trust_jacobian0) else float("inf")
    J_step = J_last  # the Jacobian the steps use (J_last, Broyden-updated along chord steps)
    z_eval = F_eval = None  # the last evaluated iterate and its residual
    asked_near = False  # fresh_jacobian_within has asked for its Jacobian
    chord = method.chord_contraction > 0.0  # the chord rules apply (off when jacobian0 is refused)
    newton_step = True  # the step into the current iterate used that iterate's predecessor's own Jacobian
    hist: list[float] = []
    ev = None
    n_eval = 0
    n_var = 0
    msg = "converged"
    converged = False
    it = 0
    z_prev = dz_prev = None
    lam = 1.0
    fine_prev = fine
    bounded = method.radius < math.inf  # (no distance is farther than an infinite radius)
    for it in range(1, method.max_iter + 1):
        ev = evaluate(z, with_var, fine)
        n_eval += 1
        n_var += with_var
        res = float(np.abs(ev.F).max()) if ev is not None else math.inf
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
            J_last, fresh, res_J = ev.J, True, res
            J_step = J_last
        elif chord and method.broyden and J_step is not None and z_eval is not None:
            # Broyden's (good) rank-one update of the stepping Jacobian along the last step
            s_ = z - z_eval
            ss_ = float(s_ @ s_)
            if ss_ > 0.0:
                J_step = J_step + np.outer(ev.F - F_eval - J_step @ s_, s_) / ss_
        z_eval, F_eval = z.copy(), ev.F
        # an iterate reached by a step on an previous Jacobian lands just below tol where a Newton step
        # lands far below it: it is accepted at chord_accept * tol (quantities along a slow mode
        # of the orbit, e.g. a heavy flywheel's speed, need the margin)
        if res <= method.tol * (1.0 if newton_step else method.chord_accept) and fine:
            converged = True
            break
        if len(hist) > method.stall_after and res > 0.5 * min(hist[:-method.stall_window]):
            msg = f"Newton stalled at residual {res:.2e} (no fixed point of the period map nearby)"
            break
        # a chord evaluation keeps the previous Jacobian where it still contracts (or on the first step
        # from jacobian0); else (or predicted to converge but did not) it needs its own Jacobian
        ratio = res / hist[-2] if len(hist) >= 2 and hist[-2] > 0.0 else float("inf")
        first_chord = len(hist) == 1 and jacobian0 is not None
        if first_chord and res > method.chord_start_below:
            # too far for the previous Jacobian (another orbit may be nearer along its step): a Jacobian
            # here, and full Newton steps from here on, as without jacobian0
            first_chord = chord = False
            J_last = J_step = None
            res_J = float("inf")
        keep = ev.J is None and J_last is not None and (
            first_chord or (chord and ratio <= method.chord_contraction))
        # contracting, but slowly: one more chord step, and the next iterate gets its own Jacobian
        slow = (ev.J is None and J_last is not None and not keep and chord
                and ratio < 1.0)
        if ev.J is None and not keep and not slow:
            ev = evaluate(z, True, fine)
            n_eval += 1
            n_var += 1
            if ev is None:
                msg = "the integration of the period map failed"
                break
            J_last, fresh, res_J = ev.J, True, res
            J_step, F_eval = J_last, ev.F
        dz = _solve(J_step, ev.F)
        if not np.isfinite(dz).all():
            msg = "the Newton step is not finite (singular Jacobian)"
            break
        step = float(np.abs(dz).max())
        if step > method.max_step:  # keep Newton in the neighbourhood where the lock sequence holds
            dz *= method.max_step / step
        z_prev, dz_prev, lam = z, dz, 1.0
        newton_step = ev.J is not None  # the Jacobian of this iterate itself
        z = z + dz
        if bounded and np.linalg.norm(z - z0) > method.radius:
            msg = "the iterate left the neighbourhood of the start"
            break
        coarse = not fine
        if res < method.coarse_until:
            fine = True
            if coarse and method.fine_predicted > 0.0:
                # after one coarse residual no rate is known; a rising one predicts nothing
                fine = res <= method.fine_predicted or (
                    len(hist) >= 2 and res < hist[-2] and res ** 3 / hist[-2] ** 2 <= method.fine_predicted)
        with_var = True
        if (method.skip_last_variational and not coarse and len(hist) >= 2 and step < method.max_step
                and res < 100.0 * method.tol):
            C = res / max(hist[-2], 1e-300) ** 2
            with_var = C * res * res > 0.1 * method.tol
        if res <= method.reuse_below or keep or (chord and J_last is not None):
            with_var = False
        if slow:
            with_var = True
        near = method.fresh_jacobian_within
        if (chord and near > 0.0 and res_J > near and res > method.tol and min(ratio, 1.0) * res <= near
                and not asked_near):
            with_var = asked_near = True  # once: the iterate predicted within it is the one
    else:
        msg = f"no convergence in {method.max_iter} Newton iterations (residual {hist[-1]:.2e})" if hist else \
            "no convergence"
    if not converged and msg == "converged":
        msg = f"residual {hist[-1]:.2e} above tolerance {method.tol:.1e}"
    return NewtonResult(z, ev, J_last, converged, hist[-1] if hist else float("nan"), it, msg, n_eval, fresh, n_var,
                        tuple(hist), J_step)
