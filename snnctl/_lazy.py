"""Lazy exports of a package (PEP 562): each public name is imported from its module when it is first read.

A command imports only the layers it uses: ``snnctl --version`` loads none of NumPy, networkx, SciPy or numba,
and ``snnctl reconstruct`` none of the readers, plots and baselines it does not need. A package keeps its whole
public API (every name of its ``__all__`` still works, ``from snnctl.motion import read_bvh`` too); a name is
imported on its first read and is then a plain attribute.

A public name that is also the name of one of the package's modules (``snnctl.search.reconstruct``, the
function, in ``reconstruct.py``) must be imported eagerly: importing the module sets the package's attribute
of that name to the module, which would hide the function from a lazy lookup.

>>> import types
>>> pkg = types.ModuleType("pkg")
>>> pkg.__getattr__, pkg.__dir__ = lazy_exports(pkg, {"json": ("dumps",)})
>>> pkg.dumps([1])
'[1]'
>>> "dumps" in vars(pkg), "dumps" in pkg.__dir__()
(True, True)
"""

from __future__ import annotations

import importlib
import types
from collections.abc import Callable, Iterable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: types.ModuleType | str, exports: Mapping[str, Iterable[str]], *,
                 submodules: Iterable[str] = ()) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The module ``__getattr__`` and ``__dir__`` of ``package`` that import each name of ``exports`` (module name
    → names it defines) from its module when first read, and keep it in the package's namespace.

    ``package``: the package module, or its ``__name__`` (from its own ``__init__``). ``submodules``: names of
    the package's modules that are attributes too, imported when first read (``snnctl.motion`` after
    ``import snnctl``).
    """
    import sys

    namespace = (sys.modules[package] if isinstance(package, str) else package).__dict__
    name_of = namespace["__name__"]
    where = {name: module for module, names in exports.items() for name in names}
    subs = frozenset(submodules)

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is not None:
            value = getattr(importlib.import_module(module), name)
        elif name in subs:
            value = importlib.import_module(f"{name_of}.{name}")
        else:
            raise AttributeError(f"module {name_of!r} has no attribute {name!r}")
        namespace[name] = value  # read once: later reads are plain attribute lookups
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *where, *subs})

    return __getattr__, __dir__
