"""Commands on the periodic steady state: ``steady`` and ``sweep``."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Optional

import typer

from flapmech.cli.app import app, compile_notice, emit_json, resolve_design
from flapmech.cli.model_cmd import DESIGN_ARG, FIGURE_SUFFIXES
from flapmech.cli.options import quantity
from flapmech.files import atomic_output, check_output_file, save_figure
from flapmech.errors import ConvergenceError, InputError

STEADY_JSON_KEYS = ("frequency_hz", "flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W",
                    "converged", "stable", "floquet_max_abs", "model")


@app.command("steady")
def steady_cmd(
    design: Optional[Path] = DESIGN_ARG,
    freq: Optional[float] = typer.Option(None, "--freq", metavar="HZ", parser=quantity("Hz", "--freq"),
                                         help="Drive frequency, e.g. 9.2 or '9.2 Hz' (default: the design's)."),
    json_out: bool = typer.Option(False, "--json", help=(
        "Print one JSON object (SI, one wing): frequency_hz, flap_amplitude_deg, max_rotation_deg, mean_lift_N, "
        "mean_input_power_W, converged, stable, floquet_max_abs, model, then mean_aero_power_W, "
        "mean_loss_power_W, max_drive_torque_Nm, phase_lag_deg, residual, iterations, message and "
        "symmetric_orbit (false: an orbit that breaks the mirror symmetry, solved over the whole period) and "
        "periods (the drive periods after which the orbit repeats: 1, or 2-6 for a subharmonic orbit where "
        "the wing grazes its lock), then warnings (flapping past 90 deg, where the wings collide; input power "
        "above the default mission's actuator share).")),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write one steady period (Fig. 6) to this PNG/SVG."),
):
    """Periodic steady state of one wing by Newton shooting: amplitude, rotation, lift, power, stability; a
    warning where the wing flaps past 90 deg or draws more than the default mission's actuator share."""
    from flapmech.optimize.problem import default_power_share_W, operating_warnings
    from flapmech.solvers import steady_state

    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    d = resolve_design(design)
    compile_notice()
    ss = steady_state(d, freq)
    if plot is not None and ss.converged:
        save_figure(ss.plot(), plot, "--plot", dpi=150)
    ss = replace(ss, warnings=tuple(operating_warnings(ss.flap_amplitude_deg, ss.mean_input_power_W,
                                                       default_power_share_W())))
    if json_out:
        s = ss.to_dict()
        out = {k: s[k] for k in STEADY_JSON_KEYS}
        out.update({k: v for k, v in s.items() if k not in out})
        emit_json(out)
        return
    if not ss.converged:
        raise ConvergenceError(f"{ss.message}; try another --freq near it, or more strips/transient cycles "
                               "through the Python API (flapmech.Shooting)")
    from rich.console import Console
    from rich.table import Table

    sub = f", repeating every {ss.periods} drive periods" if ss.periods > 1 else ""
    tab = Table(title=f"{d.name}: periodic steady state at {ss.frequency_hz:g} Hz (one wing{sub})")
    tab.add_column("quantity")
    tab.add_column("value", justify="right")
    for name, val in (("flap amplitude", f"{ss.flap_amplitude_deg:.3f} deg"),
                      ("max rotation", f"{ss.max_rotation_deg:.3f} deg"),
                      ("mean lift", f"{ss.mean_lift_N*1e3:.4f} mN ({ss.mean_lift_N/9.80665*1e3:.3f} gf)"),
                      ("mean input power", f"{ss.mean_input_power_W:.5f} W"),
                      ("mean aero power", f"{ss.mean_aero_power_W:.5f} W"),
                      ("peak drive torque", f"{ss.max_drive_torque_Nm*1e3:.3f} mN m"),
                      ("theta lags phi by", f"{ss.phase_lag_deg:.2f} deg"),
                      ("largest Floquet multiplier", f"{ss.floquet_max_abs:.4f} ({'stable' if ss.stable else 'UNSTABLE'})"),
                      ("Newton iterations / residual", f"{ss.iterations} / {ss.residual:.1e}")):
        tab.add_row(name, val)
    Console().print(tab)
    for w in ss.warnings:
        typer.echo(f"flapmech: warning: {w}", err=True)


