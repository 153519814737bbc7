"""One report's run: the folder and page it writes, the design it is about, and the results
several sections share, computed once.

Each section of a report is a step ``step(run)`` (:mod:`flapmech.report.sections`,
:mod:`flapmech.report.response`, :mod:`flapmech.report.tables` and the sections of their own
modules) that adds to ``run.page`` and saves its figures through :meth:`Run.save`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flapmech.cli.progress import stage
from flapmech.report.html import Page

SIMULATION_CYCLES = 30
FREQUENCY_RESPONSE_HZ = np.linspace(5.0, 18.0, 53)  # 0.25 Hz apart: the continuation steps no farther


@dataclass
class Run:
    """What the steps of one report share: where it goes, what it is about, what was computed."""

    out: Path
    figdir: Path
    page: Page
    design: object
    progress: bool
    t0: float = field(default_factory=time.perf_counter)
    cache: dict = field(default_factory=dict)
    files: list = field(default_factory=list)
    # what the report is about: the embedded default (reproduce) or a user's design (report/design.py)
    name: str = "default"
    label: str = "the default design"
    paper: bool = True  # the paper's own designs: optimized designs and every paper comparison
    frequencies_hz: np.ndarray = field(default_factory=lambda: FREQUENCY_RESPONSE_HZ)

    def say(self, msg: str) -> None:
        if self.progress:
            stage(msg)

    def save(self, fig, name: str) -> Path:
        from flapmech.report.figures import save

        png = save(fig, self.figdir, name)
        self.files += [f"figures/{name}.png", f"figures/{name}.svg"]
        return png

    # results several sections share, computed once
    def simulation(self):
        if "sim" not in self.cache:
            from flapmech.solvers.simulate import simulate

            self.cache["sim"] = simulate(self.design, cycles=SIMULATION_CYCLES)
        return self.cache["sim"]

    def motor(self):
        if "motor" not in self.cache:
            from flapmech.actuator.motor import load_motor

            self.cache["motor"] = load_motor("kp00")
        return self.cache["motor"]

    def power_budget_per_wing_W(self) -> float:
        """Half the motor's peak output power: what one wing may draw."""
        return self.motor().operating_points().peak_power_W / 2

    def optimized(self) -> dict:
        """``{"peak-power": Design, "peak-efficiency": Design}`` of the default mission (Sec. IV-A)."""
        if "optimized" not in self.cache:
            if not self.paper:
                self.cache["optimized"] = {}
                return self.cache["optimized"]
            from flapmech.optimize.optimizer import PAPER_OPERATING_POINTS, paper_designs

            self.say("optimizing the designs at the motor's peak power and peak efficiency (the default "
                     "mission; 30-60 s)")
            started = self.cache.pop("optimizing", None)  # {op: work started with the run (reproduce)}
            self.cache["optimized"] = (paper_designs() if started is None else
                                       {op: started[op].result() for op in PAPER_OPERATING_POINTS})
        return self.cache["optimized"]

    def vehicle_weight_N(self, design) -> float:
        """The weight the optimizer holds ``design``'s wings to: the default mission's vehicle with
        two wings of this design's mass (``Vehicle.mass_kg``), times g."""
        from flapmech.dynamics.model import Oscillator
        from flapmech.optimize.mission import default_mission

        wing_mass = Oscillator.from_design(design).mass.mass_kg
        return default_mission().vehicle.mass_kg(wing_mass) * design.environment.gravity_m_s2


def write_designs(run: Run) -> None:
    """The design the report is about and the optimized designs, as TOML files beside the page."""
    from flapmech.design import save_design

    save_design(run.design, run.out / f"design-{run.name}.toml")
    run.files.append(f"design-{run.name}.toml")
    for name, d in run.optimized().items():
        save_design(d, run.out / f"design-{name}.toml")
        run.files.append(f"design-{name}.toml")


def summary_key(name: str) -> str:
    """A design name as a key of summary.json (no hyphens)."""
    return name.replace("-", "_")
