"""Printed numbers of the compiled kernels, as exact hex floats: ``python tests/portable_probe.py``.

Run in this process and in one whose kernels are compiled for another CPU target
(tests/test_portable.py); the two must agree to the last bit.
"""

import json


def probe() -> dict:
    import flapmech

    design = flapmech.default_design()
    sim = flapmech.simulate(design, 9.2, cycles=4)
    ss = flapmech.steady_state(design, 9.2)
    hard = flapmech.steady_state(design, 8.2)
    dt = flapmech.drivetrain_steady_state(flapmech.default_vehicle(), start=flapmech.Resonant())
    values = {
        "simulate.flap_amplitude_deg": sim.flap_amplitude_deg,
        "simulate.mean_lift_N": sim.mean_lift_N,
        "steady.flap_amplitude_deg": ss.flap_amplitude_deg,
        "steady.mean_lift_N": ss.mean_lift_N,
        "steady.mean_input_power_W": ss.mean_input_power_W,
        "steady_8.2.mean_lift_N": hard.mean_lift_N,
        "drivetrain.mean_crank_speed_hz": dt.mean_crank_speed_hz,
        "drivetrain.total_lift_N": dt.total_lift_N,
        "drivetrain.electrical_power_W": dt.electrical_power_W,
    }
    return {k: float(v).hex() for k, v in values.items()}


if __name__ == "__main__":
    print(json.dumps(probe()))
