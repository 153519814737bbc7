"""Time simulation of the driven wing (Fig. 6): ``flapmech.simulate(design, frequency_hz, cycles)``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flapmech.design import Design
from flapmech.dynamics.model import AERO_ON, N_STATE, OMEGA, PSI_STAR, Oscillator, outputs_along
from flapmech.dynamics.springs import lock_state
from flapmech.dynamics.wing_system import KINKS
from flapmech.errors import InputError, check_range
from flapmech.hybrid.integrator import STATUS_OK, STATUS_TEXT, integrate
from flapmech.hybrid.systems import WING
from flapmech.results import Result, draw_panels

_NO_ARRAY = np.zeros(0)
_KINKS = np.array(KINKS, dtype=np.int64)
_NO_KINKS = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True)
class Trajectory:
    """Raw result of one integration: states at output times plus solver diagnostics."""

    t: np.ndarray
    y: np.ndarray  # (n_t, N_STATE)
    lock_state: np.ndarray
    y_end: np.ndarray
    s_end: int
    status: int
    n_steps: int
    n_rejected: int
    event_times: np.ndarray
    event_states: np.ndarray
    monodromy: np.ndarray | None = None  # d y_end / d y0 of the mechanical states, when asked for
    n_fev: int = 0  # right-hand-side evaluations (not counting the lock tests on the dense output)

    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK

    @property
    def message(self) -> str:
        return STATUS_TEXT.get(self.status, "unknown")


def run(osc: Oscillator, y0, t0: float, t1: float, t_out=None, *, s0: int | None = None, rtol: float = 1e-10,
        atol: float = 1e-12, h_max: float | None = None, max_steps: int = 5_000_000, max_events: int = 4096,
        capture: float = 1e-3, monodromy: bool = False) -> Trajectory:
    """Integrate ``osc`` from ``t0`` to ``t1``, returning states at ``t_out`` (defaults to the end points).

    ``atol`` is relative to the natural scales (1 rad, omega rad/s) of each mechanical state; the
    running integrals use the same rtol. A wing whose next bounce off the paper-law stop would
    rise less than ``capture * psi*`` is held at the stop instead of bouncing ever smaller bounces.
    """
    y = np.zeros(N_STATE)
    y0 = np.asarray(y0, dtype=float)
    y[: y0.size] = y0
    p, r, c, dr = osc.writable_kernel_args
    w = float(p[OMEGA])
    period = 2 * math.pi / w
    if s0 is None:
        s0 = int(lock_state(y[1], p[PSI_STAR]))
    if h_max is None:
        h_max = period / 40.0
    t_out = np.array([t0, t1]) if t_out is None else np.ascontiguousarray(t_out, dtype=float)
    Y = np.full((t_out.size, N_STATE), np.nan)
    S = np.zeros((t_out.size, 1), dtype=np.int64)
    # the kernel writes an event before it counts it, and only the counted ones are read
    ev_t = np.empty(max_events)
    ev_k = np.empty(max_events, dtype=np.int64)
    ev_s = np.empty(max_events, dtype=np.int64)
    # atol relative to the natural scales (1 rad, omega rad/s); the running integrals are tiny in SI:
    # an absolute floor relative to their size
    a_int = atol * 1e-6
    atol_v = np.array([atol, atol, atol * w, atol * w, a_int, a_int, a_int, a_int])
    # without the variational equations the kernel only reads the monodromy's shape
    Phi = np.eye(4) if monodromy else np.empty((4, 4))
    s = np.array([int(s0)], dtype=np.int64)
    P = (p, r, c, dr, _NO_ARRAY, _NO_ARRAY)
    kinks = _KINKS if p[AERO_ON] != 0.0 else _NO_KINKS
    y_end, _, status, n_steps, n_rej, n_ev, _, n_fev = integrate(
        WING, P, y, s, float(t0), float(t1), float(rtol), atol_v, period / 200.0, float(h_max),
        t_out, Y, S, ev_t, ev_k, ev_s, int(max_steps), float(capture), bool(monodromy), Phi, kinks)
    s_end = s[0]
    S = S[:, 0]
    n_ev = min(n_ev, max_events)
    return Trajectory(t_out, Y, S, y_end, int(s_end), int(status), int(n_steps), int(n_rej),
                      ev_t[:n_ev].copy(), ev_s[:n_ev].copy(), Phi if monodromy else None, int(n_fev))


@dataclass(frozen=True, repr=False)
class Simulation(Result):
    """A simulated time history of one wing (SI; angles in rad unless the name says deg).

    The cycle quantities (``flap_amplitude_deg``, ``mean_lift_N`` ...) are those of the last
    simulated drive period; whether that period is already the steady state is measured by
    ``cycle_to_cycle_change`` (relative change of the mean lift and power against the cycle
    before). ``converged`` says whether the integrator reached the end time (``message`` why not);
    a transient from rest need not be periodic yet. ``mean_loss_power_W`` is the power lost to
    spar friction and to the lock's capture impulses (Eq. 24's input minus the air's share).
    """

    design: Design
    frequency_hz: float
    t: np.ndarray
    theta_rad: np.ndarray
    psi_rad: np.ndarray
    theta_dot_rad_s: np.ndarray
    psi_dot_rad_s: np.ndarray
    phi_rad: np.ndarray
    lift_N: np.ndarray
    drag_N: np.ndarray
    drive_torque_Nm: np.ndarray
    input_power_W: np.ndarray
    aero_power_W: np.ndarray
    lock_state: np.ndarray
    flap_amplitude_deg: float
    max_rotation_deg: float
    mean_lift_N: float
    mean_input_power_W: float
    mean_aero_power_W: float
    mean_loss_power_W: float
    cycle_to_cycle_change: float
    converged: bool
    message: str
    n_steps: int
    model: dict = field(repr=False, default_factory=dict)
    # limits the last cycle passes (flapping past 90 deg, power above an actuator's share), one line
    # each; the solver knows no actuator: the application that judges the cycle fills them in
    warnings: tuple = ()

    @property
    def solver_ok(self) -> bool:
        """Older name of :attr:`converged` (the drive-train module still reads it)."""
        return self.converged

    @property
    def solver_message(self) -> str:
        """Older name of :attr:`message`."""
        return self.message

    def _repr_title(self) -> str:
        return f"Simulation of {self.design.name} at {self.frequency_hz:g} Hz, {self.summary_cycles()} cycles"

    def _repr_figures(self) -> dict:
        return dict(flap_amplitude_deg=self.flap_amplitude_deg, max_rotation_deg=self.max_rotation_deg,
                    mean_lift_N=self.mean_lift_N, mean_input_power_W=self.mean_input_power_W,
                    cycle_to_cycle_change=self.cycle_to_cycle_change)

    def summary_cycles(self) -> int:
        return int(round((self.t[-1] - self.t[0]) * self.frequency_hz))

    def _record(self) -> dict:
        """The cycle quantities and the resolved model: ``to_dict()`` is what ``flapmech simulate --json`` prints."""
        return dict(
            frequency_hz=self.frequency_hz,
            cycles=self.summary_cycles(),
            flap_amplitude_deg=self.flap_amplitude_deg,
            max_rotation_deg=self.max_rotation_deg,
            mean_lift_N=self.mean_lift_N,
            mean_input_power_W=self.mean_input_power_W,
            mean_aero_power_W=self.mean_aero_power_W,
            mean_loss_power_W=self.mean_loss_power_W,
            cycle_to_cycle_change=self.cycle_to_cycle_change,
            converged=self.converged,
            message=self.message,
            model=self.model,
            warnings=list(self.warnings),
        )

    def to_xarray(self):
        """The time histories as an ``xarray.Dataset`` along ``time_s``."""
        import xarray as xr

        names = ("theta_rad", "psi_rad", "theta_dot_rad_s", "psi_dot_rad_s", "phi_rad", "lift_N", "drag_N",
                 "drive_torque_Nm", "input_power_W", "aero_power_W", "lock_state")
        attrs = {k: v for k, v in self._record().items() if k != "model"}
        attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in attrs.items()}
        return xr.Dataset({n: ("time_s", getattr(self, n)) for n in names}, coords={"time_s": self.t}, attrs=attrs)

    def last_cycles(self, n: int = 2):
        """Boolean mask of the samples in the last ``n`` drive periods."""
        return self.t >= self.t[-1] - n / self.frequency_hz - 1e-12

    def plot(self, ax=None, cycles: int = 3):
        """Fig. 6 over the last ``cycles`` periods: theta with the drive phi (the main panel), psi
        against the lock, and the lift (deg, mN).

        ``ax``: one Axes (the main panel), three (every panel), or None for a new Figure (no
        pyplot). Returns the Figure.
        """
        from flapmech.style import label_hline, legend_outside

        m = self.last_cycles(cycles)
        tc = (self.t[m] - self.t[m][0]) * self.frequency_hz

        def flapping(a):
            a.plot(tc, np.degrees(self.theta_rad[m]), color="C0", lw=2, label="flapping θ")
            a.plot(tc, np.degrees(self.phi_rad[m]), color="0.5", lw=1, ls="--", label="drive φ\n(four-bar)")
            a.set_ylabel("flapping angle (deg)")
            legend_outside(a)

        def rotation(a):
            a.plot(tc, np.degrees(self.psi_rad[m]), color="C1", lw=2)
            ps = math.degrees(self.design.springs.lock_angle_rad)
            for v in (ps, -ps):
                label_hline(a, v, f"lock {v:+.0f}°")
            a.set_ylabel("rotation ψ (deg)")

        def lift(a):
            a.plot(tc, self.lift_N[m] * 1e3, color="C2", lw=1.5)
            label_hline(a, self.mean_lift_N * 1e3, f"mean\n{self.mean_lift_N * 1e3:.1f} mN", color="C2", ls="--")
            a.set_ylabel("lift, one wing (mN)")

        fig, axes = draw_panels(ax, (flapping, rotation, lift), figsize=(7, 6.5), sharex=True)
        axes[0].set_title(f"{self.design.name}: steady flapping at {self.frequency_hz:.3g} Hz (Fig. 6)")
        axes[-1].set_xlabel("time (drive periods)")
        for a in axes:
            a.grid(alpha=0.3)
        return fig


@dataclass(frozen=True)
class Transient:
    """Settings of a time simulation (an immutable strategy object).

    rtol : relative tolerance of the integrator (its steps are adaptive).
    samples_per_cycle : output samples per drive period.
    """

    rtol: float = 1e-10
    samples_per_cycle: int = 200

    def __post_init__(self):
        check_range(self.rtol, "rtol", 1e-14, 1e-2)
        check_range(self.samples_per_cycle, "samples_per_cycle", 8, 1e5)


def simulate(design: Design, frequency_hz: float | None = None, cycles: float = 20, *,
             method: Transient = Transient(), initial=None, oscillator: Oscillator | None = None) -> Simulation:
    """Simulate one wing from ``initial`` (default: at rest) for ``cycles`` drive periods.

    Parameters
    ----------
    design : Design
    frequency_hz : float, optional
        Drive frequency (Hz); default ``design.drive.frequency_hz``.
    cycles : float
        Number of drive periods to simulate (> 0).
    method : Transient
        The integrator's tolerance and the output samples per period.
    initial : array_like, optional
        Initial (theta, psi, theta_dot, psi_dot) in rad and rad/s.
    oscillator : Oscillator, optional
        A prepared kernel model (e.g. with physics switched off); overrides ``design``'s.
    """
    f = design.drive.frequency_hz if frequency_hz is None else frequency_hz
    f = check_range(f, "frequency_hz", 0, 1000, lo_open=True, unit="Hz")
    cycles = check_range(cycles, "cycles", 0, 1e5, lo_open=True)
    if not isinstance(method, Transient):
        raise InputError(f"must be a Transient, got {type(method).__name__}", key="method")
    spc, rtol = int(method.samples_per_cycle), method.rtol
    osc = (oscillator or Oscillator.from_design(design)).at_frequency(f)
    period = 1.0 / f
    t1 = cycles * period
    n = max(2, int(round(cycles * spc)) + 1)
    t = np.linspace(0.0, t1, n)
    y_init = np.zeros(4) if initial is None else np.asarray(initial, dtype=float)
    if y_init.shape != (4,) or not np.all(np.isfinite(y_init)):
        raise InputError("must be four finite numbers (theta, psi, theta_dot, psi_dot)", key="initial")
    tr = run(osc, y_init, 0.0, t1, t, rtol=rtol)
    Y = tr.y
    out = np.zeros((n, 6))
    outputs_along(t, Y, *osc.kernel_args, out)

    def cycle_means(k):  # means over the k-th period counted back from the end (k = 1: last)
        t_hi = t1 - (k - 1) * period
        t_lo = t_hi - period
        if t_lo < -1e-12:
            return np.full(4, np.nan)
        ya = np.array([np.interp(t_lo, t, Y[:, j]) for j in range(4, 8)])
        yb = np.array([np.interp(t_hi, t, Y[:, j]) for j in range(4, 8)])
        # the quadrature states are sampled exactly at period multiples when spc divides evenly
        return (yb - ya) / period

    last = cycle_means(1)
    prev = cycle_means(2)
    with np.errstate(invalid="ignore", divide="ignore"):
        change = float(np.nanmax(np.abs(last[:2] - prev[:2]) / np.maximum(np.abs(last[:2]), 1e-300))) \
            if np.all(np.isfinite(prev[:2])) else float("nan")
    m = t >= t1 - period - 1e-12
    return Simulation(
        design=design, frequency_hz=f, t=t,
        theta_rad=Y[:, 0], psi_rad=Y[:, 1], theta_dot_rad_s=Y[:, 2], psi_dot_rad_s=Y[:, 3],
        phi_rad=out[:, 5], lift_N=out[:, 0], drag_N=out[:, 1], drive_torque_Nm=out[:, 2],
        input_power_W=out[:, 3], aero_power_W=out[:, 4], lock_state=tr.lock_state,
        flap_amplitude_deg=float(np.degrees(np.nanmax(np.abs(Y[m, 0])))),
        max_rotation_deg=float(np.degrees(np.nanmax(np.abs(Y[m, 1])))),
        mean_lift_N=float(last[0]), mean_input_power_W=float(last[1]),
        mean_aero_power_W=float(last[2]), mean_loss_power_W=float(last[3]),
        cycle_to_cycle_change=change, converged=tr.ok, message=tr.message, n_steps=tr.n_steps,
        model=osc.model_dict(),
    )
