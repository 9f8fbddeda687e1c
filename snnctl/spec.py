"""One fitted joint controller, described once: :class:`ControllerSpec`.

A controller is a word of the grammar (and its genome, when the 7-number genome can express it), the seed of
its motor weights, its continuous genes (``gain``, ``speed``), its unit (``scale``, radians per controller
unit) and the drive it was fitted with (``drive``, ``lead``, ``ease``): everything needed to rebuild it and
drive it through trigger points. What a fit adds around it (the DOF, its error, its triggers, how many
candidates were tried) lives in the values that compose a spec: :class:`snnctl.search.ControllerEntry` (a
controller file's entry), :class:`snnctl.search.FitResult`, :class:`snnctl.Controller`, and the studio's
outcome and DOF state. Each reads the spec's fields through it, so a new gene is one field here.

Every field carries, in its dataclass metadata, ``why`` (what it is), ``since`` (the first controller-file
schema that stores it) and ``implied`` (its value in the schemas before that): the controller-file reader
(:mod:`snnctl.search.controllers`) builds its schema table and old-file defaults from them.

Examples
--------
>>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
>>> spec = ControllerSpec(word=word, genome=(0, 0, 0, 0, 0, 5, 5), gain=1.5)
>>> ControllerSpec.from_dict(spec.to_dict(), source="walk.json") == spec
True
>>> spec.to_graph().graph["genome"]
[0, 0, 0, 0, 0, 5, 5]
>>> ControllerSpec(word=word, gain=-1.0)
Traceback (most recent call last):
...
snnctl.errors.ParameterError: controller: gain is -1.0; expected a positive finite number
>>> ControllerSpec.from_dict({**spec.to_dict(), "speed": "fast"}, source="walk.json: dofs['Knee.z']")
Traceback (most recent call last):
...
snnctl.errors.ControllerFileError: walk.json: dofs['Knee.z'].speed is 'fast'; expected a positive finite number
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import InitVar, dataclass, field
from typing import Any

from snnctl import _rules
from snnctl.errors import ControllerFileError, ParameterError

__all__ = ["ControllerSpec", "SPEC_FIELDS", "SpecView"]


def _gene(default: Any, why: str, *, since: int = 1, implied: Any = None,
          rule: Callable[[Any], Any] | None = None) -> Any:
    return field(default=default, metadata={"why": why, "since": since, "implied": implied, "rule": rule})


_REQUIRED = dataclasses.MISSING


@dataclass(frozen=True)
class ControllerSpec:
    """One joint controller: its word, genome, seed, continuous genes, unit and drive (see the module docstring).

    Every field is checked where the spec is made: a wrong type or a value out of range raises
    :class:`~snnctl.errors.ParameterError` naming it (``where`` names the controller in that message). The
    word is checked to be text here and parsed where it is used (a file's is parsed when the file is read), so
    a spec is cheap to make.

    Examples
    --------
    >>> spec = ControllerSpec(word="net theta_d -> theta { }", gain=2.0, drive="ease", ease=(0.1, 0.2))
    >>> spec.gain, spec.seed, spec.ease
    (2.0, 0, (0.1, 0.2))
    >>> ControllerSpec(word="w", seed=1.5, where="Knee.z")
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: Knee.z: seed is 1.5; expected a whole number >= 0 (and below 2**63)
    """

    # the order is the one the spec's fields have in exports' metadata and, after word, genome and seed, in a
    # controller file's entry: keep it, so the same controller gives the same bytes
    word: str = _gene(_REQUIRED, "the controller's word, as text of the grammar", rule=_rules.name)
    genome: tuple[int, ...] | None = _gene(None, "its 7-number genome, or None for a word the genome cannot "
                                                 "express", rule=_rules.genome)
    gain: float = _gene(1.0, "eN drive gain (multiplies the model's k_in)", since=2, implied=1.0,
                        rule=_rules.positive)
    speed: float = _gene(1.0, "MN pool strength (multiplies the model's joint step)", since=2, implied=1.0,
                         rule=_rules.positive)
    scale: float = _gene(1.0, "radians per controller unit (the DOF's range when fitted)", since=2, implied=1.0,
                         rule=_rules.positive)
    seed: int = _gene(0, "seed of the motor weights W", rule=_rules.seed)
    drive: str = _gene("staircase", "the signal θd it was fitted with (snnctl.motion.drive)", since=3,
                       implied="staircase")
    lead: float = _gene(0.0, "how far ahead (s) the drive reads its trigger points", since=3, implied=0.0)
    ease: tuple[float, ...] | None = _gene(None, "the 'ease' drive's tangents (two or four numbers; None for the "
                                                 "other drives)", since=4, implied=None)
    where: InitVar[str] = "controller"

    def __post_init__(self, where: str) -> None:
        put = object.__setattr__
        for fl in dataclasses.fields(self):
            rule = fl.metadata["rule"]
            if rule is not None:
                put(self, fl.name, _rules.apply(f"{where}: {fl.name}", rule, getattr(self, fl.name)))
        drive, lead = _rules.apply(where, _rules.drive, self.drive, self.lead)
        put(self, "drive", drive)
        put(self, "lead", lead)
        # the "ease" drive needs its tangents, the other drives have none
        put(self, "ease", _rules.apply(f"{where}: ease", _rules.ease, drive, self.ease))

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON-ready values (tuples as lists), in field order.

        Examples
        --------
        >>> ControllerSpec(word="w").to_dict()["genome"] is None
        True
        """
        return {fl.name: _plain(getattr(self, fl.name)) for fl in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, d: Any, source: str) -> ControllerSpec:
        """The spec of a mapping that holds every field, each once (e.g. a controller file's entry).

        ``source`` names where the mapping comes from (``"walk.json: dofs['Knee.z']"``): a missing or unknown
        field and a bad value raise :class:`~snnctl.errors.ControllerFileError` naming it and the field.

        Examples
        --------
        >>> ControllerSpec.from_dict({"word": "w"}, source="walk.json")
        Traceback (most recent call last):
        ...
        snnctl.errors.ControllerFileError: walk.json: missing field 'genome'; a controller holds ...
        """
        if not isinstance(d, Mapping):
            raise ControllerFileError(f"{source} is {_rules.show(d)}; expected an object {{...}}")
        for key in d:
            if key not in SPEC_FIELDS:
                raise ControllerFileError(f"{source}: unknown field {_rules.show(key)}; allowed: "
                                          f"{', '.join(SPEC_FIELDS)}")
        for key in SPEC_FIELDS:
            if key not in d:
                raise ControllerFileError(f"{source}: missing field {key!r}; a controller holds "
                                          f"{', '.join(SPEC_FIELDS)}")
        values: dict[str, Any] = {}
        for fl in dataclasses.fields(cls):
            rule = fl.metadata["rule"]
            try:
                values[fl.name] = d[fl.name] if rule is None else rule(d[fl.name])
            except _rules.Bad as bad:
                raise ControllerFileError(f"{source}.{fl.name}{bad.tail}") from None
        try:
            values["drive"], values["lead"] = _rules.drive(values["drive"], values["lead"])
        except _rules.Bad as bad:
            raise ControllerFileError(f"{source}{bad.tail}") from None
        try:
            values["ease"] = _rules.ease(values["drive"], values["ease"])
        except _rules.Bad as bad:
            raise ControllerFileError(f"{source}.ease{bad.tail}") from None
        try:
            return cls(**values)
        except ParameterError as exc:
            raise ControllerFileError(f"{source}: {exc}") from None

    def to_graph(self) -> Any:
        """Its network graph (:func:`snnctl.network.word_to_graph`; the word is parsed here).

        The graph does not depend on the model parameters: they are the simulator's
        (:func:`snnctl.sim.simulate`).

        Examples
        --------
        >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
        >>> g = ControllerSpec(word=word, seed=3).to_graph()
        >>> g.number_of_nodes(), g.graph["genome"]
        (14, [0, 0, 0, 0, 0, 5, 5])
        """
        from snnctl.lang import parse_word
        from snnctl.network import word_to_graph

        return word_to_graph(parse_word(self.word, source="controller"), seed=self.seed, gain=self.gain,
                             speed=self.speed, scale=self.scale)

    def replace(self, **changes: Any) -> ControllerSpec:
        """A copy with ``changes`` applied (checked again).

        Examples
        --------
        >>> ControllerSpec(word="w").replace(gain=2.0).gain
        2.0
        """
        for key in changes:
            if key not in SPEC_FIELDS:
                raise ParameterError(f"ControllerSpec has no field {key!r}: allowed {', '.join(SPEC_FIELDS)}")
        return dataclasses.replace(self, **changes)


def _plain(v: Any) -> Any:
    return list(v) if isinstance(v, tuple) else v


#: The names of the :class:`ControllerSpec` fields, in order.
SPEC_FIELDS: tuple[str, ...] = tuple(fl.name for fl in dataclasses.fields(ControllerSpec))


class SpecView:
    """A mixin for a value with a ``spec`` attribute: the spec's fields read as its own (``entry.gain``).

    The values that compose a :class:`ControllerSpec` hold it once and copy none of its fields; this reads them
    through, so code that only reads a controller's genes works with any of them.

    Examples
    --------
    >>> class Entry(SpecView):
    ...     def __init__(self, spec):
    ...         self.spec = spec
    >>> entry = Entry(ControllerSpec(word="w", gain=2.0))
    >>> entry.gain, entry.word
    (2.0, 'w')
    >>> entry.colour
    Traceback (most recent call last):
    ...
    AttributeError: 'Entry' object has no attribute 'colour'
    """

    def __getattr__(self, name: str) -> Any:
        # called only for names the value itself lacks; while unpickling, before the fields exist, it must not
        # look for "spec" through itself
        spec = self.__dict__.get("spec")
        if name in SPEC_FIELDS and spec is not None:
            return getattr(spec, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
