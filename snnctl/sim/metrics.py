"""Step-response and tracking measures used by the calibration tests and validation figures.

>>> import numpy as np
>>> m = step_metrics(np.r_[np.zeros(10), np.linspace(0, 1, 11), np.ones(20)], amp=1.0, t0=10)
>>> round(m["rise_time"], 3), m["overshoot"]
(0.008, 0.0)
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["step_metrics", "initial_jerk"]


def step_metrics(theta: ArrayLike, *, amp: float, t0: int, dt: float = 1e-3) -> dict[str, float]:
    """ERR against the step, overshoot (fraction of ``amp``), 10–90 % rise time (s) and final value.

    Examples
    --------
    >>> import numpy as np
    >>> m = step_metrics(np.r_[np.zeros(10), np.full(100, 1.2)], amp=1.0, t0=10)
    >>> round(m["overshoot"], 3), round(m["err"], 3), m["rise_time"]
    (0.2, 0.2, 0.0)
    """
    x = np.asarray(theta, dtype=np.float64)[t0:] / amp
    above10, above90 = np.flatnonzero(x >= 0.1), np.flatnonzero(x >= 0.9)
    rise = (above90[0] - above10[0]) * dt if len(above90) else float("inf")
    return {"err": float(np.mean(np.abs(x - 1.0))), "overshoot": float(max(float(np.max(x)) - 1.0, 0.0)),
            "rise_time": float(rise), "t90": float(above90[0] * dt) if len(above90) else float("inf"),
            "final": float(np.mean(x[-50:]))}


def initial_jerk(theta: ArrayLike, *, t0: int, window: float = 0.1, smooth: float = 0.01,
                 dt: float = 1e-3) -> float:
    """Peak |d³θ/dt³| in the first ``window`` s after ``t0``, of θ smoothed by a ``smooth``-s moving average.

    Examples
    --------
    >>> import numpy as np
    >>> initial_jerk(np.zeros(300), t0=10)
    0.0
    >>> smooth = 0.5 * (1 - np.cos(np.linspace(0, np.pi, 300)))
    >>> initial_jerk(np.r_[np.zeros(10), np.ones(290)], t0=10) > initial_jerk(smooth, t0=10)
    True
    """
    k = max(1, int(round(smooth / dt)))
    x = np.convolve(np.asarray(theta, dtype=np.float64), np.ones(k) / k, mode="same")
    seg = x[t0: t0 + int(round(window / dt)) + 3]
    return float(np.max(np.abs(np.diff(seg, 3))) / dt ** 3)
