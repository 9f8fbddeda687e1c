"""The eased drive is the piecewise cubic scipy.interpolate.PPoly makes of its coefficients, bit for bit.

:func:`snnctl.motion.drive.ease_interpolant` evaluates the cubic itself (importing scipy.interpolate costs more
than a reconstruction); its values must stay exactly PPoly's, or every fit and reconstruction would change.
"""

import numpy as np
import pytest
from scipy.interpolate import PPoly

from snnctl.motion import Triggers
from snnctl.motion.drive import ease_interpolant


def _ppoly(triggers, t, pairs):
    """The eased drive as it was made with PPoly (the same coefficients as ease_interpolant)."""
    times, values = triggers.times, triggers.values
    span, rise = np.diff(times), np.diff(values)
    falling = rise < 0
    m_out = np.where(falling, pairs[2 % len(pairs)], pairs[0])
    m_in = np.where(falling, pairs[3 % len(pairs)], pairs[1])
    coef = np.vstack([rise * (m_out + m_in - 2.0) / span ** 3, rise * (3.0 - 2.0 * m_out - m_in) / span ** 2,
                      rise * m_out / span, values[:-1]])
    return PPoly(coef, times, extrapolate=True)(np.clip(t, times[0], times[-1]))


@pytest.mark.parametrize("seed", range(20))
def test_ease_is_ppoly_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 40))
    times = np.cumsum(rng.uniform(1e-3, 0.5, n)) + rng.uniform(-1, 1)
    values = rng.normal(0, 1, n)
    values[rng.random(n) < 0.1] = 0.0  # flat segments and exact zeros
    tr = Triggers(times, values, np.arange(n))
    # every breakpoint itself, both ends, outside the triggers, and a 1-ms grid as the search uses
    t = np.concatenate([times, np.arange(times[0] - 0.1, times[-1] + 0.1, 1e-3), [-np.inf, np.inf]])
    pairs = tuple(rng.uniform(0, 3, 4 if seed % 2 else 2))
    ours = ease_interpolant(tr, t, pairs)
    assert ours.shape == t.shape
    assert np.array_equal(ours, _ppoly(tr, t, pairs))
    assert np.array_equal(np.signbit(ours), np.signbit(_ppoly(tr, t, pairs)))  # even the sign of a zero


def test_ease_keeps_the_shape_of_t():
    tr = Triggers(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]), np.array([0, 1, 2]))
    t = np.linspace(0, 2, 12).reshape(3, 4)
    assert np.array_equal(ease_interpolant(tr, t, (0.5, 1.5)), _ppoly(tr, t.ravel(), (0.5, 1.5)).reshape(3, 4))
