"""One joint controller as an object: fit it on a DOF, call it on targets, export it.

A thin layer over :func:`snnctl.search.make_task`, :func:`snnctl.search.fit_dof`,
:func:`snnctl.search.simulate_controller` and :mod:`snnctl.export`, for scipy-style use.

Examples
--------
>>> import numpy as np
>>> import snnctl
>>> ctl = snnctl.Controller("net theta_d -> theta { bus + { ff eN => syn MN[20] } bus - { ff eN => syn MN[20] } }")
>>> ctl.genome
(0, 0, 0, 0, 0, 20, 20)
>>> theta = ctl(np.full(400, 0.5), theta0=0.0)
>>> bool(0.45 < theta[-1] < 0.55)
True
>>> sorted(ctl.to_nir().nodes)[:2]
['MN', 'MN_prev']
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from snnctl.sim.params import DEFAULT_PARAMS, Params
from snnctl.spec import ControllerSpec, SpecView

if TYPE_CHECKING:
    from snnctl.search import Execution, SearchSettings

__all__ = ["Controller"]

# the trigger points of a controller that has none (a step to 0.5 rad for 1 s): its entry's and scripts' drive
_NO_TRIGGERS = ((0.0, 1.0), (0.0, 0.5))


class Controller(SpecView):
    """A spiking joint controller: its :class:`~snnctl.spec.ControllerSpec` (word, seed, continuous genes, unit,
    drive), the model it runs in, and what it was fitted on.

    Parameters
    ----------
    word : str, Word or ControllerSpec
        The controller's word (text of the grammar, or a parsed :class:`~snnctl.lang.word.Word`), or its whole
        spec.
    params : Params
        The model parameters.
    dof : str, optional
        The DOF it controls (for exports and messages).
    triggers : (times, values), optional
        Its trigger points (s, radians), e.g. from a fit: the default drive of :meth:`to_brian2_script`.
    error : float, optional
        Its per-sample ERR on the motion it was fitted on.
    **spec
        The other fields of its :class:`~snnctl.spec.ControllerSpec` (with a word): ``seed`` of the motor
        weights W; ``gain``, ``speed`` and ``scale`` (eN drive gain, MN pool strength, radians per controller
        unit; see :func:`snnctl.network.word_to_graph`); ``drive``, ``lead`` and ``ease``, the signal θd it was
        fitted with (:mod:`snnctl.motion.drive`; ``ease`` for the ``"ease"`` drive only): what
        :meth:`drive_signal` makes from trigger points. Calling the controller takes θd samples directly,
        whatever they are. The spec's fields read as the controller's own (``ctl.gain``).

    Every value is checked as a controller file's entry is (:class:`~snnctl.search.ControllerEntry`): a wrong
    type or a value out of range raises :class:`~snnctl.errors.ParameterError` naming it, e.g. a seed that is
    not a whole number from 0 to 2**63 - 1, or a gain that is not a positive number.

    Examples
    --------
    >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
    >>> ctl = Controller(word, dof="Knee.z", gain=2.0)
    >>> ctl
    Controller(genome=[0, 0, 0, 0, 0, 5, 5], gain=2, speed=1, scale=1, dof='Knee.z')
    >>> ctl.gain == ctl.spec.gain == 2.0, ctl.triggers
    (True, None)
    >>> Controller(word, seed=-1)
    Traceback (most recent call last):
    ...
    snnctl.errors.ParameterError: controller 'controller': seed is -1; expected a whole number >= 0 (and below 2**63)
    """

    spec: ControllerSpec

    def __init__(self, word: Any, *, params: Params = DEFAULT_PARAMS, dof: str | None = None, triggers: Any = None,
                 error: float | None = None, **spec: Any) -> None:
        from snnctl.errors import ParameterError
        from snnctl.lang import Word, format_word, parse_word
        from snnctl.lang.genome import genome_reason, word_to_genome
        from snnctl.search import ControllerEntry

        if dof is not None and (not isinstance(dof, str) or not dof):
            raise ParameterError(f"dof = {dof!r}: allowed None or the DOF's name")
        if isinstance(word, ControllerSpec):
            if spec:
                raise ParameterError(f"give a ControllerSpec or a word with {', '.join(spec)}, not both")
            spec, word = word.to_dict(), word.word
            spec.pop("word")
        if isinstance(word, str):
            w = parse_word(word, source=f"controller {dof!r}" if dof else "<word>")
        elif isinstance(word, Word):
            w = word
        else:
            raise ParameterError(f"word is a {type(word).__name__}: allowed the text of a word, a snnctl.lang.Word "
                                 "or a snnctl.spec.ControllerSpec")
        if not isinstance(params, Params):
            raise ParameterError(f"params is a {type(params).__name__}: allowed a snnctl.sim.Params "
                                 "(Params.from_dict for a mapping)")
        if triggers is not None and (isinstance(triggers, str) or not hasattr(triggers, "__len__")
                                     or len(triggers) != 2):
            raise ParameterError(f"triggers = {triggers!r}: allowed None or (times, values)")
        self._word_obj = w
        # the word in its one-line form and the genome it has (None when the genome cannot express it)
        spec["genome"] = None if genome_reason(w) else tuple(word_to_genome(w))
        times, values = _NO_TRIGGERS if triggers is None else triggers
        # the entry checks every value (types, ranges, the drive's ease) as a controller file's entry is checked
        e = ControllerEntry(dof or "controller", format_word(w, layout="line"), error=error, trigger_times=times,
                            trigger_values=values, **spec)
        self.spec = e.spec
        self.params, self.dof, self.error = params, dof, e.error
        self.triggers = None if triggers is None else (e.trigger_times, e.trigger_values)
        self.graph = self.to_graph()

    def __repr__(self) -> str:
        g = self.genome
        what = f"genome={list(g)}" if g is not None else f"word={self.word!r}"
        return (f"Controller({what}, gain={self.gain:.4g}, speed={self.speed:.4g}, scale={self.scale:.4g}"
                + (f", dof={self.dof!r}" if self.dof else "") + ")")

    # ------------------------------------------------------------------ construction
    @classmethod
    def fit(cls, motion: Any, dof: str, settings: SearchSettings | None = None, *, seed: int = 0,
            params: Params | None = None, trigger_mode: str = "auto", execution: Execution | None = None
            ) -> "Controller":
        """Fit a controller to DOF ``dof`` of ``motion`` (Algorithm 2, :func:`snnctl.search.fit_dof`).

        ``settings`` (default ``SEARCH_PRESETS["refine"]``), ``seed``, ``params`` and ``execution`` go to
        :func:`~snnctl.search.fit_dof`, ``trigger_mode`` to :func:`~snnctl.search.make_task`.

        Examples
        --------
        >>> from snnctl.motion import load_bundled
        >>> from snnctl.search import SEARCH_PRESETS
        >>> ctl = Controller.fit(load_bundled("walk"), "RightKnee.z", SEARCH_PRESETS["refine"].replace(limit=3,
        ...                      tune=False))
        >>> ctl.dof, len(ctl.genome), ctl.error < 1
        ('RightKnee.z', 7, True)
        """
        from snnctl.search import SEARCH_PRESETS, fit_dof, make_task
        from snnctl.search.settings import Execution
        from snnctl.sim import ABSOLUTE_PARAMS

        settings = SEARCH_PRESETS["refine"] if settings is None else settings
        if params is None:
            params = ABSOLUTE_PARAMS if getattr(settings, "units", None) == "absolute" else DEFAULT_PARAMS
        task = make_task(motion, dof, params=params, trigger_mode=trigger_mode)
        r = fit_dof(task, settings, seed=seed, params=params,
                    execution=Execution(progress=False) if execution is None else execution)
        return cls(r.spec, params=params, dof=dof, triggers=(task.triggers.times, task.triggers.values),
                   error=r.error)

    @classmethod
    def from_file(cls, path: Any, dof: str) -> "Controller":
        """The controller of DOF ``dof`` in a controller file (:func:`snnctl.search.load_controllers`).

        Examples
        --------
        >>> import tempfile
        >>> from snnctl.search import ControllerSet, save_controllers
        >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
        >>> ctl = Controller(word, dof="Knee.z", gain=2.0)
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     path = Path(tmp, "knee.json")
        ...     save_controllers(path, ControllerSet(entries={"Knee.z": ctl.to_entry()}, motion="walk", duration=1.0))
        ...     back = Controller.from_file(path, "Knee.z")
        ...     Controller.from_file(path, "Hip.x")
        Traceback (most recent call last):
        ...
        snnctl.errors.SearchError: ...knee.json: no controller for DOF 'Hip.x'; the file has: Knee.z
        >>> back.spec == ctl.spec, back.dof
        (True, 'Knee.z')
        """
        from snnctl.errors import SearchError
        from snnctl.search import load_controllers

        cs = load_controllers(path)
        if dof not in cs.entries:
            raise SearchError(f"{path}: no controller for DOF {dof!r}; the file has: "
                              f"{', '.join(sorted(cs.entries)[:12])}" + (" ..." if len(cs.entries) > 12 else ""))
        return cls.from_entry(cs.entries[dof], cs.model_params())

    @classmethod
    def from_entry(cls, entry: Any, params: Params = DEFAULT_PARAMS) -> "Controller":
        """The controller of a :class:`~snnctl.search.ControllerEntry`.

        Examples
        --------
        >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
        >>> ctl = Controller(word, dof="Knee.z", triggers=([0.0, 0.5], [0.0, 0.3]))
        >>> back = Controller.from_entry(ctl.to_entry())
        >>> back.spec == ctl.spec, back.dof, back.triggers
        (True, 'Knee.z', ((0.0, 0.5), (0.0, 0.3)))
        """
        return cls(entry.spec, params=params, dof=entry.dof, triggers=(entry.trigger_times, entry.trigger_values),
                   error=entry.error)

    def to_entry(self) -> Any:
        """Its :class:`~snnctl.search.ControllerEntry` (for a :class:`~snnctl.search.ControllerSet` and its file).

        Examples
        --------
        >>> Controller("net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }",
        ...            dof="Knee.z").to_entry().genome
        (0, 0, 0, 0, 0, 5, 5)
        """
        from snnctl.search import ControllerEntry

        times, values = self.triggers if self.triggers else _NO_TRIGGERS
        return ControllerEntry(self.dof or "controller", spec=self.spec, error=self.error, trigger_times=tuple(times),
                               trigger_values=tuple(values))

    # ------------------------------------------------------------------ use
    def drive_signal(self, times: Any, values: Any, t: Any) -> np.ndarray:
        """Its drive θd at times ``t`` through trigger points ``times``, ``values`` (s, radians).

        Examples
        --------
        >>> ctl = Controller("net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }")
        >>> ctl.drive_signal([0.0, 1.0], [0.0, 0.5], [0.0, 0.5]).tolist()
        [0.5, 0.5]
        """
        from snnctl.motion import Triggers, drive_signal

        times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
        return drive_signal(Triggers(times, values, np.full(len(times), -1)), t, self.drive, self.lead, self.ease)

    def __call__(self, targets: Any, theta0: float | None = None, *, backend: str = "reference") -> np.ndarray:
        """θ (radians) on the grid of ``targets`` (desired angles, one per step of ``params.dt``).

        ``theta0``: the initial angle (default ``targets[0]``).
        """
        from snnctl.search import simulate_controller

        targets = np.asarray(targets, dtype=float).ravel()
        th0 = float(targets[0] if theta0 is None else theta0)
        return simulate_controller(self._word_obj, targets, theta0=th0, seed=self.seed, gain=self.gain,
                                   speed=self.speed, scale=self.scale, params=self.params, backend=backend)

    def to_graph(self) -> Any:
        """Its network graph (:func:`snnctl.network.word_to_graph`).

        Examples
        --------
        >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
        >>> g = Controller(word).to_graph()
        >>> g.number_of_nodes(), g.graph["genome"]
        (14, [0, 0, 0, 0, 0, 5, 5])
        """
        from snnctl.network import word_to_graph

        return word_to_graph(self._word_obj, seed=self.seed, gain=self.gain, speed=self.speed, scale=self.scale)

    def _meta(self) -> dict:
        meta = {"dof": self.dof or "", **self.spec.to_dict()}
        meta["genome"] = meta["genome"] or []
        if meta["ease"] is None:
            del meta["ease"]
        return meta

    def to_nir(self, *, extensions: bool = False) -> Any:
        """Its :class:`nir.NIRGraph` (:func:`snnctl.export.nir.controller_to_nir`).

        Examples
        --------
        >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
        >>> graph = Controller(word, dof="Knee.z").to_nir()
        >>> type(graph).__name__, type(graph.nodes["MN"]).__name__
        ('NIRGraph', 'CubaLIF')
        """
        from snnctl.export.nir import controller_to_nir

        return controller_to_nir(self.graph, self.params, name=self.dof or "controller", extensions=extensions,
                                 metadata=self._meta())

    def to_brian2_script(self, path: Any = None) -> str:
        """A standalone Brian2 script of it (:func:`snnctl.export.brian2_script.brian2_script`).

        Its default drive is its own drive through :attr:`triggers` (a step to 0.5 rad for 1 s when there are
        none). With ``path``, the script is also written there.

        Examples
        --------
        Writing the script does not import Brian2; running it does.

        >>> import tempfile
        >>> word = "net theta_d -> theta { bus + { ff eN => syn MN[5] } bus - { ff eN => syn MN[5] } }"
        >>> ctl = Controller(word, dof="Knee.z")
        >>> with tempfile.TemporaryDirectory() as tmp:
        ...     text = ctl.to_brian2_script(Path(tmp, "knee.py"))
        ...     Path(tmp, "knee.py").read_text() == text
        True
        >>> text.splitlines()[0], "controller of DOF Knee.z" in text
        ('#!/usr/bin/env python', True)
        """
        from snnctl._io import atomic_write_text
        from snnctl.export import script_drive
        from snnctl.export.brian2_script import brian2_script

        times, values = self.triggers if self.triggers else _NO_TRIGGERS
        text = brian2_script(self.graph, params=self.params, trigger_times=times, trigger_values=values,
                             meta=self._meta(), drive=script_drive(self.to_entry(), self.params.dt),
                             filename="script.py" if path is None else Path(path).name)
        if path is not None:
            atomic_write_text(Path(path), text)
        return text
