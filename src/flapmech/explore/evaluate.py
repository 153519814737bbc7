"""One point of a study: build its design, solve it, and return a plain record.

Everything here runs in worker processes, so it takes and returns only plain, picklable values.
A point never raises: a design the parameters make invalid is ``invalid_design``, a solver that
does not converge is ``not_converged``, anything unexpected is ``error``; each with its reason.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

from flapmech.design import Design
from flapmech.errors import InputError

STATUSES = ("ok", "not_converged", "invalid_design", "error")

# name: (kind, unit, meaning); kind f = float, i = integer, b = boolean. One wing throughout.
OUTPUTS = {
    "frequency_hz": ("f", "Hz", "drive frequency of the steady state"),
    "flap_amplitude_deg": ("f", "deg", "flapping amplitude"),
    "max_rotation_deg": ("f", "deg", "largest passive rotation |psi|"),
    "mean_lift_N": ("f", "N", "cycle-mean lift of one wing"),
    "mean_input_power_W": ("f", "W", "cycle-mean input power of one wing"),
    "mean_aero_power_W": ("f", "W", "cycle-mean aerodynamic power of one wing"),
    "mean_loss_power_W": ("f", "W", "cycle-mean power lost to spar friction and lock capture, one wing"),
    "max_drive_torque_Nm": ("f", "N*m", "largest drive torque"),
    "phase_lag_deg": ("f", "deg", "lag of theta's fundamental behind the drive"),
    "floquet_max_abs": ("f", "1", "largest Floquet multiplier modulus (< 1: stable)"),
    "residual": ("f", "1", "scaled periodicity residual of the shooting solve"),
    "iterations": ("i", "1", "Newton iterations of the shooting solve"),
    "stable": ("b", "1", "converged and all Floquet multipliers inside the unit circle"),
    "converged": ("b", "1", "the shooting solve met its tolerance"),
    "periods": ("i", "1", "drive periods after which the orbit repeats (more than 1: a subharmonic, at a graze)"),
    "wing_mass_kg": ("f", "kg", "mass of one wing"),
}
PEAK_OUTPUTS = {
    "peak_frequency_hz": ("f", "Hz", "frequency of the flapping-amplitude peak of the frequency response"),
    "peak_amplitude_deg": ("f", "deg", "flapping amplitude at the peak"),
}

#: The outputs a steady state carries as its fields (``SteadyState.summary`` names), with their kinds.
_STEADY_OUTPUTS = tuple((name, k) for name, (k, _, _) in OUTPUTS.items() if name != "wing_mass_kg")


def output_names(kind: str) -> tuple[str, ...]:
    return tuple(OUTPUTS) + (tuple(PEAK_OUTPUTS) if kind == "peak" else ())


def _blank(kind: str) -> dict:
    out = {}
    for name, (k, _, _) in {**OUTPUTS, **(PEAK_OUTPUTS if kind == "peak" else {})}.items():
        out[name] = math.nan if k == "f" else (0 if k == "i" else False)
    return out


def evaluate_point(base: Design, keys, values, compute: dict) -> dict:
    """The record of one point: outputs (SI, one wing), ``status`` and ``reason``.

    Parameters
    ----------
    base : Design
        The study's base design (fixed keys applied).
    keys, values : sequences
        Dotted design keys and their SI values at this point.
    compute : dict
        :meth:`Compute.normalized` of the study.
    """
    from flapmech.dynamics.model import Oscillator
    from flapmech.explore.spec import apply_changes
    from flapmech.solvers import frequency_response, steady_state

    kind = compute["kind"]
    rec = dict(_blank(kind), status="ok", reason="")
    t_start = time.perf_counter()
    try:
        try:
            design = apply_changes(base, dict(zip(keys, (float(v) for v in values))))
            osc = Oscillator.from_design(design)
        except InputError as err:
            rec.update(status="invalid_design", reason=str(err))
            return rec
        rec["wing_mass_kg"] = float(osc.mass.mass_kg)
        if not (math.isfinite(rec["wing_mass_kg"]) and rec["wing_mass_kg"] > 0):
            rec.update(status="invalid_design", reason=f"wing mass {rec['wing_mass_kg']:g} kg is not positive")
            return rec
        if kind == "peak":
            freqs = np.linspace(compute["freq_min_hz"], compute["freq_max_hz"], compute["n_freq"])
            fr = frequency_response(design, freqs, oscillator=osc)
            rec["peak_frequency_hz"] = float(fr.peak_frequency_hz)
            rec["peak_amplitude_deg"] = float(fr.peak_amplitude_deg)
            if not math.isfinite(fr.peak_frequency_hz):
                rec.update(status="not_converged", reason=f"frequency response: {fr.message}")
                return rec
            f = fr.peak_frequency_hz
        else:
            f = compute.get("frequency_hz")
        ss = steady_state(design, f, oscillator=osc)
        for name, kind_ in _STEADY_OUTPUTS:
            v = getattr(ss, name)
            rec[name] = bool(v) if kind_ == "b" else (int(v) if kind_ == "i" else float(v))
        if not ss.converged:
            rec.update(status="not_converged", reason=ss.message)
    except InputError as err:  # e.g. a drive frequency the parameters put out of range
        rec.update(status="invalid_design", reason=str(err))
    except Exception as err:  # noqa: BLE001 -- a failing point is recorded, never stops the study
        rec.update(status="error", reason=f"{type(err).__name__}: {' '.join(str(err).split())}")
    finally:
        rec["compute_time_s"] = time.perf_counter() - t_start
    return rec


def evaluate_batch(base: Design, keys, compute: dict, ids, values) -> list[dict]:
    """Records of a batch of points (``ids`` with their rows of ``values``, sequences or arrays:
    an (n,) integer and an (n, len(keys)) float array pickle as two buffers), in order.

    Each record carries ``id`` and the worker's process id (``pid``) for the journal.
    """
    pid = os.getpid()
    out = []
    for i, row in zip(ids, values):
        rec = evaluate_point(base, keys, row, compute)
        rec["id"] = int(i)
        rec["pid"] = pid
        out.append(rec)
    return out


def warm_up_point(base: Design, keys, compute: dict, values) -> float:
    """Solve one point's steady state twice in this process; the estimated compute time (s) of the
    point on a warm worker.

    The first solve loads the compiled kernels (a new worker's start-up); the second is what a
    steady state costs a warm worker, the unit a batch is sized in. A ``peak`` point is estimated
    as ``n_freq`` such steady states (at the middle of its range), and is not solved whole here.
    """
    steady = compute
    if compute["kind"] == "peak":
        steady = dict(compute, kind="steady", frequency_hz=0.5 * (compute["freq_min_hz"] + compute["freq_max_hz"]))
    evaluate_point(base, keys, values, steady)
    seconds = float(evaluate_point(base, keys, values, steady)["compute_time_s"])
    return seconds * (compute["n_freq"] if compute["kind"] == "peak" else 1)
