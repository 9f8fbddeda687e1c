"""The model parameters: one frozen, validated set (units, default, why).

Polykretis et al. (2023, §3.4) take their values from a paper we do not have,
so the defaults below are our calibration (see ``docs/model.md`` for the
measurements behind them). Every field is dimensionless unless its unit says
otherwise; decay factors are per time step of ``dt``. ``u`` is the controller's
unit: its ``scale`` in radians (the DOF's range for controllers the default
search fits; 1 rad for the absolute model).

Two calibrated sets: :data:`DEFAULT_PARAMS` (range-normalised units, the default
search) and :data:`ABSOLUTE_PARAMS` (the earlier calibration in radians, used by
the paper's search ``search="paper"`` and by controller files of schema 1).

Examples
--------
>>> from snnctl.sim.params import DEFAULT_PARAMS, Params
>>> DEFAULT_PARAMS.dt
0.001
>>> p = DEFAULT_PARAMS.replace(step=0.002)
>>> p.step
0.002
>>> Params(d_fac=1.5)
Traceback (most recent call last):
...
snnctl.errors.ParameterError: Params.d_fac = 1.5 is out of range: allowed 0 <= d_fac <= 1 (a decay factor per step)
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from snnctl.errors import ParameterError
from snnctl.network.graph import NEURON_KINDS

__all__ = ["Params", "DEFAULT_PARAMS", "ABSOLUTE_PARAMS", "NEURON_KINDS", "param_table", "params_difference"]


_INF = math.inf


def _f(default: float, unit: str, lo: float, hi: float, why: str, *, lo_open: bool = False,
       hi_open: bool = False) -> float:
    return field(default=default, metadata={"unit": unit, "lo": lo, "hi": hi, "why": why,
                                            "lo_open": lo_open, "hi_open": hi_open})


@dataclass(frozen=True)
class Params:
    """Parameters of the controller model (Eq. 1–4) and of the joint.

    Every field carries ``unit``, the allowed range and a ``why`` in its
    dataclass metadata; :func:`param_table` renders them. Construction checks
    every value and raises :class:`~snnctl.errors.ParameterError` naming the
    field, the value and the allowed range.

    Use :meth:`replace` to derive a variant.

    Examples
    --------
    >>> p = Params(dt=0.002)
    >>> p.dt, p.k_in, p == DEFAULT_PARAMS
    (0.002, 4.0, False)
    >>> Params(dt="1 ms")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: Params.dt = '1 ms' is not a number: allowed a float 0 < dt <= 0.1
    """

    dt: float = _f(1e-3, "s", 0.0, 0.1, "the fixed time step of Eq. 1; 1 ms resolves MN rates up to 1 kHz",
                   lo_open=True)
    # --- LIF (Eq. 1), per neuron kind -----------------------------------------------------------
    du_eN: float = _f(0.5, "1/step", 0.0, 1.0, "eN current decay: short memory, so the eN rate follows the error "
                      "within a few ms but the dN inhibition still lasts a few steps")
    dv_eN: float = _f(0.98, "1/step", 0.0, 1.0, "eN voltage decay: a 50-step integration window, so the rate grows "
                      "smoothly with the error and the dead band is small (2.5 mrad)")
    vth_eN: float = _f(1.0, "a.u.", 0.0, _INF, "eN threshold; the scale of u and v", lo_open=True)
    du_dN: float = _f(0.5, "1/step", 0.0, 1.0, "dN current decay, as eN")
    dv_dN: float = _f(0.98, "1/step", 0.0, 1.0, "dN voltage decay, as eN")
    vth_dN: float = _f(1.0, "a.u.", 0.0, _INF, "dN threshold", lo_open=True)
    du_PSI: float = _f(0.5, "1/step", 0.0, 1.0, "PSI current decay, as eN: the PSI mirrors its eN's rate")
    dv_PSI: float = _f(0.9, "1/step", 0.0, 1.0, "PSI voltage decay")
    vth_PSI: float = _f(1.6, "a.u.", 0.0, _INF, "PSI threshold: above 1 so that the PSI fires only when its "
                        "eN fires fast, i.e. only for large errors (range adaptation)", lo_open=True)
    du_MN: float = _f(0.78, "1/step", 0.0, 1.0, "MN current decay (4.5-ms time constant): the main lag between "
                      "error and movement; calibrated on the walk/run knee")
    dv_MN: float = _f(0.7, "1/step", 0.0, 1.0, "MN voltage decay")
    vth_MN: float = _f(1.0, "a.u.", 0.0, _INF, "MN threshold; with W ~ U(0,1) and the eN at full rate most MNs "
                       "of a pool fire at several hundred Hz", lo_open=True)
    # --- drives ---------------------------------------------------------------------------------
    k_in: float = _f(4.0, "1/u", 0.0, _INF, "eN drive per unit of error, I = k_in*gain*s_bus*(θd-θ)/scale: the eN "
                     "fires above 0.25 % of the unit and saturates (1 spike/step) near 12.5 % of it, so every DOF "
                     "works in the proportional range whatever its size; chosen by a sweep over the calibration "
                     "clips, see docs/model.md", lo_open=True)
    k_d: float = _f(0.05, "s/u", 0.0, _INF, "dN drive per unit/s of joint speed, I = k_d*s_bus*dθ/dt/scale")
    w_speed: float = _f(1.0, "a.u.", 0.0, _INF, "strength of the dN -> eN inhibition (multiplies the graph's "
                        "weight -1): damping")
    w_static: float = _f(1.0, "a.u.", 0.0, _INF, "strength of the eN -> PSI synapse (multiplies the graph's "
                         "weight 1)")
    w_motor: float = _f(1.0, "a.u.", 0.0, _INF, "scale of the motor weights W ~ U(0,1) (the paper's W; kept 1)")
    # --- facilitation (Eq. 3) -------------------------------------------------------------------
    U_fac: float = _f(0.0045, "1/spike", 0.0, _INF, "facilitation increment per eN spike: at the eN's full rate f "
                      "reaches 1 in about 300 ms and f_max in about 1 s, so speed builds up over a whole movement "
                      "(150-600 ms between trigger points) instead of its first 50 ms")
    d_fac: float = _f(0.997, "1/step", 0.0, 1.0, "facilitation decay (333-ms time constant, of the order of a "
                      "movement between two trigger points): each new movement starts gradually and its speed "
                      "peaks later in the segment; chosen by a sweep, see docs/model.md")
    f_max: float = _f(1.5, "1", 0.0, _INF, "saturation of f: a fully facilitated synapse is 1.5x the static "
                      "one, so fac trades a slow start for a fast middle", lo_open=True)
    f0: float = _f(0.0, "1", 0.0, _INF, "initial f of facilitating synapses: 0, a controller at rest "
                   "has fully decayed facilitation")
    # --- presynaptic inhibition (Eq. 4) ---------------------------------------------------------
    U_PSI: float = _f(0.05, "1/spike", 0.0, _INF, "inhibition per PSI spike: g drops by U_PSI; fast enough (with "
                      "d_PSI) to act within a 15-ms movement, so small fast steps of a 50-MN pool do not overshoot, "
                      "while g recovers within ~10 ms once the PSI stops, so large steps still settle")
    d_PSI: float = _f(0.9, "1/step", 0.0, 1.0, "decay of the inhibition h (10-ms time constant): g recovers "
                      "towards g_max between PSI spikes")
    g_max: float = _f(1.0, "1", 0.0, _INF, "maximum of g (uninhibited synapse)", lo_open=True)
    # --- joint ----------------------------------------------------------------------------------
    step: float = _f(0.0002, "u/spike", 0.0, _INF, "joint movement per MN spike, times the controller's speed "
                     "gene and scale: a pool of 50 moves up to about 9 units/s, pool 1 under 0.2 units/s; chosen "
                     "with k_in by the same sweep", lo_open=True)

    def __post_init__(self) -> None:
        for fl in dataclasses.fields(self):
            value = getattr(self, fl.name)
            m = fl.metadata
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
                raise ParameterError(f"Params.{fl.name} = {value!r} is not a number: allowed a float "
                                     f"{_range_text(fl.name, m)}")
            # + 0.0 turns -0.0 into 0.0 and changes no other value: equal Params then hold the very same floats,
            # so a cache that finds an equal Params (caches compare by equality) finds the same model
            value = float(value) + 0.0
            lo_bad = value <= m["lo"] if m["lo_open"] else value < m["lo"]
            hi_bad = value >= m["hi"] if m["hi_open"] else value > m["hi"]
            if math.isnan(value) or lo_bad or hi_bad or math.isinf(value):
                raise ParameterError(f"Params.{fl.name} = {value!r} is out of range: allowed "
                                     f"{_range_text(fl.name, m)}")
            object.__setattr__(self, fl.name, value)
        self._set_hash()

    def _set_hash(self) -> None:
        # hashed once, not at each of the thousands of lookups of the template caches; a hash only picks a
        # bucket: the caches decide a hit by equality (the dataclass's __eq__, over every field)
        object.__setattr__(self, "_hash", hash(tuple(getattr(self, fl.name) for fl in dataclasses.fields(self))))

    def __hash__(self) -> int:
        return int(self.__dict__["_hash"])

    def __getstate__(self) -> dict[str, float]:
        # the fields only: the hash is computed again where it is unpickled (a worker of another Python)
        return {fl.name: getattr(self, fl.name) for fl in dataclasses.fields(self)}

    def __setstate__(self, state: dict[str, float]) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)
        self._set_hash()

    @classmethod
    def from_dict(cls, data: Any, *, where: str = "params") -> Params:
        """The :class:`Params` of a mapping that holds every field, each once (e.g. a controller file's).

        A missing field is never filled with today's default, which could change what a stored model means;
        it, an unknown field and a bad value raise :class:`~snnctl.errors.ParameterError` naming ``where``.

        Examples
        --------
        >>> Params.from_dict(DEFAULT_PARAMS.to_dict()) == DEFAULT_PARAMS
        True
        >>> Params.from_dict({"dt": 0.001})
        Traceback (most recent call last):
        ...
        snnctl.errors.ParameterError: params: missing field 'du_eN' (and 24 more): a model holds every parameter...
        """
        names = [fl.name for fl in dataclasses.fields(cls)]
        if not isinstance(data, Mapping):
            raise ParameterError(f"{where} is {_show(data)}: allowed an object with the fields {', '.join(names)}")
        unknown = [k for k in data if k not in names]
        if unknown:
            raise ParameterError(f"{where}: unknown field {_show(unknown[0])}: allowed {', '.join(names)}")
        missing = [k for k in names if k not in data]
        if missing:
            more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
            raise ParameterError(f"{where}: missing field {missing[0]!r}{more}: a model holds every parameter it "
                                 f"was fitted with ({', '.join(names)}); nothing is filled with today's defaults")
        try:
            return cls(**{k: data[k] for k in names})
        except ParameterError as exc:
            raise ParameterError(f"{where}: {exc}") from None

    def replace(self, **changes: float) -> Params:
        """Return a copy with ``changes`` applied (validated again).

        Examples
        --------
        >>> DEFAULT_PARAMS.replace(k_in=2.0).k_in
        2.0
        >>> DEFAULT_PARAMS.replace(kin=2.0)
        Traceback (most recent call last):
        ...
        snnctl.errors.ParameterError: Params has no field 'kin': allowed U_PSI, U_fac, d_PSI, d_fac, dt, du_MN, ...
        """
        names = {fl.name for fl in dataclasses.fields(self)}
        for key in changes:
            if key not in names:
                raise ParameterError(f"Params has no field {key!r}: allowed {', '.join(sorted(names))}")
        return dataclasses.replace(self, **changes)

    def neuron(self, kind: str) -> tuple[float, float, float]:
        """Return ``(d_u, d_v, v_th)`` of neuron ``kind`` (one of :data:`NEURON_KINDS`).

        Examples
        --------
        >>> DEFAULT_PARAMS.neuron("MN")
        (0.78, 0.7, 1.0)
        """
        if kind not in NEURON_KINDS:
            raise ParameterError(f"neuron kind {kind!r} is unknown: allowed {', '.join(NEURON_KINDS)}")
        return (getattr(self, f"du_{kind}"), getattr(self, f"dv_{kind}"), getattr(self, f"vth_{kind}"))

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain ``dict``.

        Examples
        --------
        >>> d = DEFAULT_PARAMS.to_dict()
        >>> len(d), d["dt"], d["vth_PSI"]
        (26, 0.001, 1.6)
        """
        return dataclasses.asdict(self)


def params_difference(a: Params, b: Params) -> str:
    """The fields in which ``a`` and ``b`` differ, as text (``"dt 0.001 against 0.002, ..."``).

    Examples
    --------
    >>> params_difference(DEFAULT_PARAMS, DEFAULT_PARAMS.replace(dt=0.002))
    'dt 0.001 against 0.002'
    """
    diff = [f"{fl.name} {getattr(a, fl.name)!r} against {getattr(b, fl.name)!r}" for fl in dataclasses.fields(a)
            if getattr(a, fl.name) != getattr(b, fl.name)]
    return ", ".join(diff) or "none"


def _show(v: Any) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def _range_text(name: str, m: Mapping[str, Any]) -> str:
    lo = "<" if m["lo_open"] else "<="
    hi = "<" if m["hi_open"] else "<="
    text = f"{m['lo']:g} {lo} {name}" + (f" {hi} {m['hi']:g}" if m["hi"] != _INF else " (finite)")
    if m["unit"] == "1/step":
        text += " (a decay factor per step)"
    return text


def param_table() -> list[tuple[str, str, float, str, str]]:
    """Rows ``(name, unit, default, allowed, why)`` for the documentation.

    Examples
    --------
    >>> param_table()[0][:3]
    ('dt', 's', 0.001)
    """
    rows: list[tuple[str, str, float, str, str]] = []
    for fl in dataclasses.fields(Params):
        m = fl.metadata
        rows.append((fl.name, m["unit"], cast(float, fl.default), _range_text(fl.name, m), m["why"]))
    return rows


#: The calibrated defaults (range-normalised units).
DEFAULT_PARAMS = Params()

#: The earlier calibration, in radians (scale 1): k_in 8 /rad, facilitation with a 33-ms time constant.
#: The paper's search (``search="paper"``) uses it, so that search reproduces its published numbers.
ABSOLUTE_PARAMS = Params(k_in=8.0, k_d=0.05, U_fac=0.045, d_fac=0.97, f_max=1.5, step=0.0002)
