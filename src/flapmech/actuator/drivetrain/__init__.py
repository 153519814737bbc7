"""The coupled drive train: motor, crank, double four-bar and both wings as one system.

- ``kinematics.py``: the crank-to-lever kinematics (lever angles, transmission ratios);
- ``model.py``: the equations (Eqs. 25-28 with both wings) as a hybrid system;
- ``solve.py``: one revolution, the periodic orbit on the section theta_1 = 0 (Newton with the
  variational equations), the start-up (from rest, a voltage ramp, the resonant guess);
- ``results.py``: the result objects; ``ideal.py``: the comparison with the paper's ideal drive;
- ``flywheel.py``: flywheel sizing for a ripple target; ``continuation.py``: operating points
  against supply voltage (or any parameter), through folds.

Public names are loaded on first use, so that the compiled model can be imported by the hybrid
integrator without importing the solvers (which import the integrator).
"""

from __future__ import annotations

import importlib

_PUBLIC = {
    "SinusoidalLinkage": "kinematics",
    "lever_kinematics": "kinematics",
    "linkage_vector": "kinematics",
    "DriveTrainSteadyState": "results",
    "WingCycle": "results",
    "drivetrain_steady_state": "solve",
    "IdealDriveComparison": "ideal",
    "compare_with_ideal_drive": "ideal",
    "FlywheelSizing": "flywheel",
    "size_flywheel": "flywheel",
    "DriveTrainContinuation": "continuation",
    "DriveTrainSweep": "continuation",
    "drivetrain_continuation": "continuation",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


def __dir__():
    return __all__
