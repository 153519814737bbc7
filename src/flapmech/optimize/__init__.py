"""Integrated design optimization: the paper's Fig. 3 loop (Sec. I-B, IV-A).

The actuator (motor + gearbox, Fig. 9) fixes a crank speed and an output power; the oscillator
must have its amplitude peak at that speed; the aerodynamics must turn the power into lift
L >= m g; the scheme repeats until the three agree. Here:

- :mod:`~flapmech.optimize.mission`: the mission file (vehicle masses, actuator, battery,
  requirements, bounds on every design variable), :func:`default_mission`, :func:`load_mission`.
- :mod:`~flapmech.optimize.problem`: design variables and their scaling, the steady-state
  analysis of a candidate, the requirements, the peak search.
- :mod:`~flapmech.optimize.iterative`: the paper's iterative scheme (:class:`Iterative`).
- :mod:`~flapmech.optimize.simultaneous`: all variables at once by SLSQP (:class:`Simultaneous`).
- :mod:`~flapmech.optimize.optimizer`: :func:`optimize` (search, re-solve at full resolution,
  transient re-check, :class:`DesignSummary`), :func:`paper_designs`.
- :mod:`~flapmech.optimize.coupled` and :mod:`~flapmech.optimize.codesign`: the vehicle
  co-designed on the coupled drive train (``actuator.drive = "coupled"``): :func:`codesign`;
  :mod:`~flapmech.optimize.cell`: on the mission's battery, from full charge to cutoff
  (:mod:`~flapmech.optimize.mission_cell`: the mission's ``[battery]``).

>>> import flapmech.optimize as opt
>>> res = opt.optimize(opt.default_mission(), "peak-power")      # doctest: +SKIP
>>> res.summary.total_lift_gf, res.save("peak-power.toml")       # doctest: +SKIP
"""

from flapmech.optimize.codesign import CoDesignResult, codesign
from flapmech.optimize.iterative import Iterative
from flapmech.optimize.mission import (Mission, default_mission, load_mission, mission_from_dict, mission_to_toml,
                                       save_mission)
from flapmech.optimize.optimizer import (DesignSummary, OptimizationResult, method_named, optimize, paper_designs,
                                         paper_results)
from flapmech.optimize.problem import OperatingPoint, operating_point
from flapmech.optimize.simultaneous import Simultaneous

__all__ = [
    "CoDesignResult",
    "DesignSummary",
    "Iterative",
    "Mission",
    "OperatingPoint",
    "OptimizationResult",
    "Simultaneous",
    "codesign",
    "default_mission",
    "load_mission",
    "method_named",
    "mission_from_dict",
    "mission_to_toml",
    "operating_point",
    "optimize",
    "paper_designs",
    "paper_results",
    "save_mission",
]
