"""How much a design's steady state depends on its aerodynamic model.

:func:`aero_sensitivity` solves the periodic steady state (flapmech.solvers.steady_state) of one
design under every coefficient model and quasi-steady term set of :data:`DEFAULT_CASES` (or the
cases given) and sets amplitude, rotation, lift and power side by side, with the vehicle's weight
from a mission so that each row says whether the wings still carry it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flapmech.design import Design
from flapmech.results import Result, draw_panels

_T, _RC, _RD, _AM = "translation", "rotational_circulation", "rotational_damping", "added_mass"

#: (model, terms) pairs solved by default: the paper's model with the terms it admits, and each
#: measured model from translation alone to every term.
DEFAULT_CASES = (
    ("paper", (_T,)), ("paper", (_T, _RD)), ("paper", (_T, _AM)), ("paper", (_T, _RD, _AM)),
    *((m, terms) for m in ("dickinson1999", "whitney2010")
      for terms in ((_T,), (_T, _RC), (_T, _RD), (_T, _RC, _RD), (_T, _RC, _RD, _AM))),
)


@dataclass(frozen=True)
class ModelCase:
    """The steady state of the design under one model and term set (one wing; SI, angles in deg)."""

    model: str
    terms: tuple
    converged: bool
    message: str
    flap_amplitude_deg: float
    max_rotation_deg: float
    mean_lift_N: float
    mean_input_power_W: float
    mean_aero_power_W: float

    @property
    def label(self) -> str:
        short = {_T: "T", _RC: "RC", _RD: "RD", _AM: "AM"}
        return f"{self.model} [{'+'.join(short[t] for t in self.terms)}]"


@dataclass(frozen=True, repr=False)
class AeroSensitivity(Result):
    """Steady states of one design under several aerodynamic models.

    ``weight_N`` is the vehicle's weight (mission mass budget with this design's wings) and
    ``n_wings`` the wings that carry it; :meth:`lift_to_weight` is n_wings * lift / weight.
    ``converged`` says that every case has a steady state; ``message`` names those that have none.
    """

    design_name: str
    frequency_hz: float
    weight_N: float
    n_wings: int
    cases: tuple

    @property
    def converged(self) -> bool:
        return all(c.converged for c in self.cases)

    @property
    def message(self) -> str:
        failed = [c.label for c in self.cases if not c.converged]
        solved = f"{len(self.cases) - len(failed)} of {len(self.cases)} cases have a steady state"
        return solved + (f"; not {', '.join(failed)}" if failed else "")

    def _repr_title(self) -> str:
        return f"AeroSensitivity of {self.design_name} at {self.frequency_hz:g} Hz, {len(self.cases)} cases"

    def _repr_figures(self) -> dict:
        ltw = [self.lift_to_weight(c) for c in self.cases if c.converged]
        return dict(weight_N=self.weight_N, n_wings=self.n_wings,
                    lift_to_weight_range=f"{min(ltw):.3g}..{max(ltw):.3g}" if ltw else "none")

    def lift_to_weight(self, case: ModelCase) -> float:
        return self.n_wings * case.mean_lift_N / self.weight_N if case.converged else math.nan

    def case(self, model: str, terms) -> ModelCase:
        """The row of ``model`` with exactly ``terms`` (KeyError if it was not solved)."""
        for c in self.cases:
            if c.model == model and set(c.terms) == set(terms):
                return c
        raise KeyError(f"{model} {tuple(terms)} was not solved")

    def _record(self) -> dict:
        """Design, frequency, weight, then one record per case (NaN as null): ``to_dict()`` is what
        ``flapmech aero models --json`` prints."""
        rows = []
        for c in self.cases:
            r = dict(model=c.model, terms=list(c.terms), label=c.label, converged=c.converged, message=c.message)
            for k in ("flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W",
                      "mean_aero_power_W"):
                v = getattr(c, k)
                r[k] = v if math.isfinite(v) else None
            ltw = self.lift_to_weight(c)
            r["lift_to_weight"] = ltw if math.isfinite(ltw) else None
            r["lifts_weight"] = bool(ltw >= 1.0) if math.isfinite(ltw) else None
            rows.append(r)
        return dict(design=self.design_name, frequency_hz=self.frequency_hz, weight_N=self.weight_N,
                    n_wings=self.n_wings, cases=rows)

    def to_xarray(self):
        import xarray as xr

        labels = [c.label for c in self.cases]
        keys = ("flap_amplitude_deg", "max_rotation_deg", "mean_lift_N", "mean_input_power_W", "mean_aero_power_W")
        data = {k: ("case", np.array([getattr(c, k) for c in self.cases], float)) for k in keys}
        data["converged"] = ("case", np.array([c.converged for c in self.cases]))
        return xr.Dataset(data, coords={"case": labels}, attrs=dict(design=self.design_name,
                                                                     frequency_hz=self.frequency_hz,
                                                                     weight_N=self.weight_N, n_wings=self.n_wings))

    def plot(self, ax=None):
        """Lift of all wings against the weight (the main panel), and input power, per case (bars).

        ``ax``: one Axes (the main panel), two (every panel), or None for a new Figure (no
        pyplot). Returns the Figure.
        """
        x = np.arange(len(self.cases))
        lift = np.array([self.n_wings * c.mean_lift_N if c.converged else 0.0 for c in self.cases])
        power = np.array([self.n_wings * c.mean_input_power_W if c.converged else 0.0 for c in self.cases])
        colors = ["C0" if c.model == "paper" else "C1" if c.model == "dickinson1999" else "C2" for c in self.cases]
        labels = [c.label for c in self.cases]

        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        def lifts(ax):
            ax.bar(x, lift * 1e3, color=colors)
            weight = ax.axhline(self.weight_N * 1e3, color="k", ls="--", lw=1)
            ax.set_ylabel("lift, all wings (mN)")
            models = [Patch(color="C0", label="paper (Eqs. 7-9)"), Patch(color="C1", label="Dickinson 1999"),
                      Patch(color="C2", label="Whitney & Wood 2010")]
            ax.legend([*models, weight], [*(m.get_label() for m in models), "vehicle weight"], frameon=False,
                      fontsize="small", ncol=2, loc="upper right")
            ax.set_ylim(0, 1.45 * max(float(lift.max()), self.weight_N) * 1e3)  # room for the legend
            for i, c in enumerate(self.cases):
                if not c.converged:
                    ax.annotate("no steady state", (i, 0), rotation=90, ha="center", va="bottom",
                                fontsize="x-small")

        def powers(ax):
            ax.bar(x, power, color=colors)
            ax.set_ylabel("input power, all wings (W)")
            # the labels' abbreviations of the quasi-steady terms summed
            terms = ["T translation", "RC rotational circulation", "RD rotational damping", "AM added mass"]
            ax.legend([Line2D([], [], ls="none")] * len(terms), terms, title="terms in [ ]", frameon=False,
                      fontsize="small", title_fontsize="small", handlelength=0, handletextpad=0, ncol=2,
                      loc="upper right")
            ax.set_ylim(0, 1.6 * max(float(power.max()), 1e-9))

        fig, axes = draw_panels(ax, (lifts, powers), figsize=(8, 5.5), sharex=True)
        axes[-1].set_xticks(x, labels, rotation=60, ha="right", fontsize="small")
        axes[0].set_title(f"{self.design_name} at {self.frequency_hz:.4g} Hz under each aerodynamic model")
        return fig


def aero_sensitivity(design: Design, cases=DEFAULT_CASES, frequency_hz: float | None = None,
                     mission=None) -> AeroSensitivity:
    """The steady state of ``design`` under each (model, terms) of ``cases``.

    Parameters
    ----------
    design : Design
        The design; only its ``aero.model`` and ``aero.terms`` change between cases.
    cases : sequence of (str, sequence of str)
        Coefficient model and term set per case (default :data:`DEFAULT_CASES`).
    frequency_hz : float, optional
        Drive frequency (Hz); default the design's.
    mission : Mission, optional
        Gives the vehicle's mass budget and wing count (default: the embedded default mission).

    Returns
    -------
    AeroSensitivity
        One :class:`ModelCase` per case; a case without a steady state has ``converged=False``
        and the solver's message.
    """
    from flapmech.optimize.mission import default_mission
    from flapmech.solvers import steady_state
    from flapmech.wing.geometry import mass_properties

    m = default_mission() if mission is None else mission
    weight = m.vehicle.mass_kg(mass_properties(design.wing).mass_kg) * design.environment.gravity_m_s2
    f = design.drive.frequency_hz if frequency_hz is None else float(frequency_hz)
    rows = []
    for model, terms in cases:
        d = design.replace(aero=dict(model=model, terms=tuple(terms)))
        ss = steady_state(d, f)
        nan = math.nan
        ok = bool(ss.converged)
        msg = ss.message
        if not ok and model != "paper" and "rotational_damping" not in d.aero.terms:
            msg += ("; without rotational_damping a measured model leaves the rotation undamped "
                    "(the air can feed it, and the wing may flip past its lock)")
        rows.append(ModelCase(model, d.aero.terms, ok, msg,
                              ss.flap_amplitude_deg if ok else nan, ss.max_rotation_deg if ok else nan,
                              ss.mean_lift_N if ok else nan, ss.mean_input_power_W if ok else nan,
                              ss.mean_aero_power_W if ok else nan))
    return AeroSensitivity(design.name, f, float(weight), int(m.vehicle.n_wings), tuple(rows))
