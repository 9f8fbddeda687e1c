"""Controllers out of snnctl: NIR graphs (:mod:`snnctl.export.nir`) and standalone Brian2 scripts
(:mod:`snnctl.export.brian2_script`).

>>> from snnctl.export import FORMATS
>>> FORMATS
('nir', 'brian2', 'graph')
"""

from snnctl.export._common import entry_graph, entry_target, safe_name, script_drive

__all__ = ["FORMATS", "entry_graph", "entry_target", "script_drive", "safe_name"]

#: The formats of ``snnctl export``.
FORMATS = ("nir", "brian2", "graph")
