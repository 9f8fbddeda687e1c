"""The resource limits snnctl enforces before it starts work (listed with their reasons in ``docs/limits.md``).

Each limit is checked where the input enters — the word parser, the graph compiler, the simulator's entry point,
the whole-character fit — and a job over it is refused at once with
:class:`~snnctl.errors.ResourceLimitError`, naming the number, the limit and what to do instead.

Examples
--------
>>> check_limit("neurons of the word", 35, MAX_NEURONS)
>>> check_limit("neurons of the word", 20_000, MAX_NEURONS)
Traceback (most recent call last):
...
snnctl.errors.ResourceLimitError: neurons of the word: 20,000 is over the limit of 10,000
"""

from __future__ import annotations

import os

from snnctl.errors import ResourceLimitError

__all__ = ["MAX_WORD_CHARS", "MAX_NEURONS", "MAX_SYNAPSES", "MAX_STEPS", "MAX_RECORD_BYTES", "cpu_count",
           "check_limit", "record_bytes"]

#: Characters of one word's text (the largest genome word has under 400; a hand-written word may be longer).
MAX_WORD_CHARS = 100_000
#: Neurons of one word's network (eN, dN, PSI and MN together).
MAX_NEURONS = 10_000
#: Synapses of one word's network (motor, static, presynaptic, speed and actuation synapses).
MAX_SYNAPSES = 200_000
#: Time steps of one simulation (10,000 s at the default 1 ms step).
MAX_STEPS = 10_000_000
#: Bytes one simulation may take for what it records, counted per step: 16 per controller (θ and θd), 8 per
#: neuron for spikes (a boolean raster, then the index arrays of the spike trains made from it) and 16 per neuron
#: and recorded state variable. ``validation/bench_limits.py`` measures the peak of a run at this limit.
MAX_RECORD_BYTES = 512 * 2**20


def cpu_count() -> int:
    """CPUs this process may use (its affinity mask where the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def check_limit(what: str, value: int, limit: int, hint: str = "") -> None:
    """Raise :class:`ResourceLimitError` if ``value`` is over ``limit``; ``what`` names the quantity."""
    if value > limit:
        raise ResourceLimitError(f"{what}: {value:,} is over the limit of {limit:,}" + (f"; {hint}" if hint else ""))


def record_bytes(n_controllers: int, n_steps: int, n_neurons: int, *, spikes: bool = True,
                 n_variables: int = 0) -> int:
    """Bytes a simulation records (see :data:`MAX_RECORD_BYTES`).

    >>> record_bytes(1, 1000, 35)
    296000
    """
    per_step = 16 * n_controllers + n_neurons * ((8 if spikes else 0) + 16 * n_variables)
    return int(n_steps) * per_step