@app.command("sweep")
def sweep_cmd(
    design: Optional[Path] = DESIGN_ARG,
    freq_min: float = typer.Option(..., "--freq-min", metavar="HZ", parser=quantity("Hz", "--freq-min"),
                                   help="Lowest drive frequency, e.g. 7 or '7 Hz'."),
    freq_max: float = typer.Option(..., "--freq-max", metavar="HZ", parser=quantity("Hz", "--freq-max"),
                                   help="Highest drive frequency, e.g. 12 or '12 Hz'."),
    points: int = typer.Option(50, "--points", help=(
        "Number of requested frequencies, equally spaced (a count). Where they are more than 3 % apart "
        "the continuation adds points between them; the output marks which points were requested.")),
    out: Optional[Path] = typer.Option(None, "--out", help=(
        "Write the curve to FILE.csv or FILE.nc: one row per point, then one per frequency without a period-1 "
        "orbit (the motion the wing settles on), then one per frequency that did not converge (NaN values), with "
        "the columns converged, stable, requested (0: inserted by the continuation) and periods (1 on the curve, "
        "n for a period-n orbit, 'aperiodic' in the CSV and 0 in the netCDF for a motion that does not repeat).")),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write Fig. 10 (amplitude, lift, power) to this PNG."),
    json_out: bool = typer.Option(False, "--json", help=(
        "Print the curve and its peak as one JSON object: peak_frequency_hz, peak_amplitude_deg, "
        "fold_frequencies_hz, points, n_requested (how many frequencies were asked for), failed_frequencies_hz, "
        "settled (per frequency without a period-1 orbit: frequency_hz, periods -- an integer, or 'aperiodic' -- "
        "flap_amplitude_deg, max_rotation_deg, mean_lift_N, mean_input_power_W, floquet_max_abs, stable, "
        "message), converged, message, then per point (arclength order) frequency_hz, flap_amplitude_deg, "
        "mean_lift_N, mean_input_power_W, stable, requested (false: inserted by the continuation), "
        "symmetric_orbit, periods (1), and the model. Exit status 0 even where the solver failed (converged is "
        "false); without --json that is 1.")),
):
    """Frequency response of one wing by continuation (Fig. 10), with the resonance peak located; where no
    period-1 orbit exists, the subharmonic orbit or aperiodic motion the wing settles on. Exit status 1 only
    where the solver failed at a frequency."""
    import numpy as np

    from flapmech.solvers import frequency_response

    if not 2 <= points <= 100_000:
        raise InputError(f"{points} is out of range; allowed [2, 100000]", key="--points")
    if not (0 < freq_min < freq_max):
        raise InputError(f"needs 0 < --freq-min < --freq-max, got {freq_min:g} and {freq_max:g} Hz",
                         key="--freq-min")
    if out is not None:
        check_output_file(out, "--out", (".csv", ".nc"), "curve file")
    if plot is not None:
        check_output_file(plot, "--plot", FIGURE_SUFFIXES)
    d = resolve_design(design)
    compile_notice()
    import sys

    if sys.stdout.isatty() and not json_out:
        from rich.progress import Progress

        with Progress(transient=True) as bar:
            task = bar.add_task("frequency response", total=points)
            fr = frequency_response(d, np.linspace(freq_min, freq_max, points),
                                    progress=lambda done, total: bar.update(task, completed=done))
    else:
        fr = frequency_response(d, np.linspace(freq_min, freq_max, points))
    if out is not None:
        with atomic_output(out) as tmp:
            if out.suffix.lower() == ".csv":
                fr.to_csv(tmp)
            else:
                fr.to_xarray().to_netcdf(tmp)
    if plot is not None:
        save_figure(fr.plot(**_limits(d)), plot, "--plot", dpi=150)
    if json_out:
        emit_json(fr.to_dict())
        return
    where = "on the period-1 curve" if len(fr.settled) else "solved"
    n_req, n_pts = len(fr.requested_frequencies_hz), fr.frequency_hz.size
    added = f" and {n_pts - int(fr.requested.sum())} the continuation added" if n_pts > fr.requested.sum() else ""
    typer.echo(f"{d.name}: peak amplitude {fr.peak_amplitude_deg:.2f} deg at {fr.peak_frequency_hz:.3f} Hz; "
               f"{int(fr.requested.sum())} of {n_req} requested frequencies {where}{added}")
    for m in fr.settled:
        what = ("the motion is aperiodic (means and largest amplitudes of its march)" if m.aperiodic else
                f"the wing settles on a period-{m.periods} orbit{'' if m.stable else ' (unstable)'}")
        typer.echo(f"no period-1 orbit at {m.frequency_hz:.4g} Hz: {what}: amplitude "
                   f"{m.flap_amplitude_deg:.2f} deg, mean lift {m.mean_lift_N * 1e3:.2f} mN")
    if not fr.converged:
        failed = ", ".join(f"{x:.4g}" for x in fr.failed_frequencies_hz)
        raise ConvergenceError(f"{fr.message}" + (f" (at {failed} Hz; marked converged = 0 in --out and x in --plot)"
                                                  if failed else ""))


def _limits(design) -> dict:
    """Fig. 10's limit lines for ``design`` on the default mission's vehicle: the lift one wing must
    give, the power share one wing may draw, and the drive frequency."""
    from flapmech.dynamics.model import Oscillator
    from flapmech.optimize.mission import default_mission
    from flapmech.optimize.problem import operating_point

    m = default_mission()
    weight = m.vehicle.mass_kg(Oscillator.from_design(design).mass.mass_kg) * design.environment.gravity_m_s2
    share = operating_point(m, m.actuator.operating_point).power_share_W
    return dict(lift_needed_N=weight / m.vehicle.n_wings, power_share_W=share, drive_hz=design.drive.frequency_hz)
