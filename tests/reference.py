"""An independent integrator for the tests: scipy's DOP853 with event-terminated lock switches.

It calls the model's right-hand side and its lock rules (``lock_region``, ``lock_transition``),
so it checks the compiled integrator -- stepping, dense output, event location -- against
another one on the same model.
"""

import numpy as np
from scipy.integrate import solve_ivp

from flapmech.dynamics.model import N_STATE, PSI_STAR, drive_angle, lock_region, lock_transition, rhs
from flapmech.dynamics.springs import lock_state


def reference_run(osc, y0, t0, t1, rtol=1e-11, atol=1e-13, capture=1e-3, max_events=100_000):
    p, r, c, dr = osc.kernel_args
    y = np.zeros(N_STATE)
    y[: len(y0)] = y0
    s = int(lock_state(y[1], p[PSI_STAR]))
    t = t0
    n_events = 0
    while t < t1 - 1e-15:
        def fun(tt, yy, s=s):
            dy = np.empty(N_STATE)
            rhs(tt, yy, p, r, c, dr, s, dy)
            return dy

        def leave(tt, yy, s=s):
            return lock_region(drive_angle(tt, p)[0], yy, s, p, r, c, dr)

        leave.terminal, leave.direction = True, -1
        sol = solve_ivp(fun, (t, t1), y, method="DOP853", rtol=rtol, atol=atol, events=[leave])
        assert sol.success, sol.message
        t = sol.t[-1]
        y = sol.y[:, -1].copy()
        if sol.status == 1:
            n_events += 1
            assert n_events < max_events
            s = int(lock_transition(drive_angle(t, p)[0], y, s, p, r, c, dr, capture))
    return y, s, n_events


def check_wing_jacobian(osc, rng, states=(0, 1, -1, 2), psd_scale=50.0, phi=0.2):
    """The variational Jacobian (``wing_jacobian``) against central differences of ``wing_rhs`` at
    random states in each lock state of ``states``."""
    from flapmech.dynamics.model import wing_jacobian, wing_rhs

    p, r, c, dr = osc.kernel_args
    for s in states:
        y = np.zeros(8)
        y[:4] = [rng.uniform(-1.5, 1.5), 1.1 if s > 0 else -1.1 if s < 0 else rng.uniform(-0.9, 0.9),
                 rng.uniform(-90, 90), 0.0 if abs(s) == 2 else rng.uniform(-psd_scale, psd_scale)]
        J = np.zeros((4, 4))
        wing_jacobian(phi, y, p, r, c, dr, s, J)
        Jn = np.zeros((4, 4))
        for k in range(4):
            h = 1e-6 * max(1.0, abs(y[k]))
            fp, fm = np.zeros(8), np.zeros(8)
            yp, ym = y.copy(), y.copy()
            yp[k] += h
            ym[k] -= h
            wing_rhs(phi, 0.0, yp, p, r, c, dr, s, fp)
            wing_rhs(phi, 0.0, ym, p, r, c, dr, s, fm)
            Jn[:, k] = (fp[:4] - fm[:4]) / (2 * h)
        if abs(s) == 2:
            Jn[:, [1, 3]] = 0.0  # held at the stop: psi, psi_dot are not free
        np.testing.assert_allclose(J, Jn, rtol=1e-6, atol=1e-6 * np.abs(Jn).max())


def reference_revolution(train, x, s, rtol=1e-10, capture=1e-3, t_max=None):
    """One revolution of the coupled drive train (``actuator/drivetrain``) from the section state
    ``x`` = (omega_1, left, right wing states) with lock states ``s``, by scipy's DOP853 with each
    wing's lock region and the section theta_1 = 2 pi as terminal events.

    Returns (period, y_end, s_end, n_events).
    """
    from flapmech.actuator.drivetrain.model import N_TRAIN, TH1, W1, train_event, train_rhs, train_transition

    P = train.P
    ws = (np.empty((4, 8)), np.empty((4, 4)), np.empty((2, 3)))
    y = train.start_state(np.asarray(x, dtype=float))
    s = np.array(s, dtype=np.int64)
    w_ref = max(abs(float(y[W1])), 1.0)
    atol = train.atol(w_ref, rtol)
    t = 0.0
    t_max = 20.0 * 2 * np.pi / w_ref if t_max is None else t_max
    n_events = 0
    n_stall = 0
    first_step = None
    while True:
        s_now = s.copy()

        def fun(_t, yy, s_now=s_now):
            dy = np.empty(N_TRAIN)
            train_rhs(yy, P, s_now, dy, ws)
            return dy

        # a state that starts (to round-off) just outside its new region would never see the region
        # function cross zero: measure the crossing from where it starts, and a hair below it
        off = [min(train_event(k, y, P, s_now, ws), 0.0) - 1e-13 for k in (0, 1)]
        events = []
        for k in (0, 1):
            def leave(_t, yy, k=k, s_now=s_now, o=off[k]):
                return train_event(k, yy, P, s_now, ws) - o
            leave.terminal, leave.direction = True, -1
            events.append(leave)

        def section(_t, yy):
            return yy[TH1] - 2 * np.pi
        section.terminal, section.direction = True, 1
        events.append(section)
        sol = solve_ivp(fun, (t, t_max), y, method="DOP853", rtol=rtol, atol=atol, events=events,
                        first_step=first_step)
        assert sol.success, sol.message
        assert sol.status == 1, "the crank did not complete a revolution"
        t_new = float(sol.t[-1])
        if sol.t.size >= 3:
            first_step = float(sol.t[-2] - sol.t[-3])
        stalled = t_new - t <= 1e-13 * max(1.0, t_new)
        n_stall = n_stall + 1 if stalled else 0
        t, y = t_new, sol.y[:, -1].copy()
        if sol.t_events[2].size:
            return t, y, (int(s[0]), int(s[1])), n_events
        for k in (0, 1):
            if sol.t_events[k].size:
                n_events += 1
                assert n_events < 200_000
                if n_stall > 2:  # switching back and forth on the spot: let the angle decide
                    from flapmech.actuator.drivetrain.model import train_fallback
                    s[k] = train_fallback(k, y, P)
                else:
                    s[k] = train_transition(k, y, P, s, capture, ws)
