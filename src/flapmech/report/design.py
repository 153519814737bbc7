"""``flapmech report DESIGN --out DIR``: the report of :mod:`flapmech.report.reproduce` for any design.

The same page machinery and the same sections, run on the user's design instead of the embedded
default, with the sections that only a design report has (its periodic steady state and its
coupled drive train) and without the ones that are about the paper's own designs (the two
optimized designs; the paper's numbers are compared only where they do not depend on the design:
the vehicle's masses, the aerodynamic model, the motor and the linkage). Output folder::

    report.html             one self-contained page (figures embedded)
    summary.json            every number the page reports, SI, nested by section
    figures/*.png, *.svg    each figure of the page
    design-<name>.toml      the design the report is about
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from flapmech.optimize.problem import operating_warnings
from flapmech.report.response import step_frequency_response
from flapmech.report.run import Run, write_designs
from flapmech.report.sections import (step_aerodynamics, step_linkage, step_mission, step_momentum, step_motor,
                                      step_simulation)
from flapmech.report.tables import step_design_table, step_discrepancies, step_paper_numbers
from flapmech.report.comparison import DEG, GF
from flapmech.report.html import Page, esc


def design_report(design, out="flapmech-report", progress: bool | None = None, source: str | None = None) -> Path:
    """Write the report of ``design`` (a Design or a design TOML file) to the folder ``out``.

    Returns the path of ``report.html``. ``progress``: one line per step on stderr (default: only
    when stdout is a terminal). ``source``: the file the design came from, named on the page.
    """
    import matplotlib

    matplotlib.use("Agg")
    from flapmech import __version__
    from flapmech.design import Design, load_design

    if not isinstance(design, Design):
        source = str(design)
        design = load_design(design)
    if progress is None:
        progress = sys.stdout.isatty()
    out = Path(out)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    name = _file_name(design.name)
    page = Page(f"flapmech report: {design.name}",
                f"The design <code>{esc(design.name)}</code>" + (f" (<code>{esc(source)}</code>)" if source else "")
                + f" through the method of <i>Design and Optimization of a Biologically Inspired Flapping "
                f"Mechanism for Flapping Wing Micro Air Vehicles</i>. flapmech {esc(__version__)}; written by "
                f"<code>flapmech report</code>. One wing unless a number says otherwise; SI in "
                f"<code>summary.json</code>.")
    page.store("meta.flapmech_version", __version__)
    page.store("meta.design_name", design.name)
    page.store("meta.design_source", source)
    f0 = design.drive.frequency_hz
    run = Run(out, figdir, page, design, progress, name=name, label=f"the design {design.name}", paper=False,
                  frequencies_hz=np.linspace(0.55 * f0, 1.95 * f0, 53))
    steps = (("mass budget", step_mission),
             ("aerodynamics (Fig. 5)", step_aerodynamics),
             ("momentum theory (Eqs. 1-6)", step_momentum),
             ("periodic steady state", step_steady_state),
             ("frequency response (Fig. 10)", step_frequency_response),
             ("time simulation (Fig. 6)", step_simulation),
             ("motor and gearbox (Fig. 9)", step_motor),
             ("double four-bar (Fig. 8)", step_linkage),
             ("drive train", step_drive_train),
             ("design table", step_design_table),
             ("the paper's numbers", step_paper_numbers),
             ("discrepancies", step_discrepancies))
    for label, step in steps:
        run.say(label)
        step(run)
    run.say("writing files")
    write_designs(run)
    page.store("meta.files", sorted(run.files + ["report.html", "summary.json"]))
    (out / "summary.json").write_text(json.dumps(page.summary, indent=2) + "\n")
    report = out / "report.html"
    report.write_text(page.render(), encoding="utf-8")
    run.say(f"done: {report}")
    return report


def _file_name(name: str) -> str:
    safe = "".join(c if c.isalnum() or c in "-_." else "-" for c in name).strip("-.")
    return safe or "design"


def step_steady_state(run) -> None:
    """The design's periodic steady state at its drive frequency: the numbers, the stability, one period."""
    from flapmech.solvers import steady_state

    page, d = run.page, run.design
    ss = steady_state(d)
    weight, budget = run.vehicle_weight_N(d), run.power_budget_per_wing_W()
    sec = page.section("The design's periodic steady state", "steady-state")
    sec.p(f"The periodic orbit of one wing at the design's drive frequency, found by Newton shooting "
          f"(Eqs. 17-22), its stability from the Floquet multipliers. The default mission's vehicle with two of "
          f"these wings weighs "
          f"{page.num('steady_state.vehicle_weight_N', weight, 'gf', scale=1 / GF)}; the motor gives each wing "
          f"{page.num('steady_state.power_budget_per_wing_W', budget, 'W')} at its peak power.")
    page.store("steady_state.converged", bool(ss.converged))
    page.store("steady_state.message", str(ss.message))
    if not ss.converged:
        sec.note(f"<b>The shooting did not converge:</b> {esc(ss.message)}. The time simulation below shows the "
                 f"wing started from rest.", "warning")
        return
    S = "steady_state."
    rows = [
        ["drive frequency", page.num(S + "frequency_hz", ss.frequency_hz, "Hz")],
        ["flapping amplitude", page.num(S + "flap_amplitude_rad", math.radians(ss.flap_amplitude_deg), "deg",
                                        scale=1 / DEG, sig=4)],
        ["largest rotation", page.num(S + "max_rotation_rad", math.radians(ss.max_rotation_deg), "deg",
                                      scale=1 / DEG, sig=4)],
        ["mean lift, one wing", page.num(S + "mean_lift_N", ss.mean_lift_N, "mN", scale=1e3, sig=4) + " = "
         + page.num(S + "mean_lift_N", ss.mean_lift_N, "gf", scale=1 / GF, sig=4)],
        ["lift of two wings / weight", page.num(S + "lift_to_weight", 2 * ss.mean_lift_N / weight)],
        ["mean input power, one wing", page.num(S + "mean_input_power_W", ss.mean_input_power_W, "W", sig=4)],
        ["input power / actuator share", page.num(S + "power_to_budget", ss.mean_input_power_W / budget)],
        ["peak drive torque", page.num(S + "max_drive_torque_Nm", ss.max_drive_torque_Nm, "mN m", scale=1e3)],
        ["θ lags φ by", page.num(S + "phase_lag_rad", math.radians(ss.phase_lag_deg), "deg", scale=1 / DEG)],
        ["largest Floquet multiplier", page.num(S + "floquet_max_abs", ss.floquet_max_abs)
         + (" (stable)" if ss.stable else " (<b>unstable</b>)")],
    ]
    page.store(S + "stable", bool(ss.stable))
    sec.table(["", esc(d.name)], rows)
    warns = operating_warnings(ss.flap_amplitude_deg, ss.mean_input_power_W, budget)
    page.store(S + "warnings", warns)
    for w in warns:
        sec.note(f"<b>Warning:</b> {esc(w)}.", "warning")
    png = run.save(ss.plot(), "steady-period")
    sec.figure(png, f"One period of the periodic orbit of {esc(run.label)}: flapping with the drive, rotation "
               "against the lock, lift.", "one steady period: flapping, rotation and lift")


