"""Controllers out of snnctl: NIR graphs (:mod:`snnctl.export.nir`) and standalone Brian2 scripts
(:mod:`snnctl.export.brian2_script`).

>>> from snnctl.export import FORMATS
>>> FORMATS
('nir', 'brian2', 'graph')
"""

from snnctl.export._common import INDEX, entry_graph, entry_target, export_file_names, safe_name, script_drive

__all__ = ["FORMATS", "INDEX", "entry_graph", "entry_target", "script_drive", "safe_name", "export_file_names"]

#: The formats of ``snnctl export``.
FORMATS = ("nir", "brian2", "graph")
