"""Inputs and the comparison used by the parity tests and ``validation/parity.py``.

>>> xs = make_inputs(100, seed=0)
>>> len(xs), xs[0].shape
(9, (100,))
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

__all__ = ["make_inputs", "knee_angle", "eased_knee_drive", "compare"]


@functools.lru_cache(maxsize=1)
def _walk_knee() -> tuple[np.ndarray, np.ndarray, Any, tuple[float, ...]]:
    """The bundled walk's right knee, read once: clip times, angles, its triggers and its fitted ease."""
    from snnctl.motion import detect_triggers, load_bundled
    from snnctl.motion.drive import fit_ease

    m = load_bundled("walk")
    t, x = m.times - m.times[0], np.array(m.dof("RightKnee.z"))
    tr = detect_triggers(t, x)
    for a in (t, x):  # cached: every caller gets these very arrays, so none may change them for the others
        a.setflags(write=False)
    return t, x, tr, fit_ease([(tr, t, x)])


def knee_angle(n_steps: int, *, dt: float = 1e-3) -> np.ndarray:
    """The right-knee angle of the bundled walk, linearly resampled to ``n_steps`` steps (wrapping).

    Examples
    --------
    >>> knee_angle(5).round(4).tolist()
    [-0.2491, -0.2506, -0.252, -0.2535, -0.255]
    """
    t, x, _, _ = _walk_knee()
    tt = (np.arange(n_steps) * dt) % t[-1]
    return np.asarray(np.interp(tt, t, x), dtype=np.float64)


def eased_knee_drive(n_steps: int, *, dt: float = 1e-3) -> np.ndarray:
    """The default drive of the bundled walk's right knee (the eased interpolant through its triggers, its ease
    fitted on the knee, read 30 ms ahead), on ``n_steps`` steps (wrapping).

    Examples
    --------
    >>> x = eased_knee_drive(5)
    >>> x.shape, bool(np.all(np.isfinite(x)))
    ((5,), True)
    """
    from snnctl.motion import DEFAULT_LEAD, drive_signal

    t, _, tr, ease = _walk_knee()
    tt = (np.arange(n_steps) * dt) % t[-1]
    return np.asarray(drive_signal(tr, tt, "ease", DEFAULT_LEAD, ease), dtype=np.float64)


def make_inputs(n_steps: int, *, seed: int = 0, dt: float = 1e-3) -> list[np.ndarray]:
    """Seeded desired angles: steps (up, down, small), ramps, sinusoids, a random walk, a recorded knee and the
    default (eased) drive of that knee.

    Examples
    --------
    >>> a, b = make_inputs(50, seed=1), make_inputs(50, seed=1)
    >>> all(np.array_equal(x, y) for x, y in zip(a, b))  # seeded: the same inputs every time
    True
    >>> bool(a[0][0] == 0.0 and a[0][-1] > 0), bool(a[1][-1] < 0)  # a step up, a step down
    (True, True)
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n_steps) * dt
    t0 = int(rng.integers(5, max(6, n_steps // 5)))
    out = []
    for amp in (rng.uniform(0.3, 1.2), -rng.uniform(0.3, 1.2), rng.uniform(0.02, 0.1)):
        x = np.zeros(n_steps)
        x[t0:] = amp
        out.append(x)
    a = rng.uniform(-1, 1)
    out.append(a * np.clip((t - t0 * dt) / (0.5 * t[-1] + dt), 0, 1))
    out.append(rng.uniform(0.2, 0.8) * np.sin(2 * np.pi * rng.uniform(0.5, 4) * t + rng.uniform(0, np.pi)))
    out.append(rng.uniform(0.1, 0.5) * np.sin(2 * np.pi * rng.uniform(4, 8) * t))
    out.append(np.cumsum(rng.normal(0, 0.02, n_steps)))
    out.append(knee_angle(n_steps, dt=dt))
    out.append(eased_knee_drive(n_steps, dt=dt))
    return out


def compare(graphs: Any, theta_d: np.ndarray, *, backend: str = "brian2", params: Any = None) -> dict[str, Any]:
    """Run the reference and ``backend`` on the same batch; count identical cases.

    A case is identical when every neuron spikes at the same steps and θ is bit for bit the same.

    Examples
    --------
    >>> from snnctl.network import genome_graph
    >>> compare([genome_graph([0, 0, 0, 0, 0, 1, 1])], np.r_[np.zeros(5), np.full(45, 0.5)], backend="reference")
    {'cases': 1, 'identical': 1, 'max_theta_diff': 0.0, 'n_spikes': 88, 'failed': []}
    """
    from snnctl.sim import DEFAULT_PARAMS, simulate

    params = params or DEFAULT_PARAMS
    a = simulate(graphs, theta_d, backend="reference", params=params)
    b = simulate(graphs, theta_d, backend=backend, params=params)
    diffs = np.max(np.abs(a.theta - b.theta), axis=1)
    assert a.spikes is not None and b.spikes is not None  # simulate(spikes=True) collects them
    same = []
    for k in range(a.n_ctrl):
        sa, sb = a.spikes[k], b.spikes[k]
        same.append(bool(sa.keys() == sb.keys() and all(np.array_equal(sa[i], sb[i]) for i in sa)
                         and np.array_equal(a.theta[k], b.theta[k])))
    return {"cases": a.n_ctrl, "identical": int(sum(same)), "max_theta_diff": float(diffs.max()),
            "n_spikes": int(sum(len(v) for s in a.spikes for v in s.values())),
            "failed": [k for k, ok in enumerate(same) if not ok]}
