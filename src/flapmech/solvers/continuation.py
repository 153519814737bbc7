"""Frequency response by continuation in frequency: ``flapmech.frequency_response``.

The curve is G(z, lambda) = 0 of the half-period shooting map (``solvers/response_curve.py``):
z the wing's state at a section of fixed drive phase, lambda = f/f_ref. Where the curve is a
graph of frequency, natural continuation solves G = 0 at each requested frequency by Newton from
a polynomial predictor (fast, and the values are at the user's frequencies). Where the natural
step fails, jumps off its branch, crosses a sign change of det(G_z) or sees the curve turn steep
(a fold approaching), the curve is followed by the arclength engine (``solvers/arclength.py``)
instead, round the folds of a bent, hardening peak (Duffing-like), tracing the unstable middle
branch, until the curve is a graph again beyond them; requested frequencies it crosses are solved
there too, so in a hysteresis range each requested frequency has all three states. A fold is
where the tangent's frequency component changes sign, located by regula falsi on it along the
arc. Every point is labelled stable or not from its Floquet multipliers (full-period monodromy =
(half-period one)^2). The lock makes the shooting map only piecewise smooth (the number of
bounces before the wing is held at the stop changes along the curve); where the arclength
corrector stalls at such a kink, the natural strategy takes over (creeping up in halved steps,
a fresh solve, and a downward sweep where the upward one jumped, which returns both stable
branches but not the unstable one), and ``message`` says so. The peak of the amplitude is
refined by ``solvers/peak.py``; the result is ``solvers/response.py``'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from flapmech.design import Design
from flapmech.dynamics.model import Oscillator
from flapmech.errors import InputError, check_range
from flapmech.solvers.arclength import Arc, Arclength
from flapmech.solvers.newton import MapEvaluation, Newton, newton
from flapmech.solvers.peak import response_peak
from flapmech.solvers.response import FrequencyResponse
from flapmech.solvers.response_curve import HalfPeriodCurve, ResponsePoint, arc_point, fold_gap, settle
from flapmech.solvers.shooting import MIRROR_WITHIN, Shooting, mirror_residual, steady_state


@dataclass(frozen=True)
class Continuation:
    """Settings of the continuation (an immutable strategy object).

    rtol : integration tolerance.  tol : corrector tolerance (scaled residual).
    max_corrector : Newton iterations per point.  peak_rtol : relative accuracy of the peak
    frequency.  samples : samples per half period used for the amplitude.  max_points : arclength
    steps at most.  arclength : follow folds by pseudo-arclength continuation (False: the natural
    sweep up and, where it jumps, down only).  max_step : longest arclength step, in the scaled
    unknowns (rad, rad/s over omega_ref, f/f_ref).  reuse_jacobian : a natural step starts with
    chord steps on the previous point's Jacobian (no variational equations; refreshed where the
    chord contracts poorly, near |mu| = 1 or a fold, and every few points; False: a Jacobian
    for every point).  predictor_points : points of the polynomial predictor (5: quartic).
    """

    rtol: float = 1e-7
    tol: float = 1e-6
    max_corrector: int = 8
    peak_rtol: float = 1e-6
    samples: int = 512
    max_points: int = 2000
    arclength: bool = True
    max_step: float = 0.05
    reuse_jacobian: bool = True
    predictor_points: int = 5


# A fold of G is where a half-period multiplier crosses -1, an eigenvalue 1 + mu_h of G_z crosses
# 0 (the section's state z itself can change fast with frequency where the rotation or a bounce
# passes the section, so its secant is no guide; the multipliers do not depend on the section).
_FOLD_NEAR = 0.1  # min |eig(G_z)| below which a fold is near: go on in arclength
_FOLD_POSSIBLE = 0.3  # ... below which a failed or jumping natural step is taken to have passed one
_MIN_STEP = 1e-3  # arclength step (scaled) below which the corrector has stalled (a kink)
# A natural corrector whose residual has not halved in two iterations, after three, is cycling
# across a kink of the map (the wing grazing its lock: the map has a square-root term there)
_STALL_WINDOW, _STALL_AFTER = 2, 3
_KINK_CURVATURE = 1e3  # a turn of the tangent sharper than this (rad per unit arclength) is a kink
_RANGE_MARGIN = 0.1  # fraction of the range the trace may leave it by to get round a fold


#: A corrector iterate this close to the curve (scaled residual) lends its monodromy to the next,
#: which is then integrated without variational equations.
SKIP_VAR_RESIDUAL = 1e-4
#: A chord step (old Jacobian) whose residual fell by at least this factor is followed by another.
CHORD_CONTRACTION = 0.2
#: A point's Jacobian starts the next point's Newton only where its |mu| is below _MU_REUSE, its
#: fold distance min |eig(G_z)| above _GAP_REUSE (clear of _FOLD_POSSIBLE) and it was inherited
#: over fewer than _MAX_JAC_AGE steps.
_MU_REUSE = 0.8
_GAP_REUSE = 0.35
_MAX_JAC_AGE = 4
_SMOOTH_RESIDUAL = 1e-4
#: The tolerance of a whole-period solve warm-started from the sweep's last point (an orbit that
#: breaks the symmetry at a graze of the lock)
_ASYMMETRIC_TOL = 1e-10


def frequency_response(design: Design, frequencies_hz, *, method: Continuation = Continuation(),
                       oscillator: Oscillator | None = None, progress=None) -> FrequencyResponse:
    """Steady states of one wing along its frequency-response curve, through folds.

    Parameters
    ----------
    design : Design
    frequencies_hz : array_like
        Drive frequencies (Hz), at least two; sorted and made unique. Where they are more than
        3 % apart, points are added in between (a branch is followed in short steps).
    method : Continuation
        Settings.
    oscillator : Oscillator, optional
        A prepared kernel model (physics switched off for analytic checks).
    progress : callable, optional
        Called with (frequencies done, frequencies planned) as the sweep goes.

    Where the curve is a graph of frequency, the points are exactly at the requested frequencies
    (natural continuation, each point warm-started from the previous ones). Where it folds (a
    bent, hardening peak), it is followed by pseudo-arclength continuation round the folds,
    unstable middle branch included, and the requested frequencies it passes are solved on
    every branch; see the module docstring and :class:`FrequencyResponse`. The peak of the
    flapping amplitude (on a stable branch) is refined to ``method.peak_rtol`` in frequency.
    """
    fr = np.unique(np.asarray(frequencies_hz, dtype=float).ravel())
    asked = fr.copy()
    if fr.size < 2:
        raise InputError("needs at least two distinct frequencies", key="frequencies_hz")
    for v in fr:
        check_range(v, "frequencies_hz", 0, 1000, lo_open=True, unit="Hz")
    # a sweep needs steps short enough to follow a branch: add points where the grid is sparse
    dense = [fr[0]]
    for f_next in fr[1:]:
        n_sub = int(np.ceil((f_next - dense[-1]) / (0.03 * f_next)))
        dense += list(np.linspace(dense[-1], f_next, n_sub + 1)[1:])
    fr = np.array(dense)
    osc = oscillator or Oscillator.from_design(design)
    tracer = _Tracer(design, osc, fr, method, progress)
    tracer.trace()
    pts = tracer.points + tracer.down_points
    if not pts:
        return FrequencyResponse.empty("no steady state found in the range", design.name, osc.model_dict())
    # full Newton, each start through evaluated states: their alike errors keep the amplitude smooth
    pk_f, pk_a = response_peak(tracer.points, tracer.folds, tracer.f_ref, lambda lam, near: tracer.natural(
        lam, near[-1].phase, tracer.predict(near, lam, refined=False)), method.peak_rtol)
    # where no period-1 orbit was found: the orbit (or the aperiodic motion) the wing settles on
    settled = {f: settle(design, f, osc, method.rtol) for f in sorted(set(tracer.failed))}
    failed = [f for f, m in settled.items() if m is None]
    off_curve = tuple(m for m in settled.values() if m is not None)
    n_fail = len(failed)
    notes = list(tracer.notes)
    if tracer.asymmetric:
        notes.insert(0, f"at {len(tracer.asymmetric)} frequencies ({', '.join(f'{x:.4g}' for x in tracer.asymmetric)} Hz) "
                        "the orbit breaks the mirror symmetry (solved over the whole period)")
    if off_curve:
        notes.insert(0, f"{len(off_curve)} of {fr.size} frequencies have no period-1 orbit (" + ", ".join(
            f"{m.frequency_hz:.4g} Hz: {m.periods_text}" for m in off_curve) + ")")
    if n_fail:
        notes.insert(0, f"{n_fail} of {fr.size} frequencies did not converge")
    for q in pts:  # the requested frequencies exactly, not as f_ref * (f / f_ref)
        if q.requested:
            g = fr[np.argmin(np.abs(fr - q.info["frequency_hz"]))]
            if abs(g - q.info["frequency_hz"]) <= 1e-12 * g:
                q.info["frequency_hz"] = float(g)
    col = lambda key: np.array([q.info[key] for q in pts])  # noqa: E731
    mu = col("mu")
    return FrequencyResponse(
        frequency_hz=col("frequency_hz"), flap_amplitude_deg=col("amplitude_deg"),
        max_rotation_deg=col("rotation_deg"), mean_lift_N=col("lift"), mean_input_power_W=col("power"),
        floquet_max_abs=mu, stable=mu < 1.0, fold_frequencies_hz=np.array(tracer.folds, dtype=float),
        peak_frequency_hz=pk_f, peak_amplitude_deg=pk_a, converged=n_fail == 0,
        message="; ".join(notes) if notes else "ok", design_name=design.name, model=osc.model_dict(),
        branch=np.array([q.branch for q in pts], dtype=int),
        at_requested_frequency=np.array([q.requested for q in pts], dtype=bool),
        symmetric_orbit=np.array([q.symmetric for q in pts], dtype=bool),
        requested_frequencies_hz=asked, failed_frequencies_hz=np.array(failed, dtype=float), settled=off_curve,
        rhs_evaluations=int(tracer.work[0]), variational_evaluations=int(tracer.work[1]),
        floquet_frequency_hz=np.array([q.info.get("mu_frequency_hz") or q.info["frequency_hz"] for q in pts], float),
        section_time_s=np.array([q.phase / (2 * math.pi * q.info["frequency_hz"]) for q in pts]),
        section_state=np.array([tracer.curve(q.phase).to_state(q.u)[0] for q in pts]))


class _Tracer:
    """The sweep: natural steps at the requested frequencies, arclength round folds, fallbacks."""

    def __init__(self, design, osc, fr, method, progress):
        self.design, self.osc, self.fr, self.m, self.progress = design, osc, fr, method, progress
        self.f_ref = float(np.mean(fr))
        self.lam = fr / self.f_ref
        self.points: list[ResponsePoint] = []  # the upward pass, in arclength order
        self.down_points: list[ResponsePoint] = []  # fallback downward sweeps
        self.folds: list[float] = []
        self.notes: list[str] = []
        self.failed: list[float] = []
        self.asymmetric: list[float] = []  # requested frequencies whose orbit broke the symmetry
        self.n_arc = 0
        self._fallback_jumps: list[int] = []  # grid indices where the upward sweep jumped unaided
        self._curves = {}
        self.work = [0, 0]  # rhs evaluations, variational half periods (shared by every section phase)
        self._fresh = {}  # (lambda, requested) -> the point a fresh solve gave
        self.arc_method = _arclength(method)

    # -- building blocks ---------------------------------------------------------------------
    def curve(self, phase) -> HalfPeriodCurve:
        cur = self._curves.get(phase)
        if cur is None:
            cur = self._curves[phase] = HalfPeriodCurve(self.osc, phase, self.f_ref, self.m.rtol, self.m.samples,
                                                        self.work)
        return cur

    def natural(self, lam, phase, z_guess, requested=True, branch=1, near: ResponsePoint | None = None):
        """Newton in the state at fixed lambda (``solvers/newton.py``): a ResponsePoint, or None.

        Within SKIP_VAR_RESIDUAL of the curve an iterate is integrated without variational
        equations (a chord step); Newton from that close lands within ~its residual squared, so
        the last monodromy stands for the point's (stability, fold test) to ~SKIP_VAR_RESIDUAL.
        With ``near`` (a neighbouring point of the same section phase) whose Jacobian may be
        reused (:meth:`reusable`), Newton starts with chord steps on it; a point that needed no
        new Jacobian keeps the neighbour's G_z and Floquet modulus (``jac_age`` counts the steps).
        """
        cur = self.curve(phase)
        w = np.array([1.0, 1.0, 1.0 / lam, 1.0 / lam])  # the residual as steady_state measures it
        last = {}

        def evaluate(z, with_var, fine):
            ev = cur.evaluate(np.concatenate([z, [lam]]), with_var)
            if ev is None:
                return None
            G, Jx, info = ev.F, ev.J, ev.payload
            if with_var:
                last.update(Jx=Jx, mu=info["mu"])
            return MapEvaluation(w * G, None if Jx is None else w[:, None] * Jx, info)

        old = self.reusable(near, phase)
        J0 = None if old is None else w[:, None] * old.Jx
        nm = newton(evaluate, z_guess, Newton(tol=self.m.tol, max_iter=self.m.max_corrector, max_step=0.5,
                                              skip_last_variational=False, reuse_below=SKIP_VAR_RESIDUAL,
                                              chord_contraction=CHORD_CONTRACTION if J0 is not None else 0.0,
                                              broyden=J0 is not None, fresh_jacobian_within=SKIP_VAR_RESIDUAL,
                                              trust_jacobian0=True, stall_window=_STALL_WINDOW,
                                              stall_after=_STALL_AFTER),
                    fine_from_start=True, jacobian0=J0)
        if not nm.converged:
            return None
        info = nm.evaluation.payload
        info["predictor_residual"] = nm.history[0] if nm.history else float("inf")
        if "Jx" in last:
            Jx, age = last["Jx"], 0
            info["mu"], info["mu_frequency_hz"] = last["mu"], info["frequency_hz"]
        elif old is not None:
            Jx, age = old.Jx, old.jac_age + 1
            info["mu"], info["mu_frequency_hz"] = old.info["mu"], old.info.get("mu_frequency_hz")
        else:
            return None
        return ResponsePoint(phase, np.concatenate([nm.z, [lam]]), info, float(np.linalg.det(Jx)), fold_gap(Jx),
                             branch, requested, Jx=Jx, jac_age=age, z_best=nm.z_next)

    def reusable(self, p: ResponsePoint | None, phase) -> ResponsePoint | None:
        """``p`` if its Jacobian may start the next natural step by chord steps, else None.

        Not near the stability boundary or a fold (|mu| or the distance of a half-period
        multiplier from -1 within a margin of them: there the point's own Jacobian decides), and
        not inherited over more than ``_MAX_JAC_AGE`` steps (the multipliers drift).
        """
        if (not self.m.reuse_jacobian or p is None or p.Jx is None or p.phase != phase or not p.symmetric
                or p.jac_age >= _MAX_JAC_AGE):
            return None
        mu = p.info.get("mu")
        if mu is None or not mu < _MU_REUSE or not p.gap > _GAP_REUSE:
            return None
        if not p.info.get("predictor_residual", float("inf")) <= _SMOOTH_RESIDUAL:
            return None  # the curve is not smooth here (a kink of the map): so may be its multipliers
        return p

    def fresh(self, lam, requested=True, near: ResponsePoint | None = None):
        """A shooting solve from scratch at lambda, then the same corrector at its section (kept:
        a fallback sweep starts where the upward one solved afresh, with the same result).
        ``near``: the sweep's last point, where the whole-period shooting starts if the orbit
        breaks the symmetry (``steady_state``'s ``neighbour``)."""
        key = (float(lam), bool(requested))
        if key not in self._fresh:
            self._fresh[key] = self._fresh_solve(lam, requested, near)
        pt = self._fresh[key]
        return None if pt is None else replace(pt, info=dict(pt.info))

    def _fresh_solve(self, lam, requested, near=None):
        f = lam * self.f_ref
        # period-1 orbits only: the response follows them (a subharmonic is a point of no curve here)
        method = Shooting(rtol=self.m.rtol, tol=self.m.tol, max_periods=1)
        ss = None
        if near is not None and near.symmetric:
            # the natural step and the creep from ``near`` failed: where the wing grazes its lock the
            # orbit next to a symmetric one breaks the symmetry; whole-period shooting from near's
            # state at the same drive phase finds it without the cold solve's transients; converged
            # tightly, so that its Floquet multipliers (sensitive there: the map has a square-root
            # term) do not depend on where it started
            start = (near.phase / (2 * math.pi * f), self.curve(near.phase).to_state(near.u)[0])
            ss = steady_state(self.design, f, method=replace(method, symmetric=False, tol=_ASYMMETRIC_TOL),
                              oscillator=self.osc, initial=start)
            self.work[0] += ss.rhs_evaluations
            if not (ss.converged and mirror_residual(ss) > MIRROR_WITHIN * method.tol):
                ss = None  # none, or the symmetric orbit: the cold solve decides, as without near
        if ss is None:
            ss = steady_state(self.design, f, method=method, oscillator=self.osc)
            self.work[0] += ss.rhs_evaluations
            if not ss.converged:
                return None
        return self._point(lam, requested, ss, ss.symmetric_orbit)

    def _point(self, lam, requested, ss, symmetric):
        """The response's point of the converged steady state ``ss`` at lambda: a symmetric orbit
        through the natural corrector at its section, one that breaks the symmetry as it is."""
        f = lam * self.f_ref
        phase = (2 * math.pi * f * ss.section_time_s) % (2 * math.pi)
        if not symmetric:
            # the orbit broke the mirror symmetry: a point of the response, but not of the curve
            # the half-period map continues (the sweep starts afresh after it)
            info = dict(frequency_hz=f, amplitude_deg=ss.flap_amplitude_deg, rotation_deg=ss.max_rotation_deg,
                        lift=ss.mean_lift_N, power=ss.mean_input_power_W, mu=ss.floquet_max_abs,
                        residual=ss.residual, mu_frequency_hz=f)
            u = np.concatenate([self.curve(phase).D * ss.section_state, [lam]])
            return ResponsePoint(phase, u, info, float("nan"), float("nan"), 1, requested, symmetric=False)
        return self.natural(lam, phase, self.curve(phase).D * ss.section_state, requested)

    def predict(self, hist, lam, refined=True):
        """Polynomial extrapolation (degree up to ``predictor_points`` - 1) of z to lam from the last
        points of one phase; ``refined``: through their Newton-refined states on a chord sweep."""
        same = [h for h in hist[-max(self.m.predictor_points, 1):] if h.phase == hist[-1].phase]
        # the states refined by Newton's next step where known: a converged chord iterate is only
        # within ~tol of the curve, and the extrapolation amplifies that
        zs = [h.z_best if (refined and h.z_best is not None and self.m.reuse_jacobian) else h.u[:4] for h in same]
        if len(same) == 1:
            return zs[0].copy()
        x = [h.lam for h in same]
        if len(set(x)) < len(x):
            return zs[-1].copy()
        out = np.zeros(4)
        for a, za in enumerate(zs):  # Lagrange form
            w = 1.0
            for b in range(len(same)):
                if b != a:
                    w *= (lam - x[b]) / (x[a] - x[b])
            out += w * za
        return out

    # -- the sweep ---------------------------------------------------------------------------
    def trace(self):
        self.points = self.sweep(range(len(self.fr)), arclength=self.m.arclength)
        jumps = list(dict.fromkeys(self._fallback_jumps))  # (a jump noted twice gives the same sweep)
        for k in jumps:  # fallback: sweep down from where the upward sweep jumped until the branches rejoin
            down = self.sweep(range(k, -1, -1), arclength=False, stop_near=self.points, branch=-1)
            self.down_points += down
            if down and k > 0:  # a second stable branch: the jump was a fold, located to the grid step
                f_jump = 0.5 * (self.fr[k - 1] + self.fr[k])
                if not any(abs(f_jump - g) <= self.fr[k] - self.fr[k - 1] for g in self.folds):
                    self.folds.append(f_jump)

    def sweep(self, order, arclength, stop_near=None, branch=1):
        """Natural steps through ``order`` (indices of the grid), handing over to arclength where
        the curve folds; with ``stop_near``, a fallback downward sweep that ends where it rejoins
        those points."""
        order = list(order)
        out: list[ResponsePoint] = []
        hist: list[ResponsePoint] = []
        main = stop_near is None
        pos = 0
        no_arc_at = -1  # after a stalled arclength trace, the next point is left to the fallback
        n_same = 0  # consecutive points of a downward sweep that the upward one already has
        while pos < len(order):
            i = order[pos]
            lam = self.lam[i]
            pt, trigger = None, None
            if hist:
                z_pred = self.predict(hist, lam)
                pt = self.natural(lam, hist[-1].phase, z_pred, branch=branch, near=hist[-1])
                trigger = self.fold_signal(hist, pt)
            if trigger is not None and arclength and pos != no_arc_at:
                if trigger == "fold near":  # keep the point, and go on in arclength from it
                    out.append(pt)
                    hist.append(pt)
                    pos += 1
                seg = self.arc(hist, pos, order)
                if seg is not None:
                    pos_before = pos
                    new, pos, hist, ok = seg
                    out += new
                    if ok and pos == pos_before and not new:
                        ok = False  # no progress: leave this point to the fallback
                    if not ok:  # stalled or left the range: resume past it by the fallback (natural steps)
                        no_arc_at = pos
                        if pos < len(order):
                            self._fallback_jumps.append(order[pos])
                    self._progress(order, pos)
                    continue
                if trigger == "fold near":
                    continue
            if pt is not None and main and hist and _leap(hist, pt):
                self._fallback_jumps.append(i)  # kept, but it may be on another branch
            if pt is None and hist:
                pt = self.creep(hist, lam, branch)
            if pt is None:
                pt = self.fresh(lam, near=hist[-1] if hist else None)
                if pt is not None:
                    pt.branch = branch
                    if hist and main and pt.symmetric:  # (an asymmetric orbit is not a jump of this curve)
                        self._fallback_jumps.append(i)
            if pt is None:
                if main:
                    self.failed.append(float(self.fr[i]))
                hist = []
                pos += 1
                continue
            if not pt.symmetric:
                if main:
                    out.append(pt)
                    self.asymmetric.append(float(self.fr[i]))
                hist = []
                pos += 1
                self._progress(order, pos)
                continue
            hist.append(pt)
            pos += 1
            if not main:
                same = [q for q in stop_near if q.requested and abs(q.lam - lam) <= 1e-12 * lam
                        and abs(q.info["amplitude_deg"] - pt.info["amplitude_deg"])
                        <= 1e-4 * abs(pt.info["amplitude_deg"])]
                if same:
                    n_same += 1
                    if out or n_same >= 2:
                        # rejoined the upward branch; or, from the start, retracing it point for
                        # point (the same orbits continue the same way): nothing new below
                        break
                    continue  # on a branch already found: nothing new here
                n_same = 0
            out.append(pt)
            self._progress(order, pos)
        return out

    def _progress(self, order, pos):
        if self.progress is not None:
            self.progress(min(pos, len(order)), len(order))

    def fold_signal(self, hist, pt):
        """Why the natural step should hand over to arclength, or None."""
        last = hist[-1]
        if pt is not None and np.sign(pt.det) != np.sign(last.det):
            return "det(G_z) changed sign"  # a real multiplier crossed: a fold lies between
        if pt is not None and pt.gap < _FOLD_NEAR and pt.gap < last.gap:
            return "fold near"
        if last.gap < _FOLD_POSSIBLE:
            if pt is None:
                return "natural corrector failed"
            if _leap(hist, pt):
                return "jump"
        return None

    def creep(self, hist, lam, branch, depth=3):
        """Approach lam from the last solution in halved steps, following the branch as far as it goes
        (to within 1/8 of the step: where it needs to go closer, the branch usually ends at a graze of
        the lock, and a fresh solve follows)."""
        hist = list(hist)
        for _ in range(depth):
            last = hist[-1]
            lam_mid = 0.5 * (last.lam + lam)
            mid = self.natural(lam_mid, last.phase, self.predict(hist, lam_mid), requested=False, branch=branch,
                               near=last)
            if mid is None:
                # the branch ends between last and lam_mid. (Going round again would repeat this
                # very solve -- same last point, same lam_mid -- and fail the same way.)
                return None
            hist.append(mid)
            pt = self.natural(lam, mid.phase, self.predict(hist, lam), branch=branch, near=mid)
            if pt is not None:
                return pt
        return None

    # -- arclength -------------------------------------------------------------------------
    def arc(self, hist, pos, order):
        """Follow the curve in arclength from hist[-1] (going up in frequency) round its folds.

        Returns (points, position in ``order`` to resume at, history for the natural predictor,
        ok) or None if it could not start. Points at the requested frequencies the curve crosses
        are solved there; arclength steps are kept only if a fold was passed.
        """
        start = hist[-1]
        engine = Arc(self.curve(start.phase), self.arc_method)
        first = engine.start(start.u, +1)
        if first is None:
            return None
        span = self.lam[-1] - self.lam[0]
        lam_hi = self.lam[-1]
        h = np.linalg.norm(start.u - hist[-2].u) if len(hist) >= 2 else span / max(len(self.lam) - 1, 1)
        h = float(np.clip(h, 1e-4, self.m.max_step))
        prev = ResponsePoint(start.phase, start.u, start.info, start.det, start.gap, 1, start.requested, first.tangent)
        lam_trigger = self.lam[order[pos]] if pos < len(order) else self.lam[-1]
        seg, folds, why, prev = self.round_folds(engine.trace(first, h), prev, lam_trigger)
        self.folds += [lf * self.f_ref for lf in folds]
        keep_all = bool(folds) or bool(why)
        new = [q for q in seg if (keep_all or q.requested) and self.lam[0] * (1 - 1e-12) <= q.lam <= lam_hi]
        # resume at the first requested frequency beyond the furthest point reached
        lam_max = max([start.lam] + [q.lam for q in seg])
        pos_next = pos
        while pos_next < len(order) and self.lam[order[pos_next]] <= lam_max * (1 + 1e-12):
            pos_next += 1
        tail = [prev]  # the last points, going up, for the natural predictor
        for q in reversed(seg[:-1]):
            if q.lam < tail[0].lam and len(tail) < 3:
                tail.insert(0, q)
            else:
                break
        if why:
            self.notes.append(why + "; continued by natural continuation from there (an unstable branch "
                                    "there is not traced)")
            ok_hist = tail if prev.tangent[4] > 0 else []
            return new, pos_next, ok_hist, False
        return new, pos_next, tail, True

    def round_folds(self, steps, prev: ResponsePoint, lam_trigger):
        """Take the engine's ``steps`` from ``prev`` until the curve is a graph of frequency again
        beyond its folds (or past ``lam_trigger``), leaves the range or the corrector stalls.

        Returns (every point passed, in arclength order, with the requested frequencies crossed;
        the folds' lambdas; why the trace stopped early, or ""; the last point).
        """
        span = self.lam[-1] - self.lam[0]
        lam_lo, lam_hi = self.lam[0] - _RANGE_MARGIN * span, self.lam[-1]
        lam_targets = list(self.lam)  # on every branch the curve passes
        seg: list[ResponsePoint] = []
        folds: list[float] = []
        too_many = f"more than {self.m.max_points} arclength steps"
        if self.n_arc >= self.m.max_points:
            return seg, folds, too_many, prev
        for step in steps:
            self.n_arc += 1
            pt = arc_point(prev.phase, step.point)
            chain = [pt]
            if step.kink == "turn":
                # the tangent jumps instead of turning smoothly: a kink of the map (the lock
                # engaging), not a smooth fold; noted, not located
                self.notes.append(f"the curve turns back at a kink of the shooting map near "
                                  f"{pt.lam * self.f_ref:.5g} Hz (not reported as a fold)")
            elif step.fold is not None:
                chain = [arc_point(prev.phase, q) for q in step.fold_points] + [pt]
                if self.lam[0] * (1 - 1e-12) <= step.fold <= self.lam[-1] * (1 + 1e-12):
                    folds.append(step.fold)
            a = prev
            for b in chain:
                seg += self.crossings(a, b, lam_targets) + [b]
                a = b
            prev = pt
            lam = pt.lam
            if lam > lam_hi:  # past the top of the range
                return seg, folds, "", prev
            if lam < lam_lo:
                return seg, folds, (f"the curve leaves the range below {self.fr[0]:.5g} Hz after the fold at "
                                    f"{folds[-1] * self.f_ref:.5g} Hz" if folds
                                    else "the curve leaves the range downward"), prev
            if pt.tangent[4] > 0 and lam > (max(folds) if folds else lam_trigger):
                return seg, folds, "", prev  # a graph again beyond the folds (or past the trouble)
            if self.n_arc >= self.m.max_points:
                return seg, folds, too_many, prev
        stalled = f"the arclength corrector stalled near {prev.lam * self.f_ref:.5g} Hz (a kink of the map?)"
        return seg, folds, stalled, prev

    def crossings(self, a: ResponsePoint, b: ResponsePoint, lam_targets):
        """Points at the requested frequencies strictly between a and b (natural solves)."""
        out = []
        lo, hi = sorted((a.lam, b.lam))
        inside = [x for x in lam_targets if lo < x < hi]
        if not inside:
            return out
        inside.sort(reverse=b.lam < a.lam)
        chord = np.linalg.norm(b.u - a.u)
        for x in inside:
            w = (x - a.lam) / (b.lam - a.lam)
            guess = (1 - w) * a.u[:4] + w * b.u[:4]
            q = self.natural(x, a.phase, guess, branch=1 if b.lam > a.lam else -1, near=a)
            if q is None or np.linalg.norm(q.u[:4] - guess) > 0.5 * chord + 10 * self.m.tol:
                self.notes.append(f"no point at {x * self.f_ref:.5g} Hz on the branch between "
                                  f"{a.lam * self.f_ref:.5g} and {b.lam * self.f_ref:.5g} Hz")
                continue
            out.append(q)
        return out


def _arclength(m: Continuation) -> Arclength:
    """The engine's settings for the half-period map: steps grown by 1.6 after an easy step (at
    most two corrector iterations, a turn under ~5.7 deg), shrunk by 0.6 after a hard one; the
    parameter column at each predictor; folds located by up to five solves on the arc."""
    return Arclength(min_step=_MIN_STEP, max_step=m.max_step, grow=1.6, grow_iterations=2, grow_turn=0.995,
                     shrink=0.6, shrink_iterations=4, shrink_turn=0.95,
                     corrector=Newton(tol=m.tol, max_iter=m.max_corrector, max_step=math.inf,
                                      skip_last_variational=False),
                     confine_iterates=True, column="predictor", renormalize_tangent=False, fold_evaluations=5,
                     fold_ftol=1e-5, kink_curvature=_KINK_CURVATURE)


def _leap(hist, pt):
    """Whether the amplitude leaps from the last points to pt (it fell off the end of its branch)."""
    a = [h.info["amplitude_deg"] for h in hist[-2:]] + [pt.info["amplitude_deg"]]
    d_prev = abs(a[-2] - a[-3]) if len(a) == 3 else np.inf
    return abs(a[-1] - a[-2]) > 5 * d_prev + 0.5
