"""What every result object shares (see docs/model-reference.md, "Results").

Every result (``Simulation``, ``SteadyState``, ``FrequencyResponse``, ``OptimizationResult``,
``MotorCurves``, ``DoubleFourBar``, ``StudyRun``, ``DriveTrainSteadyState``) offers ``converged``
(or ``feasible``) and ``message``; ``to_dict()``, JSON-safe (NaN as None), which is what ``--json`` prints;
``to_xarray()`` where it has a time or frequency axis; ``plot(ax=None)``, which draws on the
axes given or on a new :class:`matplotlib.figure.Figure` (never pyplot's global state), computes
nothing new and returns the Figure; and a ``repr`` of a few lines with the key figures.
This module holds the pieces they share: :func:`jsonable`, :func:`figure_axes`, :func:`result_repr`.
"""

from __future__ import annotations

import math
from typing import Any


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays as Python numbers and lists, tuples as lists and
    every non-finite float (NaN, inf) as None: JSON has no NaN, null says "not defined"."""
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        obj = float(obj)
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def figure_axes(ax=None, nrows: int = 1, ncols: int = 1, **figure_kw):
    """``(figure, axes)`` to draw on: the axes given (one Axes or a sequence) and their figure, or a
    new :class:`~matplotlib.figure.Figure` (no pyplot, so no global state and any backend) with an
    ``nrows x ncols`` grid. ``axes`` is a flat list."""
    if ax is not None:
        if hasattr(ax, "ravel"):  # a numpy array of Axes
            axes = list(ax.ravel())
        elif isinstance(ax, (list, tuple)):
            axes = list(ax)
        else:
            axes = [ax]
        return axes[0].figure, axes
    from matplotlib.figure import Figure

    figure_kw.setdefault("layout", "constrained")
    sharex = figure_kw.pop("sharex", False)
    fig = Figure(**figure_kw)
    grid = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, list(grid.ravel())


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "nan" if not math.isfinite(v) else f"{v:.6g}"
    return str(v)


def result_repr(title: str, items: dict, ok_name: str, ok: bool, message: str) -> str:
    """A few lines: ``title``, the key figures ``name = value`` (three to a line) and the status."""
    pairs = [f"{k}={_fmt(v)}" for k, v in items.items()]
    lines = [f"<{title}"]
    for i in range(0, len(pairs), 3):
        lines.append("  " + ", ".join(pairs[i:i + 3]))
    lines.append(f"  {ok_name}={_fmt(bool(ok))}: {message}>")
    return "\n".join(lines)
