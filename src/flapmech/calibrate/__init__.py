"""Calibrate a design to measurements of the built wing (or a vehicle to a bench test of it), and
say what the data can tell apart.

``flapmech calibrate DESIGN DATA.csv --fit KEY[,KEY...] --out calibrated.toml`` in Python::

    from flapmech.calibrate import calibrate, load_measurements
    cal = calibrate(design, load_measurements("measured.csv"),
                    ("springs.K_f1_Nm_per_rad", "wing.holder_inertia_kg_m2"))
    cal.parameters()     # key -> value, std, 95 % interval, identifiable
    cal.design           # the calibrated design

- :mod:`flapmech.calibrate.measurements`: the measurement CSV (operating points at drive frequencies
  or at a vehicle's supply voltages, or a time series).
- :mod:`flapmech.calibrate.keys`: the keys fitted, their start values and ranges.
- :mod:`flapmech.calibrate.fit`: the weighted least-squares fit, its standard errors and identifiability.
- :mod:`flapmech.calibrate.drive_train`: the model of a vehicle's rows, its drive train's steady states.
- :mod:`flapmech.calibrate.result`: :class:`Calibration`, its export and its figure.
"""

from flapmech.calibrate.drive_train import predict_drive_train
from flapmech.calibrate.fit import LeastSquares, calibrate, predict
from flapmech.calibrate.keys import fit_keys, with_values
from flapmech.calibrate.measurements import (DEFAULT_RELATIVE_STD, DRIVE_TRAIN_QUANTITIES, QUANTITIES, SUPPLY_COLUMN,
                                             Measurements, load_measurements, measurements_at_voltages,
                                             measurements_from_table, reduce_time_series)
from flapmech.calibrate.result import Calibration

__all__ = ["Calibration", "DEFAULT_RELATIVE_STD", "DRIVE_TRAIN_QUANTITIES", "LeastSquares", "Measurements",
           "QUANTITIES", "SUPPLY_COLUMN", "calibrate", "fit_keys", "load_measurements", "measurements_at_voltages",
           "measurements_from_table", "predict", "predict_drive_train", "reduce_time_series", "with_values"]
