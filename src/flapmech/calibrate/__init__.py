"""Calibrate a design to measurements of the built wing, and say what the data can tell apart.

``flapmech calibrate DESIGN DATA.csv --fit KEY[,KEY...] --out calibrated.toml`` in Python::

    from flapmech.calibrate import calibrate, load_measurements
    cal = calibrate(design, load_measurements("measured.csv"),
                    ("springs.K_f1_Nm_per_rad", "wing.holder_inertia_kg_m2"))
    cal.parameters()     # key -> value, std, 95 % interval, identifiable
    cal.design           # the calibrated design

- :mod:`flapmech.calibrate.measurements`: the measurement CSV (operating points or a time series).
- :mod:`flapmech.calibrate.fit`: the weighted least-squares fit, its standard errors and identifiability.
- :mod:`flapmech.calibrate.result`: :class:`Calibration`, its export and its figure.
"""

from flapmech.calibrate.fit import LeastSquares, calibrate, fit_keys, predict, with_values
from flapmech.calibrate.measurements import (DEFAULT_RELATIVE_STD, QUANTITIES, Measurements, load_measurements,
                                             measurements_from_table, reduce_time_series)
from flapmech.calibrate.result import Calibration

__all__ = ["Calibration", "DEFAULT_RELATIVE_STD", "LeastSquares", "Measurements", "QUANTITIES", "calibrate",
           "fit_keys", "load_measurements", "measurements_from_table", "predict", "reduce_time_series",
           "with_values"]
