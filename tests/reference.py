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
