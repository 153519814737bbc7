"""The wing's half-period shooting map as a curve in (state, frequency), and its points.

u = (z, lambda): z = (theta, psi, theta_dot/omega_ref, psi_dot/omega_ref) at a section of fixed
drive phase, lambda = f/f_ref; G(u) = H_f(y0) + y0 (the half-period map of solvers/shooting.py
with the mirror symmetry's sign flip). :class:`HalfPeriodCurve` is a curve of the arclength
engine (``solvers/arclength.py``) and the natural steps' map; :class:`ResponsePoint` is a
converged point of the frequency response (``solvers/continuation.py``); :func:`settle` is the
motion the wing settles on where the response has no period-1 orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flapmech.design import Design
from flapmech.dynamics.model import PSI_STAR, Oscillator
from flapmech.dynamics.springs import lock_state
from flapmech.solvers.arclength import ArcPoint
from flapmech.solvers.newton import MapEvaluation
from flapmech.solvers.response import SettledMotion
from flapmech.solvers.shooting import (MAX_STEPS_PER_HALF_PERIOD, SUBHARMONIC_MARCH, Shooting, _peak,
                                       harmonic_guess, steady_state)
from flapmech.solvers.simulate import run

#: Drive periods, after the subharmonic search's march, over which an aperiodic motion's means and
#: extremes are taken (the means of a motion that does not repeat converge as 1 / periods)
APERIODIC_PERIODS = 40
_SAMPLES_PER_PERIOD = 64


class HalfPeriodCurve:
    """The half-period map as a curve of the arclength engine (``solvers/arclength.py``): G, its
    Jacobians and the point quantities at u = (z, f/f_ref), at one section phase (rad).

    ``rtol``: the integration tolerance; ``samples``: samples per half period for the amplitudes;
    ``work``: the counters [rhs evaluations, variational half periods] it adds to.
    """

    def __init__(self, osc: Oscillator, phase: float, f_ref: float, rtol: float, samples: int, work=None):
        self.osc = osc
        self.phase = phase
        self.f_ref = f_ref
        self.w_ref = 2 * math.pi * f_ref
        self.rtol = rtol
        self.samples = samples
        self.D = np.array([1.0, 1.0, 1.0 / self.w_ref, 1.0 / self.w_ref])
        self.work = work if work is not None else [0, 0]  # [rhs evaluations, variational half periods]

    def to_state(self, z):
        return z[:4] / self.D, z[4] * self.f_ref

    def evaluate(self, z, with_jacobian=True) -> MapEvaluation | None:
        """G, G_z and the point's quantities (the payload) at z, or None if the integration failed.

        Without ``with_jacobian`` the variational equations are not integrated: G_z and the
        Floquet modulus ``mu`` are then None.
        """
        y0, f = self.to_state(z)
        if not (np.all(np.isfinite(z)) and abs(y0[0]) < math.pi and abs(y0[1]) < math.pi and f > 0):
            return None  # not a state of a flapping wing: a corrector that ran away
        o = self.osc.at_frequency(f)
        t0 = self.phase / (2 * math.pi * f)
        T2 = 0.5 / f
        n = self.samples
        t_out = t0 + np.linspace(0, T2, n + 1)
        s0 = int(lock_state(y0[1], o.params[PSI_STAR]))
        tr = run(o, y0, t0, t0 + T2, t_out, s0=s0, rtol=self.rtol, atol=self.rtol * 1e-3,
                 monodromy=with_jacobian, max_steps=MAX_STEPS_PER_HALF_PERIOD)
        self.work[0] += tr.n_fev
        self.work[1] += int(with_jacobian)
        if not tr.ok:
            return None
        G = self.D * (tr.y_end[:4] + y0)
        Jx = mu = None
        if with_jacobian:
            Jx = self.D[:, None] * (tr.monodromy + np.eye(4)) / self.D[None, :]
            mu = np.max(np.abs(np.linalg.eigvals(tr.monodromy @ tr.monodromy)))
        means = (tr.y[-1, 4:] - tr.y[0, 4:]) / T2
        # the residual as steady_state measures it: rates over the point's own omega, not omega_ref
        res = float(np.max(np.abs(G * [1.0, 1.0, self.f_ref / f, self.f_ref / f])))
        info = dict(frequency_hz=f, amplitude_deg=math.degrees(_peak(tr.y[:, 0])),
                    rotation_deg=math.degrees(_peak(tr.y[:, 1])), lift=means[0], power=means[1], mu=mu,
                    residual=res, mu_frequency_hz=f if with_jacobian else None)
        return MapEvaluation(G, Jx, info)

    def parameter_derivative(self, z, ev: MapEvaluation):
        return self.jac_f(z, ev.F)

    @staticmethod
    def residual_weights(z):
        """The rates' rows over the point's own omega (the residual as steady_state measures it)."""
        return np.array([1.0, 1.0, 1.0 / z[4], 1.0 / z[4]])

    def jac_f(self, z, G):
        """dG/d(f/f_ref) by a forward difference (one more half period, without the monodromy)."""
        y0, f = self.to_state(z)
        df = 1e-6 * f
        o2 = self.osc.at_frequency(f + df)
        t02 = self.phase / (2 * math.pi * (f + df))
        s0 = int(lock_state(y0[1], o2.params[PSI_STAR]))
        tr2 = run(o2, y0, t02, t02 + 0.5 / (f + df), s0=s0, rtol=self.rtol, atol=self.rtol * 1e-3,
                  max_steps=MAX_STEPS_PER_HALF_PERIOD)
        self.work[0] += tr2.n_fev
        if not tr2.ok:
            return None
        return (self.D * (tr2.y_end[:4] + y0) - G) / (df / self.f_ref)


@dataclass
class ResponsePoint:
    """A converged point: section phase, u = (z, f/f_ref), its quantities, det(G_z) and, on
    arclength steps, the unit tangent."""

    phase: float
    u: np.ndarray
    info: dict
    det: float
    gap: float  # min |eig(G_z)|: the distance of a half-period multiplier from -1
    branch: int = 1
    requested: bool = True
    tangent: np.ndarray | None = None
    symmetric: bool = True  # False: an orbit that breaks the mirror symmetry (whole-period shooting)
    Jx: np.ndarray | None = None  # G_z at this point, or at the neighbour it was taken from (chord)
    z_best: np.ndarray | None = None  # the state plus Newton's next step (predictor input; u is the evaluated one)
    jac_age: int = 0  # 0: Jx and mu computed at this point; k: inherited over k natural steps

    @property
    def lam(self) -> float:
        return float(self.u[4])


def fold_gap(Jx) -> float:
    """min |eig(G_z)|: how far a half-period multiplier is from -1 (0 at a fold)."""
    return float(np.min(np.abs(np.linalg.eigvals(Jx))))


def arc_point(phase, q: ArcPoint) -> ResponsePoint:
    """The engine's point as a point of the response (not at a requested frequency)."""
    Jx = q.jacobian_evaluation.J
    return ResponsePoint(phase, q.u, q.evaluation.payload, float(np.linalg.det(Jx)), fold_gap(Jx),
                         1 if q.tangent[4] >= 0 else -1, False, q.tangent, Jx=Jx)


