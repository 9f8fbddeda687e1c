"""Where snnctl's user guides are: shipped in the package (``snnctl/docs/``, copied there by the wheel's build
step) or, in a checkout, the repository's ``docs/``; so a report can point to a guide a wheel user has.

Examples
--------
>>> guide("motion").name
'motion.md'
>>> guide_reference("motion").startswith("snnctl's motion guide (")
True
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["guide", "guide_reference"]

_PACKAGE = Path(__file__).resolve().parent


def guide(name: str) -> Path | None:
    """The file of the guide ``name`` (``"motion"`` for ``docs/motion.md``), or ``None`` where it is not there.

    Examples
    --------
    >>> guide("motion").name, guide("no-such-guide")
    ('motion.md', None)
    """
    for folder in (_PACKAGE / "docs", _PACKAGE.parent / "docs"):
        path = folder / f"{name}.md"
        if path.is_file():
            return path
    return None


def guide_reference(name: str) -> str:
    """How a report names the guide ``name``: a link to its file on this machine, and its place in the source.

    Examples
    --------
    >>> guide_reference("no-such-guide")
    "snnctl's no-such-guide guide (docs/no-such-guide.md in snnctl's source)"
    """
    path = guide(name)
    source = f"docs/{name}.md in snnctl's source"
    return f"snnctl's {name} guide ({source}: {path.as_uri()})" if path else f"snnctl's {name} guide ({source})"
