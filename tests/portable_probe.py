"""Printed numbers of the compiled kernels, as exact hex floats: ``python tests/portable_probe.py``.

Run in this process and in one whose kernels are compiled for another CPU target
(tests/test_portable.py); the two must agree to the last bit.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile

#: Where tests/conftest.py keeps the probe it started (the pytest config's stash).
ELSEWHERE = None
try:
    import pytest

    ELSEWHERE = pytest.StashKey()
except ImportError:  # run as a script: no pytest needed
    pass

#: The AVX2 target the other process compiles the kernels for (not the pinned ``haswell``).
OTHER_TARGET = "skylake"


def start_elsewhere(cache_dir: str | None = None) -> subprocess.Popen:
    """:func:`probe` in a new process whose kernels are compiled for :data:`OTHER_TARGET` into the
    empty numba cache ``cache_dir`` (a new temporary folder by default): about a minute of one
    core, so tests/conftest.py starts it as soon as the tests are collected."""
    own = cache_dir is None
    cache_dir = cache_dir or tempfile.mkdtemp(prefix="flapmech-probe-numba-")
    env = {**os.environ, "NUMBA_CPU_NAME": OTHER_TARGET, "NUMBA_CPU_FEATURES": "", "NUMBA_CACHE_DIR": cache_dir}
    proc = subprocess.Popen([sys.executable, os.path.abspath(__file__)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    proc.own_cache_dir = cache_dir if own else None
    return proc


def stop(proc: subprocess.Popen) -> None:
    """Kill a probe from :func:`start_elsewhere` still running and remove the cache it made."""
    if proc.poll() is None:
        proc.kill()
        proc.communicate()
    if proc.own_cache_dir:
        shutil.rmtree(proc.own_cache_dir, ignore_errors=True)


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
