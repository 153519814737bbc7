"""Solvers of the coupled drive train (its equations are :mod:`flapmech.actuator.drivetrain`).

- ``section.py``: the section map: one revolution of the hybrid integrator from the section
  theta_1 = 0 back to it, with its variational equations (``Train``, ``TrainMap``);
- ``startup.py``: where a solve starts (``Rest``, ``Ramp``, ``Resonant``, ``Warm``) and the states
  those starts give (from rest, after a ramp of the supply in time, the resonant seed, the constant-speed guess);
- ``solve.py``: the periodic orbit by Newton on the section map, warm starts, the result
  (``drivetrain_steady_state``, its settings ``DriveTrainShooting``);
- ``results.py``: the result objects; ``ideal.py``: the comparison with the paper's ideal drive;
- ``flywheel.py``: flywheel sizing for a ripple target; ``continuation.py``: operating points
  against supply voltage (or any parameter), through folds;
- ``flight.py``: the hovering flight on the vehicle's cell, from full charge to cutoff
  (``hover_flight``, ``HoverFlight``);
- ``envelope.py``: total lift against throttle at several states of charge, through its folds
  (``envelope``, ``ThrottleEnvelope``; the continuation's ``parameter="throttle"``).
"""

from flapmech.solvers.drivetrain.results import DriveTrainSteadyState, WingCycle
from flapmech.solvers.drivetrain.startup import Ramp, Resonant, Rest, Warm, start_from, vehicle_start
from flapmech.solvers.drivetrain.solve import DriveTrainShooting, drivetrain_steady_state
from flapmech.solvers.drivetrain.ideal import IdealDriveComparison, compare_with_ideal_drive
from flapmech.solvers.drivetrain.flywheel import FlywheelSizing, size_flywheel
from flapmech.solvers.drivetrain.continuation import DriveTrainContinuation, DriveTrainSweep, drivetrain_continuation
from flapmech.solvers.drivetrain.flight import HoverFlight, hover_flight
from flapmech.solvers.drivetrain.envelope import ThrottleEnvelope, envelope

__all__ = ["DriveTrainContinuation", "DriveTrainShooting", "DriveTrainSteadyState", "DriveTrainSweep",
           "FlywheelSizing", "HoverFlight", "IdealDriveComparison", "Ramp", "Resonant", "Rest", "ThrottleEnvelope",
           "Warm", "WingCycle",
           "compare_with_ideal_drive", "drivetrain_continuation", "drivetrain_steady_state", "envelope", "hover_flight",
           "size_flywheel", "start_from", "vehicle_start"]