def settle(design: Design, frequency_hz: float, osc: Oscillator, rtol: float) -> SettledMotion | None:
    """The motion the wing settles on at ``frequency_hz`` (Hz) where the response found no period-1 orbit.

    A steady state that looks for subharmonic orbits (``Shooting.max_periods``) gives a period-n
    orbit; where it finds none that the march repeats, the wing's motion marched from the
    one-harmonic guess for ``SUBHARMONIC_MARCH`` periods, then ``APERIODIC_PERIODS`` more, is
    aperiodic: its means (lift, input power) over those periods and its largest flapping and
    rotation amplitudes there. None where neither the shooting nor the march succeeds (a solver
    failure). ``osc``: the sweep's kernel model; ``rtol``: the integration tolerance.
    """
    ss = steady_state(design, frequency_hz, method=Shooting(rtol=rtol), oscillator=osc)
    if ss.converged:
        return SettledMotion(float(frequency_hz), int(ss.periods), ss.flap_amplitude_deg, ss.max_rotation_deg,
                             ss.mean_lift_N, ss.mean_input_power_W, ss.floquet_max_abs, bool(ss.stable), ss.message)
    o = osc.at_frequency(frequency_hz)
    T = 1.0 / frequency_hz
    t_g, y_g = harmonic_guess(o)
    t_start = t_g + SUBHARMONIC_MARCH * T
    n = APERIODIC_PERIODS * _SAMPLES_PER_PERIOD
    t_out = t_start + np.linspace(0.0, APERIODIC_PERIODS * T, n + 1)
    tr = run(o, y_g, t_g, t_out[-1], np.concatenate([[t_g], t_out]), rtol=rtol, atol=rtol * 1e-3)
    if not tr.ok:
        return None
    Y = tr.y[1:]
    means = (Y[-1, 4:] - Y[0, 4:]) / (APERIODIC_PERIODS * T)
    return SettledMotion(float(frequency_hz), 0, math.degrees(float(np.max(np.abs(Y[:, 0])))),
                         math.degrees(float(np.max(np.abs(Y[:, 1])))), float(means[0]), float(means[1]),
                         float("nan"), False,
                         f"aperiodic: {ss.message}; means and extremes over {APERIODIC_PERIODS} drive periods "
                         f"after a march of {SUBHARMONIC_MARCH}")
