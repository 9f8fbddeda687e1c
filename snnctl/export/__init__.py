"""Controllers out of snnctl: NIR graphs (:mod:`snnctl.export.nir`) and standalone Brian2 scripts
(:mod:`snnctl.export.brian2_script`).

>>> from snnctl.export import FORMATS
>>> FORMATS
('nir', 'brian2', 'graph')
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from snnctl._lazy import lazy_exports

__all__ = ["FORMATS", "INDEX", "entry_graph", "entry_target", "script_drive", "safe_name", "export_file_names"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "snnctl.export._common": ("INDEX", "entry_graph", "entry_target", "export_file_names", "safe_name", "script_drive"),
})

if TYPE_CHECKING:
    from snnctl.export._common import INDEX, entry_graph, entry_target, export_file_names, safe_name, script_drive

#: The formats of ``snnctl export``.
FORMATS = ("nir", "brian2", "graph")
