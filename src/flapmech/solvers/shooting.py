"""Periodic steady state by Newton shooting: ``flapmech.steady_state(design, frequency_hz)``.

The driven wing's steady response is odd under a half-period shift (theta, psi and their rates
change sign when t -> t + T/2; the mirror symmetry of the model). Its orbit is therefore a fixed
point of the half-period map composed with a sign flip:

    F(y0) = H(y0) + y0 = 0,    H: y(t0) -> y(t0 + T/2),

solved by Newton's method with dF/dy0 = Phi + I, where the monodromy Phi of the half-period map
is integrated with the same Runge-Kutta stages as the orbit and carries the saltation matrices of
the lock switches (flapmech/hybrid/integrator.py). The section time t0 is taken where the wing rotates
freely (no lock, no hold at the stop), so the map is smooth there. The full-period monodromy is
(-Phi)^2 = Phi^2; its eigenvalues are the Floquet multipliers. ``symmetric=False`` shoots over
the whole period instead (for orbits that break the symmetry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from flapmech.design import Design
from flapmech.dynamics.model import AERO_ON, OMEGA, PSI_STAR, Oscillator, outputs_along
from flapmech.solvers.simulate import run
from flapmech.dynamics.springs import lock_state
from flapmech.errors import check_range
from flapmech.results import Result, draw_panels
from flapmech.solvers.newton import MapEvaluation, Newton, newton


#: Drive periods marched (from the one-harmonic guess) to find a subharmonic orbit's period, and
#: how closely the march must repeat itself after n periods (scaled state) to be taken as one.
SUBHARMONIC_MARCH = 60
SUBHARMONIC_CLOSURE = 1e-5

#: A half period takes a few hundred steps; an iterate that needs this many has left the orbit's
#: neighbourhood (a Newton step into a chattering state) and is abandoned.
MAX_STEPS_PER_HALF_PERIOD = 200_000

#: The Floquet multipliers come from a Jacobian computed within this many tolerances of the orbit:
#: an evaluation Newton integrates without the variational equations (predicted to converge)
#: carries them where the iterate before it was farther (a good seed reaches the fine tolerance
#: in fewer, longer steps). They cost no right-hand sides, only time.
MULTIPLIERS_WITHIN = 10.0

#: A whole-period orbit whose half period maps its section state to minus itself within this many
#: tolerances is the mirror-symmetric orbit (the ones that break the symmetry miss it by ~1e-3).
MIRROR_WITHIN = 10.0


@dataclass(frozen=True)
class Shooting:
    """Settings of the shooting solver (an immutable strategy object).

    rtol : integration tolerance of the converged orbit (1e-7 gives cycle means to about 1e-8).
    coarse_rtol : integration tolerance of the first Newton iteration far from the orbit (the later
    ones before the fine stage, nearer, at the geometric mean of coarse_rtol and rtol: a step from
    there lands within the fine map's tolerance, where one from coarse_rtol lands at its error).
    seed_rtol, seed_capture : a cold solve's first iteration, from the seed (:func:`harmonic_guess`,
    0.15-0.35 from the orbit), integrates at ``seed_rtol`` with the wing held at the stop once its
    next bounce would rise less than ``seed_capture`` psi* (every other iteration, and the orbit:
    1e-3 psi*, ``simulate.run``'s): a map within ~1e-3 of the orbit's, whose Newton step lands
    about as near the orbit as one on the fine map, for a quarter of its right-hand sides.
    fine_predicted : from the seed, the coarse stage ends where the next iterate is predicted
    (C r^2) within this fraction of ``tol`` (``Newton.fine_predicted``; 0: where the residual falls
    below ``Newton.coarse_until``): a fine evaluation that lands above tol needs another, which
    costs more than one more coarse one.
    tol : Newton tolerance on the scaled periodicity residual (rad, and rad/s divided by omega).
    max_iter : Newton iterations at most.
    transient_cycles : drive periods integrated from the initial guess before Newton starts.
    symmetric : shoot over half a period using the mirror symmetry (default) or the whole period.
    samples : output samples per period of the returned time histories.
    periods : the orbit's period in drive periods; > 1 shoots over that many (a subharmonic orbit,
    whole periods, ``symmetric`` not used).
    max_periods : where no period-1 orbit is found (or only an unstable one that breaks the
    symmetry), march from the one-harmonic guess for
    ``SUBHARMONIC_MARCH`` periods and shoot for an orbit of up to this many periods that the march
    repeats (1: do not look). Near a graze of the lock the attractor can be period 2 or 3.
    """

    rtol: float = 1e-7
    tol: float = 1e-6
    max_iter: int = 25
    transient_cycles: float = 0.0
    symmetric: bool = True
    samples: int = 256
    coarse_rtol: float = 1e-5
    periods: int = 1
    max_periods: int = 6
    seed_rtol: float = 1e-2
    seed_capture: float = 1e-2
    fine_predicted: float = 0.1


@dataclass(frozen=True, repr=False)
class SteadyState(Result):
    """The periodic steady state of one wing at one drive frequency (SI; one wing).

    Cycle means follow Eqs. (23)-(24). ``phase_lag_deg`` is the lag of theta's fundamental
    behind the drive phi. ``floquet_multipliers`` are the eigenvalues of the full-period monodromy
    (|mu| < 1 for all: ``stable``). ``residual`` is the scaled periodicity residual; ``converged``
    says whether it met the tolerance -- a result with ``converged=False`` is not a steady state.
    """

    frequency_hz: float
    flap_amplitude_deg: float
    max_rotation_deg: float
    mean_lift_N: float
    mean_input_power_W: float
    mean_aero_power_W: float
    mean_loss_power_W: float
    max_drive_torque_Nm: float
    phase_lag_deg: float
    floquet_multipliers: np.ndarray
    floquet_max_abs: float
    stable: bool
    converged: bool
    residual: float
    iterations: int
    message: str
    t: np.ndarray
    theta_rad: np.ndarray
    psi_rad: np.ndarray
    theta_dot_rad_s: np.ndarray
    psi_dot_rad_s: np.ndarray
    phi_rad: np.ndarray
    lift_N: np.ndarray
    input_power_W: np.ndarray
    section_time_s: float = 0.0
    section_state: np.ndarray = field(default_factory=lambda: np.zeros(4))
    model: dict = field(default_factory=dict, repr=False)
    rhs_evaluations: int = 0  # right-hand sides the solve evaluated (Newton, transient): its cost
    symmetric_orbit: bool = True  # found as a mirror-symmetric orbit (half-period shooting)
    periods: int = 1  # the orbit repeats after this many drive periods (> 1: a subharmonic)
    # limits the orbit passes (flapping past 90 deg, power above an actuator's share), one line each;
    # the solver knows no actuator: the application that judges the orbit fills them in
    warnings: tuple = ()

    def summary(self) -> dict:
        """Scalars, as ``flapmech steady --json`` prints them."""
        return dict(
            frequency_hz=self.frequency_hz, flap_amplitude_deg=self.flap_amplitude_deg,
            max_rotation_deg=self.max_rotation_deg, mean_lift_N=self.mean_lift_N,
            mean_input_power_W=self.mean_input_power_W, mean_aero_power_W=self.mean_aero_power_W,
            mean_loss_power_W=self.mean_loss_power_W, max_drive_torque_Nm=self.max_drive_torque_Nm,
            phase_lag_deg=self.phase_lag_deg, converged=self.converged, stable=self.stable,
            floquet_max_abs=self.floquet_max_abs, residual=self.residual, iterations=self.iterations,
            message=self.message, symmetric_orbit=self.symmetric_orbit, periods=self.periods, model=self.model,
            warnings=list(self.warnings))

    def _record(self) -> dict:
        """:meth:`summary`: ``to_dict()`` is what ``flapmech steady --json`` prints."""
        return self.summary()

    def _repr_title(self) -> str:
        return f"SteadyState at {self.frequency_hz:g} Hz" + (
            f" (period {self.periods} drive periods)" if self.periods > 1 else "")

    def _repr_figures(self) -> dict:
        return dict(flap_amplitude_deg=self.flap_amplitude_deg, max_rotation_deg=self.max_rotation_deg,
                    mean_lift_N=self.mean_lift_N, mean_input_power_W=self.mean_input_power_W,
                    floquet_max_abs=self.floquet_max_abs, stable=self.stable)

    def to_xarray(self):
        import xarray as xr

        names = ("theta_rad", "psi_rad", "theta_dot_rad_s", "psi_dot_rad_s", "phi_rad", "lift_N", "input_power_W")
        attrs = {k: v for k, v in self.summary().items() if k != "model"}
        attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in attrs.items()}
        return xr.Dataset({n: ("time_s", getattr(self, n)) for n in names}, coords={"time_s": self.t}, attrs=attrs)

    def plot(self, ax=None):
        """One steady period (Fig. 6): theta with the drive phi (the main panel), psi against the
        lock, and the lift. ``ax``: one Axes (the main panel), three (every panel), or None for a
        new Figure (no pyplot). Returns the Figure."""
        from flapmech.style import label_hline, legend_outside

        tc = (self.t - self.t[0]) * self.frequency_hz

        def flapping(a):
            a.plot(tc, np.degrees(self.theta_rad), lw=2, label="flapping θ")
            a.plot(tc, np.degrees(self.phi_rad), "--", color="0.5", label="drive φ")
            a.set_ylabel("flapping angle (deg)")
            legend_outside(a)

        def rotation(a):
            a.plot(tc, np.degrees(self.psi_rad), color="C1", lw=2)
            ps = math.degrees(self.model.get("lock_angle_rad", float("nan")))
            if math.isfinite(ps):
                for v in (ps, -ps):
                    label_hline(a, v, f"lock {v:+.0f}°")
            a.set_ylabel("rotation ψ (deg)")

        def lift(a):
            a.plot(tc, self.lift_N * 1e3, color="C2")
            label_hline(a, self.mean_lift_N * 1e3, f"mean\n{self.mean_lift_N * 1e3:.1f} mN", color="C2", ls="--")
            a.set_ylabel("lift, one wing (mN)")

        fig, axes = draw_panels(ax, (flapping, rotation, lift), figsize=(7, 6), sharex=True)
        axes[-1].set_xlabel("time (drive periods)")
        axes[0].set_title(f"periodic steady state at {self.frequency_hz:.4g} Hz"
                          + (f", period {self.periods} drive periods" if self.periods > 1 else "")
                          + ("" if self.converged else " (NOT converged)"))
        for a in axes:
            a.grid(alpha=0.3)
        return fig


def _scale(w):
    return np.array([1.0, 1.0, 1.0 / w, 1.0 / w])


#: The flip's stiffening of the flapping at stroke reversal, k_flip = FLIP_STIFFNESS rho omega^2
#: sum r^2 c^2 dr (N m/rad; the coefficient is dimensionless). The normal force of the flip (the
#: (3/4) c psi_dot of Eq. 8 at radius r, against theta at theta = +-A) has the moment
#: rho r^2 c^2 |theta_dot| psi_dot per strip, with psi_dot ~ psi* omega: the stiffness scales with
#: the air's moment, not with the flapping inertia. Fitted to the converged orbits at 9.2 Hz, it
#: grows 1.48-1.54x from a span of 149 to 171 mm (sum r^2 c^2 dr 1.51x; J(psi*), mostly the
#: holder's, 1.10x). The coefficient is the default design's, 0.15 J(psi*) omega^2 there (the
#: least of the 0.15-0.24 J(psi*) omega^2 fitted from 7.5 to 12 Hz: the seed's error in phase
#: costs more Newton steps below resonance than above it).
FLIP_STIFFNESS = 0.26512


def harmonic_guess(osc: Oscillator, flip: bool = False):
    """A first guess of the orbit from one-harmonic balance of the flapping equation.

    With psi held at the lock, theta obeys J theta_dd + c theta_d + K_f1 theta = K_f1 phi, with J
    the flapping inertia at psi* and c the viscous damping that dissipates the same power as the
    blade elements do for theta = A sin(omega t - lag) (mean |theta_d|^3 = 4/(3 pi) (A omega)^3).
    Returns (t0, y0) at the stroke reversal theta = +A, where the wing is taken half-way through
    its rotation from -psi* to +psi*, turning over about a quarter period.

    ``flip``: model the flip at stroke reversal (the seed of the periodic steady state): where the
    air acts, the flip's normal force adds the stiffness ``FLIP_STIFFNESS`` rho omega^2 sum r^2 c^2 dr
    to K_f1, and the rotation turns sinusoidally over half a period,
    psi = -psi* cos(omega (t - t_r) + pi/3) from psi = -psi*/2 at the reversal t_r of that
    motion (rate (sqrt 3 / 2) psi* omega there). The state is given at the same t0 (the
    reversal of the guess without the flip), so that the section, and with it the sampling of
    the orbit, stays where it was. Without ``flip``, the one-harmonic guess above (the
    subharmonic search's march and the drive train's start-up begin there).
    """
    t0, A, _ = _one_harmonic(osc, 0.0)
    ps = osc.params[PSI_STAR]
    w = osc.params[OMEGA]
    if not (flip and osc.params[AERO_ON]):
        return t0, np.array([A, -0.5 * ps, 0.0, 4.0 * ps * w / math.pi])
    from flapmech.dynamics.model import RHO

    st = osc.strips
    k_flip = FLIP_STIFFNESS * osc.params[RHO] * w * w * float(np.sum(st.r_m ** 2 * st.chord_m ** 2 * st.width_m))
    t_r, A, lag = _one_harmonic(osc, k_flip)
    arg = min(max(w * (t0 - t_r) + math.pi / 3.0, 0.0), math.pi)  # the flip's progress at t0
    return t0, np.array([A * math.sin(w * t0 - lag), -ps * math.cos(arg), A * w * math.cos(w * t0 - lag),
                         ps * w * math.sin(arg)])


def _one_harmonic(osc: Oscillator, flip_stiffness_Nm_per_rad: float):
    """One-harmonic balance of the flapping equation with the stiffness K_f1 + ``flip_stiffness_Nm_per_rad``
    against the inertia J(psi*): (t at theta = +A, A in rad, lag in rad with theta = A sin(omega t - lag))."""
    from flapmech.aerodynamics.coefficients import normal_force_coefficient
    from flapmech.dynamics.model import AERO, KF1, PHI0, RHO, flap_inertia_at_lock

    p = osc.params
    w = p[OMEGA]
    ps = p[PSI_STAR]
    J = flap_inertia_at_lock(p)  # Eq. (18) at the lock
    K = max(p[KF1], 1e-12)
    a = math.pi / 2 - ps
    cd = normal_force_coefficient(a, int(p[AERO])) * math.sin(a) if p[AERO_ON] else 0.0
    st = osc.strips
    I3 = float(np.sum(st.r_m ** 3 * st.chord_m * st.width_m))
    A = p[PHI0]
    for _ in range(30):
        c = p[RHO] * cd * I3 * 4.0 / (3.0 * math.pi) * A * w
        H = K / complex(K + flip_stiffness_Nm_per_rad - J * w * w, c * w)
        A_new = min(abs(H) * p[PHI0], 0.95 * math.pi)
        if abs(A_new - A) <= 1e-6 * A_new:
            A = A_new
            break
        A = 0.5 * (A + A_new)
    lag = -math.atan2(H.imag, H.real)  # theta = A sin(omega t - lag)
    return (math.pi / 2 + lag) / w, A, lag  # theta = +A, theta_d = 0


def _section(osc, y_start, t_start, cycles, rtol):
    """Integrate a transient; return a section (t0, y0, s0) in its last period where the wing is free,
    and the right-hand sides it took."""
    w = osc.params[OMEGA]
    T = 2 * math.pi / w
    n = 128
    t_last = np.linspace(t_start + (cycles - 1) * T, t_start + cycles * T, n + 1)
    tr = run(osc, y_start, t_start, t_start + cycles * T, t_last, rtol=rtol, atol=rtol * 1e-3)
    if not tr.ok:
        return None
    Y, S = tr.y, tr.lock_state
    psi = Y[:, 1]
    ok = np.where((S[:-1] == 0) & (np.sign(psi[:-1]) != np.sign(psi[1:])))[0]
    if ok.size == 0:
        free = np.where(S == 0)[0]
        if free.size == 0:
            return (t_last[0], Y[0, :4].copy(), int(S[0])), tr.n_fev
        k = free[0]
    else:
        k = ok[0]
    return (t_last[k], Y[k, :4].copy(), int(S[k])), tr.n_fev


def steady_state(design: Design, frequency_hz: float | None = None, *, method: Shooting = Shooting(),
                 initial=None, oscillator: Oscillator | None = None) -> SteadyState:
    """The periodic steady state of one wing driven at ``frequency_hz`` (default: the design's).

    Parameters
    ----------
    design : Design
    frequency_hz : float, optional
        Drive frequency (Hz).
    method : Shooting
        Solver settings.
    initial : tuple (t0, y0), optional
        A guess of the orbit's state ``y0`` = (theta, psi, theta_dot, psi_dot) at time ``t0``
        (e.g. from a neighbouring frequency); Newton starts there without a transient.
    oscillator : Oscillator, optional
        A prepared kernel model (physics switched off for analytic checks).

    Without ``initial``, Newton starts from a one-harmonic estimate with the flip at stroke
    reversal (:func:`harmonic_guess`); if that does not converge, it starts again after a
    three-period transient from it, and if the half-period (mirror-symmetric) shooting still fails
    -- the orbit may have broken the symmetry, which the lock and the capture at the stop allow --
    it shoots over the whole period from a longer transient (and, where that orbit is the
    mirror-symmetric one after all, over half a period from it). Where the symmetric orbit found
    is unstable, a stable one that breaks the symmetry (whole period, after the longer transient)
    is returned instead if there is one. If that finds no orbit, or only an unstable one (where the
    wing grazes its lock), it looks for the subharmonic orbit a march settles on
    (``Shooting.max_periods``) and returns it if it converges (and is stable, in the second case):
    the result's ``periods`` says how many drive periods it repeats after.
    """
    out = _solve(design, frequency_hz, method, initial, oscillator)
    symmetric = method.symmetric and method.periods == 1
    if initial is not None or (out.converged and (out.stable or not symmetric)):
        return out
    n_fev = out.rhs_evaluations
    retries = []
    if method.transient_cycles < 3:
        retries.append(replace(method, transient_cycles=3.0))
    if method.symmetric:
        retries.append(replace(method, transient_cycles=max(method.transient_cycles, 10.0), symmetric=False))
    for m in retries if not out.converged else ():
        out = _solve(design, frequency_hz, m, None, oscillator)
        n_fev += out.rhs_evaluations
        if out.converged:
            break
    if out.converged and symmetric and out.symmetric_orbit and not out.stable:
        # an unstable symmetric orbit: where it lost its stability by breaking the symmetry, the wing
        # settles on a stable orbit that breaks it, found over the whole period after a transient
        alt = _solve(design, frequency_hz, retries[-1], None, oscillator)
        n_fev += alt.rhs_evaluations
        if alt.converged and alt.stable and mirror_residual(alt) > MIRROR_WITHIN * method.tol:
            out = alt
    if out.converged and symmetric and not out.symmetric_orbit and mirror_residual(out) <= (
            MIRROR_WITHIN * method.tol):
        # the whole-period shooting found the mirror-symmetric orbit the half-period one missed (its
        # Newton stalled near a graze of the lock): the symmetric orbit, from there
        sym = _solve(design, frequency_hz, method, (out.section_time_s, out.section_state), oscillator)
        n_fev += sym.rhs_evaluations
        if sym.converged:
            out = sym
    # no period-1 orbit, or only an unstable one that breaks the symmetry (where the wing grazes its
    # lock): the motion may settle on a subharmonic orbit instead
    lost = not out.converged or (not out.symmetric_orbit and not out.stable)
    if lost and method.periods == 1 and method.max_periods > 1:
        sub = _subharmonic(design, frequency_hz, method, oscillator,
                           "unstable" if out.converged else "not found")
        n_fev += sub.rhs_evaluations
        if sub.converged and (sub.stable or not out.converged):
            out = sub
        elif not out.converged:
            out = replace(out, message=f"{out.message}; {sub.message}")
    return out if n_fev == out.rhs_evaluations else replace(out, rhs_evaluations=n_fev)


def mirror_residual(ss: SteadyState) -> float:
    """How far a whole-period orbit is from the mirror symmetry: max |y(t0 + T/2) + y(t0)|, scaled
    as the shooting residual (0 for a symmetric orbit; ~1e-3 where the wing grazes its lock)."""
    n = ss.t.size - 1
    if n < 2 or n % 2:
        return math.inf
    y = np.array([ss.theta_rad, ss.psi_rad, ss.theta_dot_rad_s, ss.psi_dot_rad_s])
    return float(np.max(np.abs(_scale(2 * math.pi * ss.frequency_hz) * (y[:, n // 2] + y[:, 0]))))


def _subharmonic(design, frequency_hz, method, oscillator, why="not found") -> SteadyState:
    """March from the one-harmonic guess, find the fewest periods n <= max_periods after which the
    motion repeats itself, and shoot over n periods from a section of the march's end, at the fine
    tolerance from the start (near a graze the map is only as smooth as its integration), and once
    more at 1/100 of it if that stalls."""
    f = design.drive.frequency_hz if frequency_hz is None else frequency_hz
    osc = (oscillator or Oscillator.from_design(design)).at_frequency(f)
    T = 1.0 / f
    t_g, y_g = harmonic_guess(osc)
    m = SUBHARMONIC_MARCH
    tr = run(osc, y_g, t_g, t_g + m * T, t_g + T * np.arange(m + 1), rtol=method.rtol, atol=method.rtol * 1e-3)
    if not tr.ok:
        return replace(_failed(osc, f, "the subharmonic search's march failed"), rhs_evaluations=tr.n_fev)
    X = tr.y[:, :4] * _scale(osc.params[OMEGA])
    n_max = min(int(method.max_periods), m // 4)
    closure = [float(np.max(np.abs(X[m - n + 1:] - X[m - 2 * n + 1:m - n + 1]))) for n in range(1, n_max + 1)]
    n = next((k + 1 for k, c in enumerate(closure) if c <= SUBHARMONIC_CLOSURE), None)
    if n is None or n == 1:
        what = (f"marched {m} periods, the motion repeats itself after 1 to {n_max} periods to no better than "
                f"{min(closure):.1e} (aperiodic, e.g. where the wing grazes its lock)") if n is None else \
            "the march repeats itself every period, but no period-1 orbit converged from it"
        return replace(_failed(osc, f, f"no subharmonic orbit: {what}"), rhs_evaluations=tr.n_fev)
    sec = _section(osc, tr.y_end[:4], t_g + m * T, 1, method.rtol)
    if sec is None:
        return replace(_failed(osc, f, "the subharmonic search's march failed"), rhs_evaluations=tr.n_fev)
    (t0, x, _), n_sec = sec
    n_fev = tr.n_fev + n_sec
    for rtol in (method.rtol, max(method.rtol * 1e-2, 1e-12)):
        m_n = replace(method, periods=n, symmetric=False, max_periods=1, rtol=rtol, coarse_rtol=rtol)
        out = _solve(design, f, m_n, (t0, x), oscillator)
        n_fev += out.rhs_evaluations
        if out.converged:
            break
    msg = (f"converged to a period-{n} orbit (the period-1 orbit: {why}; the motion "
           f"marched from the one-harmonic guess repeats itself every {n} periods"
           + ("" if rtol == method.rtol else f"; integrated at rtol {rtol:.0e}") + ")") if out.converged else \
        f"the period-{n} orbit the march suggests did not converge: {out.message}"
    return replace(out, message=msg, rhs_evaluations=n_fev)


def _solve(design, frequency_hz, method, initial, oscillator) -> SteadyState:
    f = design.drive.frequency_hz if frequency_hz is None else frequency_hz
    f = check_range(f, "frequency_hz", 0, 1000, lo_open=True, unit="Hz")
    osc = (oscillator or Oscillator.from_design(design)).at_frequency(f)
    w = osc.params[OMEGA]
    T = 1.0 / f
    n_per = max(int(method.periods), 1)
    symmetric = bool(method.symmetric) and n_per == 1
    span = T / 2 if symmetric else n_per * T
    sign = -1.0 if symmetric else 1.0
    D = _scale(w)
    D_rows, D_cols = D[:, None], D[None, :]
    sign_eye = sign * np.eye(4)
    n_transient = 0
    if initial is None:
        t_g, y_g = harmonic_guess(osc, flip=True)
        if method.transient_cycles > 0:
            sec = _section(osc, y_g, t_g, method.transient_cycles, 1e-6)
            if sec is None:
                return _failed(osc, f, "the transient integration failed")
            (t0, x, s0), n_transient = sec
        else:
            t0, x, s0 = t_g, y_g, 0
    else:
        t0, x = float(initial[0]), np.asarray(initial[1], float).copy()
        s0 = int(lock_state(x[1], osc.params[PSI_STAR]))
    n_span = int(method.samples) // 2 if symmetric else int(method.samples) * n_per
    t_out = t0 + _grid(span, n_span + 1)  # sampled as it goes: the last one is the result
    held = s0 not in (-1, 0, 1)
    from_seed = initial is None and method.transient_cycles <= 0
    n_fev = [n_transient]
    last_fine = [math.inf]  # the residual of the last fine evaluation
    last_any = [math.inf]  # ... of the last evaluation

    def evaluate(z, with_var, fine):
        x = z / D
        with_var = with_var or (fine and last_fine[0] > MULTIPLIERS_WITHIN * method.tol)
        s = s0 if held else int(lock_state(x[1], osc.params[PSI_STAR]))
        seed = {}  # run's own bounce capture, but at the seed
        if fine:
            rtol = method.rtol
        elif math.isinf(last_any[0]) and from_seed:
            # the step from the seed lands 5e-4-0.08 from the orbit however exact its map (the seed's
            # error, squared): the integration error and the last bounces (below seed_capture psi*)
            # move it little farther, for a quarter of the right-hand sides
            rtol = max(method.seed_rtol, method.rtol)
            seed = dict(capture=method.seed_capture)
        elif math.isinf(last_any[0]):
            rtol = max(method.coarse_rtol, method.rtol)
        else:
            rtol = math.sqrt(max(method.coarse_rtol, method.rtol) * method.rtol)
        tr = run(osc, x, t0, t0 + span, t_out, s0=s, rtol=rtol, atol=rtol * 1e-3, monodromy=with_var,
                 max_steps=MAX_STEPS_PER_HALF_PERIOD, **seed)
        n_fev[0] += tr.n_fev
        if not tr.ok:
            return None
        J = D_rows * (tr.monodromy - sign_eye) / D_cols if with_var else None
        F = D * (tr.y_end[:4] - sign * x)
        last_any[0] = float(np.abs(F).max())
        if fine:
            last_fine[0] = last_any[0]
        return MapEvaluation(F, J, (x, tr))

    nm = newton(evaluate, D * x, _newton(method.tol, method.max_iter,
                                         method.fine_predicted * method.tol if from_seed else 0.0),
                fine_from_start=method.coarse_rtol <= method.rtol)
    if nm.evaluation is None:
        return replace(_failed(osc, f, nm.message), rhs_evaluations=n_fev[0])
    x_tr, tr = nm.evaluation.payload
    Phi = None if nm.jacobian is None else D_cols * nm.jacobian / D_rows + sign_eye
    return _finish(osc, f, t0, x_tr, tr, Phi, symmetric, n_per, nm.converged, nm.residual, nm.iterations, nm.message,
                   n_fev[0])


@lru_cache(maxsize=64)
def _newton(tol, max_iter, fine_predicted) -> Newton:
    """The Newton settings of a solve (immutable: the solves with the same ones share them)."""
    return Newton(tol=tol, max_iter=max_iter, fine_predicted=fine_predicted)


@lru_cache(maxsize=64)
def _grid(span: float, n: int) -> np.ndarray:
    """``np.linspace(0, span, n)``, read-only (the solves at one frequency share it)."""
    g = np.linspace(0.0, span, n)
    g.setflags(write=False)
    return g


def _finish(osc, f, t0, x, tr, Phi, symmetric, periods, converged, res, it, msg, n_fev):
    """The result from the converged iterate's own trajectory ``tr`` (started at x), monodromy ``Phi``
    (of the half period if ``symmetric``, else of the ``periods`` drive periods), after ``n_fev``
    right-hand sides."""
    T = periods / f
    n_span = tr.t.size - 1
    Y = tr.y
    if symmetric:
        # the second half period is the first with the sign of the mechanical states flipped
        half = Y
        Y = np.empty((2 * n_span + 1, half.shape[1]))
        Y[:n_span + 1] = half
        np.multiply(half[1:, :4], -1, out=Y[n_span + 1:, :4])
        np.add(half[1:, 4:], half[-1, 4:] - half[0, 4:], out=Y[n_span + 1:, 4:])
        t = t0 + _grid(T, 2 * n_span + 1)
    else:
        t = tr.t
    means = (Y[-1, 4:] - Y[0, 4:]) / T
    out = np.empty((t.size, 6))  # every row written
    outputs_along(t, np.ascontiguousarray(Y), *osc.kernel_args, out)
    mu = np.linalg.eigvals(Phi @ Phi if symmetric else Phi)
    mu_max = float(np.abs(mu).max())
    theta = Y[:, 0]
    amp = _peak(theta)
    # phase of theta's fundamental behind phi (phi = Phi_o sin(omega t))
    ph = np.exp(-2j * math.pi * f * t[:-1])
    th1 = (theta[:-1] * ph).sum()
    phi1 = (out[:-1, 5] * ph).sum()
    lag = math.degrees(math.atan2((phi1 / th1).imag, (phi1 / th1).real)) if abs(th1) > 0 else float("nan")
    return SteadyState(
        frequency_hz=f, flap_amplitude_deg=math.degrees(amp), max_rotation_deg=math.degrees(_peak(Y[:, 1])),
        mean_lift_N=float(means[0]), mean_input_power_W=float(means[1]), mean_aero_power_W=float(means[2]),
        mean_loss_power_W=float(means[3]), max_drive_torque_Nm=float(np.abs(out[:, 2]).max()),
        phase_lag_deg=lag, floquet_multipliers=mu, floquet_max_abs=mu_max, stable=bool(converged and mu_max < 1.0),
        converged=converged, residual=float(res), iterations=int(it), message=msg, t=t,
        theta_rad=theta, psi_rad=Y[:, 1], theta_dot_rad_s=Y[:, 2], psi_dot_rad_s=Y[:, 3], phi_rad=out[:, 5],
        lift_N=out[:, 0], input_power_W=out[:, 3], section_time_s=float(t0), section_state=np.asarray(x).copy(),
        model=osc.model_dict(), periods=int(periods), rhs_evaluations=n_fev, symmetric_orbit=symmetric)


def _peak(v: np.ndarray) -> float:
    """max |v| of a sampled periodic signal, refined by a parabola through the largest sample."""
    a = np.abs(v)
    k = int(a.argmax())
    if 0 < k < len(v) - 1:
        y0, y1, y2 = a[k - 1], a[k], a[k + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            return float(y1 - 0.125 * (y2 - y0) ** 2 / den)
    return float(a[k])


def _failed(osc, f, msg):
    nan = float("nan")
    e = np.zeros(0)
    return SteadyState(f, nan, nan, nan, nan, nan, nan, nan, nan, np.full(4, np.nan), nan, False, False, nan, 0, msg,
                       e, e, e, e, e, e, e, e, model=osc.model_dict())
