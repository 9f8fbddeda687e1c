"""Brian2 export: a standalone ``.py`` script per controller that needs only ``brian2`` and ``numpy``.

The script is not a restatement of the model: it carries the source of :mod:`snnctl.sim.brian2_backend`
(its equation strings, its schedule, :func:`~snnctl.sim.brian2_backend.build_network` and
:func:`~snnctl.sim.brian2_backend.run_network`) with the imports from snnctl replaced by the controller's
compiled arrays (:func:`snnctl.sim.reference.compile_batch`, every float written with ``repr``, which
round-trips exactly) and the model parameters. It therefore builds the same :class:`brian2.Network` as
``snnctl simulate --backend brian2`` and gives the same spikes, bit for bit.

No text of the controller file is ever written into the script as code or inside its docstring: names and
settings enter as ``repr()`` of plain Python values (``CONTROLLER``, ``NEURONS``), and the docstring shows a DOF
name or a file name only through a whitelist of letters, digits and ``._-``. The script is compiled before it is
returned, so a script that would not run is never written.

Run it as ``python script.py`` (drive: the controller's own drive through its stored triggers — the staircase
computed in the script, or an interpolant's samples embedded by snnctl, ``drive=``) or with
``--theta-d FILE.npy`` (one desired angle per step, radians), ``--steps N``, ``--target cython``,
``-o spikes.npz`` (``theta``, ``spikes`` (steps × neurons, bool), ``neurons``) and ``--print`` (one line
``step neuron`` per spike).

Examples
--------
>>> from snnctl.network import genome_graph
>>> hostile = "x" + '"' * 3 + "; import os"  # a DOF name that would end a docstring
>>> text = brian2_script(genome_graph([0, 0, 0, 0, 0, 1, 1]), trigger_times=[0.0, 0.1], trigger_values=[0.0, 0.5],
...                      meta={"dof": hostile}, filename="knee.py")
>>> compile(text, "knee.py", "exec") is not None
True
>>> text.splitlines()[1][3:]
'Brian2 simulation of the snnctl controller of DOF x_____import_os (exact name: CONTROLLER["dof"])'
>>> "python knee.py --theta-d angles.npy" in text
True
>>> imports = [line for line in text.splitlines() if line.lstrip().startswith(("import ", "from "))]
>>> sorted({line.split()[1].split(".")[0] for line in imports})
['__future__', 'argparse', 'brian2', 'collections', 'numpy', 'os', 'pathlib', 'sys', 'tempfile', 'types', 'typing']
"""

from __future__ import annotations

import ast
import inspect
from dataclasses import asdict
from typing import Any, Sequence

import numpy as np

from snnctl.errors import ExportError, SimulationInputError
from snnctl.sim.params import DEFAULT_PARAMS, Params

__all__ = ["brian2_script", "backend_source"]

#: What the script defines in place of the backend's imports from snnctl.
_STUBS = ("BackendError", "DEFAULT_PARAMS", "Batch", "compile_batch")


