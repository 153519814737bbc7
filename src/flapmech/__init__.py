"""flapmech: design resonant flapping-wing mechanisms for flapping-wing micro air vehicles.

The physics, one area per subpackage:

- ``flapmech.aerodynamics``: blade-element loads (the lift equation, Eqs. 7-11), coefficient
  models, Fig. 5 and the design angle of attack, momentum theory (Eqs. 1-6).
- ``flapmech.wing``: planform, strips, mass and inertia (Eq. 13).
- ``flapmech.dynamics``: spring laws (Eqs. 14, 22), the oscillator (Eqs. 12-21) and its symbolic
  derivation, the compiled integrator, time simulation (Fig. 6).
- ``flapmech.actuator``: DC motor and gearbox (Eqs. 25-30), the double four-bar linkage.
"""

from flapmech.aerodynamics.loads import AeroLoads, aerodynamic_loads
from flapmech.design import Design, default_design, design_from_dict, load_design, save_design
from flapmech.dynamics.model import Oscillator
from flapmech.dynamics.simulate import Simulation, simulate
from flapmech.errors import ConvergenceError, FlapmechError, InputError
from flapmech.steady import (Continuation, FrequencyResponse, Shooting, SteadyState, frequency_response,
                             steady_state)

__version__ = "0.1.0"

__all__ = [
    "AeroLoads",
    "aerodynamic_loads",
    "Continuation",
    "ConvergenceError",
    "FrequencyResponse",
    "Shooting",
    "SteadyState",
    "frequency_response",
    "steady_state",
    "Design",
    "FlapmechError",
    "InputError",
    "Oscillator",
    "Simulation",
    "default_design",
    "design_from_dict",
    "load_design",
    "save_design",
    "simulate",
    "__version__",
]