_START_TEXT = {"resonant": "the solver's resonant seed finds", "rest": "switched on from rest"}


def step_drive_train(run) -> None:
    """The coupled drive train (motor, crank, double four-bar, both wings): the operating points it
    settles at from a resonant guess and from rest, each against the ideal drive at its mean speed."""
    from flapmech.solvers.drivetrain import compare_with_ideal_drive, drivetrain_steady_state, start_from
    from flapmech.vehicle import VehicleParts

    page, d = run.page, run.design
    sec = page.section("The coupled drive train", "drive-train")
    sec.p("The optimizer and the paper (Sec. IV) drive the wings by a sinusoid at a constant crank speed. "
          "Here the KP-00's electrics, the crank's inertia and friction and the real double four-bar drive both "
          "wings, and the crank runs at whatever speed the torques settle it at; the ideal drive runs at that "
          "mean speed. A drive train can have more than one stable operating point: the one near the wings' "
          "resonance and the one a start from rest reaches can differ (the Sommerfeld effect). A vehicle is "
          "switched on from rest (the embedded default vehicle's start-up); the resonant column is the solver's "
          "seed near the wings' resonance, the orbit a soft start (the voltage ramped up) reaches where it exists.")
    found = []
    for start in ("resonant", "rest"):
        res = drivetrain_steady_state(VehicleParts(d, run.motor()), start=start_from(start))
        page.store(f"drive_train.{start}.converged", bool(res.converged))
        if not res.converged:
            sec.note(f"<b>From the {start} start the coupled solve did not converge</b> (residual "
                     f"{res.residual:.2e} after {res.iterations} iterations).", "warning")
            continue
        if any(abs(res.mean_crank_speed_hz / r.mean_crank_speed_hz - 1) < 1e-3 for _, r in found):
            page.store(f"drive_train.{start}.same_as", found[0][0])
            continue
        found.append((start, res))
    if not found:
        return
    rows = {k: [label] for k, label in (("f", "mean crank speed"), ("ripple", "speed ripple (max − min) / mean"),
                                        ("pe", "electrical input power"), ("pw", "wing input power, both"),
                                        ("amp", "flapping amplitude"), ("lift", "total mean lift"),
                                        ("stable", "stable"))}
    header = [""]
    for start, res in found:
        D = f"drive_train.{start}."
        ideal = compare_with_ideal_drive(result=res)
        amp = 0.5 * (res.left.flap_amplitude_deg + res.right.flap_amplitude_deg)
        header += ["resonant seed (solver)" if start == "resonant" else f"switched on from {start}", "ideal drive"]
        rows["f"] += [page.num(D + "mean_crank_speed_hz", res.mean_crank_speed_hz, "Hz"),
                      page.num(D + "ideal.frequency_hz", ideal.frequency_hz, "Hz")]
        rows["ripple"] += [page.num(D + "speed_ripple", res.speed_ripple, "%", scale=100), "0 %"]
        rows["pe"] += [page.num(D + "electrical_power_W", res.electrical_power_W, "W"), "&ndash;"]
        rows["pw"] += [page.num(D + "total_input_power_W", res.total_input_power_W, "W"),
                       page.num(D + "ideal.total_input_power_W", ideal.ideal_total_input_power_W, "W")]
        rows["amp"] += [page.num(D + "flap_amplitude_rad", math.radians(amp), "deg", scale=1 / DEG),
                        page.num(D + "ideal.flap_amplitude_rad", math.radians(ideal.ideal_flap_amplitude_deg), "deg",
                                 scale=1 / DEG)]
        rows["lift"] += [page.num(D + "total_lift_N", res.total_lift_N, "gf", scale=1 / GF),
                         page.num(D + "ideal.total_lift_N", ideal.ideal_total_lift_N, "gf", scale=1 / GF)]
        stable = getattr(res, "stable", None)
        rows["stable"] += [page.num(D + "stable", bool(stable)) if stable is not None else "&ndash;", ""]
    sec.table(header, list(rows.values()))
    # draw a stable operating point where there is one, and say which it is and whether it is stable
    start, res = next(((s_, r) for s_, r in found if getattr(r, "stable", False)), found[0])
    png = run.save(res.plot(), "drive-train")
    how = "stable" if getattr(res, "stable", False) else "unstable: a disturbance leaves it"
    sec.figure(png, f"Crank speed, motor current and both wings' flapping over one crank revolution of the coupled "
               f"drive train (the operating point {_START_TEXT[start]}; {how}).",
               "crank speed, current and flapping angle against crank angle")
