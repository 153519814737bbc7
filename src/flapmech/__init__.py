"""flapmech: design resonant flapping-wing mechanisms for flapping-wing micro air vehicles.

The layers, bottom to top (docs/model-reference.md, section 0):

- files: ``flapmech.design`` (and ``vehicle``'s sections), ``document``, ``spec``, ``units``,
  ``results`` (the one result protocol), ``errors``;
- physics: ``flapmech.aerodynamics`` (blade elements, Eqs. 7-11; momentum theory, Eqs. 1-6),
  ``flapmech.wing`` (Eq. 13), ``flapmech.dynamics`` (springs and lock, Eqs. 14, 22; the oscillator,
  Eqs. 12-21, and its symbolic derivation), ``flapmech.actuator`` (motor and gearbox, Eqs. 25-30;
  the double four-bar; the cell and its driver; the coupled drive train's equations),
  ``flapmech.vehicle``;
- kernel: ``flapmech.hybrid``, the one compiled integrator of every hybrid system;
- solvers: ``flapmech.solvers``: simulation, the one periodic-orbit Newton, shooting, the one
  arclength engine, the frequency response, and the drive train's steady state, continuation,
  flywheel sizing and flight;
- applications: ``flapmech.optimize``, ``explore``, ``build``, ``report``, ``cli``, ``viz``.
"""

from flapmech._portable import pin as _pin_cpu_dispatch

_pin_cpu_dispatch()  # before numpy loads: the same last bits on every x86-64 CPU (flapmech._portable)

from flapmech._kernel_cache import ensure_consistent as _ensure_kernel_cache  # noqa: E402

_ensure_kernel_cache()  # before any compiled kernel is loaded from numba's cache

from flapmech.aerodynamics.loads import AeroLoads, aerodynamic_loads  # noqa: E402
from flapmech.design import Design, default_design, design_from_dict, load_design, save_design  # noqa: E402
from flapmech.dynamics.model import Oscillator  # noqa: E402
from flapmech.errors import ConvergenceError, FlapmechError, InputError  # noqa: E402
from flapmech.solvers import (Continuation, FrequencyResponse, Shooting, Simulation, SteadyState,  # noqa: E402
                              Transient, frequency_response, simulate, steady_state)
from flapmech.solvers.drivetrain import (DriveTrainShooting, DriveTrainSteadyState, Ramp, Resonant, Rest,  # noqa: E402
                                         Warm, drivetrain_continuation, drivetrain_steady_state)
from flapmech.vehicle import Vehicle, VehicleParts, default_vehicle, load_vehicle  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "AeroLoads",
    "aerodynamic_loads",
    "Continuation",
    "ConvergenceError",
    "DriveTrainShooting",
    "DriveTrainSteadyState",
    "drivetrain_continuation",
    "drivetrain_steady_state",
    "FrequencyResponse",
    "Shooting",
    "SteadyState",
    "Transient",
    "Vehicle",
    "VehicleParts",
    "Warm",
    "frequency_response",
    "steady_state",
    "Design",
    "FlapmechError",
    "InputError",
    "Oscillator",
    "Ramp",
    "Resonant",
    "Rest",
    "Simulation",
    "default_design",
    "default_vehicle",
    "design_from_dict",
    "load_design",
    "load_vehicle",
    "save_design",
    "simulate",
    "__version__",
]