def backend_source() -> str:
    """The source of :mod:`snnctl.sim.brian2_backend` without its docstrings (their examples use snnctl, which
    the script stands without), its imports from snnctl and its ``if TYPE_CHECKING:`` block.

    Examples
    --------
    >>> src = backend_source()
    >>> "from snnctl" in src, "if TYPE_CHECKING:" in src, "def build_network(" in src
    (False, False, True)
    >>> compile(src, "brian2_backend.py", "exec").co_filename
    'brian2_backend.py'
    """
    from snnctl.sim import brian2_backend

    src = inspect.getsource(brian2_backend)
    tree = ast.parse(src)
    drop: set = set()
    body = tree.body
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        drop.update(range(body[0].lineno, (body[0].end_lineno or body[0].lineno) + 1))
    for node in body:
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in ("snnctl", "__future__"):
            drop.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
            extra = [a.name for a in node.names if node.module != "__future__" and a.name not in _STUBS]
            if extra:
                raise ExportError(f"snnctl.sim.brian2_backend imports {', '.join(extra)} from {node.module}, which "
                                  "the standalone script does not provide: extend snnctl.export.brian2_script")
        elif isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            drop.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))  # names for the type checker only
        elif isinstance(node, ast.Import) and any(a.name.split(".")[0] == "snnctl" for a in node.names):
            raise ExportError("snnctl.sim.brian2_backend imports snnctl at module level, which the standalone "
                              "script cannot: extend snnctl.export.brian2_script")
    for defn in ast.walk(tree):
        if isinstance(defn, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and len(defn.body) > 1:
            first = defn.body[0]
            value = first.value if isinstance(first, ast.Expr) else None
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                drop.update(range(first.lineno, (first.end_lineno or first.lineno) + 1))
    lines = src.splitlines()
    return "\n".join(line for i, line in enumerate(lines, 1) if i not in drop).strip() + "\n"


def _literal(a: np.ndarray) -> str:
    a = np.asarray(a)
    if a.dtype == bool:
        return f"np.array({a.astype(bool).tolist()!r}, dtype=bool)"
    if np.issubdtype(a.dtype, np.integer):
        return f"np.array({a.astype(np.int64).tolist()!r}, dtype=np.int64)"
    return f"np.array({[float(x) for x in a.astype(np.float64).ravel()]!r}, dtype=np.float64)"


_HEADER = '''#!/usr/bin/env python
"""{title}

Generated by snnctl {version}: a standalone Brian2 simulation of one spiking joint controller
(Polykretis et al. 2023) that needs only brian2 and numpy. The model code below is snnctl's Brian2
backend (snnctl.sim.brian2_backend); the network is embedded as its compiled arrays.

    python {script}                       # drive: the controller's own drive through its triggers
    python {script} --theta-d angles.npy  # one desired angle (radians) per step of dt
    python {script} -o spikes.npz --print # save theta/spikes, print one "step neuron" line per spike
"""

from __future__ import annotations

import argparse
import sys
import types

import numpy as np


class BackendError(ValueError):
    """A Brian2 code-generation target that is not supported."""


class Batch(types.SimpleNamespace):
    """The compiled network (snnctl.sim.reference.Batch's arrays, embedded)."""


def compile_batch(graphs, params):  # the script embeds its compiled network
    raise BackendError("this script simulates its embedded network only")


DEFAULT_PARAMS = types.SimpleNamespace(**{params!r})

# ---------------------------------------------------------------- snnctl.sim.brian2_backend
'''

_FOOTER = '''
# ---------------------------------------------------------------- the controller
CONTROLLER = {meta!r}
NEURONS = {neurons!r}
NET = Batch(
{fields}
)
TRIGGER_TIMES = np.array({times!r}, dtype=np.float64)
TRIGGER_VALUES = np.array({values!r}, dtype=np.float64)
THETA0 = {theta0!r}
#: The controller's drive sampled on its grid by snnctl (None: Algorithm 1's staircase, computed below).
DRIVE = {drive}


def staircase(n_steps):
    """Algorithm 1's target: between trigger k and k+1, the value at trigger k+1 (radians per step)."""
    t = np.arange(n_steps) * DEFAULT_PARAMS.dt
    k = np.searchsorted(TRIGGER_TIMES - TRIGGER_TIMES[0], t, side="right")
    return TRIGGER_VALUES[np.minimum(k, len(TRIGGER_TIMES) - 1)]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--theta-d", help=".npy of desired angles, one per step (default: the controller's drive)")
    parser.add_argument("--steps", type=int, default=None, help="number of steps (default: the whole input)")
    parser.add_argument("--theta0", type=float, default=None, help="initial joint angle (default: as snnctl)")
    parser.add_argument("--target", default="numpy", choices=TARGETS, help="Brian2 code generation target")
    parser.add_argument("-o", "--output", help="write theta, spikes and neuron names to this .npz")
    parser.add_argument("--print", action="store_true", help="print one line 'step neuron' per spike")
    args = parser.parse_args(argv)
    import brian2 as b2

    if args.theta_d:
        theta_d = np.asarray(np.load(args.theta_d), dtype=np.float64).ravel()
        theta0 = args.theta0
    elif DRIVE is not None:
        theta_d = DRIVE
        theta0 = THETA0 if args.theta0 is None else args.theta0
    else:
        span = TRIGGER_TIMES[-1] - TRIGGER_TIMES[0]
        theta_d = staircase(int(round(span / DEFAULT_PARAMS.dt)) + 1)
        theta0 = THETA0 if args.theta0 is None else args.theta0
    if args.steps is not None:
        theta_d = theta_d[:args.steps]
    b2.start_scope()
    network, objects = build_network(NET, theta_d[None, :], params=DEFAULT_PARAMS, theta0=theta0,
                                     target=args.target)
    out = run_network(network, objects)
    spikes, theta = out["spikes"], out["theta"][0]
    if args.print:
        for step, i in zip(*np.nonzero(spikes)):
            print(step, NEURONS[i])
    print(f"{{CONTROLLER.get('dof', 'controller')}}: {{len(theta_d)}} steps, {{int(spikes.sum())}} spikes, "
          f"final theta {{float(theta[-1])!r}} rad", file=sys.stderr if args.print else sys.stdout)
    if args.output:
        np.savez(args.output, theta=theta, spikes=spikes, neurons=np.array(NEURONS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
'''


def _finite(value: Any, what: str) -> list[float]:
    """``value`` as a non-empty list of finite floats, or :class:`SimulationInputError` naming ``what``."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise SimulationInputError(f"{what}: expected a sequence of numbers, got {type(value).__name__}") from None
    if a.ndim != 1 or a.size == 0:
        raise SimulationInputError(f"{what}: expected a non-empty 1-D sequence of numbers, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise SimulationInputError(f"{what}: value {int(np.argmax(~np.isfinite(a)))} is not finite")
    return [float(x) for x in a]


def _drive_inputs(trigger_times: Any, trigger_values: Any, drive: Any,
                  theta0: Any) -> tuple[list[float], list[float], list[float] | None]:
    """The script's trigger times and values (empty when only ``drive`` is given) and drive samples, checked."""
    if (trigger_times is None) != (trigger_values is None):
        raise SimulationInputError("brian2_script: give trigger_times and trigger_values together (or neither, "
                                   "with drive=, a θd array)")
    if trigger_times is None and drive is None:
        raise SimulationInputError("brian2_script: give the script's drive: drive= (a θd array, radians, one per "
                                   "step of dt) or trigger_times= and trigger_values= (its staircase)")
    times = [] if trigger_times is None else _finite(trigger_times, "trigger_times")
    values = [] if trigger_values is None else _finite(trigger_values, "trigger_values")
    if len(times) != len(values):
        raise SimulationInputError(f"brian2_script: {len(times)} trigger_times but {len(values)} trigger_values")
    if theta0 is not None:
        _finite([theta0], "theta0")
    return times, values, None if drive is None else _finite(drive, "drive")


def _plain(value: Any) -> Any:
    """``value`` as plain Python (NumPy scalars and arrays to numbers and lists, tuples to lists), so that its
    ``repr()`` is a literal that needs nothing imported."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _docstring_text(text: str, fallback: str) -> str:
    """``text`` as it may appear in the script's docstring: letters, digits and ``._-`` kept, anything else ``_``
    (``fallback`` if nothing is left). A quote, a backslash or a newline could end or change the docstring."""
    out = "".join(ch if (ch.isalnum() and ch.isprintable()) or ch in "._-" else "_" for ch in str(text))
    return out if out.strip("._-") else fallback


def brian2_script(graph: Any, *, params: Params = DEFAULT_PARAMS, trigger_times: Sequence[float] | None = None,
                  trigger_values: Sequence[float] | None = None, theta0: float | None = None,
                  meta: dict | None = None, drive: Any = None, filename: str = "script.py") -> str:
    """The text of a standalone Brian2 script simulating one controller.

    Parameters
    ----------
    graph : networkx.DiGraph
        The controller's network graph (:func:`snnctl.network.word_to_graph`).
    params : Params
        The model parameters.
    trigger_times, trigger_values : sequence of float, optional
        The controller's trigger points (s, radians): the script's default drive is their staircase. Needed
        unless ``drive`` is given.
    theta0 : float, optional
        Initial joint angle of that drive (default: the first trigger value; with ``drive`` and no triggers, the
        drive's first sample).
    meta : dict, optional
        What the script says about the controller (``dof``, ``word``, genes): its ``CONTROLLER``; the DOF is
        named in its title (through a whitelist of characters; the exact name is ``CONTROLLER["dof"]``).
    drive : sequence of float, optional
        The default drive's samples: a plain θd input (radians, one per step of ``params.dt``), embedded
        exactly; default: the staircase of the triggers, computed by the script.
    filename : str
        The script's file name, for the usage lines of its docstring (through the same whitelist).

    Raises
    ------
    SimulationInputError
        For neither triggers nor ``drive``, only one of ``trigger_times`` and ``trigger_values``, or values that
        are not finite numbers.
    ExportError
        If the text would not compile (never expected: it is checked so that no such script is written).

    Examples
    --------
    >>> import numpy as np
    >>> from snnctl.network import genome_graph
    >>> text = brian2_script(genome_graph([0, 0, 0, 0, 0, 1, 1]), drive=np.linspace(0.0, 0.5, 200))
    >>> "DRIVE = np.array([0.0, " in text
    True
    """
    from snnctl import __version__
    from snnctl.sim.reference import Batch, compile_batch

    times, values, samples = _drive_inputs(trigger_times, trigger_values, drive, theta0)

    net = compile_batch([graph], params)
    local = list(net.local[0])
    neurons = [str(net.node_ids[0][local.index(i)]) for i in range(len(net.kind))]
    fields = []
    for name in Batch._fields:
        value = getattr(net, name)
        if name in ("kernel", "slots", "node_ids", "local"):
            continue
        if isinstance(value, np.ndarray):
            fields.append(f"    {name}={_literal(value)},")
        elif isinstance(value, (int, float, np.integer, np.floating)):
            fields.append(f"    {name}={float(value) if isinstance(value, (float, np.floating)) else int(value)!r},")
    meta = _plain(dict(meta or {}))
    title = "Brian2 simulation of an snnctl controller"
    if "dof" in meta:
        shown = _docstring_text(meta["dof"], "(unnamed)")
        title = (f"Brian2 simulation of the snnctl controller of DOF {shown}"
                 + ("" if shown == meta["dof"] else ' (exact name: CONTROLLER["dof"])'))
    header = _HEADER.format(title=title, version=_docstring_text(__version__, "?"),
                            script=_docstring_text(filename, "script.py"), params=_plain(asdict(params)))
    footer = _FOOTER.format(meta=meta, neurons=neurons, fields="\n".join(fields), times=times, values=values,
                            theta0=(float(theta0) if theta0 is not None else values[0] if values else None),
                            drive="None" if samples is None else f"np.array({samples!r}, dtype=np.float64)")
    text = header + backend_source() + footer
    try:
        compile(text, _docstring_text(filename, "script.py"), "exec", dont_inherit=True)
    except (SyntaxError, ValueError) as exc:
        raise ExportError(f"the Brian2 script of controller {meta.get('dof', '')!r} would not compile ({exc}); "
                          "this is a bug in snnctl.export.brian2_script") from None
    return text
