"""Motion clips shipped with snnctl; see ``ATTRIBUTION.md`` and :mod:`snnctl.motion.datasets`."""
